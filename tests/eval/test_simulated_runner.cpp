// SimulatedRunner against fake backends: training on first use, a fresh world per request
// with the request's container mass and seed, results from the supervisor's dispense.
#include <gtest/gtest.h>

#include "fake_backends.hpp"
#include "granular/common/errors.hpp"
#include "granular/eval/simulated_runner.hpp"

using namespace granular::eval;
using evalfake::Backends;
using evalfake::TempPath;

TEST(SimulatedRunner, TrainsWhenTheStoreHasNoModelsThenDispensesOnFreshWorlds) {
  Backends fake;
  TempPath store("store.sqlite");
  SimulatedRunnerOptions o;
  o.store_path = store.path;
  o.train_trials = 4;
  SimulatedRunner runner(fake.b, o);
  int last_done = 0;
  runner.prepare({Strategy::gpr, Strategy::baseline}, [&](int done, int total) {
    EXPECT_EQ(total, 4);
    last_done = done;
  });
  EXPECT_EQ(last_done, 4);
  EXPECT_EQ(runner.trained_cycles(), 4);
  EXPECT_GE(runner.store().trial_count(granular::store::TrialKind::scoop, runner.cell().name,
                                       runner.cell().material.name),
            4u);
  const std::size_t opened_before = fake.opened.size();
  const auto r = runner.run({1, 60, 1800, 42}, Strategy::gpr, 42);
  ASSERT_EQ(fake.opened.size(), opened_before + 1);
  EXPECT_DOUBLE_EQ(fake.opened.back().container_mg, 1800);
  EXPECT_EQ(fake.opened.back().seed, 42u);
  EXPECT_DOUBLE_EQ(r.target_mg, 60);
  EXPECT_EQ(r.strategy, Strategy::gpr);
  EXPECT_TRUE(r.within_tolerance) << r.message;
  const auto b = runner.run({1, 60, 1800, 42}, Strategy::baseline, 42);
  EXPECT_EQ(fake.opened.size(), opened_before + 2);
  EXPECT_EQ(b.strategy, Strategy::baseline);
  EXPECT_EQ(runner.store().dispenses().size(), 2u);
}

TEST(SimulatedRunner, ASecondBenchOnTheSameStoreDoesNotRetrain) {
  Backends fake;
  TempPath store("store.sqlite");
  SimulatedRunnerOptions o;
  o.store_path = store.path;
  o.train_trials = 3;
  {
    SimulatedRunner first(fake.b, o);
    first.prepare({Strategy::gpr});
    EXPECT_EQ(first.trained_cycles(), 3);
  }
  SimulatedRunner second(fake.b, o);
  second.prepare({Strategy::gpr});
  EXPECT_EQ(second.trained_cycles(), 0);
}

TEST(SimulatedRunner, BaselineNeedsNoModels) {
  Backends fake;
  TempPath store("store.sqlite");
  SimulatedRunnerOptions o;
  o.store_path = store.path;
  SimulatedRunner runner(fake.b, o);
  runner.prepare({Strategy::baseline});
  EXPECT_EQ(fake.models_made, 0);
  EXPECT_NO_THROW((void)runner.run({1, 40, 2000, 1}, Strategy::baseline, 1));
  EXPECT_THROW((void)runner.run({1, 40, 2000, 1}, Strategy::gpr, 1), granular::UsageError);
}

TEST(SimulatedRunner, RefusesHardwareCellsMissingBackendsAndBadMaterial) {
  Backends fake;
  TempPath store("store.sqlite");
  SimulatedRunnerOptions o;
  o.store_path = store.path;
  o.cell.kind = "hardware";
  EXPECT_THROW(SimulatedRunner(fake.b, o), granular::UsageError);
  o.cell.kind = "simulated";
  o.material = "unobtainium";
  EXPECT_THROW(SimulatedRunner(fake.b, o), granular::UsageError);
  o.material.clear();
  granular::supervisor::CellBackends none;
  EXPECT_THROW(SimulatedRunner(none, o), granular::CellFault);
  o.train_trials = 0;
  EXPECT_THROW(SimulatedRunner(fake.b, o), granular::UsageError);
}

namespace {

/// A robot that faults on every scoop: training cycles on it end in a CellFault.
class FaultyRobot : public granular::supervisor::RobotPort {
 public:
  explicit FaultyRobot(granular::supervisor::RobotPort& inner) : inner_(inner) {}
  void go_home() override { inner_.go_home(); }
  void stroke(const granular::supervisor::Stroke& s) override { inner_.stroke(s); }
  void scoop(const granular::supervisor::ScoopPath&, granular::supervisor::ScoopDive) override {
    throw granular::CellFault("robot: cannot plan the scoop");
  }
  void pour(const granular::supervisor::PourParams& p) override { inner_.pour(p); }
  void tilt_and_hold(double t, granular::Nanoseconds h) override { inner_.tilt_and_hold(t, h); }
  void hold(granular::Nanoseconds h) override { inner_.hold(h); }
  void transfer_to_target() override { inner_.transfer_to_target(); }
  void empty_into_source() override { inner_.empty_into_source(); }

 private:
  granular::supervisor::RobotPort& inner_;
};

class SometimesFaultySession : public granular::supervisor::CellSession {
 public:
  SometimesFaultySession(std::unique_ptr<granular::supervisor::CellSession> inner, bool faulty)
      : inner_(std::move(inner)), robot_(*inner_->ports().robot), faulty_(faulty) {}
  granular::Clock& clock() override { return inner_->clock(); }
  const granular::supervisor::CellConfig& config() const override { return inner_->config(); }
  granular::supervisor::CellPorts ports() override {
    auto p = inner_->ports();
    if (faulty_) p.robot = &robot_;
    return p;
  }
  std::vector<std::pair<std::string, std::string>> status() override { return {}; }

 private:
  std::unique_ptr<granular::supervisor::CellSession> inner_;
  FaultyRobot robot_;
  bool faulty_;
};

}  // namespace

TEST(SimulatedRunner, TrainingCyclesThatFaultAreSkippedUntilTooManyFail) {
  for (const int faulty_every : {3, 1}) {
    Backends fake;
    auto inner = fake.b.open_simulated;
    int opened = 0;
    fake.b.open_simulated = [&, inner](const granular::supervisor::CellConfig& c,
                                       const granular::supervisor::SimulatedCellOptions& o)
        -> std::unique_ptr<granular::supervisor::CellSession> {
      const bool faulty = opened++ > 0 && opened % faulty_every == 0;  // the probe is fine
      return std::make_unique<SometimesFaultySession>(inner(c, o), faulty);
    };
    TempPath store("store.sqlite");
    SimulatedRunnerOptions o;
    o.store_path = store.path;
    o.train_trials = 9;
    SimulatedRunner runner(fake.b, o);
    if (faulty_every == 3) {
      runner.prepare({Strategy::gpr});
      EXPECT_EQ(runner.trained_cycles(), 9);
      EXPECT_EQ(runner.failed_cycles(), 3);
    } else {
      try {
        runner.prepare({Strategy::gpr});
        FAIL() << "every cycle faulted and training went on";
      } catch (const granular::CellFault& e) {
        EXPECT_NE(std::string(e.what()).find("cannot plan the scoop"), std::string::npos)
            << e.what();
      }
    }
  }
}
