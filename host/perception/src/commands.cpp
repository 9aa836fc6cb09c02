// `granular perceive`.
#include "granular/perception/commands.hpp"

#include <CLI/CLI.hpp>

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "granular/common/errors.hpp"
#include "granular/perception/analysis.hpp"
#include "granular/perception/camera.hpp"
#include "granular/perception/cell_config.hpp"
#include "granular/perception/lens.hpp"

namespace granular::perception {
namespace {

struct PerceiveArgs {
  std::string image;
  double mass_mg = 0.0;
  std::optional<double> density_mg_per_mm3;
  std::string cell;
  bool json = false;
  std::string overlay;
};

constexpr double kDefaultDensity = 1.5;  // silica sand, the default material

void run_perceive(const PerceiveArgs& args) {
  if (!std::filesystem::is_regular_file(args.image)) {
    throw UsageError(fmt::format("--image {}: no such file", args.image));
  }
  PerceptionCellConfig config;
  if (!args.cell.empty()) config = load_perception_config(args.cell);
  const double density =
      args.density_mg_per_mm3.value_or(config.density_mg_per_mm3.value_or(kDefaultDensity));
  if (!(density > 0.0)) throw UsageError("--density must be > 0");
  if (args.mass_mg < 0.0) throw UsageError("--mass must be >= 0");
  FileCamera camera(args.image);
  cv::Mat image = camera.capture();
  // A calibrated camera (camera.calibration): the frame undistorted and turned to the base
  // axes first, analysed with the rectified image's calibration.
  std::optional<Rectifier> rectifier;
  if (config.lens && config.camera)
    rectifier.emplace(*config.lens, config.camera->centre_px,
                      config.inner_diameter_mm.value_or(65.0));
  if (rectifier) image = rectifier->rectify(image);
  const Calibration calibration =
      rectifier ? rectifier->calibration()
      : config.camera
          ? *config.camera
          : detect_container(image, DetectionOptions{config.inner_diameter_mm.value_or(65.0)});
  const Analysis analysis = analyse(image, args.mass_mg, density, calibration);
  const std::string report = args.json ? format_json(analysis) + "\n" : format_text(analysis);
  std::fputs(report.c_str(), stdout);
  if (!args.overlay.empty()) {
    bool written = false;
    try {
      written = cv::imwrite(args.overlay, draw_overlay(image, analysis));
    } catch (const cv::Exception& e) {
      throw UsageError(fmt::format("--overlay {}: {}", args.overlay, e.what()));
    }
    if (!written) throw UsageError(fmt::format("--overlay {}: cannot be written", args.overlay));
  }
}

}  // namespace

void add_perception_commands(CLI::App& app) {
  auto args = std::make_shared<PerceiveArgs>();
  CLI::App* cmd = app.add_subcommand(
      "perceive",
      "Analyse a top-down image of the source container: calibration, covered fraction,\n"
      "distribution score, clusters, scooping path and pile-building strokes (container frame, "
      "mm)");
  cmd->add_option("--image", args->image, "Image file (PNG, JPEG)")->required();
  cmd->add_option("--mass", args->mass_mg, "Mass in the source container from the scale (mg)")
      ->required()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option(
         "--density", args->density_mg_per_mm3,
         "Bulk density (mg/mm^3); default: the cell file's material, else 1.5 (silica sand)")
      ->check(CLI::PositiveNumber);
  cmd->add_option(
      "--cell", args->cell,
      "Cell file (YAML); its camera section gives the calibration, else the container is "
      "found in the image");
  cmd->add_flag("--json", args->json, "Print the result as JSON");
  cmd->add_option("--overlay", args->overlay, "Write the image with the result drawn on it (PNG)");
  cmd->callback([args] { run_perceive(*args); });
}

}  // namespace granular::perception
