#pragma once
// The simulated cell's camera outside a dispense: a frame of its world as `granular camera
// capture` takes it, and chessboards laid on its container plane for `granular camera
// calibrate`. Both render through the world's own camera (world/camera.hpp, with the
// options' mismatches applied, e.g. camera-lens); nothing here tells the host that camera's
// geometry: the host learns it only by calibrating on the rendered boards.
#include <opencv2/core.hpp>

#include <memory>
#include <vector>

#include "granular/perception/camera.hpp"
#include "granular/perception/camera_commands.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/session.hpp"
#include "granular/world/world.hpp"

namespace granular::cell {

/// The world the simulated cell builds for `cell` and `options` (material, container mass,
/// seed, mismatches applied). Throws granular::UsageError as SimulatedCell does.
[[nodiscard]] world::WorldConfig simulated_world_config(
    const supervisor::CellConfig& cell, const supervisor::SimulatedCellOptions& options);

/// A camera on a freshly built world of `cell` (what the simulated cell's camera sees before
/// its first motion). Throws granular::UsageError for a cell that is not simulated.
[[nodiscard]] std::unique_ptr<perception::Camera> open_simulated_camera(
    const supervisor::CellConfig& cell, const supervisor::SimulatedCellOptions& options);

/// `count` images of a cols x rows chessboard (squares of square_mm) laid on the source
/// container's plane with its rows along base +x, moved about over the field of view (the
/// first at the container's centre), through the world's camera. Throws UsageError for a
/// board that does not fit in the view or bad options.
[[nodiscard]] std::vector<cv::Mat> render_calibration_boards(
    const supervisor::CellConfig& cell, const supervisor::SimulatedCellOptions& options, int cols,
    int rows, double square_mm, int count);

/// The backends of `granular camera` for a cell file whose camera device is "sim": the
/// functions above on the file's cell.
[[nodiscard]] perception::CameraBackends camera_backends();

}  // namespace granular::cell
