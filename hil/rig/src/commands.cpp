#include "granular/rig/commands.hpp"

#include <fmt/format.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <memory>

#include "granular/common/clock.hpp"
#include "granular/common/errors.hpp"
#include "granular/rig/can_fault_plan.hpp"
#include "granular/rig/cell_file.hpp"
#include "granular/rig/launcher.hpp"
#include "granular/rig/world_link.hpp"

namespace granular::rig {
namespace {

volatile std::sig_atomic_t g_stop_requested = 0;
void on_stop_signal(int) {
  g_stop_requested = 1;
}

struct UpOptions {
  RigSettings settings;
  std::filesystem::path cell_file;
  bool detach = false;
};

std::filesystem::path cell_path(const UpOptions& o) {
  return o.cell_file.empty() ? std::filesystem::absolute(o.settings.dir) / "hil.yaml"
                             : std::filesystem::absolute(o.cell_file);
}

void print_rig(const RigEndpoints& e, const std::filesystem::path& dir,
               const std::filesystem::path& cell) {
  std::printf("rig serving from %s\n  CAN     %s, board node %d\n", dir.c_str(), e.can_uri.c_str(),
              e.node_id);
  if (e.egm_host_port != 0)
    std::printf("  EGM     the host listens on 127.0.0.1:%u\n", e.egm_host_port);
  if (!e.camera_dir.empty()) std::printf("  camera  %s\n", e.camera_dir.c_str());
  if (e.balance_tcp_port != 0)
    std::printf(
        "  balance MT-SICS on tcp 127.0.0.1:%u and serial %s (the board drives the motor)\n",
        e.balance_tcp_port, e.balance_device.c_str());
  std::printf("  world   %s, %.1f mg in the source container\n", e.material.c_str(),
              e.initial_mass_mg);
  for (const auto& [role, pid] : e.pids)
    std::printf("  %-7s pid %d, log %s/%s.log\n", role.c_str(), static_cast<int>(pid), dir.c_str(),
                role.c_str());
  std::printf("cell file: %s\n", cell.c_str());
}

void print_faults(const CanFaultPlan& plan, const std::filesystem::path& dir) {
  if (!plan.any()) return;
  std::string text;
  for (const auto& a : plan.to_args()) text += " " + a;
  std::printf("  faults  the MCU damages CAN frames:%s (counts in %s/mcu.log)\n", text.c_str(),
              dir.c_str());
}

/// `granular rig up --detach`: runs `granular rig up` (without --detach) in its own session
/// as the rig's supervisor, waits until it serves, and returns.
void rig_up_detached(const UpOptions& o, const std::vector<std::string>& original_args) {
  const auto dir = std::filesystem::absolute(o.settings.dir);
  std::filesystem::create_directories(dir);
  const auto endpoints = dir / "endpoints.yaml";
  if (rig_running_in(dir)) {
    throw UsageError(
        fmt::format("a rig already runs in {}; stop it first: granular rig down --dir {}",
                    dir.string(), dir.string()));
  }
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw CellFault("cannot find the granular program to detach: " + ec.message());
  std::vector<std::string> argv = {self.string()};
  argv.insert(argv.end(), original_args.begin(), original_args.end());
  ChildOptions opt;
  opt.die_with_parent = false;
  opt.new_session = true;
  opt.log_path = (dir / "launcher.log").string();
  ChildProcess launcher(argv, opt);
  const auto cell = cell_path(o);
  SteadyClock clock;
  const auto deadline = clock.now() + o.settings.start_timeout * 4;
  while (!std::filesystem::exists(endpoints) || !std::filesystem::exists(cell)) {
    if (!launcher.running()) {
      throw CellFault(
          fmt::format("the rig did not start; see {}", (dir / "launcher.log").string()));
    }
    if (clock.now() > deadline) {
      launcher.terminate();
      throw CellFault(
          fmt::format("the rig did not get ready; see {}", (dir / "launcher.log").string()));
    }
    clock.sleep_for(std::chrono::milliseconds(20));
  }
  print_rig(read_endpoints(endpoints), dir, cell);
  print_faults(o.settings.can_faults, dir);
  std::printf("detached (launcher pid %d); stop it with: granular rig down --dir %s\n",
              launcher.pid(), dir.c_str());
  launcher.release();
}

struct WeightOptions {
  std::filesystem::path dir = "hil-rig";
  double mass_mg = 0.0;
  double lift_mg = 0.0;
  bool remove = false;
};

void rig_up(const UpOptions& o) {
  // Signals first: a SIGTERM during start must still stop what has started.
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
  Rig rig = Rig::start(o.settings);
  const auto cell = cell_path(o);
  if (rig.endpoints().egm_host_port != 0) write_cell_file(cell, rig.endpoints());
  print_rig(rig.endpoints(), rig.dir(), cell);
  print_faults(o.settings.can_faults, rig.dir());
  std::printf("try: granular status --cell %s   (Ctrl-C stops the rig)\n", cell.c_str());
  std::fflush(stdout);
  SteadyClock clock;
  std::string exited;
  while (g_stop_requested == 0 && (exited = rig.exited_process()).empty()) {
    clock.sleep_for(std::chrono::milliseconds(50));
  }
  const auto statuses = rig.stop();
  std::error_code ec;
  std::filesystem::remove(cell, ec);
  if (!exited.empty()) {
    throw CellFault(fmt::format("the rig's {} process stopped by itself (status {}); see {}",
                                exited, statuses.count(exited) ? statuses.at(exited) : -1,
                                rig.log_file(exited).string()));
  }
  std::printf("rig stopped\n");
}

}  // namespace

void add_rig_commands(CLI::App& app) {
  auto* rig = app.add_subcommand("rig",
                                 "The HIL rig: the simulated cell as separate processes reached "
                                 "over CAN, EGM/UDP and a camera folder");
  rig->require_subcommand(1);

  auto o = std::make_shared<UpOptions>();
  auto& s = o->settings;
  auto* up = rig->add_subcommand("up", "Start the rig, write its cell file, serve until Ctrl-C");
  up->add_option("--dir", s.dir, "Working folder (logs, camera frames, cell file)")
      ->capture_default_str();
  up->add_option("--cell", o->cell_file, "Cell file to write (default DIR/hil.yaml)");
  up->add_option(
        "--can", s.can,
        "CAN transport: udp (free loopback ports), udp:127.0.0.1:PORT_BASE, socketcan:IFACE")
      ->capture_default_str();
  up->add_option("--node-id", s.node_id, "Board node id")
      ->check(CLI::Range(1, 15))
      ->capture_default_str();
  up->add_option("--egm-port", s.egm_host_port,
                 "UDP port the host listens on for EGM (0: a free one)")
      ->capture_default_str();
  up->add_option("--egm-comm-timeout-s", s.egm_comm_timeout_s,
                 "The simulated controller's EGM comm timeout (RAPID \\CommTimeout)")
      ->check(CLI::Range(0.1, 60.0))
      ->capture_default_str();
  up->add_option("--egm-cond-time-s", s.egm_cond_time_s,
                 "The simulated controller's RAPID \\CondTime: a session ends after every joint "
                 "has been converged this long")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  up->add_option("--egm-delay-ms", s.egm_delay_ms,
                 "End-to-end EGM transport delay of the simulated controller's link, ms")
      ->check(CLI::Range(0.0, 200.0))
      ->capture_default_str();
  up->add_option("--egm-jitter-ms", s.egm_jitter_ms,
                 "Most extra EGM delay per packet and direction (uniform), ms")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  up->add_option("--seed", s.seed, "World seed")->capture_default_str();
  up->add_option("--material", s.material, "Material preset of the world (hil/world/materials)");
  up->add_option("--mass-mg", s.initial_mass_mg, "Material initially in the source container")
      ->check(CLI::PositiveNumber);
  up->add_option("--camera-period-s", s.camera_period_s, "Seconds between camera frames")
      ->check(CLI::Range(0.02, 60.0))
      ->capture_default_str();
  up->add_option("--scale", s.scale,
                 "What weighs: board (the board's load cell over CAN) or mt-sics (a simulated "
                 "MT-SICS balance on TCP and a pseudo-terminal weighs the same pan; the cell file "
                 "says scale: {kind: mt-sics, tcp: ...}; the board still drives the motor)")
      ->check(CLI::IsMember({"board", "mt-sics"}))
      ->capture_default_str();
  add_can_fault_options(*up, s.can_faults);
  up->add_flag(
      "--board-uncalibrated{false}", s.board_calibrated,
      "Start the board as fresh from flashing (blank calibration page): the host refuses to "
      "weigh on it until granular scale calibrate has run (put the test weight on with "
      "granular rig weight when it asks)");
  up->add_flag("--detach", o->detach,
               "Leave the rig running in the background (stop: granular rig down)");
  up->callback([o] {
    o->settings.can_faults.validate();
    if (o->detach) {
      // Rebuild the command line from the parsed options.
      std::vector<std::string> args = {"rig",
                                       "up",
                                       "--dir",
                                       std::filesystem::absolute(o->settings.dir).string(),
                                       "--can",
                                       o->settings.can,
                                       "--node-id",
                                       std::to_string(o->settings.node_id),
                                       "--egm-port",
                                       std::to_string(o->settings.egm_host_port),
                                       "--seed",
                                       std::to_string(o->settings.seed),
                                       "--egm-comm-timeout-s",
                                       fmt::format("{}", o->settings.egm_comm_timeout_s),
                                       "--egm-cond-time-s",
                                       fmt::format("{}", o->settings.egm_cond_time_s),
                                       "--egm-delay-ms",
                                       fmt::format("{}", o->settings.egm_delay_ms),
                                       "--egm-jitter-ms",
                                       fmt::format("{}", o->settings.egm_jitter_ms),
                                       "--camera-period-s",
                                       fmt::format("{}", o->settings.camera_period_s),
                                       "--scale",
                                       o->settings.scale};
      if (!o->settings.board_calibrated) args.emplace_back("--board-uncalibrated");
      if (!o->cell_file.empty())
        args.insert(args.end(), {"--cell", std::filesystem::absolute(o->cell_file).string()});
      if (!o->settings.material.empty())
        args.insert(args.end(), {"--material", o->settings.material});
      if (o->settings.initial_mass_mg > 0)
        args.insert(args.end(), {"--mass-mg", fmt::format("{}", o->settings.initial_mass_mg)});
      const auto faults = o->settings.can_faults.to_args();
      args.insert(args.end(), faults.begin(), faults.end());
      rig_up_detached(*o, args);
    } else {
      rig_up(*o);
    }
  });

  auto weight = std::make_shared<WeightOptions>();
  auto* put = rig->add_subcommand(
      "weight",
      "Put a test weight on the running rig's scale pan, beside the source container (as a "
      "person does when granular scale calibrate or identify asks), or take it off");
  put->add_option("--dir", weight->dir, "The rig's working folder")->capture_default_str();
  auto* mass = put->add_option("--mass-mg", weight->mass_mg, "The weight, mg (0 < M <= 100000)");
  auto* lift = put->add_option(
      "--lift-mg", weight->lift_mg,
      "Instead of a weight, a hand that bears this much of the pan's load (0 < L <= 100000): "
      "the rig's source container always holds its material, so lifting the material's mass "
      "stands in for the empty source container that scale calibrate zeroes with");
  auto* remove = put->add_flag("--remove", weight->remove, "Take the test weight (or hand) off");
  put->callback([weight, mass, lift, remove] {
    if (mass->count() + lift->count() + remove->count() != 1)
      throw UsageError("rig weight: give exactly one of --mass-mg M, --lift-mg L or --remove");
    if (lift->count() > 0 && !(weight->lift_mg > 0.0 && weight->lift_mg <= 100000.0))
      throw UsageError(fmt::format("rig weight: --lift-mg must be > 0 and at most 100000, not {}",
                                   weight->lift_mg));
    if (mass->count() > 0 && !(weight->mass_mg > 0.0 && weight->mass_mg <= 100000.0))
      throw UsageError(fmt::format("rig weight: --mass-mg must be > 0 and at most 100000, not {}",
                                   weight->mass_mg));
    if (!rig_running_in(weight->dir))
      throw UsageError(fmt::format("no running rig in {}", weight->dir.string()));
    SteadyClock clock;
    WorldLink link = WorldLink::open(weight->dir / "world.link", clock);
    if (weight->remove) {
      link.set_test_weight_mg(0.0);
      std::printf("test weight taken off the pan\n");
    } else if (lift->count() > 0) {
      link.set_test_weight_mg(-weight->lift_mg);
      std::printf("a hand bears %g mg of the pan's load\n", weight->lift_mg);
    } else {
      link.set_test_weight_mg(weight->mass_mg);
      std::printf("test weight of %g mg on the pan\n", weight->mass_mg);
    }
  });

  auto dir = std::make_shared<std::filesystem::path>("hil-rig");
  auto* down = rig->add_subcommand("down", "Stop a rig started with --detach");
  down->add_option("--dir", *dir, "The rig's working folder")->capture_default_str();
  down->callback([dir] {
    if (!stop_rig_in(*dir)) throw UsageError(fmt::format("no running rig in {}", dir->string()));
    std::printf("rig in %s stopped\n", dir->c_str());
  });
}

}  // namespace granular::rig
