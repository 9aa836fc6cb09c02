#pragma once
// Camera calibration on a chessboard laid on the source container's plane (OpenCV calib3d):
// intrinsics and lens distortion from all views, then the image-to-base rotation and the
// scale (mm per ideal pixel) from where the board's corners land once undistorted.
//
// What the person does (docs/real-cell.md, "The camera"): print a chessboard of COLS x ROWS
// inner corners with squares of S mm, lay it flat where the container's floor is, its rows
// of COLS corners along the robot's base +x (against a ruler or a jig), and capture a few
// frames with the board moved about (translated only: keep it square to base x) so that it
// covers the field the container takes. The rotation is taken within +/-90 deg of the
// image's u axis (a chessboard is symmetric under a half turn).
#include <opencv2/core.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "granular/perception/lens.hpp"

namespace granular::perception {

struct BoardSpec {
  int cols = 0;  ///< inner corners along a row (laid along base +x)
  int rows = 0;  ///< inner corners along a column
  double square_mm = 0.0;
};

/// "9x6" -> cols 9, rows 6. Throws granular::UsageError for anything else (each 2..64).
BoardSpec parse_board(const std::string& cols_x_rows, double square_mm);

struct CalibrationView {
  std::string name;  ///< the image file (or "view N")
  bool found = false;
  double rotation_deg = 0.0;  ///< this view's image-to-base rotation
  double mm_per_px = 0.0;     ///< this view's scale
  double residual_mm = 0.0;   ///< RMS of its corners against the fitted square grid
};

struct CameraCalibrationResult {
  LensCalibration lens;
  cv::Size image_size;
  double rms_px = 0.0;             ///< calibrateCamera's reprojection RMS
  double residual_mm = 0.0;        ///< RMS over every corner on the container plane
  double rotation_spread_deg = 0;  ///< largest minus smallest view rotation
  int used_views = 0;
  std::vector<CalibrationView> views;
};

/// Calibrates from the images (8-bit BGR or grey, all one size). Views where the board is
/// not found are listed and skipped. The focal length is fixed at the larger image side and
/// the principal point at the image centre: a board lying flat on one plane cannot tell the
/// focal length from the distance, and the distortion coefficients take up the difference
/// (the mapping from pixels to the plane is the same).
/// Throws granular::UsageError for bad sizes, PerceptionError when fewer than `min_views`
/// views show the board, or the views disagree on the rotation by more than 2 deg (the board
/// was turned between them).
CameraCalibrationResult calibrate_camera(const std::vector<cv::Mat>& images,
                                         const std::vector<std::string>& names,
                                         const BoardSpec& board, int min_views = 3);

/// Reads every *.png, *.jpg, *.jpeg of `folder` (sorted by name) and calibrates.
/// Throws granular::UsageError if the folder is missing, has no image or one cannot be read.
CameraCalibrationResult calibrate_camera_from_folder(const std::filesystem::path& folder,
                                                     const BoardSpec& board);

/// Writes `result` into the cell file's camera section as `calibration:` (replacing one
/// there), keeping every other line as it is: the old file is kept as FILE.bak and the new
/// one written to a temporary file and renamed over it. `calibrated_utc` is stored with it.
/// Throws granular::UsageError if the file cannot be read or written or has no block-style
/// `camera:` section.
void write_calibration_to_cell_file(const std::filesystem::path& cell_file,
                                    const CameraCalibrationResult& result,
                                    const std::string& calibrated_utc);

/// Writes `bytes` to `path` atomically (a temporary file beside it, then renamed).
/// Throws granular::UsageError if it cannot.
void write_file_atomically(const std::filesystem::path& path, const std::string& bytes);

}  // namespace granular::perception
