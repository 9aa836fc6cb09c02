#include "granular/rig/launcher.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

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
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  close(fd);
  return ok;
}

}  // namespace

std::uint16_t find_free_udp_ports(unsigned count) {
  std::random_device rd;
  std::mt19937 rng(rd() ^ static_cast<unsigned>(getpid()));
  std::uniform_int_distribution<unsigned> dist(20000, 59000);
  for (int attempt = 0; attempt < 200; ++attempt) {
    const unsigned base = dist(rng);
    bool all = true;
    for (unsigned i = 0; i < count && all; ++i) all = udp_port_free(static_cast<std::uint16_t>(base + i));
    if (all) return static_cast<std::uint16_t>(base);
  }
  throw CellFault("no free UDP ports on 127.0.0.1 for the rig");
}

std::filesystem::path find_rig_program() {
  if (const char* env = std::getenv("GRANULAR_RIG_PROGRAM"); env != nullptr && *env != '\0') {
    std::filesystem::path p(env);
    if (!std::filesystem::exists(p)) throw UsageError("GRANULAR_RIG_PROGRAM=" + p.string() + " does not exist");
    return p;
  }
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto p = self.parent_path() / "granular-rig";
    if (std::filesystem::exists(p)) return p;
  }
  throw UsageError("cannot find the granular-rig program next to " + self.string() +
                   " (build it, or set GRANULAR_RIG_PROGRAM)");
}

Rig Rig::start(const RigSettings& s) {
  if (s.dir.empty()) throw UsageError("rig: empty working folder");
  if (s.node_id > 15) throw UsageError("rig: node id must be 0..15");
  if (!(s.camera_period_s > 0.0)) throw UsageError("rig: camera period must be > 0 s");
  std::error_code ec;
  std::filesystem::create_directories(s.dir / "camera", ec);
  if (ec) throw UsageError("rig: cannot create " + (s.dir / "camera").string() + ": " + ec.message());
  const auto dir = std::filesystem::absolute(s.dir);
  const auto program = s.program.empty() ? find_rig_program() : s.program;

  std::string can = s.can;
  if (can == "udp") can = "udp:127.0.0.1:" + std::to_string(find_free_udp_ports(8));
  if (can.rfind("udp:", 0) != 0 && can.rfind("socketcan:", 0) != 0) {
    throw UsageError("rig: CAN transport must be udp, udp:HOST:PORT_BASE or socketcan:IFACE, not '" + can + "'");
  }
  std::uint16_t egm_port = s.egm_host_port;
  if (egm_port == 0) egm_port = find_free_udp_ports(2);

  const auto ready = dir / "endpoints.yaml";
  std::filesystem::remove(ready, ec);
  Rig rig;
  rig.detached_ = s.detach;
  rig.log_file_ = dir / "rig.log";

  std::vector<std::string> argv = {program.string(),
                                   "--can", can,
                                   "--node-id", std::to_string(s.node_id),
                                   "--egm-host-port", std::to_string(egm_port),
                                   "--seed", std::to_string(s.seed),
                                   "--ready-file", ready.string()};
  if (s.camera) {
    argv.insert(argv.end(), {"--camera-dir", (dir / "camera").string(), "--camera-period-s",
                             std::to_string(s.camera_period_s)});
  }
  if (!s.material.empty()) {
    argv.push_back("--material");
    argv.push_back(s.material);
  }
  if (s.initial_mass_mg > 0.0) {
    argv.push_back("--initial-mass-mg");
    argv.push_back(std::to_string(s.initial_mass_mg));
  }
  ChildOptions opt;
  opt.die_with_parent = !s.detach;
  opt.new_session = s.detach;
  opt.log_path = rig.log_file_.string();
  rig.process_.emplace(argv, opt);

  SteadyClock clock;
  const auto deadline = clock.now() + s.start_timeout;
  while (!std::filesystem::exists(ready)) {
    if (!rig.process_->running()) {
      throw CellFault("rig exited during start (status " +
                      std::to_string(rig.process_->exit_status().value_or(-1)) + "); its log:\n" +
                      tail_of(rig.log_file_));
    }
    if (clock.now() > deadline) {
      rig.process_->terminate();
      throw CellFault("rig did not get ready within " + std::to_string(s.start_timeout.count()) +
                      " ms; its log:\n" + tail_of(rig.log_file_));
    }
    clock.sleep_for(std::chrono::milliseconds(10));
  }
  rig.endpoints_ = read_endpoints(ready);
  if (s.detach) rig.process_->release();
  return rig;
}

Rig::~Rig() {
  if (process_ && !detached_) stop();
}

bool Rig::running() { return process_ && process_->running(); }

int Rig::stop(std::chrono::milliseconds grace) {
  if (!process_) return -1;
  const int status = process_->terminate(grace);
  return status;
}

bool stop_detached_rig(const std::filesystem::path& dir, std::chrono::milliseconds grace) {
  const auto ready = dir / "endpoints.yaml";
  if (!std::filesystem::exists(ready)) return false;
  const RigEndpoints e = read_endpoints(ready);
  if (e.pid <= 0 || !process_group_alive(e.pid)) return false;
  kill(-e.pid, SIGTERM);
  SteadyClock clock;
  const auto deadline = clock.now() + grace;
  while (process_group_alive(e.pid) && clock.now() < deadline) {
    clock.sleep_for(std::chrono::milliseconds(10));
  }
  if (process_group_alive(e.pid)) kill(-e.pid, SIGKILL);
  std::error_code ec;
  std::filesystem::remove(ready, ec);
  return true;
}

}  // namespace granular::rig
