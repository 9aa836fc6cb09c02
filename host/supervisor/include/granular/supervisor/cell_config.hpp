#pragma once
// The cell file: everything that differs between one cell and another (geometry, material,
// scooper, CAN, robot, camera, limits, tolerance). YAML; see docs in host/supervisor/README.md
// and the example host/supervisor/cells/simulated.yaml (the built-in cell written out).
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace granular::supervisor {

struct ContainerGeometry {
  std::array<double, 3> floor_centre_in_base_mm{};  ///< centre of the inner floor, base frame
  double inner_diameter_mm = 0.0;
  double wall_height_mm = 0.0;
};

struct MaterialConfig {
  std::string name;               ///< a preset name of the simulated world, or any label
  double density_mg_per_mm3 = 0;  ///< bulk density, used by perception's mass map
};

struct ScooperConfig {
  double floor_length_mm = 0;
  double floor_width_mm = 0;
  double wall_height_mm = 0;
  double tcp_offset_mm = 0;  ///< tool0 z to the scoop floor centre
  double capacity_mg = 0;
};

struct CanConfig {
  std::string interface;  ///< bus URI: mem:NAME, udp:127.0.0.1:PORT_BASE, socketcan:can0
  int node_id = 0;        ///< the end-effector board's node id, 0..15 (protocol kMaxNodeId)
};

struct RobotConfig {
  std::string address;  ///< the controller's IPv4 address: EGM packets from others are ignored
  int egm_port = 0;     ///< the UDP port the host listens on for EGM, 1..65535
  /// Optional (default 200, 20..10000): a motion fails when the robot's EGM feedback stops
  /// for longer than this. An IRC5 sends every 4 ms, so 200 ms is 50 lost packets; the HIL
  /// rig, whose simulated controller is a process that a loaded machine can starve, uses
  /// its controller's comm timeout (1000).
  int feedback_timeout_ms = 200;
  // What the controller is set up with (host/hardware/controller: the RAPID module and the
  // configuration files); each optional, with the shipped module's value as the default.
  /// The controller's UDPUC device (its transmission protocol's name, which the RAPID module
  /// names in EGMSetupUC): letters, digits and _, starting with a letter, at most 32.
  std::string egm_device = "EGM_CELL";
  /// The RAPID module's \CommTimeout (0.1..60 s): the controller ends the EGM session when
  /// the host has not answered for this long.
  double comm_timeout_s = 1.0;
  /// The RAPID module's convergence band per joint, +/- this many degrees (each in (0, 5]).
  std::array<double, 6> convergence_band_deg{0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
  /// Optional (default 10, 0.5..45): the host refuses to send a reference further than this
  /// from the robot's feedback (any joint). The feedback trails the reference by the servo
  /// lag and the network's delay, so a cell with a long end-to-end delay needs more.
  double max_reference_deviation_deg = 10.0;
  /// Optional `robot.speed_scale` (0.1..1, default 1): every motion is replayed this much
  /// slower in time (same path); the CLI's --speed-scale overrides it. First runs of a new
  /// cell use 0.25 (docs/real-cell.md).
  double speed_scale = 1.0;
  /// Optional `robot.home_height_mm`: the scoop floor's height above the source floor at
  /// home (the scoop level above the source's centre); unset: the primitive settings'
  /// value (80 mm). `granular teach --point home` writes it.
  std::optional<double> home_height_mm = std::nullopt;
};

/// The camera model `granular camera calibrate` measured on a chessboard laid on the
/// container plane (cell file `camera.calibration`). When present, perception undistorts and
/// turns every frame with it; the camera section's own mm_per_px is then not used.
struct CameraCalibration {
  double mm_per_px = 0;     ///< on the container plane, of the undistorted image
  double rotation_deg = 0;  ///< the image's u axis in the base frame, counter-clockwise from +x
  std::array<double, 4> camera_matrix{};  ///< fx, fy, cx, cy (px)
  std::array<double, 5> distortion{};     ///< k1, k2, p1, p2, k3 (OpenCV's model)
  double rms_px = 0;                      ///< optional: the fit's reprojection error
  int images = 0;                         ///< optional: how many views it used
  std::string calibrated_utc;             ///< optional: when
};

/// A region the tool must never enter, an axis-aligned box in the robot base frame (mm):
/// the cell file's optional `keep_out` list. Every planned motion is checked against every
/// box before it is sent (host/adapters: the flange, the tool between flange and scoop, and
/// the scoop's floor corners along the whole trajectory).
struct KeepOutBox {
  std::string name;
  std::array<double, 3> min_mm{};
  std::array<double, 3> max_mm{};
};

struct CameraConfig {
  std::string device;  ///< "sim" (the simulated cell's renderer), a V4L2 device path or a folder
  int width_px = 0;
  int height_px = 0;
  /// (u, v) of the source container's centre in the raw (as captured) image.
  std::array<double, 2> container_centre_px{};
  double mm_per_px = 0;  ///< the nominal scale, used while there is no calibration
  /// Optional V4L2 settings locked before every capture (absent: the camera's automatic).
  double exposure_ms = 0;   ///< > 0: manual exposure of this long
  int white_balance_k = 0;  ///< > 0: manual white balance at this colour temperature
  std::optional<CameraCalibration> calibration;  ///< optional: from `granular camera calibrate`
};

/// What weighs the source container. Optional in the file (`scale:`), default the board.
///   scale: {kind: board}                                    the end-effector board's load cell
///   scale: {kind: mt-sics, device: /dev/ttyUSB0, baud: 9600} a balance on a serial port
///   scale: {kind: mt-sics, tcp: HOST:PORT}                  a balance on Ethernet
/// With an MT-SICS balance the board still drives the vibration motor.
struct ScaleConfig {
  std::string kind = "board";  ///< "board" or "mt-sics"
  std::string device;          ///< mt-sics over serial: the device path
  int baud = 9600;             ///< mt-sics over serial (optional, default 9600)
  std::string tcp;             ///< mt-sics over TCP: HOST:PORT
  /// mt-sics: where a settled mass comes from: "estimate" (the host's fit of the balance's
  /// dynamic stream, the balance's stable weight when the fit does not converge) or
  /// "stable-flag" (always the balance's stable weight). Optional, default estimate.
  std::string settle = "estimate";
  double update_rate_hz = 20.0;  ///< mt-sics, estimate: the balance's SIR rate (optional)
  double pan_natural_hz = 0.8;   ///< mt-sics, estimate: the pan's frequency as shown (optional)
  double pan_damping = 0.8;      ///< mt-sics, estimate: the pan's damping ratio (optional)

  [[nodiscard]] bool mt_sics() const { return kind == "mt-sics"; }
};

struct LimitsConfig {
  double min_target_mg = 0;
  double max_target_mg = 0;
  double edge_case_below_mg = 0;  ///< source mass under which it is an edge case
  double reserve_mg = 0;          ///< the source must hold target + reserve
  int max_scoops = 0;             ///< scoops per dispense before it gives up
  int max_pile_strokes = 0;       ///< pile-building strokes per scoop
  int max_shakes = 0;             ///< fine-tuning shakes per dispense before it gives up
};

/// kind: "simulated" runs the in-process simulated cell with this geometry; "hardware"
/// talks to a real cell (or the HIL rig) at the given addresses.
struct CellConfig {
  std::string name;
  std::string kind;
  ContainerGeometry source;
  ContainerGeometry target;
  MaterialConfig material;
  ScooperConfig scooper;
  CanConfig can;
  RobotConfig robot;
  CameraConfig camera;
  ScaleConfig scale;
  LimitsConfig limits;
  /// +/- around the target that counts as a hit, unless a request names its own
  /// (DispenseRequest::tolerance_mg); within kMinToleranceMg..kMaxToleranceMg.
  double tolerance_mg = 0;
  std::vector<KeepOutBox> keep_out;  ///< optional `keep_out` boxes (none by default)
  /// The rack: floor centres (base frame, mm) of further target containers, each of the
  /// target's diameter and wall height. Optional in the file (`target_positions_mm`); target
  /// position 0 is `target`, position i the i-th entry here.
  std::vector<std::array<double, 3>> target_positions_mm;
  /// The number of target positions (1 + the rack's entries).
  [[nodiscard]] int target_count() const {
    return 1 + static_cast<int>(target_positions_mm.size());
  }
  /// Target position `i`'s container (0: `target`). Throws std::out_of_range.
  [[nodiscard]] ContainerGeometry target_at(int i) const {
    if (i == 0) return target;
    ContainerGeometry g = target;
    g.floor_centre_in_base_mm = target_positions_mm.at(static_cast<std::size_t>(i - 1));
    return g;
  }

  [[nodiscard]] bool simulated() const { return kind == "simulated"; }
};

/// The range of a tolerance, mg: the cell file's and a request's (`--tolerance-mg`, the job
/// API's `tolerance_mg`). Under 0.2 mg the scale's 0.1 mg settled value leaves the shakes no
/// band to stop in; over 5 mg the paper's fine-tuning thresholds no longer hold.
inline constexpr double kMinToleranceMg = 0.2;
inline constexpr double kMaxToleranceMg = 5.0;

/// The tolerance a request dispenses to: `requested` if given, else the cell's. Throws
/// granular::UsageError naming `option` (e.g. "--tolerance-mg 0.1: must be in 0.2..5 mg")
/// when it is not finite or outside kMinToleranceMg..kMaxToleranceMg.
[[nodiscard]] double resolve_tolerance_mg(std::optional<double> requested, const CellConfig& cell,
                                          const std::string& option = "--tolerance-mg");

/// The built-in simulated cell: the defaults of docs/conventions.md, material silica sand.
[[nodiscard]] CellConfig builtin_simulated_cell();

/// Parses a cell file's text. Every key of the schema is required (except the robot's
/// optional ones, which keep their defaults) and no other key is allowed; values are
/// checked (positive sizes, node id 0..15, port 1..65535, a target range inside 0..1000 mg,
/// tolerance in kMinToleranceMg..kMaxToleranceMg; the optional `scale` section: kind board or
/// mt-sics, mt-sics with exactly one of device (with an optional standard baud rate) or tcp
/// HOST:PORT, only on a hardware cell). `origin` names the file in messages. Throws
/// granular::UsageError naming the file and the key (e.g. "cell file c.yaml: missing key
/// limits.reserve_mg", "...: unknown key camera.fps", "...: source.inner_diameter_mm must be > 0").
[[nodiscard]] CellConfig parse_cell_yaml(const std::string& text, const std::string& origin);

/// Reads and parses a cell file. Throws granular::UsageError if it cannot be read or parsed.
[[nodiscard]] CellConfig load_cell_file(const std::filesystem::path& path);

/// The YAML text of `config` in the cell file schema (parse_cell_yaml reads it back).
[[nodiscard]] std::string to_yaml(const CellConfig& config);

}  // namespace granular::supervisor
