#include "granular/server/serve_command.hpp"

#include <CLI/CLI.hpp>

#include <pthread.h>
#include <signal.h>

#include <cstdio>
#include <memory>

#include "granular/common/data_directory.hpp"
#include "granular/common/errors.hpp"
#include "granular/server/server.hpp"
#include "granular/store/store.hpp"

namespace granular::server {

namespace {

struct ServeCli {
  ServeOptions options;
  std::string store_file;
  std::string token_file;
  std::optional<double> container_mg;
  std::optional<std::uint64_t> seed;
  std::optional<double> sim_rate;
};

void run_serve(const supervisor::CellBackends& backends, ServeCli& cli) {
  ServeOptions o = cli.options;
  o.store_file =
      cli.store_file.empty() ? store::default_store_path() : std::filesystem::path(cli.store_file);
  o.token_file = cli.token_file;
  if (cli.container_mg) {
    if (!(*cli.container_mg > 0) || *cli.container_mg > 100000)
      throw UsageError("--container: must be > 0 and at most 100000 mg");
    o.simulated.container_mg = *cli.container_mg;
  }
  if (cli.seed) o.simulated.seed = *cli.seed;
  if (cli.sim_rate) {
    if (!(*cli.sim_rate > 0) || *cli.sim_rate > 10000)
      throw UsageError("--sim-rate: must be > 0 and at most 10000 simulated seconds a second");
    o.simulated.pace = *cli.sim_rate;
  }
  if (o.web_dir.empty()) {
    std::error_code ec;
    const std::filesystem::path web = data_directory() / "web";
    if (std::filesystem::is_directory(web, ec)) o.web_dir = web;
  }
  // SIGINT and SIGTERM are taken by this thread (sigwait), never by the server's threads.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  DosingServer server(o, backends);
  server.start();
  std::printf("granular serve: %s (API under %sapi/v1/, OpenAPI at %sapi/v1/openapi.json)\n",
              server.url().c_str(), server.url().c_str(), server.url().c_str());
  std::printf("granular serve: writes need Authorization: Bearer TOKEN; the token is in %s\n",
              server.token_file().string().c_str());
  if (server.interrupted_at_start() > 0)
    std::printf(
        "granular serve: %d job(s) were running when the last server stopped: "
        "recorded interrupted, not run again\n",
        server.interrupted_at_start());
  std::fflush(stdout);
  int received = 0;
  sigwait(&signals, &received);
  std::printf("granular serve: stopping (signal %d)\n", received);
  server.stop();
}

}  // namespace

void add_serve_command(CLI::App& app, supervisor::CellBackends backends,
                       std::string software_version) {
  auto shared = std::make_shared<supervisor::CellBackends>(std::move(backends));
  auto cli = std::make_shared<ServeCli>();
  cli->options.software_version = std::move(software_version);
  CLI::App* cmd = app.add_subcommand(
      "serve",
      "Run the cell as a lab instrument: a queue of dosing jobs run one at a time, dosing "
      "records, an HTTP API (/api/v1, OpenAPI at /api/v1/openapi.json) and server-sent events");
  cmd->add_option("--cell", cli->options.cell_file,
                  "Cell file (YAML); default: the built-in simulated cell");
  cmd->add_option("--listen", cli->options.listen,
                  "HOST:PORT to listen on (default 127.0.0.1:8080, loopback only; port 0: any "
                  "free port)");
  cmd->add_option("--store", cli->store_file,
                  "Store (SQLite) of the jobs, records and trials; default: $GRANULAR_STORE or "
                  "~/.local/share/granular/store.sqlite");
  cmd->add_option("--token-file", cli->token_file,
                  "File of the API token (created at first start, mode 0600); default: "
                  "$XDG_STATE_HOME/granular/token or ~/.local/state/granular/token");
  cmd->add_option("--container", cli->container_mg,
                  "Simulated cell: material in the source container at the start, mg (default "
                  "2000)");
  cmd->add_option("--material", cli->options.simulated.material,
                  "Simulated cell: material preset name or preset YAML file");
  cmd->add_option("--seed", cli->seed, "Simulated cell: the world's seed (default 1)");
  cmd->add_option("--sim-rate", cli->sim_rate,
                  "Simulated cell: at most this many simulated seconds per real second, for a "
                  "person watching the operator page (default: as fast as the machine computes)");
  cmd->callback([shared, cli] { run_serve(*shared, *cli); });
}

}  // namespace granular::server
