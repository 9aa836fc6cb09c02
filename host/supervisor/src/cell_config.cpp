#include "granular/supervisor/cell_config.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <arpa/inet.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "granular/common/errors.hpp"

namespace granular::supervisor {

namespace {

/// The keys each section of the cell file may hold ("" is the top level): the schema. A key
/// of the file that its section does not list is an error naming it, before anything of
/// that section is read. To add a key: list it here and read it in parse_cell_yaml.
const std::map<std::string, std::vector<std::string>>& known_keys() {
  static const std::map<std::string, std::vector<std::string>> keys = {
      {"",
       {"name", "kind", "source", "target", "material", "scooper", "can", "robot", "camera",
        "scale", "limits", "tolerance_mg", "keep_out", "target_positions_mm"}},
      {"source", {"floor_centre_in_base_mm", "inner_diameter_mm", "wall_height_mm"}},
      {"target", {"floor_centre_in_base_mm", "inner_diameter_mm", "wall_height_mm"}},
      {"material", {"name", "density_mg_per_mm3"}},
      {"scooper",
       {"floor_length_mm", "floor_width_mm", "wall_height_mm", "tcp_offset_mm", "capacity_mg"}},
      {"can", {"interface", "node_id"}},
      {"robot",
       {"address", "egm_port", "feedback_timeout_ms", "egm_device", "comm_timeout_s",
        "convergence_band_deg", "max_reference_deviation_deg", "speed_scale", "home_height_mm"}},
      {"camera",
       {"device", "width_px", "height_px", "container_centre_px", "mm_per_px", "exposure_ms",
        "white_balance_k", "calibration"}},
      {"camera.calibration",
       {"mm_per_px", "rotation_deg", "camera_matrix", "distortion", "rms_px", "images",
        "calibrated_utc"}},
      {"scale",
       {"kind", "device", "baud", "tcp", "settle", "update_rate_hz", "pan_natural_hz",
        "pan_damping"}},
      {"keep_out[]", {"name", "min_mm", "max_mm"}},
      {"limits",
       {"min_target_mg", "max_target_mg", "edge_case_below_mg", "reserve_mg", "max_scoops",
        "max_pile_strokes", "max_shakes"}},
  };
  return keys;
}

/// Reads one YAML map of the schema (known_keys()): refuses a key the section does not list,
/// and remembers which keys were read.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string path, const std::string& origin)
      : node_(node), path_(std::move(path)), origin_(origin) {
    if (!node_.IsMap())
      fail(path_.empty() ? "the file must be a YAML map" : path_ + " must be a map");
    // A list's items share one key list: keep_out[2] is read as keep_out[].
    const auto section =
        known_keys().find(std::regex_replace(path_, std::regex(R"(\[\d+\])"), "[]"));
    if (section == known_keys().end())
      throw std::logic_error("cell file schema: no key list for section " + path_);
    known_ = &section->second;
    for (const auto& entry : node_) {
      const std::string key = entry.first.as<std::string>();
      if (std::find(known_->begin(), known_->end(), key) == known_->end())
        fail("unknown key " + key_path(key));
    }
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw UsageError(fmt::format("cell file {}: {}", origin_, what));
  }
  std::string key_path(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  YAML::Node get(const std::string& key) {
    if (std::find(known_->begin(), known_->end(), key) == known_->end())
      throw std::logic_error("cell file schema: " + key_path(key) + " is not listed");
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
  const std::vector<std::string>* known_ = nullptr;
  std::set<std::string> seen_;
};

/// A name the controller's configuration and RAPID accept: a letter, then letters, digits, _.
bool is_controller_name(const std::string& s) {
  if (s.empty() || s.size() > 32 || !std::isalpha(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) != 0 || ch == '_';
  });
}

/// A dotted IPv4 address (what the EGM client compares the sender's address with).
bool is_ipv4(const std::string& s) {
  in_addr a{};
  return ::inet_pton(AF_INET, s.c_str(), &a) == 1;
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
    if (m.has("settle")) {
      scale.settle = m.text("settle");
      if (scale.settle != "estimate" && scale.settle != "stable-flag")
        m.fail("scale.settle must be estimate or stable-flag, not " + scale.settle);
    }
    const auto in_range = [&](const char* key, double lo, double hi, double& out) {
      if (!m.has(key)) return;
      out = m.number(key);
      if (!(out >= lo && out <= hi))
        m.fail(fmt::format("scale.{} must be in {}..{}, not {}", key, lo, hi, out));
    };
    in_range("update_rate_hz", 1.0, 1000.0, scale.update_rate_hz);
    in_range("pan_natural_hz", 0.05, 50.0, scale.pan_natural_hz);
    in_range("pan_damping", 0.02, 0.95, scale.pan_damping);
  } else if (scale.kind != "board") {
    m.fail("scale.kind must be board or mt-sics, not " + scale.kind);
  }
  m.finish();
  return scale;
}

CameraCalibration read_camera_calibration(MapReader m) {
  CameraCalibration k;
  k.mm_per_px = m.positive("mm_per_px");
  k.rotation_deg = m.number("rotation_deg");
  if (!(std::abs(k.rotation_deg) <= 180))
    m.fail("camera.calibration.rotation_deg must be in -180..180");
  k.camera_matrix = m.vector<4>("camera_matrix");
  for (const double v : k.camera_matrix)
    if (!(std::isfinite(v) && v > 0))
      m.fail("camera.calibration.camera_matrix must be 4 numbers > 0 (fx, fy, cx, cy)");
  k.distortion = m.vector<5>("distortion");
  for (const double v : k.distortion)
    if (!std::isfinite(v)) m.fail("camera.calibration.distortion must be 5 finite numbers");
  if (m.has("rms_px")) k.rms_px = m.number("rms_px");
  if (m.has("images")) k.images = m.integer("images", 1, 10000);
  if (m.has("calibrated_utc")) k.calibrated_utc = m.text("calibrated_utc");
  m.finish();
  return k;
}

// --- Safe operation: robot.speed_scale and the keep_out boxes -------------------------

constexpr double kMinSpeedScale = 0.1;

void read_speed_scale(MapReader& robot, RobotConfig& out) {
  if (!robot.has("speed_scale")) return;
  out.speed_scale = robot.number("speed_scale");
  if (!(out.speed_scale >= kMinSpeedScale && out.speed_scale <= 1.0))
    robot.fail(fmt::format("robot.speed_scale must be in 0.1..1, not {}", out.speed_scale));
}

void read_home_height(MapReader& robot, RobotConfig& out) {
  if (!robot.has("home_height_mm")) return;
  out.home_height_mm = robot.number("home_height_mm");
  if (!(*out.home_height_mm >= 20 && *out.home_height_mm <= 400))
    robot.fail(fmt::format("robot.home_height_mm must be in 20..400, not {}", *out.home_height_mm));
}

std::vector<KeepOutBox> read_keep_out(const YAML::Node& list, const std::string& origin) {
  if (!list.IsSequence())
    throw UsageError(fmt::format(
        "cell file {}: keep_out must be a list of boxes {{name, min_mm: [x, y, z], max_mm: "
        "[x, y, z]}}",
        origin));
  std::vector<KeepOutBox> boxes;
  std::set<std::string> names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    MapReader m(list[i], fmt::format("keep_out[{}]", i), origin);
    KeepOutBox b;
    b.name = m.text("name");
    b.min_mm = m.vector<3>("min_mm");
    b.max_mm = m.vector<3>("max_mm");
    for (std::size_t k = 0; k < 3; ++k)
      if (!(b.max_mm[k] > b.min_mm[k]))
        m.fail(
            fmt::format("keep_out[{}] ({}): max_mm must be above min_mm on every axis", i, b.name));
    if (!names.insert(b.name).second)
      m.fail(fmt::format("keep_out[{}]: the name {} is used twice", i, b.name));
    m.finish();
    boxes.push_back(std::move(b));
  }
  return boxes;
}

std::string keep_out_yaml(const std::vector<KeepOutBox>& boxes) {
  if (boxes.empty()) return {};
  std::string out = "keep_out:\n";
  for (const KeepOutBox& b : boxes)
    out += fmt::format("  - name: \"{}\"\n    min_mm: [{}, {}, {}]\n    max_mm: [{}, {}, {}]\n",
                       b.name, b.min_mm[0], b.min_mm[1], b.min_mm[2], b.max_mm[0], b.max_mm[1],
                       b.max_mm[2]);
  return out;
}

// --------------------------------------------------------------------------------------

ContainerGeometry read_container(MapReader m) {
  ContainerGeometry c;
  c.floor_centre_in_base_mm = m.vector<3>("floor_centre_in_base_mm");
  c.inner_diameter_mm = m.positive("inner_diameter_mm");
  c.wall_height_mm = m.positive("wall_height_mm");
  m.finish();
  return c;
}

}  // namespace

double resolve_tolerance_mg(std::optional<double> requested, const CellConfig& cell,
                            const std::string& option) {
  if (!requested) return cell.tolerance_mg;
  if (!(std::isfinite(*requested) && *requested >= kMinToleranceMg &&
        *requested <= kMaxToleranceMg))
    throw UsageError(fmt::format("{} {}: must be in {}..{} mg", option, *requested, kMinToleranceMg,
                                 kMaxToleranceMg));
  return *requested;
}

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
  c.camera = {"sim", 640, 480, {320.0, 240.0}, 32.5 / 200.0, 0.0, 0, std::nullopt};
  c.limits = {5.0, 200.0, 3000.0, 300.0, 30, 12, 400};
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
    if (!is_ipv4(c.robot.address))
      m.fail("robot.address must be the controller's IPv4 address such as 192.168.125.1, not " +
             c.robot.address);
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
    if (m.has("max_reference_deviation_deg")) {
      c.robot.max_reference_deviation_deg = m.number("max_reference_deviation_deg");
      if (!(c.robot.max_reference_deviation_deg >= 0.5 &&
            c.robot.max_reference_deviation_deg <= 45))
        m.fail("robot.max_reference_deviation_deg must be in 0.5..45");
    }
    read_speed_scale(m, c.robot);
    read_home_height(m, c.robot);
    m.finish();
  }
  {
    MapReader m = top.map("camera");
    c.camera.device = m.text("device");
    c.camera.width_px = m.integer("width_px", 16, 16384);
    c.camera.height_px = m.integer("height_px", 16, 16384);
    c.camera.container_centre_px = m.vector<2>("container_centre_px");
    c.camera.mm_per_px = m.positive("mm_per_px");
    if (m.has("exposure_ms")) {
      c.camera.exposure_ms = m.positive("exposure_ms");
      if (c.camera.exposure_ms > 10000) m.fail("camera.exposure_ms must be at most 10000");
    }
    if (m.has("white_balance_k"))
      c.camera.white_balance_k = m.integer("white_balance_k", 1000, 15000);
    if (m.has("calibration")) c.camera.calibration = read_camera_calibration(m.map("calibration"));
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
  if (!(c.tolerance_mg >= kMinToleranceMg && c.tolerance_mg <= kMaxToleranceMg))
    top.fail(fmt::format("tolerance_mg must be in {}..{} mg", kMinToleranceMg, kMaxToleranceMg));
  if (top.has("keep_out")) c.keep_out = read_keep_out(top.get("keep_out"), origin);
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
  out += fmt::format("  max_reference_deviation_deg: {}\n", c.robot.max_reference_deviation_deg);
  out += fmt::format("  speed_scale: {}\n", c.robot.speed_scale);
  if (c.robot.home_height_mm) out += fmt::format("  home_height_mm: {}\n", *c.robot.home_height_mm);
  out += fmt::format(
      "camera:\n  device: \"{}\"\n  width_px: {}\n  height_px: {}\n  container_centre_px: {}\n  "
      "mm_per_px: {}\n",
      c.camera.device, c.camera.width_px, c.camera.height_px, vec(c.camera.container_centre_px),
      c.camera.mm_per_px);
  if (c.camera.exposure_ms > 0) out += fmt::format("  exposure_ms: {}\n", c.camera.exposure_ms);
  if (c.camera.white_balance_k > 0)
    out += fmt::format("  white_balance_k: {}\n", c.camera.white_balance_k);
  if (const auto& k = c.camera.calibration) {
    out += fmt::format(
        "  calibration:\n    mm_per_px: {}\n    rotation_deg: {}\n    camera_matrix: {}\n    "
        "distortion: {}\n    rms_px: {}\n    images: {}\n",
        k->mm_per_px, k->rotation_deg, vec(k->camera_matrix), vec(k->distortion), k->rms_px,
        std::max(1, k->images));
    if (!k->calibrated_utc.empty())
      out += fmt::format("    calibrated_utc: \"{}\"\n", k->calibrated_utc);
  }
  if (c.scale.mt_sics()) {
    out += "scale:\n  kind: mt-sics\n";
    if (!c.scale.tcp.empty()) {
      out += fmt::format("  tcp: \"{}\"\n", c.scale.tcp);
    } else {
      out += fmt::format("  device: \"{}\"\n  baud: {}\n", c.scale.device, c.scale.baud);
    }
    out += fmt::format(
        "  settle: {}\n  update_rate_hz: {}\n  pan_natural_hz: {}\n  pan_damping: {}\n",
        c.scale.settle, c.scale.update_rate_hz, c.scale.pan_natural_hz, c.scale.pan_damping);
  } else {
    out += "scale:\n  kind: board\n";
  }
  out += fmt::format(
      "limits:\n  min_target_mg: {}\n  max_target_mg: {}\n  edge_case_below_mg: {}\n  "
      "reserve_mg: {}\n  max_scoops: {}\n  max_pile_strokes: {}\n  max_shakes: {}\n",
      c.limits.min_target_mg, c.limits.max_target_mg, c.limits.edge_case_below_mg,
      c.limits.reserve_mg, c.limits.max_scoops, c.limits.max_pile_strokes, c.limits.max_shakes);
  out += fmt::format("tolerance_mg: {}\n", c.tolerance_mg);
  out += keep_out_yaml(c.keep_out);
  if (!c.target_positions_mm.empty()) {
    out += "target_positions_mm:\n";
    for (const auto& p : c.target_positions_mm) out += fmt::format("  - {}\n", vec(p));
  }
  return out;
}

}  // namespace granular::supervisor
