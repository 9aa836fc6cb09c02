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
  // The runs went to the strategies' own stores, not the trained one.
  EXPECT_TRUE(runner.store().dispenses().empty());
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

TEST(SimulatedRunner, TheBaselineLaneHasNoModelsAndAStrategyNotPreparedIsRefused) {
  Backends fake;
  TempPath store("store.sqlite");
  SimulatedRunnerOptions o;
  o.store_path = store.path;
  o.train_trials = 3;
  SimulatedRunner runner(fake.b, o);
  runner.prepare({Strategy::baseline});
  // The store is trained (the baseline's timing and start tilt come from it too); the only
  // models made are the training check's: the baseline's lane fits none.
  EXPECT_EQ(runner.trained_cycles(), 3);
  EXPECT_EQ(fake.models_made, 1);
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

TEST(SimulatedRunner, StrategiesThatMustNotReadTheTruthNeverDoButTheirResultsAreScoredByIt) {
  Backends fake;
  fake.failing_truth = true;  // a decision that reads ports().truth fails this test
  TempPath store("store.sqlite");
  SimulatedRunnerOptions o;
  o.store_path = store.path;
  o.train_trials = 4;
  const std::vector<Strategy> honest{Strategy::gpr, Strategy::baseline, Strategy::baseline_saturate,
                                     Strategy::gpr_no_pour};
  SimulatedRunner runner(fake.b, o);
  runner.prepare(honest);
  for (Strategy s : honest) {
    const auto r = runner.run({1, 60, 1800, 42}, s, 42);
    ASSERT_TRUE(r.true_dispensed_mg.has_value()) << granular::supervisor::to_string(s);
    // The referee saw what arrived: the scale's result within what the transfer spills.
    EXPECT_NEAR(*r.true_dispensed_mg, r.dispensed_mg, 0.2) << granular::supervisor::to_string(s);
  }
}

TEST(SimulatedRunner, EachStrategyLearnsInItsOwnCopyOfTheTrainedStore) {
  Backends fake;
  TempPath store("store.sqlite");
  SimulatedRunnerOptions o;
  o.store_path = store.path;
  o.train_trials = 4;
  SimulatedRunner runner(fake.b, o);
  runner.prepare({Strategy::gpr, Strategy::baseline});
  const auto gpr_before = runner.digest(Strategy::gpr);
  const auto baseline_before = runner.digest(Strategy::baseline);
  ASSERT_TRUE(gpr_before && baseline_before);
  EXPECT_EQ(gpr_before->sha256, baseline_before->sha256);  // both start from the trained store
  EXPECT_EQ(gpr_before->sha256.size(), 64u);
  const std::string trained = runner.store().trials_sha256();
  EXPECT_EQ(gpr_before->sha256, trained);

  (void)runner.run({1, 60, 1800, 42}, Strategy::gpr, 42);
  const auto gpr_after = runner.digest(Strategy::gpr);
  EXPECT_NE(gpr_after->sha256, gpr_before->sha256);
  EXPECT_GT(gpr_after->trials, gpr_before->trials);
  // Nothing gpr did reached the baseline's store or the trained one.
  EXPECT_EQ(runner.digest(Strategy::baseline)->sha256, baseline_before->sha256);
  EXPECT_EQ(runner.store().trials_sha256(), trained);
  EXPECT_TRUE(runner.store().dispenses().empty());
}
