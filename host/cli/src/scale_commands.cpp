#include "granular/cli/scale_commands.hpp"

#include <CLI/CLI.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <poll.h>
#include <unistd.h>

#include <iostream>

#include "granular/balance/client.hpp"
#include "granular/can/bus_factory.hpp"
#include "granular/common/clock.hpp"
#include "granular/common/errors.hpp"
#include "granular/endeffector/board_calibration.hpp"
#include "granular/endeffector/end_effector_client.hpp"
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

// ----- the board's load cell: calibrate, identify

struct BoardOptions {
  std::string cell_file;
  double mass_mg = 0.0;
  double record_s = 5.0;
};

/// The cell's board over its CAN bus, connected (identity, versions), heartbeat running.
struct BoardLink {
  explicit BoardLink(const supervisor::CellConfig& cell)
      : bus(can::open_bus(cell.can.interface)),
        client(clock, *bus, static_cast<std::uint8_t>(cell.can.node_id)) {
    client.connect();
  }
  SteadyClock clock;
  std::unique_ptr<can::CanBus> bus;
  endeffector::EndEffectorClient client;
};

supervisor::CellConfig board_cell(const BoardOptions& o, const std::string& command) {
  if (o.cell_file.empty())
    throw UsageError(fmt::format("scale {}: --cell FILE is required", command));
  supervisor::CellConfig cell = supervisor::load_cell_file(o.cell_file);
  if (cell.simulated())
    throw UsageError(fmt::format(
        "scale {}: cell file {} is a simulated cell: its board is calibrated by the simulation",
        command, o.cell_file));
  if (cell.scale.mt_sics())
    throw UsageError(fmt::format(
        "scale {}: cell file {} weighs on an MT-SICS balance (scale.kind mt-sics); calibrate the "
        "balance with its own adjustment, and the board's load cell only where it weighs "
        "(scale.kind board)",
        command, o.cell_file));
  return cell;
}

/// Prints the instruction and waits for Enter (a line on stdin: a terminal, or a script that
/// sends one line per step) while the clock's activities (the board's heartbeat) keep
/// running. The end of stdin before the line is a UsageError: nobody said the step was done.
endeffector::Instruct instruct_person(Clock& clock, const std::string& command) {
  return [&clock, command](const std::string& instruction) {
    std::fprintf(stderr, "%s\n  press Enter when done ", instruction.c_str());
    std::fflush(stderr);
    for (;;) {
      pollfd p{STDIN_FILENO, POLLIN, 0};
      if (::poll(&p, 1, 0) != 0) break;  // a line, the end of input, or an error
      clock.sleep_for(std::chrono::milliseconds(20));
    }
    std::string line;
    if (!std::getline(std::cin, line))
      throw UsageError(fmt::format(
          "scale {}: standard input ended before the step was confirmed (\"{}\"); run it at a "
          "terminal, or send one line per step when it asks",
          command, instruction));
    std::fputc('\n', stderr);
  };
}

void run_calibrate(const BoardOptions& o) {
  if (!(o.mass_mg > 0.0) || o.mass_mg > 1e6)
    throw UsageError(fmt::format(
        "scale calibrate: --mass-mg must be > 0 and at most 1000000, not {}", o.mass_mg));
  const supervisor::CellConfig cell = board_cell(o, "calibrate");
  BoardLink board(cell);
  const unsigned today = endeffector::today_days_since_1970();
  const endeffector::LoadCellCalibration c = endeffector::calibrate_load_cell(
      board.client, o.mass_mg, today, instruct_person(board.clock, "calibrate"),
      endeffector::CalibrationWait{&board.clock});
  const nlohmann::ordered_json out = {
      {"calibrated", c.info.calibrated},
      {"reference_mass_mg", o.mass_mg},
      {"gain_counts_per_g", c.gain_counts_per_g},
      {"calibration_date", endeffector::calendar_date(c.date_days)},
      {"pan_natural_hz", c.info.pan_natural_hz},
      {"pan_damping", c.info.pan_damping},
  };
  std::fputs((out.dump() + "\n").c_str(), stdout);
  std::fflush(stdout);
}

void run_identify(const BoardOptions& o) {
  if (!(o.record_s >= 2.0 && o.record_s <= 60.0))
    throw UsageError(fmt::format("scale identify: --record-s must be 2..60, not {}", o.record_s));
  const supervisor::CellConfig cell = board_cell(o, "identify");
  BoardLink board(cell);
  endeffector::PanIdentificationSettings s;
  s.record_s = o.record_s;
  const endeffector::PanIdentification id = endeffector::identify_pan(
      board.client, board.clock, instruct_person(board.clock, "identify"), s);
  const nlohmann::ordered_json out = {
      {"pan_natural_hz", id.natural_hz},
      {"pan_damping", id.damping},
      {"step_counts", std::round(id.step_counts)},
      {"residual_counts", std::round(id.residual_counts * 100) / 100},
      {"samples", id.samples},
  };
  std::fputs((out.dump() + "\n").c_str(), stdout);
  std::fflush(stdout);
}

}  // namespace

void add_scale_commands(CLI::App& app) {
  CLI::App* scale = app.add_subcommand(
      "scale",
      "The cell's scale: an MT-SICS laboratory balance (read, info) or the board's load cell "
      "(calibrate, identify)");
  scale->require_subcommand(1);

  auto cal = std::make_shared<BoardOptions>();
  CLI::App* calibrate = scale->add_subcommand(
      "calibrate",
      "Calibrate the board's load cell with a known weight: the empty pan, the weight, then the "
      "empty source container as the zero (it asks for each; Enter goes on); stores gain, zero "
      "and today's date on the board");
  calibrate->add_option("--cell", cal->cell_file, "Cell file of the hardware cell (its CAN bus)")
      ->required();
  calibrate->add_option("--mass-mg", cal->mass_mg, "The known weight, mg (e.g. 20000 for 20 g)")
      ->required();
  calibrate->callback([cal] { run_calibrate(*cal); });

  auto ident = std::make_shared<BoardOptions>();
  CLI::App* identify = scale->add_subcommand(
      "identify",
      "Identify the pan's natural frequency and damping from a step (you put a weight on while "
      "the board records) and store them on the board for its settled-value estimate");
  identify->add_option("--cell", ident->cell_file, "Cell file of the hardware cell (its CAN bus)")
      ->required();
  identify->add_option("--record-s", ident->record_s, "Seconds to record (2..60, default 5)");
  identify->callback([ident] { run_identify(*ident); });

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
