// Calibration (given and detected), cameras, and clear errors for bad images.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "granular/perception/analysis.hpp"
#include "granular/perception/camera.hpp"
#include "granular/perception/errors.hpp"
#include "scene.hpp"

namespace gp = granular::perception;
using gp::testing::Scene;
using gp::testing::Shape;

namespace {

std::filesystem::path temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("granular_perception_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace

TEST(Calibration, PixelToContainerFrameFollowsTheConvention) {
  const auto c = gp::default_sim_calibration();
  EXPECT_DOUBLE_EQ(c.mm_per_px, 0.1625);
  const auto p = c.to_mm({420, 140});  // right of and above the centre
  EXPECT_NEAR(p.x, 100 * 0.1625, 1e-12);
  EXPECT_NEAR(p.y, 100 * 0.1625, 1e-12);
  const auto back = c.to_px(p);
  EXPECT_NEAR(back.x, 420, 1e-9);
  EXPECT_NEAR(back.y, 140, 1e-9);
}

TEST(Calibration, DetectsAnOffsetContainerDespiteGlareGradientAndMaterialAtTheWall) {
  Scene scene;
  scene.centre_px = {331.0, 236.0};
  scene.radius_px = 190.0;
  scene.mm_per_px = 32.5 / 190.0;
  scene.shapes = {{Shape::Kind::disk, {24, 10}, 8.0, {}, 1.0},
                  {Shape::Kind::disk, {-5, 3}, 6.0, {}, 0.5}};
  const auto c = gp::detect_container(scene.render());
  EXPECT_EQ(c.source, gp::CalibrationSource::detected);
  EXPECT_NEAR(c.centre_px.x, 331.0, 1.0);
  EXPECT_NEAR(c.centre_px.y, 236.0, 1.0);
  EXPECT_NEAR(c.radius_px, 190.0, 1.0);
  EXPECT_NEAR(c.mm_per_px, 32.5 / 190.0, 0.001);
}

TEST(Calibration, NoContainerGivesAClearError) {
  const cv::Mat uniform(480, 640, CV_8UC3, cv::Scalar(110, 110, 110));
  try {
    gp::detect_container(uniform);
    FAIL() << "a uniform image has no container";
  } catch (const gp::PerceptionError& e) {
    EXPECT_NE(std::string(e.what()).find("container not found"), std::string::npos) << e.what();
  }
  cv::Mat noise(480, 640, CV_8UC3);
  cv::randu(noise, 0, 255);
  EXPECT_THROW(gp::detect_container(noise), gp::PerceptionError);
}

TEST(Calibration, EmptyOrWrongImagesAreRefused) {
  EXPECT_THROW(gp::detect_container(cv::Mat()), gp::PerceptionError);
  EXPECT_THROW(gp::analyse(cv::Mat(), 1000, 1.5, gp::default_sim_calibration()),
               gp::PerceptionError);
  const cv::Mat float_image(480, 640, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5));
  EXPECT_THROW(gp::analyse(float_image, 1000, 1.5, gp::default_sim_calibration()),
               gp::PerceptionError);
  // A calibration that puts the container outside the image.
  gp::Calibration off = gp::default_sim_calibration();
  off.centre_px = {5000, 5000};
  Scene scene;
  EXPECT_THROW(gp::analyse(scene.render(), 1000, 1.5, off), gp::PerceptionError);
  gp::Calibration bad = gp::default_sim_calibration();
  bad.mm_per_px = -1;
  EXPECT_THROW(gp::analyse(scene.render(), 1000, 1.5, bad), granular::UsageError);
  EXPECT_THROW(gp::analyse(scene.render(), -5, 1.5, gp::default_sim_calibration()),
               granular::UsageError);
  EXPECT_THROW(gp::analyse(scene.render(), 1000, 0.0, gp::default_sim_calibration()),
               granular::UsageError);
}

TEST(FileCamera, ReadsAFileAndTheNewestPngOfAFolder) {
  const auto dir = temp_dir("camera");
  Scene a;
  a.shapes = {{Shape::Kind::disk, {0, 0}, 5.0, {}, 1.0}};
  Scene b = a;
  b.shapes[0].centre_mm = {10, 10};
  ASSERT_TRUE(cv::imwrite((dir / "frame_000.png").string(), a.render()));
  std::filesystem::last_write_time(
      dir / "frame_000.png",
      std::filesystem::file_time_type::clock::now() - std::chrono::seconds(10));
  ASSERT_TRUE(cv::imwrite((dir / "frame_001.png").string(), b.render()));
  gp::FileCamera folder(dir);
  const cv::Mat frame = folder.capture();
  EXPECT_EQ(folder.last_file().filename(), "frame_001.png");
  EXPECT_EQ(frame.type(), CV_8UC3);
  EXPECT_EQ(frame.size(), cv::Size(640, 480));
  gp::FileCamera file(dir / "frame_000.png");
  EXPECT_EQ(file.capture().size(), cv::Size(640, 480));
  EXPECT_EQ(file.last_file().filename(), "frame_000.png");
}

TEST(FileCamera, MissingUnreadableAndEmptyGiveClearErrors) {
  const auto dir = temp_dir("camera_errors");
  gp::FileCamera missing(dir / "nope.png");
  EXPECT_THROW(missing.capture(), gp::PerceptionError);
  { std::ofstream(dir / "garbage.png") << "this is not a PNG"; }
  gp::FileCamera garbage(dir / "garbage.png");
  try {
    garbage.capture();
    FAIL() << "garbage decoded";
  } catch (const gp::PerceptionError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be read"), std::string::npos) << e.what();
  }
  { std::ofstream(dir / "empty.png"); }
  EXPECT_THROW(gp::FileCamera(dir / "empty.png").capture(), gp::PerceptionError);
  const auto empty_dir = temp_dir("camera_empty_dir");
  try {
    gp::FileCamera(empty_dir).capture();
    FAIL() << "an empty folder has no frame";
  } catch (const gp::PerceptionError& e) {
    EXPECT_NE(std::string(e.what()).find("no PNG"), std::string::npos) << e.what();
  }
}

TEST(V4l2Camera, AMissingDeviceGivesAClearError) {
  try {
    gp::V4l2Camera camera("/dev/video_granular_does_not_exist");
    FAIL() << "opened a missing device";
  } catch (const gp::PerceptionError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be opened"), std::string::npos) << e.what();
  }
}
