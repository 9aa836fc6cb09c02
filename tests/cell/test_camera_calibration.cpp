// The camera calibrated as a person would: chessboards rendered through the simulated
// world's own camera (turned, farther away, a distorting lens), `camera calibrate`'s code on
// those PNG files, the calibration written into a cell file, and the host perceiving and
// dispensing through it. The world's camera settings are read here only to score the
// calibration (as a referee), never handed to the host.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "common/cli_runner.hpp"
#include "common/scratch.hpp"
#include "granular/adapters/camera_perception.hpp"
#include "granular/cell/simulated_camera.hpp"
#include "granular/cell/simulated_cell.hpp"
#include "granular/common/errors.hpp"
#include "granular/perception/camera_calibration.hpp"
#include "granular/perception/camera_commands.hpp"
#include "granular/perception/errors.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/supervisor.hpp"
#include "granular/world/camera.hpp"

namespace gsv = granular::supervisor;
namespace gp = granular::perception;
namespace gw = granular::world;

namespace {

constexpr int kCols = 9, kRows = 6;
constexpr double kSquareMm = 6.0;

gsv::SimulatedCellOptions lens_options(std::uint64_t seed = 1) {
  gsv::SimulatedCellOptions o;
  o.seed = seed;
  o.mismatches = {"camera-lens"};
  return o;
}

/// Writes the images as PNG files into a fresh folder, as `camera render-board` does.
std::filesystem::path write_images(const std::vector<cv::Mat>& images, const std::string& name) {
  const std::filesystem::path dir = granular::testing::scratch_file(name);
  std::filesystem::create_directories(dir);
  for (std::size_t i = 0; i < images.size(); ++i) {
    char file[32];
    std::snprintf(file, sizeof file, "board-%02zu.png", i);
    EXPECT_TRUE(cv::imwrite((dir / file).string(), images[i]));
  }
  return dir;
}

double wrap_deg(double a) {
  while (a > 180.0) a -= 360.0;
  while (a <= -180.0) a += 360.0;
  return a;
}

/// The largest distance (mm) between where the world's camera sees a raw pixel and where the
/// calibrated host model puts it, over the container's floor.
double worst_map_error_mm(const gw::CameraConfig& world_camera, double radius_mm,
                          const gp::Rectifier& host) {
  double worst = 0.0;
  for (int v = 0; v < world_camera.height_px; v += 8)
    for (int u = 0; u < world_camera.width_px; u += 8) {
      const cv::Point2d truth = world_camera.raw_px_to_mm({double(u), double(v)}, radius_mm);
      if (std::hypot(truth.x, truth.y) > radius_mm) continue;
      const cv::Point2d seen = host.raw_px_to_mm({double(u), double(v)});
      worst = std::max(worst, std::hypot(seen.x - truth.x, seen.y - truth.y));
    }
  return worst;
}

gp::CameraCalibrationResult calibrate(const std::vector<cv::Mat>& images, const std::string& name) {
  const auto dir = write_images(images, name);
  return gp::calibrate_camera_from_folder(dir, gp::parse_board("9x6", kSquareMm));
}

void report(const char* what, const gp::CameraCalibrationResult& r, double true_rotation_deg,
            double true_mm_per_px) {
  std::printf(
      "%s: rotation %.4f deg (true %.4f, error %.4f), mm_per_px %.6f (true %.6f, error %.3f %%), "
      "k1 %.4f k2 %.4f, rms %.3f px, plane residual %.4f mm, %d views\n",
      what, r.lens.rotation_deg, true_rotation_deg, r.lens.rotation_deg - true_rotation_deg,
      r.lens.mm_per_px, true_mm_per_px, 100.0 * (r.lens.mm_per_px / true_mm_per_px - 1.0),
      r.lens.distortion[0], r.lens.distortion[1], r.rms_px, r.residual_mm, r.used_views);
}

}  // namespace

TEST(CameraCalibration, RecoversTheTurnedDistortedCameraOfTheCameraLensMismatch) {
  const gsv::CellConfig cell = gsv::builtin_simulated_cell();
  const auto images =
      granular::cell::render_calibration_boards(cell, lens_options(), kCols, kRows, kSquareMm, 7);
  const gp::CameraCalibrationResult r = calibrate(images, "lens-boards");
  // The referee: the world's own camera.
  const gw::WorldConfig wc = granular::cell::simulated_world_config(cell, lens_options());
  const double radius_mm = 0.5 * cell.source.inner_diameter_mm;
  const double true_mm_per_px = radius_mm / wc.camera.inner_radius_px;
  report("camera-lens", r, wc.camera.rotation_deg, true_mm_per_px);
  EXPECT_EQ(r.used_views, 7);
  EXPECT_NEAR(wrap_deg(r.lens.rotation_deg - wc.camera.rotation_deg), 0.0, 0.5);
  EXPECT_NEAR(r.lens.mm_per_px / true_mm_per_px, 1.0, 0.01);
  // The nominal guess is 2 % off: the calibration measured the scale, it did not keep it.
  EXPECT_GT(std::abs(r.lens.mm_per_px / cell.camera.mm_per_px - 1.0), 0.015);
  EXPECT_LT(r.residual_mm, 0.05);
  // The whole map, distortion included, over the container's floor.
  const gp::Rectifier host(r.lens,
                           {cell.camera.container_centre_px[0], cell.camera.container_centre_px[1]},
                           cell.source.inner_diameter_mm);
  const double worst = worst_map_error_mm(wc.camera, radius_mm, host);
  std::printf("camera-lens: worst map error on the floor %.4f mm\n", worst);
  EXPECT_LT(worst, 0.15);
}

TEST(CameraCalibration, RecoversAnotherTurnScaleAndAPincushionLens) {
  // A world camera set directly: turned the other way, closer, pincushion and tangential.
  gw::CameraConfig cam;
  cam.rotation_deg = -17.5;
  cam.inner_radius_px = 212.0;
  cam.focal_px = 700.0;
  cam.distortion = {0.12, -0.03, 0.002, -0.001, 0.0};
  const double radius_mm = 32.5;
  std::vector<cv::Mat> images;
  const double offsets[][2] = {{0, 0}, {12, 8}, {-12, -8}, {12, -8}, {-12, 8}, {0, 9}};
  for (std::size_t n = 0; n < std::size(offsets); ++n) {
    gw::ChessboardPose pose;
    pose.centre_mm = {offsets[n][0], offsets[n][1]};
    images.push_back(gw::render_chessboard_bgr(cam, radius_mm, pose, 40 + std::uint64_t{n}));
  }
  const gp::CameraCalibrationResult r = calibrate(images, "pincushion-boards");
  const double true_mm_per_px = radius_mm / cam.inner_radius_px;
  report("pincushion", r, cam.rotation_deg, true_mm_per_px);
  EXPECT_NEAR(wrap_deg(r.lens.rotation_deg - cam.rotation_deg), 0.0, 0.5);
  EXPECT_NEAR(r.lens.mm_per_px / true_mm_per_px, 1.0, 0.01);
  const gp::Rectifier host(r.lens, {cam.centre_u_px, cam.centre_v_px}, 2 * radius_mm);
  const double worst = worst_map_error_mm(cam, radius_mm, host);
  std::printf("pincushion: worst map error on the floor %.4f mm\n", worst);
  EXPECT_LT(worst, 0.15);
}

TEST(CameraCalibration, TheNominalCameraCalibratesToTheNominalValues) {
  const gsv::CellConfig cell = gsv::builtin_simulated_cell();
  gsv::SimulatedCellOptions o;
  const auto images =
      granular::cell::render_calibration_boards(cell, o, kCols, kRows, kSquareMm, 5);
  const gp::CameraCalibrationResult r = calibrate(images, "nominal-boards");
  report("nominal", r, 0.0, cell.camera.mm_per_px);
  EXPECT_NEAR(r.lens.rotation_deg, 0.0, 0.5);
  EXPECT_NEAR(r.lens.mm_per_px / cell.camera.mm_per_px, 1.0, 0.01);
}

TEST(CameraCalibration, BoardsTurnedBetweenViewsOrMissingAreRefused) {
  gw::CameraConfig cam;
  std::vector<cv::Mat> images;
  for (int n = 0; n < 4; ++n) {
    gw::ChessboardPose pose;
    pose.angle_deg = n == 3 ? 8.0 : 0.0;
    pose.centre_mm = {3.0 * n, 0.0};
    images.push_back(gw::render_chessboard_bgr(cam, 32.5, pose, static_cast<std::uint64_t>(7 + n)));
  }
  try {
    (void)calibrate(images, "turned-boards");
    FAIL() << "no error";
  } catch (const gp::PerceptionError& e) {
    EXPECT_NE(std::string(e.what()).find("disagree on the rotation"), std::string::npos)
        << e.what();
  }
  // Two blank images and one board: too few views, the blank ones named.
  const cv::Mat blank(cam.height_px, cam.width_px, CV_8UC3, cv::Scalar(112, 110, 104));
  try {
    (void)calibrate({images[0], blank, blank}, "blank-boards");
    FAIL() << "no error";
  } catch (const gp::PerceptionError& e) {
    EXPECT_NE(std::string(e.what()).find("board-01.png"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)gp::parse_board("9x9", 6.0), granular::UsageError);
  EXPECT_THROW((void)gp::parse_board("nine", 6.0), granular::UsageError);
  EXPECT_THROW((void)gp::parse_board("9x6", 0.0), granular::UsageError);
}

namespace {

/// The builtin cell written to a file, calibrated on boards of the camera-lens world.
std::filesystem::path calibrated_cell_file(gp::CameraCalibrationResult* out = nullptr) {
  const gsv::CellConfig cell = gsv::builtin_simulated_cell();
  const std::filesystem::path file = granular::testing::scratch_file("lens-cell.yaml");
  {
    std::ofstream f(file);
    f << "# the built-in cell\n" << gsv::to_yaml(cell) << "# end\n";
  }
  const auto images =
      granular::cell::render_calibration_boards(cell, lens_options(), kCols, kRows, kSquareMm, 7);
  const gp::CameraCalibrationResult r = calibrate(images, "cell-boards");
  gp::write_calibration_to_cell_file(file, r, "2026-12-20T00:00:00Z");
  if (out) *out = r;
  return file;
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(CameraCalibration, IsWrittenIntoTheCellFileKeepingTheRestAndABackup) {
  gp::CameraCalibrationResult r;
  const std::filesystem::path file = calibrated_cell_file(&r);
  const std::string before = read_text(file.string() + ".bak");
  const gsv::CellConfig cell = gsv::load_cell_file(file);
  ASSERT_TRUE(cell.camera.calibration.has_value());
  EXPECT_NEAR(cell.camera.calibration->mm_per_px, r.lens.mm_per_px, 1e-8);
  EXPECT_NEAR(cell.camera.calibration->rotation_deg, r.lens.rotation_deg, 1e-5);
  EXPECT_NEAR(cell.camera.calibration->distortion[0], r.lens.distortion[0], 1e-7);
  EXPECT_EQ(cell.camera.calibration->calibrated_utc, "2026-12-20T00:00:00Z");
  // Everything else as it was: the backup is the file before, comments kept.
  EXPECT_EQ(gsv::to_yaml(gsv::parse_cell_yaml(before, "bak")), gsv::to_yaml([&] {
              gsv::CellConfig c = cell;
              c.camera.calibration.reset();
              return c;
            }()));
  EXPECT_NE(read_text(file).find("# the built-in cell"), std::string::npos);
  EXPECT_NE(read_text(file).find("# end"), std::string::npos);
  // Calibrating again replaces the entry, it does not add a second one.
  gp::write_calibration_to_cell_file(file, r, "2026-12-21T00:00:00Z");
  const std::string again = read_text(file);
  EXPECT_EQ(again.find("calibration:"), again.rfind("calibration:"));
  EXPECT_EQ(gsv::load_cell_file(file).camera.calibration->calibrated_utc, "2026-12-21T00:00:00Z");
}

TEST(CameraCalibration, CalibratedPerceptionSeesTheSceneAsTheNominalCameraDoes) {
  // Same world (seed, layout), two cameras: the nominal one with the nominal host, and the
  // camera-lens one with the calibrated host. Uncalibrated, the lens moves the floor's edge
  // by about 1.2 mm; calibrated, the two hosts agree.
  const gsv::CellConfig calibrated = gsv::load_cell_file(calibrated_cell_file());
  const gsv::CellConfig nominal = gsv::builtin_simulated_cell();
  gsv::SimulatedCellOptions plain;
  plain.seed = 4;
  plain.container_mg = 1500.0;
  gsv::SimulatedCellOptions lens = lens_options(4);
  lens.container_mg = 1500.0;
  auto assess = [](const gsv::CellConfig& host, const gsv::SimulatedCellOptions& world) {
    auto camera = granular::cell::open_simulated_camera(host, world);
    granular::adapters::CameraPerception perception(*camera, host);
    return perception.assess(world.container_mg);
  };
  const gsv::SceneAssessment reference = assess(nominal, plain);
  const gsv::SceneAssessment good = assess(calibrated, lens);
  const gsv::SceneAssessment bad = assess(nominal, lens);
  auto angle = [](const gsv::SceneAssessment& s) {
    return std::atan2(s.scoop_path.end.y_mm, s.scoop_path.end.x_mm) * 180.0 / std::numbers::pi;
  };
  std::printf(
      "covered fraction: nominal %.4f, calibrated %.4f, uncalibrated %.4f; score %.3f %.3f %.3f; "
      "wall point %.2f %.2f %.2f deg\n",
      reference.covered_fraction, good.covered_fraction, bad.covered_fraction, reference.score,
      good.score, bad.score, angle(reference), angle(good), angle(bad));
  EXPECT_NEAR(good.covered_fraction, reference.covered_fraction, 0.02);
  EXPECT_NEAR(good.score, reference.score, 0.3);
  EXPECT_NEAR(wrap_deg(angle(good) - angle(reference)), 0.0, 3.0);
  // Uncalibrated, the camera's 6 deg turn turns the scooping path with it.
  EXPECT_GT(std::abs(wrap_deg(angle(bad) - angle(reference))), 4.0);
}

TEST(CameraCalibration, DispensesWithATurnedDistortedCameraLandWithinTolerance) {
  const gsv::CellConfig calibrated = gsv::load_cell_file(calibrated_cell_file());
  granular::cell::SimulatedCell cell(calibrated, [] {
    gsv::SimulatedCellOptions o = lens_options(6);
    o.container_mg = 2000.0;
    return o;
  }());
  ASSERT_EQ(cell.mismatches(), std::vector<std::string>{"camera-lens"});
  granular::store::TrialStore store(granular::testing::scratch_file("lens.sqlite"));
  for (const double target : {35.0, 120.0}) {
    gsv::DispenseResult r;
    try {
      r = gsv::dispense_refereed(cell, cell.ports(), cell.config(), store,
                                 {target, gsv::Strategy::baseline}, {}, {});
    } catch (const std::exception& e) {
      FAIL() << e.what();
    }
    ASSERT_TRUE(r.true_dispensed_mg.has_value());
    std::printf("target %.1f mg: true %.3f mg (%s)\n", target, *r.true_dispensed_mg,
                r.message.c_str());
    EXPECT_NEAR(*r.true_dispensed_mg, target, 1.0);
    EXPECT_TRUE(r.within_tolerance) << r.message;
  }
}

TEST(CameraCommands, RenderBoardCalibrateCaptureAndCheckThroughTheCli) {
  // The commands as `granular camera ...` runs them, on a simulated cell's file.
  const std::filesystem::path cell = granular::testing::scratch_file("cli-cell.yaml");
  {
    std::ofstream f(cell);
    f << gsv::to_yaml(gsv::builtin_simulated_cell());
  }
  const std::filesystem::path boards = granular::testing::scratch_file("cli-boards");
  const std::filesystem::path frame = granular::testing::scratch_file("frame.png");
  auto run = [](const std::vector<std::string>& words) {
    granular::testing::run_cli(
        [](CLI::App& app) { gp::add_camera_commands(app, granular::cell::camera_backends()); },
        words);
  };
  run({"camera", "render-board", "--cell", cell.string(), "--out", boards.string(), "--count", "4",
       "--mismatch", "camera-lens"});
  EXPECT_TRUE(std::filesystem::exists(boards / "board-03.png"));
  // Uncalibrated, the check sees the lens: the container 3.6 % small.
  EXPECT_THROW(run({"camera", "check", "--cell", cell.string(), "--mismatch", "camera-lens"}),
               granular::CellFault);
  run({"camera", "calibrate", "--cell", cell.string(), "--images", boards.string(), "--board",
       "9x6", "--square-mm", "6"});
  ASSERT_TRUE(gsv::load_cell_file(cell).camera.calibration.has_value());
  EXPECT_TRUE(std::filesystem::exists(cell.string() + ".bak"));
  EXPECT_NO_THROW(run({"camera", "check", "--cell", cell.string(), "--mismatch", "camera-lens"}));
  run({"camera", "capture", "--cell", cell.string(), "--out", frame.string(), "--mismatch",
       "camera-lens"});
  const cv::Mat rectified = cv::imread(frame.string());
  EXPECT_EQ(rectified.cols, rectified.rows);  // the rectified, container-centred square
  run({"camera", "capture", "--cell", cell.string(), "--out", frame.string(), "--raw"});
  EXPECT_EQ(cv::imread(frame.string()).size(), cv::Size(640, 480));
  // Bad input: nothing written, a usage error.
  EXPECT_THROW(run({"camera", "capture", "--cell", cell.string(), "--out", "f.jpg"}),
               granular::UsageError);
  EXPECT_THROW(run({"camera", "calibrate", "--cell", cell.string(), "--images", "/nonexistent",
                    "--board", "9x6", "--square-mm", "6"}),
               granular::UsageError);
}

TEST(CameraPerceptionFrames, EachAnalysedFrameGoesToTheSinkWithPerceptionsOverlay) {
  // The frame the operator page shows: the camera's image, drawn with what perception found.
  const gsv::CellConfig host = gsv::builtin_simulated_cell();
  gsv::SimulatedCellOptions world;
  world.seed = 5;
  world.container_mg = 1500.0;
  auto camera = granular::cell::open_simulated_camera(host, world);
  const cv::Mat raw = camera->capture();
  granular::adapters::CameraPerception perception(*camera, host);
  std::vector<gsv::PerceivedFrame> frames;
  perception.set_frame_sink([&](const gsv::PerceivedFrame& f) { frames.push_back(f); });
  const gsv::SceneAssessment first = perception.assess(world.container_mg);
  const gsv::SceneAssessment second = perception.assess_toward(world.container_mg, {{20.0, 0.0}});
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_DOUBLE_EQ(frames[0].score, first.score);
  EXPECT_DOUBLE_EQ(frames[1].covered_fraction, second.covered_fraction);
  const cv::Mat drawn = cv::imdecode(frames[0].png, cv::IMREAD_COLOR);
  ASSERT_FALSE(drawn.empty());
  EXPECT_EQ(drawn.cols, raw.cols);
  EXPECT_EQ(drawn.rows, raw.rows);
  EXPECT_EQ(frames[0].width_px, raw.cols);
  // The overlay: the scooping path's green and the strokes' red where the camera's image
  // has neither.
  auto count_colour = [](const cv::Mat& img, int channel) {
    int n = 0;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
        bool pure = p[channel] > 200;
        for (int c = 0; c < 3; ++c)
          if (c != channel) pure = pure && p[c] < 40;
        n += pure ? 1 : 0;
      }
    return n;
  };
  constexpr int green = 1, red = 2;
  EXPECT_EQ(count_colour(raw, green), 0);
  EXPECT_GT(count_colour(drawn, green), 20);
  ASSERT_FALSE(first.strokes.empty());
  EXPECT_EQ(count_colour(raw, red), 0);
  EXPECT_GT(count_colour(drawn, red), 20);
  // Without a sink no frame is handed on.
  perception.set_frame_sink({});
  (void)perception.assess(world.container_mg);
  EXPECT_EQ(frames.size(), 2u);
}
