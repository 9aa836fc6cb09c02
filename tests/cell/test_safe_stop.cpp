// Safe operation on the in-process simulated cell: a stop request during a dispense (as
// Ctrl-C or `granular stop` make one) turns the vibration motor off by a board command,
// holds the arm, records the dispense aborted, and the next dispense runs; a keep-out box
// refuses a motion before anything moves.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "common/scratch.hpp"
#include "granular/cell/simulated_cell.hpp"
#include "granular/common/errors.hpp"
#include "granular/common/stop.hpp"
#include "granular/supervisor/supervisor.hpp"

namespace gsv = granular::supervisor;
using namespace std::chrono_literals;

namespace {

double max_joint_change(const std::array<double, 6>& a, const std::array<double, 6>& b) {
  double m = 0;
  for (std::size_t i = 0; i < 6; ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

}  // namespace

TEST(SafeStop, AStopDuringVibrationStopsTheMotorHoldsTheArmRecordsAbortedAndTheNextDispenseRuns) {
  granular::clear_stop();
  gsv::SimulatedCellOptions o;
  o.container_mg = 2000.0;
  o.seed = 3;
  granular::cell::SimulatedCell cell(gsv::builtin_simulated_cell(), o);
  granular::store::TrialStore store(granular::testing::scratch_file("safe-stop.sqlite"));
  granular::Clock& clock = cell.clock();

  // The "operator": the first time the motor runs, asks for a stop (as SIGINT would).
  std::optional<granular::Nanoseconds> requested_at;
  const auto watcher = clock.schedule_periodic("operator", 1ms, [&](granular::Nanoseconds now) {
    if (!requested_at && cell.vibration_duty() > 0) {
      requested_at = now;
      granular::request_stop(granular::StopReason::sigint);
    }
  });
  std::optional<granular::Nanoseconds> motor_off_at;
  const auto probe = clock.schedule_periodic("motor probe", 1ms, [&](granular::Nanoseconds now) {
    if (requested_at && !motor_off_at && cell.vibration_duty() == 0) motor_off_at = now;
  });
  {
    granular::StopGuard guard(clock);
    EXPECT_THROW((void)gsv::dispense_refereed(cell, cell.ports(), cell.config(), store,
                                              {50.0, gsv::Strategy::baseline}),
                 granular::Aborted);
    EXPECT_TRUE(guard.fired());
  }
  clock.cancel(watcher);
  ASSERT_TRUE(requested_at.has_value()) << "the dispense never ran the motor";
  // The board drives the motor no more, and it stopped well before the board's own 200 ms
  // heartbeat failsafe could have done it (the heartbeat kept running): a board command.
  clock.sleep_for(2ms);
  clock.cancel(probe);
  ASSERT_TRUE(motor_off_at.has_value());
  EXPECT_EQ(cell.vibration_duty(), 0.0);
  EXPECT_LT(*motor_off_at - *requested_at, 250ms);
  std::printf("motor off %.1f ms after the stop request (virtual time)\n",
              std::chrono::duration<double, std::milli>(*motor_off_at - *requested_at).count());

  // Recorded aborted with what reached the target (nothing yet: no portion before the
  // transfer).
  const auto records = store.dispenses();
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].state, granular::store::DispenseState::aborted);
  EXPECT_NE(records[0].message.find("SIGINT"), std::string::npos) << records[0].message;
  EXPECT_NE(records[0].message.find("delivered"), std::string::npos) << records[0].message;
  EXPECT_NEAR(records[0].dispensed_mg, 0.0, 1e-9);
  EXPECT_TRUE(gsv::needs_recovery(store, cell.config().name));

  // The arm holds where it stopped: nothing moves while the host only waits.
  const auto held = cell.robot_joints_deg();
  clock.sleep_for(1s);
  EXPECT_LT(max_joint_change(held, cell.robot_joints_deg()), 0.2);

  // The next dispense runs (its recovery empties the scoop into the source first).
  granular::clear_stop();
  const double target_before = cell.referee()->in_target_mg();
  gsv::DispenseResult r;
  ASSERT_NO_THROW(r = gsv::dispense_refereed(cell, cell.ports(), cell.config(), store,
                                             {50.0, gsv::Strategy::baseline}));
  EXPECT_TRUE(r.within_tolerance) << r.message;
  EXPECT_NEAR(cell.referee()->in_target_mg() - target_before, 50.0, 1.0);
  EXPECT_FALSE(gsv::needs_recovery(store, cell.config().name));
}

TEST(SafeStop, AKeepOutBoxRefusesTheMotionBeforeAnythingMoves) {
  granular::clear_stop();
  gsv::CellConfig config = gsv::builtin_simulated_cell();
  // A box over the target container, where the transfer must go.
  const auto& t = config.target.floor_centre_in_base_mm;
  config.keep_out.push_back(
      {"camera_mast", {t[0] - 60, t[1] - 60, t[2]}, {t[0] + 60, t[1] + 60, t[2] + 400}});
  gsv::SimulatedCellOptions o;
  o.container_mg = 2000.0;
  granular::cell::SimulatedCell cell(config, o);
  gsv::RobotPort& robot = *cell.ports().robot;
  robot.go_home();  // far from the box: allowed
  const auto before = cell.robot_joints_deg();
  try {
    robot.transfer_to_target();
    FAIL() << "the transfer into the keep-out box was not refused";
  } catch (const gsv::PlanningRefused& e) {
    EXPECT_NE(std::string(e.what()).find("keep-out box camera_mast"), std::string::npos)
        << e.what();
  }
  cell.clock().sleep_for(500ms);
  EXPECT_LT(max_joint_change(before, cell.robot_joints_deg()), 0.05) << "the arm moved";
}
