#pragma once
// `granular camera capture | calibrate | check | render-board`: the cell's camera, as a
// person sets it up (docs/real-cell.md, "The camera"). The simulated cell's camera (device
// "sim") comes from the composition root (host/cli), which links hil/.
#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "granular/perception/camera.hpp"
#include "granular/perception/camera_calibration.hpp"

#include "granular/common/cli_fwd.hpp"

namespace granular::perception {

/// What the simulated cell's world is built with (the CLI's --mismatch, --seed, ...).
struct SimulatedCameraOptions {
  std::vector<std::string> mismatches;
  std::uint64_t seed = 1;
  double container_mg = 2000.0;
  std::string material;  ///< empty: the cell file's
};

struct CameraBackends {
  /// The simulated cell's camera for a cell file whose camera.device is "sim".
  std::function<std::unique_ptr<Camera>(const std::filesystem::path& cell_file,
                                        const SimulatedCameraOptions&)>
      open_simulated;
  /// `count` chessboard images laid on the simulated cell's container plane, through its
  /// world's camera.
  std::function<std::vector<cv::Mat>(const std::filesystem::path& cell_file,
                                     const SimulatedCameraOptions&, const BoardSpec&, int count)>
      render_boards;
};

/// Adds `granular camera` and its subcommands to `app`.
void add_camera_commands(CLI::App& app, CameraBackends backends);

}  // namespace granular::perception
