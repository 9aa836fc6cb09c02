#pragma once
// Cameras: where the top-down images of the source container come from.
#include <opencv2/core.hpp>

#include <filesystem>
#include <memory>
#include <string>

namespace granular::perception {

/// A source of top-down BGR 8-bit images of the source container.
class Camera {
 public:
  virtual ~Camera() = default;
  Camera() = default;
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;
  /// One frame, CV_8UC3 BGR, never empty. Throws PerceptionError if no frame can be had.
  virtual cv::Mat capture() = 0;
};

/// Reads images from disk: either one given image file (PNG, JPEG, anything imgcodecs
/// reads), read afresh on every capture(), or a folder, from which each capture() reads the
/// newest *.png by modification time (the HIL rig's camera process writes frames there).
/// Throws PerceptionError from capture() if the file is missing/unreadable, the folder has
/// no PNG, or the image decodes empty. The constructor only stores the path.
class FileCamera final : public Camera {
 public:
  explicit FileCamera(std::filesystem::path path);
  cv::Mat capture() override;
  /// The file the last capture() read (empty before the first).
  [[nodiscard]] const std::filesystem::path& last_file() const { return last_file_; }

 private:
  std::filesystem::path path_;
  std::filesystem::path last_file_;
};

/// How a V4L2 camera is set up (the cell file's camera section).
struct V4l2Settings {
  int width_px = 640;
  int height_px = 480;
  /// > 0: auto exposure off and the exposure locked at this (V4L2 exposure_time_absolute,
  /// in 100 us units); 0: the camera's automatic exposure is left as it is.
  double exposure_ms = 0.0;
  /// > 0: auto white balance off and the temperature locked at this (K); 0: left as it is.
  int white_balance_k = 0;
  /// Frames grabbed and dropped before the one returned: the driver queues a few buffers
  /// filled before capture() was called (an old view from before a stroke). The queue is
  /// also asked to hold one buffer; this many grabs empty it even where that is ignored.
  int flush_frames = 4;
};

/// A real cell's USB camera through OpenCV videoio with the V4L2 backend.
/// `device` is "/dev/videoN" or a bare index "N". Width/height are requested (the driver may
/// pick the nearest mode; capture() returns what it delivers). Exposure and white balance
/// are locked as the settings say. capture() returns the newest frame: the buffers queued
/// before it are dropped first. A grey frame is converted to BGR. Throws PerceptionError
/// from the constructor if the device cannot be opened (or refuses a locked setting) and from
/// capture() if a frame cannot be read.
class V4l2Camera final : public Camera {
 public:
  explicit V4l2Camera(const std::string& device, int width_px = 640, int height_px = 480);
  V4l2Camera(const std::string& device, const V4l2Settings& settings);
  ~V4l2Camera() override;
  cv::Mat capture() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace granular::perception
