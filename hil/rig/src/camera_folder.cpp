#include "granular/rig/camera_folder.hpp"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include <stdexcept>
#include <vector>

namespace granular::rig {

CameraFolderWriter::CameraFolderWriter(std::filesystem::path dir, unsigned keep)
    : dir_(std::move(dir)), keep_(keep) {
  if (keep_ == 0) throw std::invalid_argument("CameraFolderWriter: keep must be >= 1");
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw std::runtime_error("camera folder " + dir_.string() + ": " + ec.message());
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    const auto name = entry.path().filename().string();
    if (name.rfind("frame-", 0) == 0 && entry.path().extension() == ".png") {
      std::filesystem::remove(entry.path(), ec);
    }
  }
}

std::filesystem::path CameraFolderWriter::frame_path(std::uint64_t n) const {
  return dir_ / fmt::format("frame-{:08d}.png", n);
}

void CameraFolderWriter::write(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    throw std::invalid_argument("CameraFolderWriter: frame must be a non-empty CV_8UC3 image");
  }
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", bgr, png, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
    throw std::runtime_error("CameraFolderWriter: PNG encoding failed");
  }
  const auto tmp = dir_ / ".frame.tmp";
  {
    FILE* f = std::fopen(tmp.c_str(), "wb");
    if (f == nullptr) throw std::runtime_error("cannot write " + tmp.string());
    const bool ok = std::fwrite(png.data(), 1, png.size(), f) == png.size();
    if (std::fclose(f) != 0 || !ok) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, frame_path(next_), ec);
  if (ec)
    throw std::runtime_error("cannot rename frame into " + dir_.string() + ": " + ec.message());
  if (next_ >= keep_) std::filesystem::remove(frame_path(next_ - keep_), ec);
  ++next_;
}

}  // namespace granular::rig
