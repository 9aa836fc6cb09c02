#include "granular/rig/endpoints.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <stdexcept>

namespace granular::rig {
namespace {

void write_atomically(const std::filesystem::path& path, const std::string& text) {
  const auto tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << text << "\n";
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec)
    throw std::runtime_error("cannot rename " + tmp + " to " + path.string() + ": " + ec.message());
}

}  // namespace

void write_endpoints(const std::filesystem::path& path, const RigEndpoints& e) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "can" << YAML::Value << e.can_uri;
  out << YAML::Key << "node_id" << YAML::Value << static_cast<int>(e.node_id);
  out << YAML::Key << "egm_host_port" << YAML::Value << e.egm_host_port;
  out << YAML::Key << "egm_delay_ms" << YAML::Value << e.egm_delay_ms;
  out << YAML::Key << "camera_dir" << YAML::Value << e.camera_dir.string();
  out << YAML::Key << "balance_tcp_port" << YAML::Value << e.balance_tcp_port;
  out << YAML::Key << "balance_device" << YAML::Value << e.balance_device;
  out << YAML::Key << "material" << YAML::Value << e.material;
  out << YAML::Key << "initial_mass_mg" << YAML::Value << e.initial_mass_mg;
  out << YAML::Key << "world" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : e.world_facts) out << YAML::Key << k << YAML::Value << v;
  out << YAML::EndMap;
  out << YAML::Key << "launcher_pid" << YAML::Value << static_cast<long>(e.launcher_pid);
  out << YAML::Key << "pids" << YAML::Value << YAML::BeginMap;
  for (const auto& [role, pid] : e.pids)
    out << YAML::Key << role << YAML::Value << static_cast<long>(pid);
  out << YAML::EndMap << YAML::EndMap;
  write_atomically(path, out.c_str());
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
    if (n["egm_delay_ms"]) e.egm_delay_ms = n["egm_delay_ms"].as<double>();
    e.camera_dir = n["camera_dir"].as<std::string>();
    if (n["balance_tcp_port"]) e.balance_tcp_port = n["balance_tcp_port"].as<std::uint16_t>();
    if (n["balance_device"]) e.balance_device = n["balance_device"].as<std::string>();
    e.material = n["material"].as<std::string>();
    e.initial_mass_mg = n["initial_mass_mg"].as<double>();
    e.launcher_pid = static_cast<pid_t>(n["launcher_pid"].as<long>());
    for (const auto& kv : n["world"])
      e.world_facts[kv.first.as<std::string>()] = kv.second.as<double>();
    for (const auto& kv : n["pids"])
      e.pids[kv.first.as<std::string>()] = static_cast<pid_t>(kv.second.as<long>());
    return e;
  } catch (const YAML::Exception& ex) {
    throw std::runtime_error("rig endpoints file " + path.string() + ": " + ex.what());
  }
}

void write_ready_file(const std::filesystem::path& path,
                      const std::map<std::string, std::string>& values) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  for (const auto& [k, v] : values) out << YAML::Key << k << YAML::Value << v;
  out << YAML::EndMap;
  write_atomically(path, out.c_str());
}

std::map<std::string, std::string> read_ready_file(const std::filesystem::path& path) {
  try {
    std::map<std::string, std::string> out;
    const YAML::Node n = YAML::LoadFile(path.string());
    for (const auto& kv : n) out[kv.first.as<std::string>()] = kv.second.as<std::string>();
    return out;
  } catch (const YAML::Exception& ex) {
    throw std::runtime_error("rig ready file " + path.string() + ": " + ex.what());
  }
}

}  // namespace granular::rig
