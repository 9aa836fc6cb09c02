#include "granular/supervisor/cell_config.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "granular/common/errors.hpp"

namespace granular::supervisor {

namespace {

/// Reads one YAML map, remembering which keys were read, so the rest can be reported.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string path, const std::string& origin)
      : node_(node), path_(std::move(path)), origin_(origin) {
    if (!node_.IsMap())
      fail(path_.empty() ? "the file must be a YAML map" : path_ + " must be a map");
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw UsageError(fmt::format("cell file {}: {}", origin_, what));
  }
  std::string key_path(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  YAML::Node get(const std::string& key) {
    seen_.insert(key);
    YAML::Node child = node_[key];
    if (!child.IsDefined() || child.IsNull()) fail("missing key " + key_path(key));
    return child;
  }
  MapReader map(const std::string& key) { return MapReader(get(key), key_path(key), origin_); }
  /// Whether an optional key is present (a key with a default).
  bool has(const std::string& key) const {
    const YAML::Node child = node_[key];
    return child.IsDefined() && !child.IsNull();
  }
  double number(const std::string& key) {
    YAML::Node n = get(key);
    try {
      return n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key_path(key) + " must be a number");
    }
  }
  double positive(const std::string& key) {
    const double v = number(key);
    if (!(v > 0)) fail(key_path(key) + " must be > 0");
    return v;
  }
  int integer(const std::string& key, int lo, int hi) {
    YAML::Node n = get(key);
    int v = 0;
    try {
      v = n.as<int>();
    } catch (const YAML::Exception&) {
      fail(key_path(key) + " must be an integer");
    }
    if (v < lo || v > hi) fail(fmt::format("{} must be in {}..{}", key_path(key), lo, hi));
    return v;
  }
  std::string text(const std::string& key) {
    YAML::Node n = get(key);
    if (!n.IsScalar()) fail(key_path(key) + " must be a string");
    std::string s = n.as<std::string>();
    if (s.empty()) fail(key_path(key) + " must not be empty");
    return s;
  }
  template <std::size_t N>
  std::array<double, N> vector(const std::string& key) {
    YAML::Node n = get(key);
    if (!n.IsSequence() || n.size() != N)
      fail(fmt::format("{} must be a list of {} numbers", key_path(key), N));
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      try {
        out[i] = n[i].as<double>();
      } catch (const YAML::Exception&) {
        fail(fmt::format("{} must be a list of {} numbers", key_path(key), N));
      }
    }
    return out;
  }
  /// Call after reading every key: reports the first key that was not read.
  void finish() const {
    for (const auto& entry : node_) {
      const std::string key = entry.first.as<std::string>();
      if (!seen_.count(key)) fail("unknown key " + key_path(key));
    }
  }

 private:
  YAML::Node node_;
  std::string path_;
  const std::string& origin_;
  std::set<std::string> seen_;
};

/// A name the controller's configuration and RAPID accept: a letter, then letters, digits, _.
bool is_controller_name(const std::string& s) {
  if (s.empty() || s.size() > 32 || !std::isalpha(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) != 0 || ch == '_';
  });
}

/// HOST:PORT with a port 1..65535.
bool is_host_port(const std::string& s) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size()) return false;
  const std::string port = s.substr(colon + 1);
  if (port.size() > 5 || !std::all_of(port.begin(), port.end(), [](char ch) {
        return std::isdigit(static_cast<unsigned char>(ch)) != 0;
      }))
    return false;
  const int p = std::stoi(port);
  return p >= 1 && p <= 65535;
}

/// The optional rack: further target positions, each the floor centre [x, y, z] of a
/// container like `target` (base frame, mm), at most 99.
std::vector<std::array<double, 3>> read_rack(MapReader& top) {
  const YAML::Node n = top.get("target_positions_mm");
  if (!n.IsSequence() || n.size() > 99)
    top.fail("target_positions_mm must be a list of at most 99 floor centres [x, y, z], mm");
  std::vector<std::array<double, 3>> rack;
  for (std::size_t i = 0; i < n.size(); ++i) {
    std::array<double, 3> p{};
    bool ok = n[i].IsSequence() && n[i].size() == 3;
    for (std::size_t k = 0; ok && k < 3; ++k) {
      try {
        p[k] = n[i][k].as<double>();
        ok = std::isfinite(p[k]);
      } catch (const YAML::Exception&) {
        ok = false;
      }
    }
    if (!ok) top.fail(fmt::format("target_positions_mm[{}] must be [x, y, z], 3 numbers, mm", i));
    rack.push_back(p);
  }
  return rack;
}

ScaleConfig read_scale(MapReader m, bool hardware) {
  ScaleConfig scale;
  scale.kind = m.text("kind");
  if (scale.kind == "mt-sics") {
    if (!hardware) m.fail("scale.kind mt-sics needs a cell of kind hardware");
    const bool serial = m.has("device"), tcp = m.has("tcp");
    if (serial == tcp)
      m.fail("scale of kind mt-sics needs exactly one of scale.device or scale.tcp");
    if (serial) {
      scale.device = m.text("device");
      if (m.has("baud")) {
        scale.baud = m.integer("baud", 1, 1000000);
        static constexpr int kRates[] = {1200,  2400,  4800,   9600,  19200,
                                         38400, 57600, 115200, 230400};
        if (std::find(std::begin(kRates), std::end(kRates), scale.baud) == std::end(kRates))
          m.fail(
              fmt::format("scale.baud must be one of 1200, 2400, 4800, 9600, 19200, 38400, "
                          "57600, 115200, 230400, not {}",
                          scale.baud));
      }
    } else {
      scale.tcp = m.text("tcp");
      if (!is_host_port(scale.tcp))
        m.fail("scale.tcp must be HOST:PORT with a port 1..65535, not " + scale.tcp);
    }
  } else if (scale.kind != "board") {
    m.fail("scale.kind must be board or mt-sics, not " + scale.kind);
  }
  m.finish();
  return scale;
}

ContainerGeometry read_container(MapReader m) {
  ContainerGeometry c;
  c.floor_centre_in_base_mm = m.vector<3>("floor_centre_in_base_mm");
  c.inner_diameter_mm = m.positive("inner_diameter_mm");
  c.wall_height_mm = m.positive("wall_height_mm");
  m.finish();
  return c;
}

}  // namespace

CellConfig builtin_simulated_cell() {
  CellConfig c;
  c.name = "simulated";
  c.kind = "simulated";
  c.source = {{400.0, 0.0, 100.0}, 65.0, 30.0};
  c.target = {{300.0, 220.0, 100.0}, 50.0, 40.0};
  c.material = {"silica_sand_70mesh", 1.5};
  c.scooper = {30.0, 18.0, 8.0, 140.0, 800.0};
  c.can = {"mem:cell", 1};
  c.robot = {"127.0.0.1", 6510};
  c.camera = {"sim", 640, 480, {320.0, 240.0}, 32.5 / 200.0};
  c.limits = {20.0, 200.0, 3000.0, 300.0, 30, 12, 400};
  c.tolerance_mg = 1.0;
  return c;
}

CellConfig parse_cell_yaml(const std::string& text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw UsageError(fmt::format("cell file {}: not valid YAML: {}", origin, e.what()));
  }
  MapReader top(root, "", origin);
  CellConfig c;
  c.name = top.text("name");
  c.kind = top.text("kind");
  if (c.kind != "simulated" && c.kind != "hardware")
    top.fail("kind must be simulated or hardware, not " + c.kind);
  c.source = read_container(top.map("source"));
  c.target = read_container(top.map("target"));
  {
    MapReader m = top.map("material");
    c.material.name = m.text("name");
    c.material.density_mg_per_mm3 = m.positive("density_mg_per_mm3");
    m.finish();
  }
  {
    MapReader m = top.map("scooper");
    c.scooper.floor_length_mm = m.positive("floor_length_mm");
    c.scooper.floor_width_mm = m.positive("floor_width_mm");
    c.scooper.wall_height_mm = m.positive("wall_height_mm");
    c.scooper.tcp_offset_mm = m.positive("tcp_offset_mm");
    c.scooper.capacity_mg = m.positive("capacity_mg");
    m.finish();
  }
  {
    MapReader m = top.map("can");
    c.can.interface = m.text("interface");
    c.can.node_id = m.integer("node_id", 0, 15);
    m.finish();
  }
  {
    MapReader m = top.map("robot");
    c.robot.address = m.text("address");
    c.robot.egm_port = m.integer("egm_port", 1, 65535);
    if (m.has("feedback_timeout_ms"))
      c.robot.feedback_timeout_ms = m.integer("feedback_timeout_ms", 20, 10000);
    if (m.has("egm_device")) {
      c.robot.egm_device = m.text("egm_device");
      if (!is_controller_name(c.robot.egm_device))
        m.fail("robot.egm_device must be 1..32 letters, digits or _, starting with a letter, not " +
               c.robot.egm_device);
    }
    if (m.has("comm_timeout_s")) {
      c.robot.comm_timeout_s = m.number("comm_timeout_s");
      if (!(c.robot.comm_timeout_s >= 0.1 && c.robot.comm_timeout_s <= 60))
        m.fail("robot.comm_timeout_s must be in 0.1..60");
    }
    if (m.has("convergence_band_deg")) {
      c.robot.convergence_band_deg = m.vector<6>("convergence_band_deg");
      for (const double band : c.robot.convergence_band_deg)
        if (!(band > 0 && band <= 5))
          m.fail("robot.convergence_band_deg must be 6 numbers in (0, 5]");
    }
    m.finish();
  }
  {
    MapReader m = top.map("camera");
    c.camera.device = m.text("device");
    c.camera.width_px = m.integer("width_px", 16, 16384);
    c.camera.height_px = m.integer("height_px", 16, 16384);
    c.camera.container_centre_px = m.vector<2>("container_centre_px");
    c.camera.mm_per_px = m.positive("mm_per_px");
    m.finish();
  }
  {
    MapReader m = top.map("limits");
    c.limits.min_target_mg = m.positive("min_target_mg");
    c.limits.max_target_mg = m.positive("max_target_mg");
    if (c.limits.max_target_mg <= c.limits.min_target_mg || c.limits.max_target_mg > 1000)
      m.fail("limits.max_target_mg must be above limits.min_target_mg and at most 1000");
    c.limits.edge_case_below_mg = m.positive("edge_case_below_mg");
    c.limits.reserve_mg = m.number("reserve_mg");
    if (c.limits.reserve_mg < 0) m.fail("limits.reserve_mg must be >= 0");
    c.limits.max_scoops = m.integer("max_scoops", 1, 100);
    c.limits.max_pile_strokes = m.integer("max_pile_strokes", 0, 100);
    c.limits.max_shakes = m.integer("max_shakes", 1, 100000);
    m.finish();
  }
  if (top.has("scale")) c.scale = read_scale(top.map("scale"), c.kind == "hardware");
  c.tolerance_mg = top.positive("tolerance_mg");
  if (top.has("target_positions_mm")) c.target_positions_mm = read_rack(top);
  top.finish();
  return c;
}

CellConfig load_cell_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw UsageError(fmt::format("cell file {}: cannot be read", path.string()));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse_cell_yaml(buffer.str(), path.string());
}

std::string to_yaml(const CellConfig& c) {
  auto vec = [](const auto& a) {
    std::string s = "[";
    for (std::size_t i = 0; i < a.size(); ++i) s += fmt::format("{}{}", i ? ", " : "", a[i]);
    return s + "]";
  };
  auto container = [&](const char* name, const ContainerGeometry& g) {
    return fmt::format(
        "{}:\n  floor_centre_in_base_mm: {}\n  inner_diameter_mm: {}\n  wall_height_mm: {}\n", name,
        vec(g.floor_centre_in_base_mm), g.inner_diameter_mm, g.wall_height_mm);
  };
  std::string out = fmt::format("name: {}\nkind: {}\n", c.name, c.kind);
  out += container("source", c.source);
  out += container("target", c.target);
  out += fmt::format("material:\n  name: {}\n  density_mg_per_mm3: {}\n", c.material.name,
                     c.material.density_mg_per_mm3);
  out += fmt::format(
      "scooper:\n  floor_length_mm: {}\n  floor_width_mm: {}\n  wall_height_mm: {}\n  "
      "tcp_offset_mm: {}\n  capacity_mg: {}\n",
      c.scooper.floor_length_mm, c.scooper.floor_width_mm, c.scooper.wall_height_mm,
      c.scooper.tcp_offset_mm, c.scooper.capacity_mg);
  out += fmt::format("can:\n  interface: \"{}\"\n  node_id: {}\n", c.can.interface, c.can.node_id);
  out += fmt::format("robot:\n  address: \"{}\"\n  egm_port: {}\n  feedback_timeout_ms: {}\n",
                     c.robot.address, c.robot.egm_port, c.robot.feedback_timeout_ms);
  out += fmt::format("  egm_device: \"{}\"\n  comm_timeout_s: {}\n  convergence_band_deg: {}\n",
                     c.robot.egm_device, c.robot.comm_timeout_s, vec(c.robot.convergence_band_deg));
  out += fmt::format(
      "camera:\n  device: \"{}\"\n  width_px: {}\n  height_px: {}\n  container_centre_px: {}\n  "
      "mm_per_px: {}\n",
      c.camera.device, c.camera.width_px, c.camera.height_px, vec(c.camera.container_centre_px),
      c.camera.mm_per_px);
  if (c.scale.mt_sics()) {
    out += "scale:\n  kind: mt-sics\n";
    if (!c.scale.tcp.empty()) {
      out += fmt::format("  tcp: \"{}\"\n", c.scale.tcp);
    } else {
      out += fmt::format("  device: \"{}\"\n  baud: {}\n", c.scale.device, c.scale.baud);
    }
  } else {
    out += "scale:\n  kind: board\n";
  }
  out += fmt::format(
      "limits:\n  min_target_mg: {}\n  max_target_mg: {}\n  edge_case_below_mg: {}\n  "
      "reserve_mg: {}\n  max_scoops: {}\n  max_pile_strokes: {}\n  max_shakes: {}\n",
      c.limits.min_target_mg, c.limits.max_target_mg, c.limits.edge_case_below_mg,
      c.limits.reserve_mg, c.limits.max_scoops, c.limits.max_pile_strokes, c.limits.max_shakes);
  out += fmt::format("tolerance_mg: {}\n", c.tolerance_mg);
  if (!c.target_positions_mm.empty()) {
    out += "target_positions_mm:\n";
    for (const auto& p : c.target_positions_mm) out += fmt::format("  - {}\n", vec(p));
  }
  return out;
}

}  // namespace granular::supervisor
