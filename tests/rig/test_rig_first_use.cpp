// A fresh install on the rig (labels hil, slow, realtime): `granular dispense` with an empty
// store trains the models on the rig's arm first and then dispenses, in one process. Its own
// program, as it is the longest rig test (some five to eight minutes of real time) and needs
// no trained store.
#include <gtest/gtest.h>

#include "rig_test_support.hpp"

namespace granular::rig {
namespace {

using namespace std::chrono_literals;
using test::dispense_on_rig;
using test::granular;
using test::has_command;
using test::read_text;
using test::RunResult;

class RigFirstUse : public test::RigFolderTest {
 protected:
  RigFirstUse() : RigFolderTest("first-use") {}
};

// A fresh store on a hardware cell: `granular dispense --target 50` trains first and then
// dispenses in the same process (the training session's EGM port and CAN socket are free
// again before the dispense opens its own), while the controller ends an EGM session at
// every half second the host holds still (RAPID \CondTime 0.5 s) and its loop starts the
// next. 8 training cycles asked for, as many more (up to 16) as the models need to have 8
// trials of each kind (a cycle whose scoop comes up (nearly) empty makes no pour trial), and
// no pile strokes:
// the rig's cell file with limits.max_pile_strokes 0, a regular case (3500 mg).
TEST_F(RigFirstUse, AFreshStoreTrainsThenDispensesInOneProcessWithSessionsEndingEveryHalfSecond) {
  if (!has_command("dispense", dir_)) GTEST_SKIP() << "no dispense command";
  const RunResult r =
      granular({"rig", "up", "--detach", "--dir", dir_.string(), "--camera-period-s", "0.2",
                "--mass-mg", "3500", "--seed", "5", "--egm-cond-time-s", "0.5"},
               dir_ / "up.log");
  ASSERT_EQ(r.status, 0) << r.output;
  std::string text = read_text(dir_ / "hil.yaml");
  const std::string strokes = "max_pile_strokes: 12";
  ASSERT_NE(text.find(strokes), std::string::npos) << text;
  text.replace(text.find(strokes), strokes.size(), "max_pile_strokes: 0");
  const auto cell = dir_ / "quick.yaml";
  std::ofstream(cell) << text;
  const test::RigDispense d =
      dispense_on_rig(dir_,
                      {"dispense", "--cell", cell.string(), "--target", "50", "--train-trials", "8",
                       "--store", (dir_ / "fresh.sqlite").string(), "--yes", "--json"},
                      1500000ms);
  EXPECT_EQ(d.run.output.find("Address already in use"), std::string::npos);
  ASSERT_EQ(d.run.status, 0) << d.run.output;
  EXPECT_NE(d.run.output.find("collecting 8 training"), std::string::npos) << d.run.output;
  EXPECT_NEAR(d.delivered_mg, 50.0, 1.0) << "within tolerance by the world's truth";
  const std::string robot_log = read_text(dir_ / "robot.log");
  EXPECT_NE(robot_log.find("ended converged"), std::string::npos)
      << "sessions must have ended on convergence:\n"
      << robot_log.substr(0, 2000);
}

}  // namespace
}  // namespace granular::rig
