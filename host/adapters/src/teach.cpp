#include "granular/adapters/teach.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>

#include "granular/common/errors.hpp"

namespace granular::adapters {

TeachPoint teach_point_from_string(const std::string& name) {
  if (name == "source") return TeachPoint::source;
  if (name == "target") return TeachPoint::target;
  if (name == "home") return TeachPoint::home;
  throw UsageError("--point must be source, target or home, not " + name);
}

Eigen::Vector3d scoop_origin_in_base(const supervisor::CellConfig& cell,
                                     const motion::JointsDeg& q) {
  Eigen::Isometry3d tcp = motion::default_scoop_tcp();
  tcp.translation() = Eigen::Vector3d(0, 0, cell.scooper.tcp_offset_mm);
  const motion::Irb120 robot;
  return (robot.forward(q) * tcp).translation();
}

namespace {

[[noreturn]] void fail(const std::string& origin, const std::string& what) {
  throw UsageError(fmt::format("cell file {}: {}", origin, what));
}

/// Offset in `text` of a YAML node's mark (line and column, 0-based).
std::size_t offset_of(const std::string& text, const YAML::Mark& m) {
  std::size_t pos = 0;
  for (int line = 0; line < m.line; ++line) {
    pos = text.find('\n', pos);
    if (pos == std::string::npos) return text.size();
    ++pos;
  }
  return pos + static_cast<std::size_t>(m.column);
}

std::string replace_flow_list(const std::string& text, const std::string& origin,
                              const YAML::Node& node, const std::string& key,
                              const std::string& value) {
  const std::size_t start = offset_of(text, node.Mark());
  if (start >= text.size() || text[start] != '[')
    fail(origin, key + " must be written as [x, y, z] on one line for teach to replace it");
  const std::size_t end = text.find(']', start);
  if (end == std::string::npos || text.find('\n', start) < end)
    fail(origin, key + " must be written as [x, y, z] on one line for teach to replace it");
  return text.substr(0, start) + value + text.substr(end + 1);
}

}  // namespace

TaughtValue teach(const std::string& text, const std::string& origin, TeachPoint point,
                  const motion::JointsDeg& q) {
  const supervisor::CellConfig cell = supervisor::parse_cell_yaml(text, origin);
  const YAML::Node root = YAML::Load(text);
  const Eigen::Vector3d p = scoop_origin_in_base(cell, q);
  TaughtValue out;
  if (point == TeachPoint::source || point == TeachPoint::target) {
    const std::string section = point == TeachPoint::source ? "source" : "target";
    out.key = section + ".floor_centre_in_base_mm";
    out.value = fmt::format("[{:.1f}, {:.1f}, {:.1f}]", p.x(), p.y(), p.z());
    out.text = replace_flow_list(text, origin, root[section]["floor_centre_in_base_mm"], out.key,
                                 out.value);
  } else {
    const auto& c = cell.source.floor_centre_in_base_mm;
    const double off_centre = std::hypot(p.x() - c[0], p.y() - c[1]);
    if (off_centre > cell.source.inner_diameter_mm / 2)
      fail(origin, fmt::format("home must be above the source container: the scoop is {:.1f} mm "
                               "from its centre (teach the source first, then move above it)",
                               off_centre));
    const double height = p.z() - c[2];
    if (!(height >= 20 && height <= 400))
      fail(origin,
           fmt::format("home must be 20..400 mm above the source floor, not {:.1f} mm", height));
    out.key = "robot.home_height_mm";
    out.value = fmt::format("{:.1f}", height);
    const YAML::Node robot = root["robot"];
    if (robot["home_height_mm"]) {
      const YAML::Node v = robot["home_height_mm"];
      const std::size_t start = offset_of(text, v.Mark());
      std::size_t end = start;
      while (end < text.size() && text[end] != '\n' && text[end] != ' ' && text[end] != '#') ++end;
      out.text = text.substr(0, start) + out.value + text.substr(end);
    } else {
      // A new line before the robot section's first key, at its indentation.
      const YAML::Mark m = robot.begin()->first.Mark();
      YAML::Mark line_mark;
      line_mark.line = m.line;
      line_mark.column = 0;
      const std::size_t line_start = offset_of(text, line_mark);
      out.text = text.substr(0, line_start) + std::string(static_cast<std::size_t>(m.column), ' ') +
                 "home_height_mm: " + out.value + "   # taught with granular teach\n" +
                 text.substr(line_start);
    }
  }
  (void)supervisor::parse_cell_yaml(out.text, origin);  // still a valid cell file
  return out;
}

void write_cell_file_atomically(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  const std::filesystem::path bak = path.string() + ".bak";
  {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0)
      throw UsageError(fmt::format("cell file {}: cannot write {}: {}", path.string(), tmp.string(),
                                   std::strerror(errno)));
    std::size_t off = 0;
    while (off < text.size()) {
      const ssize_t n = ::write(fd, text.data() + off, text.size() - off);
      if (n <= 0) {
        const int err = errno;
        ::close(fd);
        ::unlink(tmp.c_str());
        throw UsageError(
            fmt::format("cell file {}: cannot write: {}", path.string(), std::strerror(err)));
      }
      off += static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0 || ::close(fd) != 0) {
      ::unlink(tmp.c_str());
      throw UsageError(fmt::format("cell file {}: cannot flush", path.string()));
    }
  }
  std::error_code ec;
  std::filesystem::copy_file(path, bak, std::filesystem::copy_options::overwrite_existing, ec);
  if (ec) {
    ::unlink(tmp.c_str());
    throw UsageError(fmt::format("cell file {}: cannot keep the old file as {}: {}", path.string(),
                                 bak.string(), ec.message()));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    ::unlink(tmp.c_str());
    throw UsageError(
        fmt::format("cell file {}: cannot replace it: {}", path.string(), ec.message()));
  }
}

}  // namespace granular::adapters
