// The cell file's perception sections and `granular perceive`.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/cli_runner.hpp"
#include "granular/common/errors.hpp"
#include "granular/perception/cell_config.hpp"
#include "granular/perception/commands.hpp"
#include "granular/perception/errors.hpp"
#include "scene.hpp"

namespace gp = granular::perception;

namespace {

std::filesystem::path write_file(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("granular_perception_" + name);
  std::ofstream(path) << text;
  return path;
}

std::string usage_error_of(const std::filesystem::path& file) {
  try {
    gp::load_perception_config(file);
  } catch (const granular::UsageError& e) {
    return e.what();
  }
  return "";
}

void run_cli(const std::vector<std::string>& args) {
  granular::testing::run_cli([](CLI::App& app) { gp::add_perception_commands(app); }, args);
}

}  // namespace

TEST(CellConfig, ReadsCameraAndMaterialAndIgnoresOtherSections) {
  const auto file =
      write_file("cell_ok.yaml",
                 "robot: {address: 192.168.125.1}\n"
                 "camera:\n  centre_px: [321.5, 239]\n  radius_px: 201\n  mm_per_px: 0.16\n"
                 "material: {density_mg_per_mm3: 1.2}\n");
  const auto config = gp::load_perception_config(file);
  ASSERT_TRUE(config.camera.has_value());
  EXPECT_EQ(config.camera->centre_px, cv::Point2d(321.5, 239));
  EXPECT_EQ(config.camera->radius_px, 201);
  EXPECT_EQ(config.camera->mm_per_px, 0.16);
  EXPECT_EQ(config.camera->source, gp::CalibrationSource::given);
  EXPECT_EQ(config.density_mg_per_mm3, 1.2);
}

TEST(CellConfig, ReadsTheSupervisorsCameraSchema) {
  // host/supervisor's cell file: container_centre_px, no radius (it follows from the
  // source container's diameter), device and image size.
  const auto file = write_file(
      "cell_supervisor.yaml",
      "source: {floor_centre_in_base_mm: [400, 0, 100], inner_diameter_mm: 60, wall_height_mm: "
      "30}\n"
      "material: {name: silica_sand, density_mg_per_mm3: 1.5}\n"
      "camera: {device: sim, width_px: 640, height_px: 480, container_centre_px: [320, 240], "
      "mm_per_px: 0.15}\n");
  const auto config = gp::load_perception_config(file);
  ASSERT_TRUE(config.camera.has_value());
  EXPECT_EQ(config.camera->centre_px, cv::Point2d(320, 240));
  EXPECT_NEAR(config.camera->radius_px, 200.0, 1e-9);
  EXPECT_EQ(config.inner_diameter_mm, 60.0);
  EXPECT_EQ(config.density_mg_per_mm3, 1.5);
}

TEST(CellConfig, UnknownMissingAndBadValuesAreNamed) {
  EXPECT_NE(usage_error_of(
                write_file("cell_unknown.yaml",
                           "camera: {centre_px: [1, 2], radius_px: 3, mm_per_px: 0.1, focus: 2}\n"))
                .find("unknown key 'focus' in section 'camera'"),
            std::string::npos);
  EXPECT_NE(usage_error_of(write_file("cell_unknown_mat.yaml", "material: {density: 1.5}\n"))
                .find("unknown key 'density' in section 'material'"),
            std::string::npos);
  EXPECT_NE(
      usage_error_of(write_file("cell_missing.yaml", "camera: {centre_px: [1, 2], radius_px: 3}\n"))
          .find("lacks 'mm_per_px'"),
      std::string::npos);
  EXPECT_NE(
      usage_error_of(write_file("cell_negative.yaml",
                                "camera: {centre_px: [1, 2], radius_px: -3, mm_per_px: 0.1}\n"))
          .find("'radius_px' must be > 0"),
      std::string::npos);
  EXPECT_NE(
      usage_error_of(write_file("cell_bad.yaml", "camera: [unclosed\n")).find("not valid YAML"),
      std::string::npos);
  EXPECT_NE(usage_error_of("/nonexistent/cell.yaml").find("cannot be read"), std::string::npos);
}

TEST(PerceiveCommand, WritesAnOverlayAndUsesTheCellCalibration) {
  gp::testing::Scene scene;
  scene.shapes = {{gp::testing::Shape::Kind::disk, {5, 5}, 9.0, {}, 0.8}};
  const auto image = std::filesystem::temp_directory_path() / "granular_perception_cli.png";
  ASSERT_TRUE(cv::imwrite(image.string(), scene.render()));
  const auto overlay =
      std::filesystem::temp_directory_path() / "granular_perception_cli_overlay.png";
  std::filesystem::remove(overlay);
  const auto cell = write_file(
      "cli_cell.yaml", "camera: {centre_px: [320, 240], radius_px: 200, mm_per_px: 0.1625}\n");
  run_cli({"perceive", "--image", image.string(), "--mass", "300", "--cell", cell.string(),
           "--json", "--overlay", overlay.string()});
  const cv::Mat drawn = cv::imread(overlay.string());
  ASSERT_FALSE(drawn.empty());
  EXPECT_EQ(drawn.size(), cv::Size(640, 480));
  EXPECT_GT(cv::norm(drawn, cv::imread(image.string()), cv::NORM_L1), 0.0);
  // Without a cell file the container is found in the image.
  run_cli({"perceive", "--image", image.string(), "--mass", "300"});
}

TEST(PerceiveCommand, BadInputIsAUsageErrorAnUnanalysableImageAPerceptionError) {
  EXPECT_THROW(run_cli({"perceive", "--image", "/nonexistent.png", "--mass", "10"}),
               granular::UsageError);
  EXPECT_THROW(run_cli({"perceive", "--image", "x.png"}), granular::testing::CliParseError);
  const auto blank = std::filesystem::temp_directory_path() / "granular_perception_blank.png";
  ASSERT_TRUE(cv::imwrite(blank.string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(110, 110, 110))));
  EXPECT_THROW(run_cli({"perceive", "--image", blank.string(), "--mass", "10"}),
               gp::PerceptionError);
  const auto garbage = write_file("garbage_image.png", "no image here");
  EXPECT_THROW(run_cli({"perceive", "--image", garbage.string(), "--mass", "10"}),
               gp::PerceptionError);
}
