#include "granular/rig/cell_file.hpp"

#include <algorithm>
#include <fstream>
#include <stdexcept>

namespace granular::rig {

supervisor::CellConfig rig_cell_config(const RigEndpoints& e) {
  supervisor::CellConfig c = supervisor::builtin_simulated_cell();
  const auto& w = e.world_facts;
  c.name = kRigCellName;
  c.kind = "hardware";
  c.source.floor_centre_in_base_mm = {w.at("source_x_mm"), w.at("source_y_mm"),
                                      w.at("source_z_mm")};
  c.source.inner_diameter_mm = w.at("source_diameter_mm");
  c.source.wall_height_mm = w.at("source_wall_mm");
  c.target.floor_centre_in_base_mm = {w.at("target_x_mm"), w.at("target_y_mm"),
                                      w.at("target_z_mm")};
  c.target.inner_diameter_mm = w.at("target_diameter_mm");
  c.target.wall_height_mm = w.at("target_wall_mm");
  c.material.name = e.material;
  c.material.density_mg_per_mm3 = w.at("density_mg_per_mm3");
  c.can.interface = e.can_uri;
  c.can.node_id = e.node_id;
  if (e.balance_tcp_port != 0) {
    // The rig's balance weighs; the board keeps the vibration motor.
    c.scale.kind = "mt-sics";
    c.scale.tcp = "127.0.0.1:" + std::to_string(e.balance_tcp_port);
  }
  c.robot.address = "127.0.0.1";
  c.robot.egm_port = e.egm_host_port;
  // The rig's controller is a process on a shared machine: a host-side feedback timeout of
  // its own comm timeout, not the 200 ms a real IRC5 warrants (see hil/rig/README.md).
  c.robot.feedback_timeout_ms = 1000;
  // The feedback trails the reference by the servo lag and the link's delay: at the fastest
  // planned joint speed (160 deg/s) every 5 ms of delay is 0.8 deg more; 0.2 deg per ms
  // leaves room.
  c.robot.max_reference_deviation_deg = std::min(45.0, 10.0 + 0.2 * e.egm_delay_ms);
  if (!e.camera_dir.empty()) c.camera.device = e.camera_dir.string();
  c.camera.width_px = static_cast<int>(w.at("camera_width_px"));
  c.camera.height_px = static_cast<int>(w.at("camera_height_px"));
  c.camera.container_centre_px = {w.at("camera_centre_u_px"), w.at("camera_centre_v_px")};
  c.camera.mm_per_px = w.at("camera_mm_per_px");
  return c;
}

void write_cell_file(const std::filesystem::path& path, const RigEndpoints& e) {
  const std::string text = supervisor::to_yaml(rig_cell_config(e));
  (void)supervisor::parse_cell_yaml(text, path.string());  // what we write must load
  std::ofstream f(path, std::ios::trunc);
  f << "# The HIL rig's cell file, written by `granular rig up`; point granular at it:\n"
    << "#   granular status --cell " << path.string() << "\n"
    << text;
  if (!f) throw std::runtime_error("cannot write cell file " + path.string());
}

}  // namespace granular::rig
