#include "granular/rig/endpoints.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <stdexcept>

namespace granular::rig {

void write_endpoints(const std::filesystem::path& path, const RigEndpoints& e) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "can" << YAML::Value << e.can_uri;
  out << YAML::Key << "node_id" << YAML::Value << static_cast<int>(e.node_id);
  out << YAML::Key << "egm_host_port" << YAML::Value << e.egm_host_port;
  out << YAML::Key << "egm_robot_port" << YAML::Value << e.egm_robot_port;
  out << YAML::Key << "camera_dir" << YAML::Value << e.camera_dir.string();
  out << YAML::Key << "pid" << YAML::Value << static_cast<long>(e.pid);
  out << YAML::EndMap;
  const auto tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << out.c_str() << "\n";
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp + " to " + path.string() + ": " + ec.message());
}

RigEndpoints read_endpoints(const std::filesystem::path& path) {
  try {
    const YAML::Node n = YAML::LoadFile(path.string());
    RigEndpoints e;
    e.can_uri = n["can"].as<std::string>();
    const int node = n["node_id"].as<int>();
    if (node < 0 || node > 15) throw std::runtime_error("node_id out of range");
    e.node_id = static_cast<std::uint8_t>(node);
    e.egm_host_port = n["egm_host_port"].as<std::uint16_t>();
    e.egm_robot_port = n["egm_robot_port"].as<std::uint16_t>();
    e.camera_dir = n["camera_dir"].as<std::string>();
    e.pid = static_cast<pid_t>(n["pid"].as<long>());
    return e;
  } catch (const YAML::Exception& ex) {
    throw std::runtime_error("rig endpoints file " + path.string() + ": " + ex.what());
  }
}

}  // namespace granular::rig
