#pragma once
// `granular teach`: turns the arm's joints into a cell file's position and writes it into
// the file's text, keeping everything else of the file (comments, order) as it was.
#include <array>
#include <filesystem>
#include <string>

#include "granular/motion/irb120.hpp"
#include "granular/supervisor/cell_config.hpp"

namespace granular::adapters {

/// What can be taught: the source or target container (the scoop floor's centre resting
/// on the centre of the container's inner floor, scoop level) or home (the scoop level
/// above the source's centre at the height it should wait at).
enum class TeachPoint { source, target, home };
/// Throws UsageError for a name other than source, target, home.
[[nodiscard]] TeachPoint teach_point_from_string(const std::string& name);

/// The scoop frame's origin in the base frame (mm) at joints `q`, with the cell's tool
/// offset (scooper.tcp_offset_mm along tool0 z).
[[nodiscard]] Eigen::Vector3d scoop_origin_in_base(const supervisor::CellConfig& cell,
                                                   const motion::JointsDeg& q);

struct TaughtValue {
  std::string key;    ///< "source.floor_centre_in_base_mm", "robot.home_height_mm"
  std::string value;  ///< its YAML text, e.g. "[401.2, -0.3, 99.8]"
  std::string text;   ///< the whole new file text
};

/// The cell file `text` (of `origin`) with the point taught at joints `q`. The file's other
/// text is kept: the key's value is replaced where it stands (a flow list `[x, y, z]` for
/// a container; a scalar for home, or a new line in the robot section). Throws UsageError:
/// the file does not parse, a container key not written as `[x, y, z]`, home not above the
/// source container (its centre within the inner radius, the height in 20..400 mm), or
/// the new text not a valid cell file.
[[nodiscard]] TaughtValue teach(const std::string& text, const std::string& origin,
                                TeachPoint point, const motion::JointsDeg& q);

/// Writes `text` to `path` atomically: a temporary file beside it, flushed, then renamed
/// over it, after the old file was copied to PATH.bak. Throws UsageError when it cannot.
void write_cell_file_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace granular::adapters
