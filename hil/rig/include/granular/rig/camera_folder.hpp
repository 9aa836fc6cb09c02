#pragma once
// The rig camera's output: frames written as PNG files into a folder, which the host reads
// as a camera (host/perception's FileCamera reads the newest *.png of a folder).
//
// Each frame is encoded to a hidden temporary file and renamed to frame-NNNNNNNN.png, so a
// reader never sees a partial PNG; only the newest `keep` frames are kept.
#include <cstdint>
#include <filesystem>

#include <opencv2/core.hpp>

namespace granular::rig {

class CameraFolderWriter {
 public:
  /// Creates `dir` if needed and removes frames a previous run left there.
  /// Throws std::invalid_argument if keep == 0, std::runtime_error if `dir` cannot be made.
  explicit CameraFolderWriter(std::filesystem::path dir, unsigned keep = 4);
  /// Writes one BGR (CV_8UC3) frame. Throws std::invalid_argument for an empty or non-BGR
  /// image and std::runtime_error when it cannot be encoded or written.
  void write(const cv::Mat& bgr);
  [[nodiscard]] std::uint64_t frames_written() const { return next_; }
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }

 private:
  [[nodiscard]] std::filesystem::path frame_path(std::uint64_t n) const;
  std::filesystem::path dir_;
  unsigned keep_;
  std::uint64_t next_ = 0;
};

}  // namespace granular::rig
