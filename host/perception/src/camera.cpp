// Cameras: image files / folders and V4L2 devices through OpenCV videoio.
#include "granular/perception/camera.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <system_error>

#include "granular/perception/errors.hpp"

namespace granular::perception {

FileCamera::FileCamera(std::filesystem::path path) : path_(std::move(path)) {}

namespace {

std::filesystem::path newest_png(const std::filesystem::path& folder) {
  std::error_code ec;
  std::filesystem::path best;
  std::filesystem::file_time_type best_time{};
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext != ".png") continue;
    const auto t = entry.last_write_time(ec);
    if (ec) continue;
    // Ties (same mtime) go to the larger name, so numbered frames pick the last one.
    if (best.empty() || t > best_time || (t == best_time && entry.path() > best)) {
      best = entry.path();
      best_time = t;
    }
  }
  if (ec) throw PerceptionError(fmt::format("camera folder {}: {}", folder.string(), ec.message()));
  if (best.empty())
    throw PerceptionError(fmt::format("camera folder {} holds no PNG", folder.string()));
  return best;
}

}  // namespace

cv::Mat FileCamera::capture() {
  std::error_code ec;
  const auto file = std::filesystem::is_directory(path_, ec) ? newest_png(path_) : path_;
  if (!std::filesystem::exists(file, ec)) {
    throw PerceptionError(fmt::format("image {} does not exist", file.string()));
  }
  cv::Mat image = cv::imread(file.string(), cv::IMREAD_COLOR);
  if (image.empty()) {
    throw PerceptionError(
        fmt::format("image {} cannot be read (not an image, or empty)", file.string()));
  }
  last_file_ = file;
  return image;
}

struct V4l2Camera::Impl {
  cv::VideoCapture capture;
  std::string device;
  int flush_frames = 4;
};

V4l2Camera::V4l2Camera(const std::string& device, int width_px, int height_px)
    : V4l2Camera(device, V4l2Settings{width_px, height_px, 0.0, 0, 4}) {}

V4l2Camera::V4l2Camera(const std::string& device, const V4l2Settings& settings)
    : impl_(std::make_unique<Impl>()) {
  const int width_px = settings.width_px, height_px = settings.height_px;
  impl_->flush_frames = std::max(0, settings.flush_frames);
  impl_->device = device;
  const bool is_index =
      !device.empty() && std::all_of(device.begin(), device.end(),
                                     [](unsigned char c) { return std::isdigit(c) != 0; });
  const bool opened = is_index ? impl_->capture.open(std::stoi(device), cv::CAP_V4L2)
                               : impl_->capture.open(device, cv::CAP_V4L2);
  if (!opened || !impl_->capture.isOpened()) {
    throw PerceptionError(fmt::format("camera {} cannot be opened through V4L2", device));
  }
  impl_->capture.set(cv::CAP_PROP_FRAME_WIDTH, width_px);
  impl_->capture.set(cv::CAP_PROP_FRAME_HEIGHT, height_px);
  impl_->capture.set(cv::CAP_PROP_BUFFERSIZE, 1);
  // Locks: with the V4L2 backend, auto exposure 1 is V4L2_EXPOSURE_MANUAL, and
  // CAP_PROP_EXPOSURE is exposure_time_absolute (100 us units).
  if (settings.exposure_ms > 0.0) {
    if (!impl_->capture.set(cv::CAP_PROP_AUTO_EXPOSURE, 1) ||
        !impl_->capture.set(cv::CAP_PROP_EXPOSURE, settings.exposure_ms * 10.0)) {
      throw PerceptionError(fmt::format("camera {}: refuses a manual exposure of {} ms", device,
                                        settings.exposure_ms));
    }
  }
  if (settings.white_balance_k > 0) {
    if (!impl_->capture.set(cv::CAP_PROP_AUTO_WB, 0) ||
        !impl_->capture.set(cv::CAP_PROP_WB_TEMPERATURE, settings.white_balance_k)) {
      throw PerceptionError(fmt::format("camera {}: refuses a manual white balance of {} K", device,
                                        settings.white_balance_k));
    }
  }
}

V4l2Camera::~V4l2Camera() = default;

cv::Mat V4l2Camera::capture() {
  // Drop what the driver queued before now, then take the next frame.
  for (int i = 0; i < impl_->flush_frames; ++i) {
    if (!impl_->capture.grab()) {
      throw PerceptionError(fmt::format("camera {} delivered no frame", impl_->device));
    }
  }
  cv::Mat frame;
  if (!impl_->capture.read(frame) || frame.empty()) {
    throw PerceptionError(fmt::format("camera {} delivered no frame", impl_->device));
  }
  if (frame.channels() == 1) {
    cv::Mat bgr;
    cv::cvtColor(frame, bgr, cv::COLOR_GRAY2BGR);
    return bgr;
  }
  if (frame.channels() == 4) {
    cv::Mat bgr;
    cv::cvtColor(frame, bgr, cv::COLOR_BGRA2BGR);
    return bgr;
  }
  return frame;
}

}  // namespace granular::perception
