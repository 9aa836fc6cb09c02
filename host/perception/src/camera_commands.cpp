// `granular camera capture | calibrate | check | render-board`.
#include "granular/perception/camera_commands.hpp"

#include <CLI/CLI.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <opencv2/imgcodecs.hpp>

#include "granular/common/errors.hpp"
#include "granular/perception/calibration.hpp"
#include "granular/perception/cell_config.hpp"
#include "granular/perception/errors.hpp"
#include "granular/perception/lens.hpp"

namespace granular::perception {
namespace {

struct CameraArgs {
  std::string cell;
  std::string out;
  std::string images;
  std::string image;
  std::string board = "9x6";
  double square_mm = 0.0;
  int count = 7;
  bool raw = false;
  bool json = false;
  SimulatedCameraOptions sim;
};

std::unique_ptr<Camera> open_camera(const CameraArgs& args, const PerceptionCellConfig& config,
                                    const CameraBackends& backends) {
  if (config.device.empty())
    throw UsageError(fmt::format("cell file {}: the camera section names no device", args.cell));
  if (config.device == "sim") {
    if (!backends.open_simulated)
      throw UsageError("this build has no simulated cell for camera device \"sim\"");
    return backends.open_simulated(args.cell, args.sim);
  }
  std::error_code ec;
  if (std::filesystem::exists(config.device, ec) && !config.device.starts_with("/dev/"))
    return std::make_unique<FileCamera>(config.device);
  return std::make_unique<V4l2Camera>(config.device, config.v4l2);
}

void write_png(const std::filesystem::path& out, const cv::Mat& image) {
  if (out.extension() != ".png")
    throw UsageError(fmt::format("--out {}: must name a .png file", out.string()));
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes))
    throw UsageError(fmt::format("--out {}: the frame cannot be encoded", out.string()));
  write_file_atomically(out, std::string(bytes.begin(), bytes.end()));
}

PerceptionCellConfig load(const CameraArgs& args) {
  if (!std::filesystem::is_regular_file(args.cell))
    throw UsageError(fmt::format("--cell {}: no such file", args.cell));
  PerceptionCellConfig config = load_perception_config(args.cell);
  if (!config.camera)
    throw UsageError(fmt::format("cell file {}: has no camera section", args.cell));
  return config;
}

std::optional<Rectifier> rectifier_of(const PerceptionCellConfig& config) {
  if (!config.lens) return std::nullopt;
  return Rectifier(*config.lens, config.camera->centre_px, config.inner_diameter_mm.value_or(65.0));
}

void run_capture(const CameraArgs& args, const CameraBackends& backends) {
  const PerceptionCellConfig config = load(args);
  const std::filesystem::path out = args.out;
  if (out.extension() != ".png")
    throw UsageError(fmt::format("--out {}: must name a .png file", args.out));
  auto camera = open_camera(args, config, backends);
  cv::Mat frame = camera->capture();
  const auto rectifier = rectifier_of(config);
  const bool rectified = rectifier && !args.raw;
  if (rectified) frame = rectifier->rectify(frame);
  write_png(out, frame);
  const nlohmann::json j{{"out", args.out},
                         {"device", config.device},
                         {"width_px", frame.cols},
                         {"height_px", frame.rows},
                         {"rectified", rectified}};
  std::puts(j.dump().c_str());
}

std::string utc_now() {
  // The calendar date stored with the calibration (a label for a person, not a duration).
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void run_calibrate(const CameraArgs& args) {
  const PerceptionCellConfig config = load(args);
  const BoardSpec board = parse_board(args.board, args.square_mm);
  const CameraCalibrationResult r = calibrate_camera_from_folder(args.images, board);
  if (r.image_size.width != config.v4l2.width_px || r.image_size.height != config.v4l2.height_px)
    throw UsageError(fmt::format(
        "--images {}: the images are {}x{} px, the cell's camera delivers {}x{}: capture them "
        "with `granular camera capture --raw`",
        args.images, r.image_size.width, r.image_size.height, config.v4l2.width_px,
        config.v4l2.height_px));
  write_calibration_to_cell_file(args.cell, r, utc_now());
  if (args.json) {
    nlohmann::json views = nlohmann::json::array();
    for (const auto& v : r.views)
      views.push_back({{"image", v.name},
                       {"found", v.found},
                       {"rotation_deg", v.rotation_deg},
                       {"mm_per_px", v.mm_per_px},
                       {"residual_mm", v.residual_mm}});
    const nlohmann::json j{{"cell", args.cell},
                           {"mm_per_px", r.lens.mm_per_px},
                           {"rotation_deg", r.lens.rotation_deg},
                           {"camera_matrix", r.lens.camera_matrix},
                           {"distortion", r.lens.distortion},
                           {"rms_px", r.rms_px},
                           {"residual_mm", r.residual_mm},
                           {"rotation_spread_deg", r.rotation_spread_deg},
                           {"views", views}};
    std::puts(j.dump().c_str());
    return;
  }
  for (const auto& v : r.views) {
    if (v.found) {
      std::printf("  %-24s rotation %8.3f deg  %.6f mm/px  residual %.3f mm\n", v.name.c_str(),
                  v.rotation_deg, v.mm_per_px, v.residual_mm);
    } else {
      std::printf("  %-24s board not found (skipped)\n", v.name.c_str());
    }
  }
  std::printf(
      "camera calibrated on %d views: rotation %.3f deg, %.6f mm/px, distortion k1 %.4f k2 %.4f "
      "p1 %.5f p2 %.5f; reprojection %.3f px, plane residual %.3f mm, views agree within "
      "%.2f deg\nwritten to %s (the file before: %s.bak)\n",
      r.used_views, r.lens.rotation_deg, r.lens.mm_per_px, r.lens.distortion[0],
      r.lens.distortion[1], r.lens.distortion[2], r.lens.distortion[3], r.rms_px, r.residual_mm,
      r.rotation_spread_deg, args.cell.c_str(), args.cell.c_str());
}

void run_check(const CameraArgs& args, const CameraBackends& backends) {
  const PerceptionCellConfig config = load(args);
  const auto rectifier = rectifier_of(config);
  cv::Mat frame;
  if (!args.image.empty()) {
    FileCamera file(args.image);
    frame = file.capture();
  } else {
    frame = open_camera(args, config, backends)->capture();
  }
  const Calibration expected = rectifier ? rectifier->calibration() : *config.camera;
  if (rectifier) frame = rectifier->rectify(frame);
  if (!args.out.empty()) write_png(args.out, frame);
  const double diameter_mm = config.inner_diameter_mm.value_or(65.0);
  const Calibration found = detect_container(frame, DetectionOptions{diameter_mm});
  // The container as found, measured with the calibration's scale.
  const double found_diameter_mm = 2.0 * found.radius_px * expected.mm_per_px;
  const cv::Point2d off_mm = expected.to_mm(found.centre_px);
  const double off = std::hypot(off_mm.x, off_mm.y);
  const double scale_error = found_diameter_mm / diameter_mm - 1.0;
  const bool ok = off <= 1.0 && std::abs(scale_error) <= 0.02;
  const nlohmann::json j{{"calibrated", rectifier.has_value()},
                         {"container_diameter_mm", found_diameter_mm},
                         {"cell_diameter_mm", diameter_mm},
                         {"centre_offset_mm", {off_mm.x, off_mm.y}},
                         {"ok", ok}};
  if (args.json) {
    std::puts(j.dump().c_str());
  } else {
    std::printf(
        "camera %s: the container measures %.2f mm across (cell file %.2f mm, %+.2f %%), its "
        "centre is %.2f mm from where the cell file puts it (%+.2f, %+.2f)\n%s\n",
        rectifier ? "calibrated" : "not calibrated (no camera.calibration)", found_diameter_mm,
        diameter_mm, 100.0 * scale_error, off, off_mm.x, off_mm.y,
        ok ? "ok"
           : "NOT ok: within 1 mm and 2 % expected; calibrate again or correct "
             "camera.container_centre_px");
  }
  if (!ok) throw CellFault("camera check failed");
}

void run_render_board(const CameraArgs& args, const CameraBackends& backends) {
  const PerceptionCellConfig config = load(args);
  if (config.device != "sim")
    throw UsageError(fmt::format(
        "cell file {}: render-board draws on the simulated cell only (camera device \"sim\"); "
        "on a real cell lay a printed board and use `granular camera capture --raw`",
        args.cell));
  if (!backends.render_boards) throw UsageError("this build has no simulated cell");
  const BoardSpec board = parse_board(args.board, args.square_mm);
  const auto images = backends.render_boards(args.cell, args.sim, board, args.count);
  std::error_code ec;
  std::filesystem::create_directories(args.out, ec);
  if (ec) throw UsageError(fmt::format("--out {}: {}", args.out, ec.message()));
  for (std::size_t i = 0; i < images.size(); ++i)
    write_png(std::filesystem::path(args.out) / fmt::format("board-{:02}.png", i), images[i]);
  std::printf("%zu images of a %dx%d board (%.3g mm squares) in %s\n", images.size(), board.cols,
              board.rows, board.square_mm, args.out.c_str());
}

void add_sim_options(CLI::App* cmd, CameraArgs& a) {
  cmd->add_option("--mismatch", a.sim.mismatches,
                  "Simulated cell: a world mismatch (repeatable), e.g. camera-lens");
  cmd->add_option("--seed", a.sim.seed, "Simulated cell: the world's seed (default 1)");
  cmd->add_option("--container", a.sim.container_mg,
                  "Simulated cell: material in the source container, mg (default 2000)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--material", a.sim.material,
                  "Simulated cell: material preset (default: the cell file's)");
}

}  // namespace

void add_camera_commands(CLI::App& app, CameraBackends backends) {
  CLI::App* camera = app.add_subcommand(
      "camera", "The cell's camera: capture a frame, calibrate on a chessboard, check");
  camera->require_subcommand(1);
  auto shared = std::make_shared<CameraBackends>(std::move(backends));

  auto cap = std::make_shared<CameraArgs>();
  CLI::App* c = camera->add_subcommand(
      "capture",
      "Write the camera's newest frame as a PNG (queued driver buffers dropped, exposure and\n"
      "white balance locked as the cell file says; rectified when the cell is calibrated)");
  c->add_option("--cell", cap->cell, "Cell file (YAML)")->required();
  c->add_option("--out", cap->out, "The PNG file to write (atomically)")->required();
  c->add_flag("--raw", cap->raw, "The frame as the camera delivers it, even when calibrated");
  add_sim_options(c, *cap);
  c->callback([cap, shared] { run_capture(*cap, *shared); });

  auto cal = std::make_shared<CameraArgs>();
  CLI::App* k = camera->add_subcommand(
      "calibrate",
      "Calibrate on raw frames of a chessboard laid on the container plane, its rows of COLS\n"
      "corners along base +x: intrinsics, lens distortion, the image-to-base rotation and the\n"
      "scale, written into the cell file's camera.calibration (the old file kept as FILE.bak)");
  k->add_option("--cell", cal->cell, "Cell file (YAML), rewritten")->required();
  k->add_option("--images", cal->images, "Folder of the board's images (PNG, JPEG)")->required();
  k->add_option("--board", cal->board, "Inner corners COLSxROWS, e.g. 9x6 (COLS along base x)")
      ->required();
  k->add_option("--square-mm", cal->square_mm, "The board's square size (mm)")->required();
  k->add_flag("--json", cal->json, "Print the result as JSON");
  k->callback([cal] { run_calibrate(*cal); });

  auto chk = std::make_shared<CameraArgs>();
  CLI::App* h = camera->add_subcommand(
      "check",
      "Find the source container in a (rectified) frame and compare its size and centre with\n"
      "the cell file: exit 1 when it is more than 1 mm off or its diameter more than 2 %");
  h->add_option("--cell", chk->cell, "Cell file (YAML)")->required();
  h->add_option("--image", chk->image, "A raw frame to check (default: capture one)");
  h->add_option("--out", chk->out, "Also write the rectified frame (PNG)");
  h->add_flag("--json", chk->json, "Print the result as JSON");
  add_sim_options(h, *chk);
  h->callback([chk, shared] { run_check(*chk, *shared); });

  auto rb = std::make_shared<CameraArgs>();
  CLI::App* r = camera->add_subcommand(
      "render-board",
      "Simulated cell only: render a chessboard laid on the container plane through the\n"
      "world's camera, moved about the view, as board-NN.png files for `camera calibrate`");
  r->add_option("--cell", rb->cell, "Cell file (YAML) of a simulated cell")->required();
  r->add_option("--out", rb->out, "Folder to write the images into")->required();
  r->add_option("--board", rb->board, "Inner corners COLSxROWS (default 9x6)");
  r->add_option("--square-mm", rb->square_mm, "Square size (mm, default 6)")->default_val(6.0);
  r->add_option("--count", rb->count, "How many images (default 7)")->check(CLI::Range(1, 50));
  add_sim_options(r, *rb);
  r->callback([rb, shared] { run_render_board(*rb, *shared); });
}

}  // namespace granular::perception
