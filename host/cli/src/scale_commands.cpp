#include "granular/cli/scale_commands.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "granular/balance/client.hpp"
#include "granular/common/clock.hpp"
#include "granular/common/errors.hpp"
#include "granular/supervisor/cell_config.hpp"

namespace granular::cli {

namespace {

struct ScaleOptions {
  std::string cell_file;
  std::string device;
  int baud = 9600;
  std::string tcp;
  int samples = 1;
  int timeout_ms = 1000;
  bool json = false;
  CLI::Option* baud_option = nullptr;
};

void add_link_options(CLI::App* cmd, ScaleOptions& o) {
  cmd->add_option("--cell", o.cell_file,
                  "Cell file (YAML) whose scale section names an MT-SICS balance");
  cmd->add_option("--device", o.device, "Serial device of the balance (e.g. /dev/ttyUSB0)");
  o.baud_option =
      cmd->add_option("--baud", o.baud, "Baud rate of --device (default 9600, as the balance)");
  cmd->add_option("--tcp", o.tcp, "The balance on Ethernet: HOST:PORT");
  cmd->add_option("--timeout-ms", o.timeout_ms,
                  "How long the balance may stay silent before it is a fault (default 1000)")
      ->check(CLI::Range(10, 60000));
}

/// The one endpoint the options name. Throws UsageError.
balance::Endpoint endpoint_of(const ScaleOptions& o, const std::string& command) {
  const int given = int{!o.cell_file.empty()} + int{!o.device.empty()} + int{!o.tcp.empty()};
  if (given != 1)
    throw UsageError(fmt::format(
        "scale {}: give exactly one of --cell FILE, --device PATH or --tcp HOST:PORT", command));
  if (o.baud_option->count() > 0 && o.device.empty())
    throw UsageError(fmt::format("scale {}: --baud applies to --device only", command));
  if (!o.device.empty()) return balance::serial_endpoint(o.device, o.baud);
  if (!o.tcp.empty()) return balance::parse_tcp_endpoint(o.tcp);
  const supervisor::CellConfig cell = supervisor::load_cell_file(o.cell_file);
  if (!cell.scale.mt_sics())
    throw UsageError(fmt::format(
        "cell file {}: scale.kind is {}, not mt-sics: granular scale talks to a laboratory "
        "balance (the board's scale shows in granular status --cell)",
        o.cell_file, cell.scale.kind));
  if (!cell.scale.tcp.empty()) return balance::parse_tcp_endpoint(cell.scale.tcp);
  return balance::serial_endpoint(cell.scale.device, cell.scale.baud);
}

balance::ClientSettings client_settings(const ScaleOptions& o) {
  balance::ClientSettings s;
  s.response_timeout_ms = o.timeout_ms;
  s.connect_timeout_ms = std::max(o.timeout_ms, 100);
  return s;
}

/// A mass in mg as JSON prints it: to 0.0001 mg, the shortest form.
double rounded_mg(double mass_mg) {
  return std::round(mass_mg * 1e4) / 1e4;
}

void run_read(const ScaleOptions& o) {
  const balance::Endpoint endpoint = endpoint_of(o, "read");
  SteadyClock clock;
  balance::MtSicsClient client(clock, endpoint, client_settings(o));
  client.connect();
  client.start_streaming();
  for (int i = 0; i < o.samples; ++i) {
    const balance::Reading r = client.next_streamed();
    const double t_s = std::chrono::duration<double>(r.t).count();
    if (o.json) {
      const nlohmann::ordered_json line = {
          {"t_s", std::round(t_s * 1e3) / 1e3},
          {"mass_mg", rounded_mg(r.mass_mg)},
          {"stable", r.stable},
      };
      std::fputs((line.dump() + "\n").c_str(), stdout);
    } else {
      std::fputs(fmt::format("{:8.3f} s  {:12.4f} mg  {}\n", t_s, r.mass_mg,
                             r.stable ? "stable" : "dynamic")
                     .c_str(),
                 stdout);
    }
    std::fflush(stdout);
  }
  client.stop_streaming();
}

void run_info(const ScaleOptions& o) {
  const balance::Endpoint endpoint = endpoint_of(o, "info");
  SteadyClock clock;
  balance::MtSicsClient client(clock, endpoint, client_settings(o));
  client.connect();
  const balance::Identity& id = client.identity();
  const nlohmann::ordered_json info = {
      {"kind", "mt-sics"},
      {"serial", id.serial},
      {"model", id.model},
      {"capacity_g", id.capacity_g},
  };
  std::fputs((info.dump() + "\n").c_str(), stdout);
  std::fflush(stdout);
}

}  // namespace

void add_scale_commands(CLI::App& app) {
  CLI::App* scale =
      app.add_subcommand("scale", "A laboratory balance that speaks MT-SICS (serial or TCP)");
  scale->require_subcommand(1);

  auto read_options = std::make_shared<ScaleOptions>();
  CLI::App* read = scale->add_subcommand(
      "read", "Stream readings from the balance: time, net mass in mg, stable or not");
  add_link_options(read, *read_options);
  read->add_option("--samples", read_options->samples, "Readings to print (default 1)")
      ->check(CLI::Range(1, 1000000));
  read->add_flag("--json", read_options->json,
                 "One JSON object per line: {\"t_s\", \"mass_mg\", \"stable\"}");
  read->callback([read_options] { run_read(*read_options); });

  auto info_options = std::make_shared<ScaleOptions>();
  CLI::App* info = scale->add_subcommand(
      "info", "Print the balance's identification as JSON: kind, serial, model, capacity_g");
  add_link_options(info, *info_options);
  info->callback([info_options] { run_info(*info_options); });
}

}  // namespace granular::cli
