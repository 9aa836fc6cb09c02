// Chessboard calibration of the camera on the container plane, and writing it to a cell file.
#include "granular/perception/camera_calibration.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>

#include "granular/common/errors.hpp"
#include "granular/perception/errors.hpp"

namespace granular::perception {
namespace {

constexpr double kMaxRotationSpreadDeg = 2.0;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// Puts the corners in the order the object points assume: rows of `cols` corners along
/// +x of the board, successive rows toward its +y, +y 90 deg counter-clockwise from +x seen
/// from above (image v is down), and the rows' direction within +/-90 deg of the image's u.
void normalise_corner_order(std::vector<cv::Point2f>& corners, int cols, int rows) {
  auto row_dir = [&] {
    const cv::Point2f r = corners[1] - corners[0];
    return cv::Point2d(r.x, -r.y);
  };
  const cv::Point2f c = corners[static_cast<std::size_t>(cols)] - corners[0];
  const cv::Point2d col(c.x, -c.y), row = row_dir();
  if (row.x * col.y - row.y * col.x < 0.0) {  // mirrored: reverse the order of the rows
    std::vector<cv::Point2f> out(corners.size());
    for (int j = 0; j < rows; ++j)
      for (int i = 0; i < cols; ++i)
        out[static_cast<std::size_t>(j) * static_cast<std::size_t>(cols) +
            static_cast<std::size_t>(i)] =
            corners[static_cast<std::size_t>(rows - 1 - j) * static_cast<std::size_t>(cols) +
                    static_cast<std::size_t>(i)];
    corners = std::move(out);
  }
  const cv::Point2d r = row_dir();
  const double angle = std::atan2(r.y, r.x);
  if (angle <= -std::numbers::pi / 2 || angle > std::numbers::pi / 2)
    std::reverse(corners.begin(), corners.end());  // a half turn
}

std::string trim_right(const std::string& s) {
  auto end = s.find_last_not_of(" \t\r");
  return end == std::string::npos ? std::string() : s.substr(0, end + 1);
}

int indent_of(const std::string& line) {
  const auto first = line.find_first_not_of(' ');
  return first == std::string::npos ? -1 : static_cast<int>(first);
}

bool is_blank_or_comment(const std::string& line) {
  const auto first = line.find_first_not_of(" \t");
  return first == std::string::npos || line[first] == '#' || line[first] == '\r';
}

}  // namespace

BoardSpec parse_board(const std::string& text, double square_mm) {
  static const std::regex pattern(R"(^\s*(\d{1,2})\s*[xX]\s*(\d{1,2})\s*$)");
  std::smatch m;
  if (!std::regex_match(text, m, pattern))
    throw UsageError(fmt::format("--board {}: expected COLSxROWS inner corners, e.g. 9x6", text));
  BoardSpec b{std::stoi(m[1]), std::stoi(m[2]), square_mm};
  if (b.cols < 2 || b.rows < 2 || b.cols > 64 || b.rows > 64)
    throw UsageError(fmt::format("--board {}: 2..64 inner corners each way", text));
  if (b.cols == b.rows)
    throw UsageError(fmt::format(
        "--board {}: a square board's rows cannot be told from its columns; use one with more "
        "corners along its rows than its columns (e.g. 9x6)",
        text));
  if (!(std::isfinite(square_mm) && square_mm > 0.0))
    throw UsageError(fmt::format("--square-mm must be > 0 (got {})", square_mm));
  return b;
}

CameraCalibrationResult calibrate_camera(const std::vector<cv::Mat>& images,
                                         const std::vector<std::string>& names,
                                         const BoardSpec& board, int min_views) {
  if (images.empty()) throw UsageError("camera calibration: no images");
  if (names.size() != images.size())
    throw UsageError("camera calibration: one name per image is needed");
  const cv::Size size = images.front().size();
  const cv::Size pattern(board.cols, board.rows);
  std::vector<cv::Point3f> object;
  for (int j = 0; j < board.rows; ++j)
    for (int i = 0; i < board.cols; ++i)
      object.emplace_back(static_cast<float>(i * board.square_mm),
                          static_cast<float>(j * board.square_mm), 0.0F);

  CameraCalibrationResult result;
  result.image_size = size;
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<std::size_t> view_of;
  for (std::size_t k = 0; k < images.size(); ++k) {
    const cv::Mat& img = images[k];
    if (img.empty() || img.depth() != CV_8U || (img.channels() != 3 && img.channels() != 1))
      throw UsageError(fmt::format("{}: not an 8-bit colour or grey image", names[k]));
    if (img.size() != size)
      throw UsageError(fmt::format("{}: {}x{} px, the first image is {}x{}", names[k], img.cols,
                                   img.rows, size.width, size.height));
    cv::Mat grey;
    if (img.channels() == 3) {
      cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
    } else {
      grey = img;
    }
    CalibrationView view;
    view.name = names[k];
    std::vector<cv::Point2f> corners;
    view.found = cv::findChessboardCorners(
        grey, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (view.found) {
      cv::cornerSubPix(grey, corners, cv::Size(5, 5), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 60, 1e-3));
      normalise_corner_order(corners, board.cols, board.rows);
      image_points.push_back(corners);
      view_of.push_back(result.views.size());
    }
    result.views.push_back(view);
  }
  result.used_views = static_cast<int>(image_points.size());
  if (result.used_views < min_views) {
    std::string missing;
    for (const auto& v : result.views)
      if (!v.found) missing += (missing.empty() ? "" : ", ") + v.name;
    throw PerceptionError(fmt::format(
        "camera calibration: the {}x{} board was found in {} of {} images, at least {} are "
        "needed (not found: {})",
        board.cols, board.rows, result.used_views, images.size(), min_views,
        missing.empty() ? "-" : missing));
  }

  // Intrinsics and distortion: focal length and principal point fixed (see the header).
  const double f = std::max(size.width, size.height);
  cv::Mat k = (cv::Mat_<double>(3, 3) << f, 0.0, 0.5 * size.width, 0.0, f, 0.5 * size.height, 0.0,
               0.0, 1.0);
  cv::Mat d = cv::Mat::zeros(1, 5, CV_64F);
  std::vector<std::vector<cv::Point3f>> object_points(image_points.size(), object);
  std::vector<cv::Mat> rvecs, tvecs;
  result.rms_px = cv::calibrateCamera(
      object_points, image_points, size, k, d, rvecs, tvecs,
      cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_FIX_FOCAL_LENGTH | cv::CALIB_FIX_PRINCIPAL_POINT |
          cv::CALIB_FIX_K3,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12));
  result.lens.camera_matrix = {k.at<double>(0, 0), k.at<double>(1, 1), k.at<double>(0, 2),
                               k.at<double>(1, 2)};
  for (int i = 0; i < 5; ++i) result.lens.distortion[static_cast<std::size_t>(i)] = d.at<double>(i);

  // Rotation and scale: per view, a similarity from the undistorted corners (y up) to the
  // board's grid on the plane.
  std::vector<cv::Point2f> board_mm;
  for (const auto& p : object) board_mm.emplace_back(p.x, p.y);
  std::vector<double> rotations, scales;
  double sum_sq_mm = 0.0;
  std::size_t corner_count = 0;
  for (std::size_t n = 0; n < image_points.size(); ++n) {
    std::vector<cv::Point2f> ideal;
    cv::undistortPoints(image_points[n], ideal, k, d, cv::noArray(), k);
    for (auto& p : ideal) p.y = -p.y;
    const cv::Mat m = cv::estimateAffinePartial2D(ideal, board_mm, cv::noArray(), cv::LMEDS);
    if (m.empty())
      throw PerceptionError(fmt::format("camera calibration: {}: no similarity fits its corners",
                                        result.views[view_of[n]].name));
    const double a = m.at<double>(0, 0), b = m.at<double>(1, 0);
    CalibrationView& view = result.views[view_of[n]];
    view.mm_per_px = std::hypot(a, b);
    view.rotation_deg = std::atan2(b, a) * 180.0 / std::numbers::pi;
    double view_sq = 0.0;
    for (std::size_t i = 0; i < ideal.size(); ++i) {
      const cv::Point2d q(ideal[i].x, ideal[i].y), g(board_mm[i].x, board_mm[i].y);
      const double x = m.at<double>(0, 0) * q.x + m.at<double>(0, 1) * q.y + m.at<double>(0, 2);
      const double y = m.at<double>(1, 0) * q.x + m.at<double>(1, 1) * q.y + m.at<double>(1, 2);
      view_sq += (x - g.x) * (x - g.x) + (y - g.y) * (y - g.y);
    }
    view.residual_mm = std::sqrt(view_sq / static_cast<double>(ideal.size()));
    sum_sq_mm += view_sq;
    corner_count += ideal.size();
    rotations.push_back(view.rotation_deg);
    scales.push_back(view.mm_per_px);
  }
  result.residual_mm = std::sqrt(sum_sq_mm / static_cast<double>(corner_count));
  const auto [lo, hi] = std::minmax_element(rotations.begin(), rotations.end());
  result.rotation_spread_deg = *hi - *lo;
  if (result.rotation_spread_deg > kMaxRotationSpreadDeg)
    throw PerceptionError(fmt::format(
        "camera calibration: the views disagree on the rotation by {:.2f} deg (at most {} "
        "allowed): keep the board's rows along base +x in every image",
        result.rotation_spread_deg, kMaxRotationSpreadDeg));
  result.lens.rotation_deg = median(rotations);
  result.lens.mm_per_px = median(scales);
  result.lens.validate();
  return result;
}

CameraCalibrationResult calibrate_camera_from_folder(const std::filesystem::path& folder,
                                                     const BoardSpec& board) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec))
    throw UsageError(fmt::format("--images {}: no such folder", folder.string()));
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") files.push_back(entry.path());
  }
  if (ec) throw UsageError(fmt::format("--images {}: {}", folder.string(), ec.message()));
  if (files.empty())
    throw UsageError(fmt::format("--images {}: holds no PNG or JPEG image", folder.string()));
  std::sort(files.begin(), files.end());
  std::vector<cv::Mat> images;
  std::vector<std::string> names;
  for (const auto& file : files) {
    cv::Mat img = cv::imread(file.string(), cv::IMREAD_COLOR);
    if (img.empty()) throw UsageError(fmt::format("{}: cannot be read as an image", file.string()));
    images.push_back(img);
    names.push_back(file.filename().string());
  }
  return calibrate_camera(images, names, board);
}

void write_file_atomically(const std::filesystem::path& path, const std::string& bytes) {
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw UsageError(fmt::format("{}: cannot be written", path.string()));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw UsageError(fmt::format("{}: cannot be written", path.string()));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw UsageError(fmt::format("{}: cannot be written ({})", path.string(), ec.message()));
  }
}

void write_calibration_to_cell_file(const std::filesystem::path& cell_file,
                                    const CameraCalibrationResult& result,
                                    const std::string& calibrated_utc) {
  std::ifstream in(cell_file, std::ios::binary);
  if (!in) throw UsageError(fmt::format("cell file {}: cannot be read", cell_file.string()));
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string original = buffer.str();
  std::vector<std::string> lines;
  {
    std::istringstream text(original);
    for (std::string line; std::getline(text, line);) lines.push_back(line);
  }
  // The camera section: `camera:` at column 0, up to the next line at column 0.
  static const std::regex camera_key(R"(^camera:\s*(#.*)?$)");
  std::size_t start = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (std::regex_match(trim_right(lines[i]), camera_key)) {
      start = i;
      break;
    }
  if (start == lines.size())
    throw UsageError(
        fmt::format("cell file {}: no block-style 'camera:' section to write the calibration into",
                    cell_file.string()));
  std::size_t end = start + 1;
  while (end < lines.size() && (is_blank_or_comment(lines[end]) || indent_of(lines[end]) > 0))
    ++end;
  int child = -1;
  for (std::size_t i = start + 1; i < end; ++i)
    if (!is_blank_or_comment(lines[i])) {
      child = indent_of(lines[i]);
      break;
    }
  if (child <= 0) child = 2;
  const std::string pad(static_cast<std::size_t>(child), ' ');
  // Drop an old calibration entry (its line and everything indented under it).
  std::vector<std::string> section(lines.begin() + static_cast<long>(start) + 1,
                                   lines.begin() + static_cast<long>(end));
  for (std::size_t i = 0; i < section.size(); ++i) {
    if (indent_of(section[i]) == child &&
        section[i].compare(static_cast<std::size_t>(child), 12, "calibration:") == 0) {
      std::size_t j = i + 1;
      while (j < section.size() && (indent_of(section[j]) > child ||
                                    (is_blank_or_comment(section[j]) && j + 1 < section.size() &&
                                     indent_of(section[j + 1]) > child)))
        ++j;
      section.erase(section.begin() + static_cast<long>(i), section.begin() + static_cast<long>(j));
      break;
    }
  }
  // Insert after the section's last entry (trailing blank lines and comments stay after it).
  std::size_t insert_at = section.size();
  while (insert_at > 0 && is_blank_or_comment(section[insert_at - 1])) --insert_at;
  const LensCalibration& l = result.lens;
  const std::string sub = pad + pad;
  std::vector<std::string> block{
      fmt::format("{}calibration:  # granular camera calibrate: a chessboard on the container "
                  "plane; perception undistorts and turns every frame with it",
                  pad),
      fmt::format("{}mm_per_px: {:.9g}", sub, l.mm_per_px),
      fmt::format("{}rotation_deg: {:.6f}", sub, l.rotation_deg),
      fmt::format("{}camera_matrix: [{:.9g}, {:.9g}, {:.9g}, {:.9g}]  # fx, fy, cx, cy (px)", sub,
                  l.camera_matrix[0], l.camera_matrix[1], l.camera_matrix[2], l.camera_matrix[3]),
      fmt::format("{}distortion: [{:.9g}, {:.9g}, {:.9g}, {:.9g}, {:.9g}]  # k1, k2, p1, p2, k3",
                  sub, l.distortion[0], l.distortion[1], l.distortion[2], l.distortion[3],
                  l.distortion[4]),
      fmt::format("{}rms_px: {:.4f}", sub, result.rms_px),
      fmt::format("{}images: {}", sub, result.used_views),
  };
  if (!calibrated_utc.empty())
    block.push_back(fmt::format("{}calibrated_utc: \"{}\"", sub, calibrated_utc));
  section.insert(section.begin() + static_cast<long>(insert_at), block.begin(), block.end());

  std::string out;
  for (std::size_t i = 0; i <= start; ++i) out += lines[i] + "\n";
  for (const auto& line : section) out += line + "\n";
  for (std::size_t i = end; i < lines.size(); ++i) out += lines[i] + "\n";

  std::filesystem::path backup = cell_file;
  backup += ".bak";
  write_file_atomically(backup, original);
  write_file_atomically(cell_file, out);
}

}  // namespace granular::perception
