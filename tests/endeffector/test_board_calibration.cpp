// `granular scale calibrate|identify`'s procedures against the real firmware application on
// the simulated board (firmware/boards/sim) with its stand-in pan, on a VirtualClock: the
// person's steps are done by the test when the procedure asks for them. The board boots
// uncalibrated (blank page); afterwards its page reads back the gain, the date and the pan's
// dynamics.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "granular/can/in_memory_bus.hpp"
#include "granular/common/errors.hpp"
#include "granular/endeffector/board_calibration.hpp"
#include "granular/endeffector/end_effector_client.hpp"
#include "granular/firmware/sim/pan_model.hpp"
#include "granular/firmware/sim/simulated_board.hpp"

namespace granular::endeffector {
namespace {

namespace p = protocol;
using namespace std::chrono_literals;

struct SimRig {
  explicit SimRig(firmware::sim::PanModelConfig pan_config) : pan(pan_config) {
    bridge = clock.schedule_periodic("sim board", 1ms, [this](Nanoseconds now) {
      if (step_at && now >= *step_at) {
        pan.set_load_mg(step_to_mg);
        step_at.reset();
      }
      while (auto f = board_bus->receive()) board.deliver(*f);
      board.run_until(static_cast<std::uint64_t>(now.count() / 1000));
      p::CanFrame out;
      while (board.pop_transmit(out)) board_bus->send(out);
    });
    clock.sleep_for(50ms);  // boot
    client.connect();
  }
  ~SimRig() { clock.cancel(bridge); }

  VirtualClock clock;
  std::shared_ptr<can::InMemoryHub> hub = can::InMemoryHub::create("mem:calibration");
  std::unique_ptr<can::InMemoryBus> host_bus = hub->endpoint();
  std::unique_ptr<can::InMemoryBus> board_bus = hub->endpoint();
  firmware::sim::PanModel pan;
  firmware::sim::SimulatedBoard board{pan, 1, {}};
  Clock::ActivityId bridge;
  EndEffectorClient client{clock, *host_bus, 1};
  std::optional<Nanoseconds> step_at;  ///< the person puts a weight on at this time
  double step_to_mg = 0.0;
};

TEST(BoardCalibration, TwoPointsWithAKnownWeightAndTheDateRoundTrip) {
  firmware::sim::PanModelConfig pan;
  pan.gain_mg_per_count = 0.008;  // 125 counts per mg: not the board's default
  SimRig rig(pan);
  auto before = rig.client.calibration_info();
  ASSERT_TRUE(before.ok()) << before.result.message;
  EXPECT_FALSE(before.value.calibrated) << "a blank page: the board boots uncalibrated";
  EXPECT_EQ(before.value.calibration_date_days, 0);

  std::vector<std::string> steps;
  const LoadCellCalibration c =
      calibrate_load_cell(rig.client, 20000.0, 20'807, [&](const std::string& instruction) {
        steps.push_back(instruction);
        // The person does what was asked, and the pan settles before they press Enter.
        const double loads[] = {0.0, 20000.0, 12000.0};  // empty, weight, the container
        rig.pan.set_load_mg(loads[std::min<std::size_t>(steps.size() - 1, 2)]);
        rig.clock.sleep_for(2s);
      });
  ASSERT_EQ(steps.size(), 3U);
  EXPECT_NE(steps[0].find("Empty the pan"), std::string::npos);
  EXPECT_NE(steps[1].find("20000 mg"), std::string::npos);
  EXPECT_NE(steps[2].find("empty source container"), std::string::npos);
  EXPECT_NEAR(c.gain_counts_per_g, 125'000.0, 125.0);
  EXPECT_TRUE(c.info.calibrated);
  EXPECT_EQ(c.info.calibration_date_days, 20'807);

  // The board weighs in mg now, from the container: 5 g in it reads 5000 mg.
  rig.pan.set_load_mg(12000.0 + 5000.0);
  rig.clock.sleep_for(3s);
  const auto t = rig.client.wait_for_stable(5s);
  ASSERT_TRUE(t);
  EXPECT_NEAR(t->mass_mg, 5000.0, 1.0);
  rig.clock.sleep_for(200ms);
  const auto status = rig.client.board_status();
  ASSERT_TRUE(status);
  EXPECT_TRUE(status->calibrated) << "the heartbeat says calibrated too";
}

// A person who goes on at once, the pan still ringing: without a wait the board refuses the
// point (not_stable); with one the command is asked again until the pan has settled.
TEST(BoardCalibration, APointTakenWhileThePanRingsIsAskedAgainUntilItSettles) {
  firmware::sim::PanModelConfig pan;
  pan.gain_mg_per_count = 0.008;
  int step = 0;
  const double loads[] = {0.0, 20000.0, 12000.0};
  {
    SimRig rig(pan);
    EXPECT_THROW(calibrate_load_cell(rig.client, 20000.0, 20'807,
                                     [&](const std::string&) {
                                       rig.pan.set_load_mg(loads[std::min(step++, 2)]);
                                       if (step == 1) rig.clock.sleep_for(2s);  // rest first
                                     }),
                 CellFault)
        << "no wait: the ringing pan is refused";
  }
  step = 0;
  SimRig rig(pan);
  const LoadCellCalibration c = calibrate_load_cell(
      rig.client, 20000.0, 20'807,
      [&](const std::string&) {
        rig.pan.set_load_mg(loads[std::min(step++, 2)]);
        if (step == 1) rig.clock.sleep_for(2s);
      },
      CalibrationWait{&rig.clock});
  EXPECT_NEAR(c.gain_counts_per_g, 125'000.0, 125.0);
  EXPECT_TRUE(c.info.calibrated);
}

TEST(BoardCalibration, AWeightThatIsNotThereIsRefusedAndTheBoardStaysUncalibrated) {
  SimRig rig(firmware::sim::PanModelConfig{});
  EXPECT_THROW(calibrate_load_cell(rig.client, 20000.0, 20'807,
                                   [&](const std::string&) { rig.clock.sleep_for(2s); }),
               CellFault)
      << "the same reading for both points is no calibration";
  const auto info = rig.client.calibration_info();
  ASSERT_TRUE(info.ok());
  EXPECT_FALSE(info.value.calibrated);
  EXPECT_THROW(calibrate_load_cell(rig.client, -5.0, 20'807, [](const std::string&) {}),
               UsageError);
}

TEST(BoardCalibration, IdentifyFindsThePansFrequencyAndDampingAndStoresThem) {
  firmware::sim::PanModelConfig pan;
  pan.natural_hz = 3.2;  // not the board's default 2.5 Hz / 0.3
  pan.damping = 0.22;
  SimRig rig(pan);
  PanIdentificationSettings s;
  s.record_s = 3.0;
  const PanIdentification id = identify_pan(rig.client, rig.clock, [&](const std::string& what) {
    EXPECT_NE(what.find("put the weight on the pan"), std::string::npos) << what;
    rig.step_at = rig.clock.now() + 400ms;
    rig.step_to_mg = 10000.0;
  });
  std::printf("identified %.3f Hz, damping %.4f (residual %.2f counts, step %.0f counts)\n",
              id.natural_hz, id.damping, id.residual_counts, id.step_counts);
  EXPECT_NEAR(id.natural_hz, 3.2, 0.03);
  EXPECT_NEAR(id.damping, 0.22, 0.01);
  const auto info = rig.client.calibration_info();
  ASSERT_TRUE(info.ok());
  EXPECT_DOUBLE_EQ(info.value.pan_natural_hz, id.natural_hz) << "stored on the board";
  EXPECT_DOUBLE_EQ(info.value.pan_damping, id.damping);
}

TEST(BoardCalibration, IdentifyWithoutAStepSaysSoAndStoresNothing) {
  SimRig rig(firmware::sim::PanModelConfig{});
  PanIdentificationSettings s;
  s.record_s = 2.0;
  try {
    (void)identify_pan(
        rig.client, rig.clock, [](const std::string&) {}, s);
    FAIL() << "identified a pan without a step";
  } catch (const CellFault& e) {
    EXPECT_NE(std::string(e.what()).find("no clear step"), std::string::npos) << e.what();
  }
  const auto info = rig.client.calibration_info();
  ASSERT_TRUE(info.ok());
  EXPECT_NEAR(info.value.pan_natural_hz, 2.5, 1e-9) << "the default stays";
}

TEST(BoardCalibration, TheStepFitRecoversAnOverdampedLookingPanToo) {
  // The world's pan (0.8 Hz, zeta 0.8): hardly an oscillation left to see.
  std::vector<double> t, y;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 3.0);
  const double wn = 2 * std::numbers::pi * 0.8, z = 0.8, wd = wn * std::sqrt(1 - z * z);
  for (int i = 0; i < 6000; ++i) {
    const double ts = i * 1e-3, tau = ts - 0.5;
    double v = 50000.0;
    if (tau >= 0) {
      v += 100000.0 *
           (1 - std::exp(-z * wn * tau) * (std::cos(wd * tau) + z * wn / wd * std::sin(wd * tau)));
    }
    t.push_back(ts);
    y.push_back(v + noise(rng));
  }
  const PanIdentification id = fit_pan_step(t, y);
  EXPECT_NEAR(id.natural_hz, 0.8, 0.02);
  EXPECT_NEAR(id.damping, 0.8, 0.02);
}

}  // namespace
}  // namespace granular::endeffector
