#include "granular/cli/cell_commands.hpp"

#include <CLI/CLI.hpp>

#include <fmt/format.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "granular/adapters/cell_check.hpp"
#include "granular/adapters/teach.hpp"
#include "granular/common/errors.hpp"
#include "granular/egm/client.hpp"
#include "granular/egm/transport.hpp"
#include "granular/supervisor/cell_config.hpp"

namespace granular::cli {
namespace {

void run_cell_check(const std::string& file, double wrist_margin_deg) {
  const supervisor::CellConfig cell = supervisor::load_cell_file(file);
  adapters::CellCheckSettings settings;
  settings.wrist_margin_deg = wrist_margin_deg;
  const auto lines = adapters::check_cell(cell, settings);
  int problems = 0;
  std::printf("cell %s (%s), speed scale %g, %zu keep-out box(es)\n", cell.name.c_str(),
              cell.kind.c_str(), cell.robot.speed_scale, cell.keep_out.size());
  for (const auto& l : lines) {
    if (l.ok) {
      std::printf("  ok       %s: %s\n", l.motion.c_str(), l.detail.c_str());
    } else {
      ++problems;
      std::printf("  PROBLEM  %s: %s\n           change %s\n", l.motion.c_str(), l.detail.c_str(),
                  l.key.c_str());
    }
  }
  std::fflush(stdout);
  if (problems > 0)
    throw UsageError(
        fmt::format("cell file {}: {} problem(s); each names the key to change", file, problems));
  std::printf("cell file %s: every primitive plans\n", file.c_str());
}

std::string read_text(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw UsageError(fmt::format("cell file {}: cannot be read", file));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void run_teach(const std::string& file, const std::string& point_name, double timeout_s) {
  const adapters::TeachPoint point = adapters::teach_point_from_string(point_name);
  const std::string text = read_text(file);
  const supervisor::CellConfig cell = supervisor::parse_cell_yaml(text, file);
  if (cell.simulated())
    throw UsageError("cell file " + file +
                     " is a simulated cell: teach reads a real arm's joints (a hardware cell)");
  motion::JointsDeg q{};
  {
    SteadyClock clock;
    std::unique_ptr<egm::UdpTransport> transport;
    try {
      transport = std::make_unique<egm::UdpTransport>(
          "0.0.0.0", static_cast<std::uint16_t>(cell.robot.egm_port));
    } catch (const std::exception& e) {
      throw CellFault(fmt::format("EGM port {}: {} (is another granular running on the cell?)",
                                  cell.robot.egm_port, e.what()));
    }
    egm::EgmClient client(clock, *transport);
    // The reply holds the arm where it is (the hold reference is its own feedback).
    q = client.read_feedback(std::chrono::milliseconds(static_cast<long>(timeout_s * 1000)));
  }
  const adapters::TaughtValue taught = adapters::teach(text, file, point, q);
  adapters::write_cell_file_atomically(file, taught.text);
  std::printf(
      "taught %s = %s from joints (%.2f, %.2f, %.2f, %.2f, %.2f, %.2f) deg; the old file is "
      "%s.bak\n",
      taught.key.c_str(), taught.value.c_str(), q[0], q[1], q[2], q[3], q[4], q[5], file.c_str());
}

}  // namespace

void add_cell_commands(CLI::App& app) {
  {
    CLI::App* cell = app.add_subcommand("cell", "The cell file: check it against the arm");
    cell->require_subcommand(1);
    auto file = std::make_shared<std::string>();
    auto margin = std::make_shared<double>(adapters::CellCheckSettings{}.wrist_margin_deg);
    CLI::App* check = cell->add_subcommand(
        "check",
        "Validate a cell file and plan every primitive the method can use at its containers "
        "(reach, joint and speed limits, wrist singularity margin, keep-out boxes); nothing "
        "moves. Exit 0 when all plan, 2 with each problem and the key to change");
    check->add_option("--cell", *file, "The cell file (YAML)")->required();
    check
        ->add_option("--wrist-margin-deg", *margin,
                     "Smallest |joint 5| allowed along a motion (default 5)")
        ->check(CLI::Range(0.0, 60.0));
    check->callback([file, margin] { run_cell_check(*file, *margin); });
  }
  {
    auto file = std::make_shared<std::string>();
    auto point = std::make_shared<std::string>();
    auto timeout = std::make_shared<double>(2.0);
    CLI::App* teach = app.add_subcommand(
        "teach",
        "Read the arm's joints over EGM and write that position into the cell file (the old "
        "file kept as FILE.bak): --point source or target with the scoop floor's centre on the "
        "container floor's centre, scoop level; --point home with the scoop level above the "
        "source where it should wait");
    teach->add_option("--cell", *file, "The cell file (YAML, kind hardware)")->required();
    teach->add_option("--point", *point, "source, target or home")->required();
    teach->add_option("--timeout-s", *timeout, "Wait this long for the robot's EGM packets")
        ->check(CLI::Range(0.1, 60.0));
    teach->callback([file, point, timeout] { run_teach(*file, *point, *timeout); });
  }
}

}  // namespace granular::cli
