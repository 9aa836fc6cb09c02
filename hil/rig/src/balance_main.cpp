// granular-rig-balance: the rig's laboratory balance (`granular rig up --scale mt-sics`). A
// simulated MT-SICS balance (hil/balance_sim) whose pan is the world's scale pan: it weighs
// the world's load-cell signal (the ADC samples on the physics link, turned into mg with the
// pan's own gain and offset, as the balance's own cell would measure the same pan) and serves
// it on TCP (127.0.0.1) and on a pseudo-terminal, as a USB-serial balance would. The host
// reaches it only through those; the board still runs the vibration motor over CAN.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <cmath>

#include "granular/balance_sim/simulated_balance.hpp"
#include "granular/rig/endpoints.hpp"
#include "granular/rig/world_link.hpp"
#include "process_main.hpp"

int main(int argc, char** argv) {
  using namespace granular;
  return rig::detail::run_process("granular-rig-balance", [&] {
    CLI::App app{
        "granular-rig-balance: the HIL rig's MT-SICS balance (started by granular rig up)"};
    std::string link_path, ready_path;
    double offset_counts = 0.0, gain_counts_per_mg = 0.0, zero_mg = 0.0;
    int tcp_port = 0;
    balance_sim::SimulatedBalanceSettings bs;
    bs.serial = "RIGBAL0001";
    bs.model = "GRANULAR-RIG";
    app.add_option("--link", link_path, "Physics link file of the world")->required();
    app.add_option("--ready-file", ready_path, "Written once the balance serves")->required();
    app.add_option("--offset-counts", offset_counts, "The pan's ADC counts at zero load")
        ->required();
    app.add_option("--gain-counts-per-mg", gain_counts_per_mg, "The pan's ADC gain")
        ->required()
        ->check(CLI::PositiveNumber);
    app.add_option("--zero-mg", zero_mg,
                   "The load the balance was zeroed with when installed (the empty source "
                   "container), mg");
    app.add_option("--tcp-port", tcp_port, "TCP port on 127.0.0.1 (0: a free one)")
        ->check(CLI::Range(0, 65535));
    app.add_option("--update-rate-hz", bs.update_rate_hz, "Readings per second")
        ->check(CLI::Range(1.0, 200.0));
    app.add_option("--unit", bs.unit, "The balance's host unit (g or mg)");
    CLI11_PARSE(app, argc, argv);
    rig::detail::install_stop_signals();

    SteadyClock clock;
    auto link = rig::WorldLink::open(link_path, clock);
    const rig::WorldTime world_time(link, clock);
    // What the balance's cell measures: the pan's load, from the newest world sample, less
    // the zero set at installation with the empty source container on it (as the board is
    // commissioned). A balance filters its cell: the mean of the last 10 ms of samples.
    std::atomic<double> last_mg{0.0};
    bs.load_mg = [&]() -> double {
      const Nanoseconds now = world_time.to_world(clock.now());
      double sum = 0.0;
      int n = 0;
      for (int i = 0; i < 10; ++i) {
        if (const auto c = link.adc_counts_at(now - std::chrono::milliseconds(i))) {
          sum += (static_cast<double>(*c) - offset_counts) / gain_counts_per_mg - zero_mg;
          ++n;
        }
      }
      if (n > 0) last_mg = sum / n;
      return last_mg;
    };
    balance_sim::SimulatedBalance balance(bs);
    const std::string pty = balance.open_pty();
    const int port = balance.listen_tcp(tcp_port);
    balance.start();
    rig::write_ready_file(ready_path, {{"tcp_port", std::to_string(port)}, {"device", pty}});
    std::fprintf(stderr, "balance serving: tcp 127.0.0.1:%d, serial %s, %.0f Hz, unit %s\n", port,
                 pty.c_str(), bs.update_rate_hz, bs.unit.c_str());
    clock.schedule_periodic("balance.log", std::chrono::seconds(5), [&](Nanoseconds now) {
      std::fprintf(stderr, "balance t=%.1f s load=%.2f mg commands=%llu\n",
                   std::chrono::duration<double>(now).count(), last_mg.load(),
                   static_cast<unsigned long long>(balance.commands_received()));
    });
    rig::detail::serve_until_stopped(clock);
    balance.stop();
    std::fprintf(stderr, "balance stopping\n");
    return 0;
  });
}
