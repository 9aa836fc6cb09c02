#include "granular/cell/simulated_cell.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <ctime>

#include "granular/adapters/board_scale.hpp"
#include "granular/adapters/camera_perception.hpp"
#include "granular/adapters/egm_robot.hpp"
#include "granular/adapters/gpr_models.hpp"
#include "granular/adapters/seen_scoop_model.hpp"
#include "granular/can/in_memory_bus.hpp"
#include "granular/cell/simulated_camera.hpp"
#include "granular/cell/world_links.hpp"
#include "granular/common/errors.hpp"
#include "granular/egm/client.hpp"
#include "granular/egm/transport.hpp"
#include "granular/endeffector/end_effector_client.hpp"
#include "granular/firmware/calibration_store.hpp"
#include "granular/firmware/sim/simulated_board.hpp"
#include "granular/motion/primitives.hpp"
#include "granular/perception/camera.hpp"
#include "granular/robot_sim/simulated_controller.hpp"
#include "granular/world/mismatch.hpp"

namespace granular::cell {

using namespace std::chrono_literals;

namespace {

world::WorldConfig world_config(const supervisor::CellConfig& cell,
                                const world::MaterialPreset& material, double container_mg,
                                world::InitialLayout layout) {
  world::WorldConfig w = world::WorldConfig::defaults();
  w.material = material;
  auto container = [](const supervisor::ContainerGeometry& g) {
    return world::ContainerGeometry{
        Eigen::Vector3d(g.floor_centre_in_base_mm[0], g.floor_centre_in_base_mm[1],
                        g.floor_centre_in_base_mm[2]),
        g.inner_diameter_mm, g.wall_height_mm};
  };
  w.source = container(cell.source);
  w.target = container(cell.target);
  for (int i = 1; i < cell.target_count(); ++i) w.rack.push_back(container(cell.target_at(i)));
  w.scoop.floor_length_mm = cell.scooper.floor_length_mm;
  w.scoop.floor_width_mm = cell.scooper.floor_width_mm;
  w.scoop.wall_height_mm = cell.scooper.wall_height_mm;
  w.scoop.capacity_mm3 = cell.scooper.capacity_mg / material.bulk_density_mg_per_mm3;
  w.initial_layout = layout;
  w.initial_mass_mg = container_mg;
  w.camera.width_px = cell.camera.width_px;
  w.camera.height_px = cell.camera.height_px;
  w.camera.centre_u_px = cell.camera.container_centre_px[0];
  w.camera.centre_v_px = cell.camera.container_centre_px[1];
  w.camera.inner_radius_px = 0.5 * cell.source.inner_diameter_mm / cell.camera.mm_per_px;
  return w;
}

world::MaterialPreset load_material(const std::string& name) {
  try {
    return world::load_material_preset(name);
  } catch (const std::invalid_argument& e) {
    throw UsageError(fmt::format("material {}: {}", name, e.what()));
  }
}

/// The simulated camera: renders the world at the clock's time.
class WorldCamera final : public perception::Camera {
 public:
  WorldCamera(const world::World& world, const Clock& clock) : world_(world), clock_(clock) {}
  cv::Mat capture() override { return world_.render_camera_bgr(clock_.now()); }

 private:
  const world::World& world_;
  const Clock& clock_;
};

const egm::Endpoint kHostEgm{"host", 6510};
const egm::Endpoint kRobotEgm{"robot", 6511};

}  // namespace

struct SimulatedCell::Parts {
  Parts(const supervisor::CellConfig& c, const world::WorldConfig& wc, std::uint64_t seed,
        const LinkFaults& faults, double pace)
      : config(c),
        clock(pace),
        world(wc, seed),
        adc(world),
        hub(can::InMemoryHub::create("cell")),
        board_bus(hub->endpoint()),
        host_bus(hub->endpoint()),
        host_can(faults.wrap_host_can ? faults.wrap_host_can(*host_bus, clock) : nullptr),
        board(adc, static_cast<std::uint8_t>(c.can.node_id)),
        client(clock, host_can ? *host_can : *host_bus, static_cast<std::uint8_t>(c.can.node_id)),
        truth(world),
        primitives(adapters::primitives_for(c)),
        robot_egm(network.endpoint(kRobotEgm)),
        host_egm(network.endpoint(kHostEgm)),
        host_egm_link(faults.wrap_host_egm ? faults.wrap_host_egm(*host_egm, clock) : nullptr),
        controller(clock, *robot_egm, kHostEgm, controller_config(c, primitives, faults)),
        egm_client(clock, host_egm_link ? *host_egm_link : *host_egm, egm_config(c)),
        camera(world, clock),
        perception(camera, c) {}

  /// The controller set up as the cell file says (the RAPID module's comm timeout and
  /// convergence bands), at home, then as the caller adjusts it (delay, CondTime, ...).
  static robot_sim::SimulatedControllerConfig controller_config(const supervisor::CellConfig& c,
                                                                const motion::Primitives& p,
                                                                const LinkFaults& faults) {
    robot_sim::SimulatedControllerConfig cfg;
    cfg.initial_joints_deg = p.home_joints();
    cfg.comm_timeout = std::chrono::duration_cast<Nanoseconds>(
        std::chrono::duration<double>(c.robot.comm_timeout_s));
    cfg.convergence_band_deg = c.robot.convergence_band_deg;
    if (faults.adjust_controller) faults.adjust_controller(cfg);
    return cfg;
  }
  static egm::EgmClientConfig egm_config(const supervisor::CellConfig& c) {
    egm::EgmClientConfig e;
    e.robot = kRobotEgm;
    e.max_reference_deviation_deg = c.robot.max_reference_deviation_deg;
    return e;
  }

  supervisor::CellConfig config;
  VirtualClock clock;
  world::World world;
  WorldScaleAdc adc;
  std::shared_ptr<can::InMemoryHub> hub;
  std::unique_ptr<can::InMemoryBus> board_bus, host_bus;
  std::unique_ptr<can::CanBus> host_can;  // a fault decorator around host_bus, if any
  firmware::sim::SimulatedBoard board;
  endeffector::EndEffectorClient client;
  std::optional<adapters::BoardScale> scale;
  WorldTruth truth;
  motion::Primitives primitives;
  egm::InMemoryNetwork network;
  std::unique_ptr<egm::EgmTransport> robot_egm, host_egm;
  std::unique_ptr<egm::EgmTransport> host_egm_link;  // a fault decorator around host_egm, if any
  robot_sim::SimulatedController controller;
  egm::EgmClient egm_client;
  std::optional<adapters::EgmRobot> robot;
  WorldCamera camera;
  adapters::CameraPerception perception;
  std::vector<std::string> mismatches;  // the world's mismatches in force, in table order
  std::string commissioned_date;        // UTC date the board was commissioned (the cell built)

  /// Installation: the board zeroed with the empty source container on the pan (the
  /// calibration page a commissioning engineer would have written), the pan's dynamics as
  /// identified on the nominal cell (`s`: the world's scale before any mismatch).
  void commission_board(const world::ScaleConfig& s) {
    firmware::PersistentCalibration cal;
    cal.scale.offset_counts = static_cast<std::int32_t>(
        std::lround(s.offset_counts + s.gain_counts_per_mg * s.container_mass_mg));
    cal.scale.gain_mg_per_count = static_cast<float>(1.0 / s.gain_counts_per_mg);
    cal.pan_natural_hz = static_cast<float>(s.natural_frequency_hz);
    cal.pan_damping = static_cast<float>(s.damping_ratio);
    std::uint8_t page[firmware::kCalibrationPageBytes];
    firmware::encode_calibration(cal, page);
    std::copy(std::begin(page), std::end(page), board.flash_page().begin());
    board.reset(firmware::ResetCause::power_on);
    // The calendar date, for the dosing records' balance calibration date only.
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char text[16];
    std::strftime(text, sizeof text, "%Y-%m-%d", &tm);
    commissioned_date = text;
  }

  void run_board(Nanoseconds now) {
    while (auto f = board_bus->receive()) board.deliver(*f);
    board.run_until(static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(now).count()));
    protocol::CanFrame out{};
    while (board.pop_transmit(out)) board_bus->send(out);
  }

  void step_world(Nanoseconds now) {
    world.step(now, primitives.robot().scoop_pose_in_base(controller.joints_deg()),
               static_cast<double>(board.pwm_duty()));
  }
};

SimulatedCell::SimulatedCell(const supervisor::CellConfig& config,
                             const supervisor::SimulatedCellOptions& options,
                             const LinkFaults& faults) {
  if (!config.simulated()) throw UsageError("cell " + config.name + " is not a simulated cell");
  if (!(options.container_mg > 0))
    throw UsageError("the source must hold some material (--container > 0)");
  const world::MaterialPreset material =
      load_material(options.material.empty() ? config.material.name : options.material);
  supervisor::CellConfig effective = config;
  effective.material.name = material.name;
  effective.material.density_mg_per_mm3 = material.bulk_density_mg_per_mm3;
  const world::WorldConfig nominal =
      world_config(effective, material, options.container_mg, world::InitialLayout::random);
  const world::WorldConfig wc = simulated_world_config(config, options);
  if (!(options.pace >= 0)) throw UsageError("the simulated cell's pace must be >= 0");
  parts_ = std::make_unique<Parts>(effective, wc, options.seed, faults, options.pace);
  Parts& p = *parts_;
  for (const world::Mismatch* m : world::resolve_mismatches(options.mismatches))
    p.mismatches.emplace_back(m->name);
  p.commission_board(nominal.scale);
  // Order of the activities at one instant: the controller moves the joints, the world
  // follows the scoop, the board samples the pan.
  p.controller.start();
  p.clock.schedule_periodic("world", 4ms, [&p](Nanoseconds now) { p.step_world(now); });
  p.clock.schedule_periodic("board", 1ms, [&p](Nanoseconds now) { p.run_board(now); });
  p.clock.sleep_for(50ms);  // the board boots
  p.client.connect();
  p.scale.emplace(p.clock, p.client);
  p.robot.emplace(p.egm_client, p.primitives, adapters::cell_safety({}, p.config));
}

SimulatedCell::~SimulatedCell() = default;

Clock& SimulatedCell::clock() {
  return parts_->clock;
}
const supervisor::CellConfig& SimulatedCell::config() const {
  return parts_->config;
}
const world::World& SimulatedCell::world() const {
  return parts_->world;
}
double SimulatedCell::vibration_duty() const {
  return static_cast<double>(parts_->board.pwm_duty());
}
std::array<double, 6> SimulatedCell::robot_joints_deg() const {
  return parts_->controller.joints_deg();
}
std::uint64_t SimulatedCell::robot_comm_timeouts() const {
  return parts_->controller.comm_timeouts();
}
std::uint64_t SimulatedCell::robot_sessions_started() const {
  return parts_->controller.sessions_started();
}
std::uint64_t SimulatedCell::robot_sessions_converged() const {
  return parts_->controller.sessions_converged();
}
egm::EgmClientStats SimulatedCell::egm_stats() const {
  return parts_->egm_client.stats();
}
SimulatedCell::PanCalibration SimulatedCell::board_pan_calibration() const {
  std::uint8_t page[firmware::kCalibrationPageBytes];
  const auto& flash = parts_->board.flash_page();
  std::copy_n(flash.begin(), firmware::kCalibrationPageBytes, std::begin(page));
  const firmware::CalibrationLoad load = firmware::decode_calibration(page);
  return {static_cast<double>(load.calibration.pan_natural_hz),
          static_cast<double>(load.calibration.pan_damping)};
}
const std::vector<std::string>& SimulatedCell::mismatches() const {
  return parts_->mismatches;
}

supervisor::CellPorts SimulatedCell::ports() {
  supervisor::CellPorts p;
  p.scale = &*parts_->scale;
  p.robot = &*parts_->robot;
  p.perception = &parts_->perception;
  p.truth = &parts_->truth;
  return p;
}

supervisor::CellSnapshot SimulatedCell::snapshot() {
  supervisor::CellSnapshot snap;
  if (const auto t = parts_->client.latest_telemetry()) snap.scale_mg = t->mass_mg;
  if (const auto q = parts_->egm_client.last_feedback()) snap.joints_deg = *q;
  return snap;
}

supervisor::BalanceInfo SimulatedCell::balance_info() {
  Parts& p = *parts_;
  std::string identity =
      fmt::format("simulated end-effector board load cell, node {}", p.config.can.node_id);
  if (const auto& id = p.client.identity())
    identity += fmt::format(", firmware {}.{}.{}", id->firmware_major, id->firmware_minor,
                            id->firmware_patch);
  return {identity, p.commissioned_date};
}

int SimulatedCell::target_positions() const {
  return parts_->config.target_count();
}

void SimulatedCell::select_target(int position) {
  const supervisor::CellConfig& c = parts_->config;
  if (position < 0 || position >= c.target_count())
    throw UsageError(fmt::format("target position {}: cell {} has positions 0-{}", position, c.name,
                                 c.target_count() - 1));
  const supervisor::ContainerGeometry g = c.target_at(position);
  parts_->primitives.set_target(
      motion::Container{Eigen::Vector3d(g.floor_centre_in_base_mm[0], g.floor_centre_in_base_mm[1],
                                        g.floor_centre_in_base_mm[2]),
                        g.inner_diameter_mm, g.wall_height_mm});
}

supervisor::TruthProbe* SimulatedCell::referee() {
  return &parts_->truth;
}

std::vector<std::pair<std::string, std::string>> SimulatedCell::status() {
  std::vector<std::pair<std::string, std::string>> lines;
  Parts& p = *parts_;
  const auto& id = p.client.identity();
  lines.emplace_back("connection", fmt::format("in-process simulated cell, board node {} on {}",
                                               p.config.can.node_id, p.host_bus->name()));
  if (id)
    lines.emplace_back(
        "firmware", fmt::format("{}.{}.{}, protocol {}.{}", id->firmware_major, id->firmware_minor,
                                id->firmware_patch, id->protocol_major, id->protocol_minor));
  lines.emplace_back("scale", fmt::format("{:.2f} mg (settled)", p.scale->settled_mass_mg()));
  const auto q = p.controller.joints_deg();
  lines.emplace_back("robot", fmt::format("simulated IRB120, motors {}, joints ({:.1f}, {:.1f}, "
                                          "{:.1f}, {:.1f}, {:.1f}, {:.1f}) deg",
                                          p.controller.motors_on() ? "on" : "off", q[0], q[1], q[2],
                                          q[3], q[4], q[5]));
  lines.emplace_back("material", fmt::format("{} ({} mg/mm^3)", p.config.material.name,
                                             p.config.material.density_mg_per_mm3));
  if (!p.mismatches.empty())
    lines.emplace_back("world mismatches", fmt::format("{}", fmt::join(p.mismatches, ", ")));
  return lines;
}

}  // namespace granular::cell

namespace granular::cell {

world::WorldConfig simulated_world_config(const supervisor::CellConfig& cell,
                                          const supervisor::SimulatedCellOptions& options) {
  if (!cell.simulated()) throw UsageError("cell " + cell.name + " is not a simulated cell");
  if (!(options.container_mg > 0))
    throw UsageError("the source must hold some material (--container > 0)");
  const world::MaterialPreset material =
      load_material(options.material.empty() ? cell.material.name : options.material);
  // The world is built from the cell's nominal description (the camera section's
  // container_centre_px and mm_per_px, never its calibration) and departs from it by the
  // mismatches; the host side (the config it is given, the board's commissioning,
  // perception, motion) keeps the nominal.
  world::WorldConfig wc =
      world_config(cell, material, options.container_mg, world::InitialLayout::random);
  world::apply_mismatches(wc, options.mismatches);
  try {
    wc.validate();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("simulated cell: ") + e.what());
  }
  return wc;
}

namespace {

/// A camera on a world of its own, at time zero.
class StillWorldCamera final : public perception::Camera {
 public:
  StillWorldCamera(const world::WorldConfig& config, std::uint64_t seed) : world_(config, seed) {}
  cv::Mat capture() override { return world_.render_camera_bgr(Nanoseconds{0}); }

 private:
  world::World world_;
};

}  // namespace

std::unique_ptr<perception::Camera> open_simulated_camera(
    const supervisor::CellConfig& cell, const supervisor::SimulatedCellOptions& options) {
  return std::make_unique<StillWorldCamera>(simulated_world_config(cell, options), options.seed);
}

std::vector<cv::Mat> render_calibration_boards(const supervisor::CellConfig& cell,
                                               const supervisor::SimulatedCellOptions& options,
                                               int cols, int rows, double square_mm, int count) {
  if (count < 1 || count > 50) throw UsageError("--count must be 1..50");
  if (cols < 2 || rows < 2 || cols > 64 || rows > 64 || !(square_mm > 0))
    throw UsageError("the board needs 2..64 inner corners each way and square_mm > 0");
  const world::WorldConfig wc = simulated_world_config(cell, options);
  const double radius_mm = 0.5 * cell.source.inner_diameter_mm;
  // The view's half extent on the plane (nominal scale), and the board's with its margin.
  const double mm_per_px = radius_mm / wc.camera.inner_radius_px;
  const double view_x = 0.5 * wc.camera.width_px * mm_per_px;
  const double view_y = 0.5 * wc.camera.height_px * mm_per_px;
  const double board_x = 0.5 * (cols + 3) * square_mm, board_y = 0.5 * (rows + 3) * square_mm;
  const double room_x = 0.85 * view_x - board_x, room_y = 0.85 * view_y - board_y;
  if (room_x < 0 || room_y < 0)
    throw UsageError(fmt::format(
        "a {}x{} board of {} mm squares ({:.0f} x {:.0f} mm with its margin) does not fit in "
        "the view ({:.0f} x {:.0f} mm)",
        cols, rows, square_mm, 2 * board_x, 2 * board_y, 2 * view_x, 2 * view_y));
  // The centre, then the corners and edges of the room the board has, in turn.
  static constexpr double kOffsets[][2] = {
      {0, 0}, {1, 1},  {-1, -1},   {1, -1},      {-1, 1},     {1, 0},     {-1, 0},
      {0, 1}, {0, -1}, {0.5, 0.5}, {-0.5, -0.5}, {0.5, -0.5}, {-0.5, 0.5}};
  std::vector<cv::Mat> images;
  for (int n = 0; n < count; ++n) {
    const auto& o = kOffsets[static_cast<std::size_t>(n) % std::size(kOffsets)];
    world::ChessboardPose pose;
    pose.cols = cols;
    pose.rows = rows;
    pose.square_mm = square_mm;
    pose.centre_mm = {o[0] * room_x, o[1] * room_y};
    images.push_back(world::render_chessboard_bgr(
        wc.camera, radius_mm, pose, options.seed * 1000 + static_cast<std::uint64_t>(n)));
  }
  return images;
}

perception::CameraBackends camera_backends() {
  auto options_of = [](const perception::SimulatedCameraOptions& o) {
    supervisor::SimulatedCellOptions s;
    s.mismatches = o.mismatches;
    s.seed = o.seed;
    s.container_mg = o.container_mg;
    s.material = o.material;
    return s;
  };
  perception::CameraBackends b;
  b.open_simulated = [options_of](const std::filesystem::path& file,
                                  const perception::SimulatedCameraOptions& o) {
    return open_simulated_camera(supervisor::load_cell_file(file), options_of(o));
  };
  b.render_boards = [options_of](const std::filesystem::path& file,
                                 const perception::SimulatedCameraOptions& o,
                                 const perception::BoardSpec& board, int count) {
    return render_calibration_boards(supervisor::load_cell_file(file), options_of(o), board.cols,
                                     board.rows, board.square_mm, count);
  };
  return b;
}

supervisor::CellBackends cell_backends() {
  supervisor::CellBackends b;
  b.open_simulated = [](const supervisor::CellConfig& c, const supervisor::SimulatedCellOptions& o)
      -> std::unique_ptr<supervisor::CellSession> { return std::make_unique<SimulatedCell>(c, o); };
  // The default scoop model first: seen, which measured the lower held-out error (and
  // falls back to the paper's for trials and views without seen inputs); see
  // adapters/seen_scoop_model.hpp.
  for (const adapters::ScoopModelKind kind :
       {adapters::ScoopModelKind::seen, adapters::ScoopModelKind::paper})
    b.scoop_models.emplace_back(std::string(adapters::to_string(kind)),
                                adapters::make_models_for(kind));
  b.make_models = b.scoop_models.front().second;
  for (const world::Mismatch& m : world::mismatches())
    b.mismatches.push_back({std::string(m.name), std::string(m.description)});
  b.materials = world::material_preset_names();
  for (const std::string& name : world::heldout_material_preset_names())
    b.materials.push_back(name);
  return b;
}

}  // namespace granular::cell
