#include "granular/hardware/hardware_cell.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <filesystem>
#include <optional>

#include "granular/adapters/balance_scale.hpp"
#include "granular/adapters/board_scale.hpp"
#include "granular/adapters/camera_perception.hpp"
#include "granular/adapters/egm_robot.hpp"
#include "granular/balance/client.hpp"
#include "granular/can/bus_factory.hpp"
#include "granular/common/errors.hpp"
#include "granular/egm/client.hpp"
#include "granular/egm/transport.hpp"
#include "granular/endeffector/board_calibration.hpp"
#include "granular/endeffector/end_effector_client.hpp"
#include "granular/motion/primitives.hpp"
#include "granular/perception/camera.hpp"

namespace granular::hardware {
namespace {

std::unique_ptr<perception::Camera> open_camera(const supervisor::CameraConfig& c) {
  if (c.device == "sim")
    throw UsageError("camera device \"sim\" exists only in the simulated cell");
  if (std::filesystem::exists(c.device) && !c.device.starts_with("/dev/")) {
    return std::make_unique<perception::FileCamera>(c.device);
  }
  perception::V4l2Settings settings;
  settings.width_px = c.width_px;
  settings.height_px = c.height_px;
  settings.exposure_ms = c.exposure_ms;
  settings.white_balance_k = c.white_balance_k;
  return std::make_unique<perception::V4l2Camera>(c.device, settings);
}

/// How the cell file's `scale` section says a settled mass is found.
adapters::BalanceScaleSettings balance_scale_settings(const supervisor::ScaleConfig& s) {
  adapters::BalanceScaleSettings b;
  b.settle = s.settle == "stable-flag" ? adapters::SettleSource::stable_flag
                                       : adapters::SettleSource::estimate;
  b.estimator.update_rate_hz = s.update_rate_hz;
  b.estimator.pan_natural_hz = s.pan_natural_hz;
  b.estimator.pan_damping = s.pan_damping;
  return b;
}

/// The balance a cell file's `scale: {kind: mt-sics, ...}` names.
balance::Endpoint balance_endpoint(const supervisor::ScaleConfig& s) {
  if (!s.tcp.empty()) return balance::parse_tcp_endpoint(s.tcp);
  return balance::serial_endpoint(s.device, s.baud);
}

}  // namespace

egm::EgmClientConfig egm_client_config(const supervisor::CellConfig& c) {
  egm::EgmClientConfig e;
  e.feedback_timeout = std::chrono::milliseconds(c.robot.feedback_timeout_ms);
  e.robot_address = c.robot.address;  // the controller sends from a port of its choosing
  e.max_reference_deviation_deg = c.robot.max_reference_deviation_deg;
  return e;
}

struct HardwareCell::Parts {
  explicit Parts(const supervisor::CellConfig& c)
      : config(c),
        bus(can::open_bus(c.can.interface)),
        client(clock, *bus, static_cast<std::uint8_t>(c.can.node_id)),
        primitives(adapters::primitives_for(c)),
        egm_transport("0.0.0.0", static_cast<std::uint16_t>(c.robot.egm_port)),
        egm_client(clock, egm_transport, egm_client_config(c)),
        camera(open_camera(c.camera)),
        perception(*camera, c) {}

  supervisor::CellConfig config;
  SteadyClock clock;
  std::unique_ptr<can::CanBus> bus;
  endeffector::EndEffectorClient client;
  std::optional<adapters::BoardScale> scale;  ///< the board: its load cell and its motor
  /// With `scale.kind: mt-sics`: the laboratory balance weighs, the board still vibrates.
  std::optional<balance::MtSicsClient> balance;
  std::optional<adapters::BalanceScale> balance_scale;
  bool calibration_checked = false;  ///< the board reported itself calibrated
  motion::Primitives primitives;
  egm::UdpTransport egm_transport;
  egm::EgmClient egm_client;
  std::optional<adapters::EgmRobot> robot;
  std::unique_ptr<perception::Camera> camera;
  adapters::CameraPerception perception;
};

HardwareCell::HardwareCell(const supervisor::CellConfig& config) {
  if (config.simulated())
    throw UsageError("cell " + config.name + " is a simulated cell, not hardware");
  try {
    parts_ = std::make_unique<Parts>(config);
  } catch (const std::system_error& e) {
    throw CellFault(fmt::format("cell {}: {}", config.name, e.what()));
  }
  Parts& p = *parts_;
  // A lost or damaged IdentityRequest or Identity is a timeout: ask again, as for any
  // command the link lost (BoardScale re-sends those). A board that answers with another
  // protocol version is refused at once.
  for (int attempt = 1;; ++attempt) {
    try {
      p.client.connect();
      break;
    } catch (const CellFault& e) {
      if (p.client.identity() || attempt == kConnectAttempts) {
        if (p.client.identity()) throw;
        throw CellFault(fmt::format("{} ({} attempts)", e.what(), kConnectAttempts));
      }
    }
  }
  p.client.set_actuators_enabled(true);
  // BoardScale configures the board's filter as it is made, with no retry of its own: a
  // lost report or Ack there is the link's fault too, so make it again.
  for (int attempt = 1;; ++attempt) {
    try {
      p.scale.emplace(p.clock, p.client);
      break;
    } catch (const CellFault& e) {
      if (attempt == kConnectAttempts)
        throw CellFault(fmt::format("{} ({} attempts)", e.what(), kConnectAttempts));
    }
  }
  if (config.scale.mt_sics()) {
    p.balance.emplace(p.clock, balance_endpoint(config.scale));
    p.balance->connect();  // reset and identification; a CellFault if it does not answer
    p.balance_scale.emplace(p.clock, *p.balance, *p.scale, balance_scale_settings(config.scale));
  }
  // Real time: the keepalive answers the robot on its own thread, also while the host plans
  // a motion for seconds (a real IRC5 ends the session after 1 s without replies).
  adapters::EgmRobotSettings robot_settings;
  robot_settings.keepalive_mode = egm::EgmClient::KeepaliveMode::thread;
  p.robot.emplace(p.egm_client, p.primitives, adapters::cell_safety(robot_settings, config));
}

HardwareCell::~HardwareCell() {
  if (parts_) {
    parts_->client.set_actuators_enabled(false);
    parts_->client.stop_heartbeat();
  }
}

Clock& HardwareCell::clock() {
  return parts_->clock;
}
const supervisor::CellConfig& HardwareCell::config() const {
  return parts_->config;
}

namespace {
/// The board's calibration page, asked again when the link lost the request or its answer.
endeffector::Reply<endeffector::CalibrationInfo> read_calibration(
    endeffector::EndEffectorClient& client) {
  endeffector::Reply<endeffector::CalibrationInfo> info;
  for (int attempt = 0; attempt < HardwareCell::kConnectAttempts; ++attempt) {
    info = client.calibration_info();
    if (info.ok() || info.result.status == endeffector::CommandStatus::rejected) break;
  }
  return info;
}

}  // namespace

supervisor::CellPorts HardwareCell::ports() {
  // The board's load cell weighs: refuse to work with it uncalibrated (its defaults are no
  // one's pan), and say how to calibrate it.
  if (!parts_->balance_scale && !parts_->calibration_checked) {
    const auto info = read_calibration(parts_->client);
    if (!info.ok())
      throw CellFault("cannot read the board's calibration page: " + info.result.message);
    if (!info.value.calibrated)
      throw CellFault(
          "the board's load cell is not calibrated, so it cannot weigh a dispense: calibrate it "
          "with a known weight, `granular scale calibrate --cell CELL_FILE --mass-mg M`, then "
          "identify its pan, `granular scale identify --cell CELL_FILE` (docs/real-cell.md)");
    parts_->calibration_checked = true;
  }
  supervisor::CellPorts ports;
  ports.scale = parts_->balance_scale ? static_cast<supervisor::ScalePort*>(&*parts_->balance_scale)
                                      : &*parts_->scale;
  ports.robot = &*parts_->robot;
  ports.perception = &parts_->perception;
  return ports;  // no truth probe: a hardware cell has no oracle
}

std::vector<std::pair<std::string, std::string>> HardwareCell::status() {
  Parts& p = *parts_;
  std::vector<std::pair<std::string, std::string>> lines;
  lines.emplace_back("connection", fmt::format("hardware cell {}, board node {} on {}",
                                               p.config.name, p.config.can.node_id, p.bus->name()));
  if (const auto& id = p.client.identity()) {
    lines.emplace_back(
        "firmware",
        fmt::format("{}.{}.{} on a {} board, protocol {}.{}", id->firmware_major,
                    id->firmware_minor, id->firmware_patch, protocol::to_string(id->board_kind),
                    id->protocol_major, id->protocol_minor));
  }
  if (p.balance) {
    const balance::Identity& id = p.balance->identity();
    const double mass_mg = p.balance_scale->settled_mass_mg();
    lines.emplace_back(
        "scale",
        fmt::format("{:.2f} mg (settled: {}), MT-SICS balance {} serial {} ({} g) on {}", mass_mg,
                    p.balance_scale->last_source() == adapters::SettleSource::estimate
                        ? "stream estimate"
                        : "stable flag",
                    id.model, id.serial, id.capacity_g, p.balance->description()));
  } else {
    lines.emplace_back("scale", fmt::format("{:.2f} mg (settled)", p.scale->settled_mass_mg()));
  }
  if (const auto info = read_calibration(p.client); info.ok()) {
    lines.emplace_back(
        "calibration",
        info.value.calibrated
            ? fmt::format("board load cell calibrated ({}), pan {:.2f} Hz, damping {:.3f}",
                          endeffector::calendar_date(info.value.calibration_date_days),
                          info.value.pan_natural_hz, info.value.pan_damping)
            : std::string("board load cell NOT calibrated: granular scale calibrate --cell "
                          "CELL_FILE --mass-mg M"));
  }
  const auto q = p.egm_client.read_feedback();
  lines.emplace_back(
      "robot",
      fmt::format("EGM on port {}, joints ({:.1f}, {:.1f}, {:.1f}, {:.1f}, {:.1f}, {:.1f}) deg",
                  p.config.robot.egm_port, q[0], q[1], q[2], q[3], q[4], q[5]));
  const egm::EgmClientStats egm = p.egm_client.stats();
  lines.emplace_back(
      "egm", fmt::format("from {}: {} sessions ({} resumed in a motion), {} lost packets; {} "
                         "packets from other senders ignored, {} malformed",
                         p.config.robot.address, egm.sessions, egm.sessions_resumed, egm.lost,
                         egm.foreign_packets, egm.bad_packets));
  // What the cell file says the controller is set up with, to compare with the controller.
  lines.emplace_back("controller",
                     fmt::format("UDPUC device {}, comm timeout {} s, convergence +/-({}) deg",
                                 p.config.robot.egm_device, p.config.robot.comm_timeout_s,
                                 fmt::join(p.config.robot.convergence_band_deg, ", ")));
  const cv::Mat image = p.camera->capture();
  lines.emplace_back("camera",
                     fmt::format("{} ({}x{})", p.config.camera.device, image.cols, image.rows));
  lines.emplace_back("material", fmt::format("{} ({} mg/mm^3)", p.config.material.name,
                                             p.config.material.density_mg_per_mm3));
  return lines;
}

namespace {

std::string describe_faults(const endeffector::FaultCounters& f) {
  return fmt::format(
      "faults active 0x{:04x} latched 0x{:04x}, heartbeat timeouts {}, ADC faults {}, CAN "
      "errors {}",
      f.active_faults, f.latched_faults, f.heartbeat_timeouts, f.adc_faults, f.can_errors);
}

supervisor::PartStatus probe_board(const supervisor::CellConfig& c, Clock& clock) {
  supervisor::PartStatus s{"board", false, ""};
  try {
    auto bus = can::open_bus(c.can.interface);
    endeffector::EndEffectorClient client(clock, *bus, static_cast<std::uint8_t>(c.can.node_id));
    std::optional<endeffector::BoardIdentity> id;
    std::string last_error;
    for (int attempt = 0; attempt < HardwareCell::kConnectAttempts && !id; ++attempt) {
      try {
        id = client.connect();
      } catch (const CellFault& e) {
        last_error = e.what();
        if (client.identity()) break;  // answered with another protocol version
      }
    }
    if (!id) {
      s.detail = last_error;
      client.stop_heartbeat();
      return s;
    }
    const auto faults = client.fault_status();
    clock.sleep_for(std::chrono::milliseconds(300));  // a board heartbeat (100 ms) or more
    const auto board = client.board_status();
    s.detail =
        fmt::format("node {} on {}: firmware {}.{}.{} ({} board), protocol {}.{}", c.can.node_id,
                    bus->name(), id->firmware_major, id->firmware_minor, id->firmware_patch,
                    protocol::to_string(id->board_kind), id->protocol_major, id->protocol_minor);
    bool ok = true;
    if (board) {
      s.detail += fmt::format(", {}", board->calibrated ? "calibrated" : "NOT calibrated");
      ok = ok && board->calibrated;
    } else {
      s.detail += ", no board heartbeat (calibration flag unknown)";
      ok = false;
    }
    if (faults.ok()) {
      s.detail += ", " + describe_faults(faults.value);
      ok = ok && faults.value.active_faults == 0;
    } else {
      s.detail += ", fault counters not answered";
      ok = false;
    }
    client.stop_heartbeat();
    s.ready = ok;
  } catch (const std::exception& e) {
    s.detail = e.what();
  }
  return s;
}

supervisor::PartStatus probe_balance(const supervisor::CellConfig& c, Clock& clock) {
  supervisor::PartStatus s{"scale", false, ""};
  try {
    balance::MtSicsClient client(clock, balance_endpoint(c.scale));
    client.connect();
    const balance::Identity& id = client.identity();
    s.detail = fmt::format("MT-SICS balance {} serial {} ({} g) on {}", id.model, id.serial,
                           id.capacity_g, client.description());
    s.ready = true;
  } catch (const std::exception& e) {
    s.detail = e.what();
  }
  return s;
}

supervisor::PartStatus probe_robot(const supervisor::CellConfig& c, Clock& clock) {
  supervisor::PartStatus s{"robot", false, ""};
  try {
    egm::UdpTransport transport("0.0.0.0", static_cast<std::uint16_t>(c.robot.egm_port));
    egm::EgmClient client(clock, transport, egm_client_config(c));
    const auto q = client.read_feedback(std::chrono::seconds(1));
    const auto stats = client.stats();
    s.detail = fmt::format(
        "EGM session running on port {} (motors on, RAPID running, EGM running), joints ({:.1f}, "
        "{:.1f}, {:.1f}, {:.1f}, {:.1f}, {:.1f}) deg, {} session(s) seen",
        c.robot.egm_port, q[0], q[1], q[2], q[3], q[4], q[5], stats.sessions);
    s.ready = true;
  } catch (const std::exception& e) {
    s.detail = fmt::format("EGM on port {}: {}", c.robot.egm_port, e.what());
  }
  return s;
}

supervisor::PartStatus probe_camera(const supervisor::CellConfig& c) {
  supervisor::PartStatus s{"camera", false, ""};
  try {
    const auto camera = open_camera(c.camera);
    const cv::Mat image = camera->capture();
    s.detail = fmt::format("{} ({}x{})", c.camera.device, image.cols, image.rows);
    s.ready = !image.empty();
  } catch (const std::exception& e) {
    s.detail = fmt::format("{}: {}", c.camera.device, e.what());
  }
  return s;
}

}  // namespace

std::vector<supervisor::PartStatus> probe_hardware_cell(const supervisor::CellConfig& config) {
  if (config.simulated())
    throw UsageError("cell " + config.name + " is a simulated cell, not hardware");
  SteadyClock clock;
  std::vector<supervisor::PartStatus> parts;
  parts.push_back(probe_board(config, clock));
  if (config.scale.mt_sics()) parts.push_back(probe_balance(config, clock));
  parts.push_back(probe_robot(config, clock));
  parts.push_back(probe_camera(config));
  return parts;
}

supervisor::CellBackends with_hardware_cell(supervisor::CellBackends backends) {
  if (!backends.probe_hardware) backends.probe_hardware = probe_hardware_cell;
  if (!backends.open_hardware) {
    backends.open_hardware =
        [](const supervisor::CellConfig& c) -> std::unique_ptr<supervisor::CellSession> {
      return std::make_unique<HardwareCell>(c);
    };
  }
  return backends;
}

}  // namespace granular::hardware
