// Faults on the links during whole `gpr` dispenses on the in-process cell (label
// reliability): the host's end of the CAN bus and of the EGM link is wrapped with the fault
// decorators (SimulatedCell's LinkFaults hook); the world, the board and the controller are
// untouched. Under 5 % dropped, truncated, duplicated or delayed CAN frames, a bus-off in
// the middle, and 5 % EGM packet loss, each dispense must either succeed within tolerance by
// the world's truth, or fail safely: a typed CellFault, the motor stopped, the robot
// holding still, the dispense stored as failed, no trial half-written, nothing reported as
// success that is not.
//
// The models come from a store trained once (10 cycles on the fault-free cell), shared by
// the test processes: CTest's fixture `reliability_models` runs `granular train` first;
// run by hand, the first test trains it in-process.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <type_traits>
#include <variant>

#include "granular/adapters/gpr_models.hpp"
#include "granular/cell/simulated_cell.hpp"
#include "granular/common/errors.hpp"
#include "granular/rig/faulty_can_bus.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/supervisor.hpp"
#include "granular/supervisor/trainer.hpp"
#include "lossy_egm_transport.hpp"

namespace gsv = granular::supervisor;
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using granular::Nanoseconds;

namespace {

const fs::path kModelsStore =
    fs::path(GRANULAR_BINARY_DIR) / "tests" / "reliability" / "reliability-models.sqlite";

/// The trained store: made once (under a file lock, so parallel test processes wait for
/// the first), then only read.
const fs::path& models_store() {
  static const bool ready = [] {
    fs::create_directories(kModelsStore.parent_path());
    const std::string lock_path = kModelsStore.string() + ".lock";
    const int fd = ::open(lock_path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (fd < 0 || ::flock(fd, LOCK_EX) != 0) throw std::runtime_error("cannot lock " + lock_path);
    if (!fs::exists(kModelsStore)) {
      const fs::path tmp = kModelsStore.string() + ".tmp";
      fs::remove(tmp);
      {
        granular::store::TrialStore store(tmp);
        std::mt19937_64 rng(1);
        gsv::SimulatedCellOptions o;
        o.container_mg = 2000;
        o.seed = 1;
        granular::cell::SimulatedCell cell(gsv::builtin_simulated_cell(), o);
        gsv::Trainer trainer(cell.clock(), cell.config(), cell.ports(), store);
        for (int i = 0; i < 10; ++i) trainer.run_cycle(rng);
      }
      fs::remove(tmp.string() + "-wal");
      fs::remove(tmp.string() + "-shm");
      fs::rename(tmp, kModelsStore);
    }
    ::flock(fd, LOCK_UN);
    ::close(fd);
    return true;
  }();
  (void)ready;
  return kModelsStore;
}

/// A copy of the trained store for one test, so each test's dispense is its own.
struct TestStore {
  TestStore()
      : path(fs::temp_directory_path() /
             ("granular-faults-" + std::to_string(::getpid()) + ".sqlite")) {
    remove_files();
    fs::copy_file(models_store(), path);
  }
  ~TestStore() { remove_files(); }
  void remove_files() const {
    std::error_code ec;
    for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(path.string() + suffix, ec);
  }
  fs::path path;
};

struct Faults {
  granular::rig::CanFaults can;               ///< from the start of the dispense
  double egm_loss = 0.0;                      ///< both directions
  Nanoseconds bus_off_at{0}, bus_off_for{0};  ///< after the dispense started; 0: none
};

struct Outcome {
  bool succeeded = false;
  std::string message;
  granular::rig::FaultyCanBus* can = nullptr;
  reliability::LossyEgmTransport* egm = nullptr;
  std::uint64_t robot_comm_timeouts = 0;
  int bus_off_ms = 0;  ///< how long the host's controller was bus-off
};

constexpr double kTargetMg = 60.0, kSourceMg = 2200.0;
constexpr std::uint64_t kSeed = 9;

/// One gpr dispense of 60 mg from 2200 mg (seed 9) under `faults`, checked: success within
/// tolerance by the world's truth, or a safe failure. Returns what happened.
Outcome dispense_under(const Faults& faults) {
  TestStore ts;
  Outcome out;
  granular::cell::LinkFaults hooks;
  hooks.wrap_host_can = [&](granular::can::CanBus& bus,
                            granular::Clock& clock) -> std::unique_ptr<granular::can::CanBus> {
    auto f = std::make_unique<granular::rig::FaultyCanBus>(bus, clock, 77);
    out.can = f.get();
    return f;
  };
  hooks.wrap_host_egm = [&](granular::egm::EgmTransport& t,
                            granular::Clock&) -> std::unique_ptr<granular::egm::EgmTransport> {
    auto l = std::make_unique<reliability::LossyEgmTransport>(t, 0.0, 78);
    out.egm = l.get();
    return l;
  };
  gsv::SimulatedCellOptions o;
  o.container_mg = kSourceMg;
  o.seed = kSeed;
  granular::cell::SimulatedCell cell(gsv::builtin_simulated_cell(), o, hooks);
  EXPECT_NE(out.can, nullptr);
  EXPECT_NE(out.egm, nullptr);
  if (out.can == nullptr || out.egm == nullptr) return out;
  granular::store::TrialStore store(ts.path);
  const std::size_t trials_before = store.all_trials().size();
  auto models = granular::adapters::make_gpr_models(store, cell.config());
  gsv::CellPorts ports = cell.ports();
  ports.scoop_model = &models->scoop();
  ports.pour_model = &models->pour();
  gsv::Supervisor sv(cell.clock(), cell.config(), ports, store);

  // The faults start with the dispense (the cell came up on clean links).
  out.can->faults = faults.can;
  out.egm->set_loss(faults.egm_loss);
  granular::Clock& clock = cell.clock();
  std::optional<granular::Clock::ActivityId> bus_off;
  if (faults.bus_off_for > Nanoseconds{0}) {
    const Nanoseconds on = clock.now() + faults.bus_off_at, off = on + faults.bus_off_for;
    auto* can = out.can;
    int* ms = &out.bus_off_ms;
    bus_off = clock.schedule_periodic("test.bus_off", 1ms, [can, on, off, ms](Nanoseconds now) {
      can->faults.bus_off = now >= on && now < off;
      if (can->faults.bus_off) ++*ms;
    });
  }
  const double target_before_mg = cell.world().mass_in_target_mg();
  try {
    const gsv::DispenseResult r = sv.dispense({kTargetMg, gsv::Strategy::gpr});
    out.succeeded = r.within_tolerance;
    out.message = r.message;
    const double truth_mg = cell.world().mass_in_target_mg() - target_before_mg;
    std::printf(
        "dispense returned: %.3f mg by the scale, %.3f mg by the world's truth, within tolerance "
        "%d\n",
        r.dispensed_mg, truth_mg, r.within_tolerance ? 1 : 0);
    EXPECT_NEAR(r.dispensed_mg, truth_mg, 0.5) << "the reported amount is not what the world holds";
    if (r.within_tolerance) {
      EXPECT_LE(std::abs(truth_mg - kTargetMg), r.tolerance_mg)
          << "reported as a success, but it is not";
      EXPECT_TRUE(r.message.empty()) << r.message;
    }
  } catch (const granular::CellFault& e) {
    out.message = e.what();
    std::printf("dispense failed safely? CellFault: %s\n", e.what());
    // Failing safely: the motor stops (the host's stop or the board's heartbeat failsafe)
    // and the robot holds still.
    clock.sleep_for(500ms);
    EXPECT_EQ(cell.vibration_duty(), 0.0) << "the motor still runs after a cell fault";
    const auto held = cell.robot_joints_deg();
    clock.sleep_for(500ms);
    double moved = 0;
    for (std::size_t i = 0; i < 6; ++i)
      moved = std::max(moved, std::abs(cell.robot_joints_deg()[i] - held[i]));
    EXPECT_LT(moved, 0.01) << "the robot moves after a cell fault";
  }
  if (bus_off) clock.cancel(*bus_off);
  // The store: intact, the dispense finished as what it was, every trial whole.
  const auto dispenses = store.dispenses();
  EXPECT_TRUE(store.unfinished_dispenses().empty()) << "a dispense left running";
  if (!dispenses.empty()) {
    const auto& d = dispenses.back();
    EXPECT_EQ(d.state == granular::store::DispenseState::succeeded, out.succeeded) << d.message;
    if (!out.succeeded) {
      EXPECT_FALSE(d.message.empty());
    }
  } else {
    ADD_FAILURE() << "no dispense recorded";
  }
  const auto trials = store.all_trials();
  for (std::size_t k = trials_before; k < trials.size(); ++k) {
    // Every trial read back whole (the store refuses to read one that lacks a value of its
    // kind) and with a finite outcome.
    const double outcome = std::visit(
        [](const auto& d) {
          using T = std::decay_t<decltype(d)>;
          if constexpr (std::is_same_v<T, granular::store::ScoopTrial>) return d.scooped_mg;
          if constexpr (std::is_same_v<T, granular::store::StrokeTrial>) return d.score_after;
          if constexpr (std::is_same_v<T, granular::store::PourTrial>) return d.poured_mg;
          if constexpr (std::is_same_v<T, granular::store::ShakeTrial>) return d.removed_mg;
        },
        trials[k].data);
    EXPECT_TRUE(std::isfinite(outcome)) << "trial " << trials[k].id;
  }
  out.robot_comm_timeouts = cell.robot_comm_timeouts();
  EXPECT_NO_THROW(granular::store::TrialStore{ts.path}) << "integrity check after the dispense";
  std::printf("outcome: %s%s%s\n", out.succeeded ? "success" : "failure",
              out.message.empty() ? "" : ": ", out.message.c_str());
  return out;
}

}  // namespace

// CTest's fixture `reliability_models` (tests/reliability/CMakeLists.txt): a fresh store.
TEST(DispenseFaultsSetup, TrainTheModels) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(kModelsStore.string() + suffix, ec);
  ASSERT_TRUE(fs::exists(models_store()));
  granular::store::TrialStore store(models_store());
  auto models = granular::adapters::make_gpr_models(store, gsv::builtin_simulated_cell());
  EXPECT_TRUE(models->scoop().ready());
  EXPECT_TRUE(models->pour().ready());
}

TEST(DispenseFaults, CleanLinksTheReferenceDispenseSucceedsAndTheEgmSessionNeverTimesOut) {
  const Outcome o = dispense_under({});
  EXPECT_TRUE(o.succeeded) << "the fault-free reference must succeed: " << o.message;
  EXPECT_EQ(o.robot_comm_timeouts, 0u)
      << "the host's keepalive holds the EGM session between motions";
}

TEST(DispenseFaults, FivePercentDroppedCanFrames) {
  Faults f;
  f.can.drop = 0.05;
  const Outcome o = dispense_under(f);
  ASSERT_NE(o.can, nullptr);
  EXPECT_GT(o.can->dropped, 10u) << "the fault was not exercised";
  EXPECT_TRUE(o.succeeded) << "a lost command or Ack is re-sent: " << o.message;
}

TEST(DispenseFaults, TruncatedCanFrames) {
  Faults f;
  f.can.truncate = 0.05;
  const Outcome o = dispense_under(f);
  ASSERT_NE(o.can, nullptr);
  EXPECT_GT(o.can->truncated, 10u);
  // The board refuses a damaged command (wrong_length); BoardScale re-sends it, so 5 % of
  // damaged frames cost time, not the dispense.
  EXPECT_TRUE(o.succeeded) << o.message;
}

TEST(DispenseFaults, DuplicatedCanFrames) {
  Faults f;
  f.can.duplicate = 0.05;
  const Outcome o = dispense_under(f);
  ASSERT_NE(o.can, nullptr);
  EXPECT_GT(o.can->duplicated, 10u);
  EXPECT_TRUE(o.succeeded) << "a duplicate frame is recognised by its sequence: " << o.message;
}

TEST(DispenseFaults, DelayedCanFrames) {
  Faults f;
  f.can.delay_min = 5ms;
  f.can.delay_max = 60ms;
  const Outcome o = dispense_under(f);
  ASSERT_NE(o.can, nullptr);
  EXPECT_GT(o.can->delayed, 100u);
  EXPECT_TRUE(o.succeeded) << "delays under the command timeout change nothing: " << o.message;
}

TEST(DispenseFaults, BusOffInTheMiddle) {
  Faults f;
  f.bus_off_at = 30s;  // about when the first scoop is weighed
  f.bus_off_for = 1s;
  const Outcome o = dispense_under(f);
  EXPECT_GE(o.bus_off_ms, 990) << "the dispense ended before the bus-off";
  EXPECT_TRUE(o.succeeded) << "commands lost in a 1 s bus-off are re-sent: " << o.message;
}

TEST(DispenseFaults, FivePercentEgmPacketLoss) {
  Faults f;
  f.egm_loss = 0.05;
  const Outcome o = dispense_under(f);
  ASSERT_NE(o.egm, nullptr);
  EXPECT_GT(o.egm->dropped, 100u);
  EXPECT_TRUE(o.succeeded) << "the robot holds its last reference through lost packets: "
                           << o.message;
}
