#include "granular/rig/commands.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <csignal>
#include <cstdio>

#include "granular/common/clock.hpp"
#include "granular/common/errors.hpp"
#include "granular/rig/launcher.hpp"

namespace granular::rig {
namespace {

volatile std::sig_atomic_t g_stop_requested = 0;
void on_stop_signal(int) { g_stop_requested = 1; }

void rig_up(const RigSettings& settings) {
  Rig rig = Rig::start(settings);
  const auto& e = rig.endpoints();
  std::printf("rig serving (pid %d)\n  CAN   %s node %d\n  EGM   host listens on 127.0.0.1:%u\n"
              "  camera %s\n  log   %s\ncell file: %s\n",
              static_cast<int>(e.pid), e.can_uri.c_str(), e.node_id, e.egm_host_port,
              e.camera_dir.c_str(), rig.log_file().c_str(), rig.cell_file().c_str());
  if (settings.detach) {
    std::printf("detached; stop it with: granular rig down --dir %s\n", settings.dir.c_str());
    return;
  }
  std::printf("try: granular status --cell %s   (Ctrl-C stops the rig)\n", rig.cell_file().c_str());
  std::fflush(stdout);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
  SteadyClock clock;
  while (g_stop_requested == 0 && rig.running()) clock.sleep_for(std::chrono::milliseconds(50));
  if (!rig.running()) {
    throw CellFault(fmt::format("the rig stopped by itself; see {}", rig.log_file().string()));
  }
  const int status = rig.stop();
  std::printf("rig stopped (status %d)\n", status);
}

}  // namespace

void add_rig_commands(CLI::App& app) {
  auto* rig = app.add_subcommand("rig", "The HIL rig: the simulated cell as separate processes reached "
                                        "over CAN, EGM/UDP and a camera folder");
  rig->require_subcommand(1);

  auto settings = std::make_shared<RigSettings>();
  auto* up = rig->add_subcommand("up", "Start the rig, write its cell file, serve until Ctrl-C");
  up->add_option("--dir", settings->dir, "Working folder (log, camera frames, cell file)")
      ->capture_default_str();
  up->add_option("--cell", settings->cell_file, "Cell file to write (default DIR/hil.yaml)");
  up->add_option("--can", settings->can,
                 "CAN transport: udp (free loopback ports), udp:127.0.0.1:PORT_BASE, socketcan:IFACE")
      ->capture_default_str();
  up->add_option("--node-id", settings->node_id, "Board node id")->check(CLI::Range(1, 15))
      ->capture_default_str();
  up->add_option("--egm-port", settings->egm_host_port, "UDP port the host listens on for EGM (0: free)")
      ->capture_default_str();
  up->add_option("--seed", settings->seed, "World seed")->capture_default_str();
  up->add_option("--material", settings->material, "Material preset of the world");
  up->add_option("--mass-mg", settings->initial_mass_mg, "Material initially in the source container")
      ->check(CLI::PositiveNumber);
  up->add_option("--camera-period-s", settings->camera_period_s, "Seconds between camera frames")
      ->check(CLI::PositiveNumber)->capture_default_str();
  up->add_flag("--detach", settings->detach, "Leave the rig running in the background");
  up->callback([settings] { rig_up(*settings); });

  auto dir = std::make_shared<std::filesystem::path>("hil-rig");
  auto* down = rig->add_subcommand("down", "Stop a rig started with --detach");
  down->add_option("--dir", *dir, "The rig's working folder")->capture_default_str();
  down->callback([dir] {
    if (!stop_detached_rig(*dir)) {
      throw UsageError(fmt::format("no running rig in {}", dir->string()));
    }
    std::printf("rig in %s stopped\n", dir->c_str());
  });
}

}  // namespace granular::rig
