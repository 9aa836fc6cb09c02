#include "granular/rig/launcher.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include "granular/common/clock.hpp"
#include "granular/common/errors.hpp"

namespace granular::rig {
namespace {

std::string tail_of(const std::filesystem::path& file, std::size_t max_chars = 2000) {
  std::ifstream f(file);
  std::stringstream ss;
  ss << f.rdbuf();
  std::string s = ss.str();
  if (s.size() > max_chars) s = "..." + s.substr(s.size() - max_chars);
  return s;
}

bool udp_port_free(std::uint16_t port) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  close(fd);
  return ok;
}

std::string number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

}  // namespace

std::uint16_t find_free_udp_ports(unsigned count) {
  std::random_device rd;
  std::mt19937 rng(rd() ^ static_cast<unsigned>(getpid()));
  std::uniform_int_distribution<unsigned> dist(20000, 59000);
  for (int attempt = 0; attempt < 200; ++attempt) {
    const unsigned base = dist(rng);
    bool all = true;
    for (unsigned i = 0; i < count && all; ++i)
      all = udp_port_free(static_cast<std::uint16_t>(base + i));
    if (all) return static_cast<std::uint16_t>(base);
  }
  throw CellFault("no free UDP ports on 127.0.0.1 for the rig");
}

std::filesystem::path find_rig_programs() {
  std::filesystem::path dir;
  if (const char* env = std::getenv("GRANULAR_RIG_PROGRAMS"); env != nullptr && *env != '\0') {
    dir = env;
  } else {
    std::error_code ec;
    dir = std::filesystem::read_symlink("/proc/self/exe", ec).parent_path();
  }
  if (!std::filesystem::exists(dir / "granular-rig-world")) {
    throw UsageError("cannot find the rig programs (granular-rig-world) in " + dir.string() +
                     " (build them, or set GRANULAR_RIG_PROGRAMS)");
  }
  return dir;
}

std::filesystem::path Rig::log_file(const std::string& role) const {
  return dir_ / (role + ".log");
}

Rig Rig::start(const RigSettings& s) {
  if (s.dir.empty()) throw UsageError("rig: empty working folder");
  if (s.node_id < 1 || s.node_id > 15) throw UsageError("rig: node id must be 1..15");
  if (s.camera && !(s.camera_period_s > 0.0)) throw UsageError("rig: camera period must be > 0 s");
  s.can_faults.validate();
  if (s.scale != "board" && s.scale != "mt-sics")
    throw UsageError("rig: scale must be board or mt-sics, not '" + s.scale + "'");
  std::error_code ec;
  std::filesystem::create_directories(s.dir, ec);
  if (ec) throw UsageError("rig: cannot create " + s.dir.string() + ": " + ec.message());
  const auto programs = s.programs_dir.empty() ? find_rig_programs() : s.programs_dir;

  Rig rig;
  rig.dir_ = std::filesystem::absolute(s.dir);
  const auto& dir = rig.dir_;
  std::string can = s.can;
  if (can == "udp") can = "udp:127.0.0.1:" + std::to_string(find_free_udp_ports(16));
  if (can.rfind("udp:", 0) != 0 && can.rfind("socketcan:", 0) != 0) {
    throw UsageError(
        "rig: CAN transport must be udp, udp:HOST:PORT_BASE or socketcan:IFACE, not '" + can + "'");
  }
  const auto link = dir / "world.link";
  std::filesystem::remove(link, ec);
  std::filesystem::remove(dir / "endpoints.yaml", ec);

  // Starts one role and waits for its ready file.
  auto launch = [&](const std::string& role, std::vector<std::string> args) {
    const auto ready = dir / (role + ".ready");
    std::filesystem::remove(ready, ec);
    args.insert(args.begin(), (programs / ("granular-rig-" + role)).string());
    args.insert(args.end(), {"--link", link.string(), "--ready-file", ready.string()});
    ChildOptions opt;
    opt.log_path = rig.log_file(role).string();
    rig.processes_.emplace_back(role, ChildProcess(args, opt));
    ChildProcess& p = rig.processes_.back().second;
    SteadyClock clock;
    const auto deadline = clock.now() + s.start_timeout;
    while (!std::filesystem::exists(ready)) {
      if (!p.running()) {
        throw CellFault("rig: " + role + " process exited during start (status " +
                        std::to_string(p.exit_status().value_or(-1)) + "); its log:\n" +
                        tail_of(rig.log_file(role)));
      }
      if (clock.now() > deadline) {
        throw CellFault("rig: " + role + " process not ready within " +
                        std::to_string(s.start_timeout.count()) + " ms; its log:\n" +
                        tail_of(rig.log_file(role)));
      }
      clock.sleep_for(std::chrono::milliseconds(5));
    }
    rig.endpoints_.pids[role] = p.pid();
    return read_ready_file(ready);
  };

  try {
    std::vector<std::string> world_args = {"--seed", std::to_string(s.seed)};
    if (!s.material.empty()) world_args.insert(world_args.end(), {"--material", s.material});
    if (s.initial_mass_mg > 0.0)
      world_args.insert(world_args.end(), {"--initial-mass-mg", number(s.initial_mass_mg)});
    auto world = launch("world", world_args);
    rig.endpoints_.material = world["material"];
    for (const auto& [k, v] : world) {
      if (k != "material") rig.endpoints_.world_facts[k] = std::stod(v);
    }
    rig.endpoints_.initial_mass_mg = rig.endpoints_.world_facts.at("initial_mass_mg");

    // The board comes commissioned for its pan, as installed in a cell: zeroed with the empty
    // source container on the pan (as hil/cell's board), gain and pan dynamics identified.
    const auto& wf = rig.endpoints_.world_facts;
    const double zero_counts = wf.at("scale_offset_counts") +
                               wf.at("scale_gain_counts_per_mg") * wf.at("scale_container_mass_mg");
    std::vector<std::string> mcu_args = {"--can", can, "--node-id", std::to_string(s.node_id)};
    if (s.board_calibrated) {
      mcu_args.insert(
          mcu_args.end(),
          {"--calibration-offset-counts", number(zero_counts), "--calibration-gain-mg-per-count",
           number(1.0 / wf.at("scale_gain_counts_per_mg")), "--pan-natural-hz",
           number(wf.at("scale_natural_hz")), "--pan-damping", number(wf.at("scale_damping"))});
    }
    const auto fault_args = s.can_faults.to_args();
    mcu_args.insert(mcu_args.end(), fault_args.begin(), fault_args.end());
    launch("mcu", mcu_args);
    rig.endpoints_.can_uri = can;
    rig.endpoints_.node_id = s.node_id;

    if (s.scale == "mt-sics") {
      auto balance =
          launch("balance", {"--offset-counts", number(wf.at("scale_offset_counts")),
                             "--gain-counts-per-mg", number(wf.at("scale_gain_counts_per_mg")),
                             // zeroed with the empty source container, as the board is
                             "--zero-mg", number(wf.at("scale_container_mass_mg"))});
      rig.endpoints_.balance_tcp_port = static_cast<std::uint16_t>(std::stoi(balance["tcp_port"]));
      rig.endpoints_.balance_device = balance["device"];
    }
    if (s.robot) {
      const std::uint16_t egm = s.egm_host_port != 0 ? s.egm_host_port : find_free_udp_ports(2);
      launch("robot",
             {"--egm-host-port", std::to_string(egm), "--comm-timeout-s",
              number(s.egm_comm_timeout_s), "--cond-time-s", number(s.egm_cond_time_s),
              "--delay-ms", number(s.egm_delay_ms), "--jitter-ms", number(s.egm_jitter_ms)});
      rig.endpoints_.egm_host_port = egm;
      rig.endpoints_.egm_delay_ms = s.egm_delay_ms + s.egm_jitter_ms;
    }
    if (s.camera) {
      const auto camera_dir = dir / "camera";
      launch("camera", {"--dir", camera_dir.string(), "--period-s", number(s.camera_period_s)});
      rig.endpoints_.camera_dir = camera_dir;
    }
    rig.endpoints_.launcher_pid = getpid();
    write_endpoints(dir / "endpoints.yaml", rig.endpoints_);
  } catch (...) {
    rig.stop();
    throw;
  }
  return rig;
}

Rig::~Rig() {
  stop();
}

std::string Rig::exited_process() {
  for (auto& [role, p] : processes_) {
    if (!p.running()) return role;
  }
  return {};
}

std::map<std::string, int> Rig::stop(std::chrono::milliseconds grace) {
  for (auto it = processes_.rbegin(); it != processes_.rend(); ++it) {
    statuses_[it->first] = it->second.terminate(grace);
  }
  processes_.clear();
  std::error_code ec;
  if (!dir_.empty()) std::filesystem::remove(dir_ / "endpoints.yaml", ec);
  return statuses_;
}

namespace {
bool any_alive(const RigEndpoints& e) {
  if (e.launcher_pid > 0 && kill(e.launcher_pid, 0) == 0) return true;
  for (const auto& [role, pid] : e.pids)
    if (process_group_alive(pid)) return true;
  return false;
}
}  // namespace

bool rig_running_in(const std::filesystem::path& dir) {
  const auto file = dir / "endpoints.yaml";
  if (!std::filesystem::exists(file)) return false;
  try {
    return any_alive(read_endpoints(file));
  } catch (const std::runtime_error&) {
    return false;
  }
}

bool stop_rig_in(const std::filesystem::path& dir, std::chrono::milliseconds grace) {
  const auto file = dir / "endpoints.yaml";
  if (!std::filesystem::exists(file)) return false;
  const RigEndpoints e = read_endpoints(file);
  if (!any_alive(e)) return false;
  if (e.launcher_pid > 0) kill(e.launcher_pid, SIGTERM);
  SteadyClock clock;
  const auto deadline = clock.now() + grace;
  while (any_alive(e) && clock.now() < deadline) clock.sleep_for(std::chrono::milliseconds(10));
  if (e.launcher_pid > 0) kill(e.launcher_pid, SIGKILL);
  for (const auto& [role, pid] : e.pids) kill(-pid, SIGKILL);
  std::error_code ec;
  std::filesystem::remove(file, ec);
  return true;
}

}  // namespace granular::rig
