// granular: the cell PC program. Subcommands come from the host libraries.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "granular/adapters/gpr_models.hpp"
#include "granular/cell/simulated_camera.hpp"
#include "granular/cell/simulated_cell.hpp"
#include "granular/cli/cell_commands.hpp"
#include "granular/cli/records_commands.hpp"
#include "granular/cli/scale_commands.hpp"
#include "granular/cli/supervisor_commands.hpp"
#include "granular/cli/version.hpp"
#include "granular/common/errors.hpp"
#include "granular/common/stop.hpp"
#include "granular/eval/commands.hpp"
#include "granular/gpr/cli.hpp"
#include "granular/hardware/hardware_cell.hpp"
#include "granular/motion/cli.hpp"
#include "granular/perception/camera_commands.hpp"
#include "granular/perception/commands.hpp"
#include "granular/protocol/version.hpp"
#include "granular/rig/commands.hpp"
#include "granular/server/serve_command.hpp"
#include "granular/world/calibrate.hpp"

namespace {

std::string version_text() {
  return fmt::format("granular {} (CAN protocol {}.{})", granular::cli::kProductVersion,
                     granular::protocol::kProtocolVersionMajor,
                     granular::protocol::kProtocolVersionMinor);
}

/// `granular sim calibrate`: simulated trials on the default (silica sand) world beside the
/// paper's figures (docs/reference/world-model.md, "Calibration targets").
void add_sim_commands(CLI::App& app) {
  CLI::App* sim = app.add_subcommand("sim", "The simulated world: calibration against the paper");
  sim->require_subcommand(1);
  CLI::App* calibrate = sim->add_subcommand("calibrate",
                                            "Run simulated scoops and pours on the silica preset "
                                            "and print them beside the paper's figures");
  auto options = std::make_shared<granular::world::CalibrationOptions>();
  calibrate->add_option("--trials", options->trials, "Trials per observation (default 8)")
      ->check(CLI::Range(1, 1000));
  calibrate->add_option("--seed", options->seed, "First world seed (default 1)");
  calibrate->callback([options] {
    const auto rows = granular::world::run_calibration(*options);
    std::fputs(granular::world::format_calibration(rows).c_str(), stdout);
  });
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "granular: dispense a requested mass of granular material (20-200 mg, +/-1 mg) with an\n"
      "ABB IRB120, a 0.1 mg scale, a top-down camera and a vibrating scoop. Without a cell\n"
      "file every command runs on the built-in simulated cell."};
  app.set_version_flag("--version", version_text(), "Print the product and protocol versions");
  app.require_subcommand(0, 1);

  try {
    // Registering reads installed data (the cell defaults): inside the try, so that a missing
    // data directory is an error message, not an abort.
    granular::gpr::add_gpr_commands(app);
    granular::motion::add_motion_commands(app);
    granular::perception::add_perception_commands(app);
    granular::perception::add_camera_commands(app, granular::cell::camera_backends());
    granular::rig::add_rig_commands(app);
    granular::cli::add_scale_commands(app);
    granular::cli::add_cell_commands(app);
    granular::cli::add_records_commands(app);
    add_sim_commands(app);
    // The cell backends: the in-process simulated cell (hil/cell) and the GPR models.
    const granular::supervisor::CellBackends cell_backends =
        granular::hardware::with_hardware_cell(granular::cell::cell_backends());
    granular::eval::add_eval_commands(app, cell_backends);
    granular::cli::add_supervisor_commands(app, cell_backends);
    granular::server::add_serve_command(app, cell_backends, granular::cli::kProductVersion);
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    std::fputs(app.help("", CLI::AppFormatMode::All).c_str(), stdout);
    return 0;
  } catch (const CLI::CallForVersion&) {
    std::puts(version_text().c_str());
    return 0;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "granular: %s\nRun 'granular --help' for usage.\n", e.what());
    return 2;
  } catch (const granular::UsageError& e) {
    std::fprintf(stderr, "granular: %s\n", e.what());
    return 2;
  } catch (const granular::Aborted& e) {
    std::fprintf(stderr, "granular: %s: the motor is off and the arm holds where it stopped\n",
                 e.what());
    return 130;
  } catch (const granular::CellFault& e) {
    std::fprintf(stderr, "granular: cell fault: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "granular: error: %s\n", e.what());
    return 1;
  }
  if (argc == 1) {
    std::fputs(app.help().c_str(), stdout);
  }
  return 0;
}
