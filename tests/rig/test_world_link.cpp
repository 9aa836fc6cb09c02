// WorldLink: the physics link between the rig's processes (label hil).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include "granular/common/clock.hpp"
#include "granular/rig/world_link.hpp"

namespace granular::rig {
namespace {

std::filesystem::path temp_link(const char* name) {
  return std::filesystem::temp_directory_path() /
         (std::string("granular-link-") + name + "-" + std::to_string(getpid()));
}

TEST(WorldLink, AdcSamplesAreFoundByWorldTime) {
  const auto path = temp_link("adc");
  auto world = WorldLink::create(path);
  SteadyClock clock;
  auto mcu = WorldLink::open(path, clock);
  EXPECT_FALSE(mcu.adc_counts_at(Nanoseconds{0}).has_value());
  for (int i = 0; i < 10; ++i) world.publish_adc_sample(std::chrono::milliseconds(i), 1000 + i);
  EXPECT_EQ(mcu.adc_counts_at(std::chrono::microseconds(4500)), 1004);
  EXPECT_EQ(mcu.adc_counts_at(std::chrono::milliseconds(5)), 1005);
  EXPECT_EQ(mcu.adc_counts_at(std::chrono::seconds(1)), 1009) << "newest when asked for the future";
  EXPECT_EQ(mcu.adc_counts_at(Nanoseconds{-1}), 1000) << "oldest when asked for the past";
  // The ring wraps: old samples are overwritten, the newest stay exact.
  for (int i = 10; i < 10000; ++i) world.publish_adc_sample(std::chrono::milliseconds(i), i);
  EXPECT_EQ(mcu.adc_counts_at(std::chrono::milliseconds(9990)), 9990);
  std::filesystem::remove(path);
}

TEST(WorldLink, CarriesPoseDutyAndImagesAcrossProcesses) {
  const auto path = temp_link("xproc");
  auto world = WorldLink::create(path);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // A device process: publishes a pose and a duty, asks for a frame and checks it.
    SteadyClock clock;
    auto dev = WorldLink::open(path, clock);
    PoseInBase pose;
    pose.translation_mm = {400.0, 0.0, 180.0};
    dev.publish_scoop_pose(pose);
    dev.publish_vibration_duty(0.25);
    const auto frame = dev.request_frame();
    std::vector<std::uint8_t> img;
    int w = 0, h = 0;
    const auto deadline = clock.now() + std::chrono::seconds(5);
    while (!dev.read_image(frame, img, w, h)) {
      if (clock.now() > deadline) _exit(2);
      clock.sleep_for(std::chrono::milliseconds(1));
    }
    _exit(w == 4 && h == 2 && img.size() == 24 && img[0] == 7 && img[23] == 7 ? 0 : 3);
  }
  SteadyClock clock;
  const auto deadline = clock.now() + std::chrono::seconds(5);
  while (world.frames_requested() == 0 && clock.now() < deadline)
    clock.sleep_for(std::chrono::milliseconds(1));
  ASSERT_EQ(world.frames_requested(), 1U);
  EXPECT_TRUE(world.scoop_pose_published());
  EXPECT_DOUBLE_EQ(world.scoop_pose().translation_mm[2], 180.0);
  EXPECT_DOUBLE_EQ(world.vibration_duty(), 0.25);
  EXPECT_DOUBLE_EQ(world.test_weight_mg(), 0.0) << "no test weight until one is put on";
  SteadyClock hand_clock;
  auto hand = WorldLink::open(path, hand_clock);  // granular rig weight
  hand.set_test_weight_mg(20000.0);
  EXPECT_DOUBLE_EQ(world.test_weight_mg(), 20000.0);
  hand.set_test_weight_mg(0.0);
  EXPECT_DOUBLE_EQ(world.test_weight_mg(), 0.0);
  hand.set_test_weight_mg(-3500.0);
  EXPECT_DOUBLE_EQ(world.test_weight_mg(), -3500.0);
  EXPECT_THROW(hand.set_test_weight_mg(-2e5), std::invalid_argument);
  EXPECT_THROW(hand.set_test_weight_mg(1e6), std::invalid_argument);
  const std::vector<std::uint8_t> image(24, 7);
  world.publish_image(4, 2, image.data(), clock.now());
  EXPECT_EQ(world.frames_published(), 1U);
  int status = 0;
  waitpid(child, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "device process status " << status;
  EXPECT_THROW(world.publish_image(5000, 1, image.data(), clock.now()), std::invalid_argument);
  std::filesystem::remove(path);
}

TEST(WorldLink, OpenFailsClearlyWithoutAWorld) {
  SteadyClock clock;
  EXPECT_THROW(WorldLink::open(temp_link("none"), clock, std::chrono::milliseconds(30)),
               std::runtime_error);
}

TEST(WorldLink, WorldTimeMapsLocalTimeOntoTheWorldsClock) {
  const auto path = temp_link("time");
  auto world = WorldLink::create(path);
  world.publish_world_time(std::chrono::seconds(100));
  SteadyClock clock;
  auto dev = WorldLink::open(path, clock);
  WorldTime time(dev, clock);
  const auto w = time.to_world(clock.now());
  EXPECT_GE(w, std::chrono::seconds(100));
  EXPECT_LT(w, std::chrono::seconds(101));
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace granular::rig
