// `granular bench --suite queue:N`: a queue of N vials through the dosing server (host/server)
// on the simulated cell, as a lab would run it: the jobs posted over HTTP at once, run one at
// a time from one source, each into its own target position of the cell's rack.
#include "queue_bench.hpp"

#include <fmt/format.h>
#include <httplib.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <thread>

#include "granular/common/clock.hpp"
#include "granular/common/errors.hpp"
#include "granular/eval/progress_bar.hpp"
#include "granular/eval/simulated_runner.hpp"
#include "granular/eval/suite.hpp"
#include "granular/server/server.hpp"
#include "granular/store/store.hpp"

namespace granular::eval {

namespace {

/// The N of "queue:N" (1-200); nullopt if `suite` is not a queue suite.
std::optional<int> queue_length(const std::string& suite) {
  return counted_suite(suite, "queue:", 200);
}

}  // namespace

bool is_queue_suite(const std::string& suite) {
  return queue_length(suite).has_value();
}

QueueBenchResult run_queue_bench(const supervisor::CellBackends& backends,
                                 const QueueBenchOptions& o) {
  const int n = *queue_length(o.suite);
  const supervisor::CellConfig& config = o.cell;
  if (supervisor::reads_truth(o.strategy))
    throw UsageError("the queue bench runs as a lab would: the oracle strategy is not offered");
  // The vials' targets: uniform over the cell's range, from the queue's own seed.
  std::mt19937_64 rng(o.seed * 1000003 + 29);
  std::uniform_real_distribution<double> target(config.limits.min_target_mg,
                                                config.limits.max_target_mg);
  std::vector<double> targets;
  double total_mg = 0;
  for (int i = 0; i < n; ++i) {
    targets.push_back(std::round(target(rng) * 10.0) / 10.0);
    total_mg += targets.back();
  }

  // One source for the whole queue: by default what the doses take, the cell's reserve, and
  // a margin so that the last vials are not dosed from a nearly empty container.
  const double least_mg = total_mg + config.limits.reserve_mg;
  const double source_mg = o.source_mg.value_or(least_mg + 2000.0);
  if (!(source_mg >= least_mg) || source_mg > 100000.0)
    throw UsageError(fmt::format(
        "--source-mg {:.1f}: the queue's {} doses take {:.1f} mg and the cell keeps a reserve "
        "of {:.1f} mg, so the source must hold {:.1f}-100000 mg",
        source_mg, n, total_mg, config.limits.reserve_mg, least_mg));

  const std::filesystem::path scratch =
      std::filesystem::temp_directory_path() / fmt::format("granular-queue-{}", ::getpid());
  std::filesystem::create_directories(scratch);
  struct Cleanup {
    std::filesystem::path dir;
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  } cleanup{scratch};
  const std::filesystem::path store_path =
      o.store_file.empty() ? scratch / "store.sqlite" : std::filesystem::path(o.store_file);

  // Models first, as for every bench (trained in the store when it has none).
  {
    SimulatedRunnerOptions ro;
    ro.cell = config;
    ro.store_path = store_path;
    ro.train_trials = o.train_trials;
    ro.train_seed = o.train_seed;
    ro.lanes_dir = scratch / "lanes";
    SimulatedRunner runner(backends, ro);
    ProgressBar bar(stderr, ::isatty(STDERR_FILENO) != 0);
    runner.prepare({o.strategy}, [&](int done, int total) {
      bar.update(done, total, "training " + runner.cell().name);
    });
    bar.finish();
  }

  server::ServeOptions so;
  so.cell_file = o.cell_file;
  so.store_file = store_path;
  so.listen = "127.0.0.1:0";
  so.token_file = scratch / "state" / "token";
  so.software_version = o.software_version;
  so.simulated.container_mg = source_mg;
  so.simulated.seed = o.seed;
  server::DosingServer srv(so, backends);
  srv.start();
  std::string token;
  std::ifstream(srv.token_file()) >> token;
  httplib::Client client("127.0.0.1", srv.port());
  client.set_read_timeout(30, 0);
  const httplib::Headers auth = {{"Authorization", "Bearer " + token}};

  auto get_json = [&](const std::string& path) {
    auto res = client.Get(path);
    if (!res || res->status != 200) throw CellFault("the dosing server did not answer GET " + path);
    return nlohmann::json::parse(res->body);
  };
  // The cell's clock before the first job (opening the cell takes some of it).
  double cell_start_s = 0;
  for (;;) {
    const auto status = get_json("/api/v1/status");
    if (status["worker"] == "error")
      throw CellFault("the cell did not open: " + std::string(status["error"]));
    if (status["worker"] == "idle") {
      cell_start_s = status["cell_time_s"];
      break;
    }
    SteadyClock pause;
    pause.sleep_for(std::chrono::milliseconds(50));
  }
  const int positions = config.target_count();
  std::vector<std::int64_t> ids;
  for (int i = 0; i < n; ++i) {
    const nlohmann::json body = {{"sample_id", fmt::format("VIAL-{:02}", i + 1)},
                                 {"target_mg", targets[static_cast<std::size_t>(i)]},
                                 {"target_position", i % positions},
                                 {"strategy", supervisor::to_string(o.strategy)},
                                 {"operator", "bench"},
                                 {"lot", o.suite}};
    auto res = client.Post("/api/v1/jobs", auth, body.dump(), "application/json");
    if (!res || res->status != 201)
      throw CellFault("the dosing server refused a job: " +
                      (res ? res->body : std::string("no answer")));
    ids.push_back(nlohmann::json::parse(res->body)["id"]);
  }
  ProgressBar bar(stderr, ::isatty(STDERR_FILENO) != 0);
  SteadyClock wall;
  // This queue's jobs only: a store that already ran a queue lists its jobs too.
  auto ours = [&](const nlohmann::json& j) {
    return std::find(ids.begin(), ids.end(), j["id"].get<std::int64_t>()) != ids.end();
  };
  nlohmann::json jobs;
  for (;;) {
    jobs = nlohmann::json::array();
    for (const auto& j : get_json("/api/v1/jobs"))
      if (ours(j)) jobs.push_back(j);
    int finished = 0;
    for (const auto& j : jobs)
      if (j["state"] != "queued" && j["state"] != "running") ++finished;
    bar.update(finished, n, "dosing the queue");
    if (finished == n) break;
    wall.sleep_for(std::chrono::milliseconds(200));
  }
  bar.finish();
  const double cell_end_s = get_json("/api/v1/status")["cell_time_s"];
  QueueBenchResult r;
  r.source_mg = source_mg;
  r.doses = n;
  r.wall_s = wall.now_s();
  r.cell_s = cell_end_s - cell_start_s;
  for (const auto& j : jobs) {
    QueueDose d;
    d.sample_id = j["sample_id"];
    d.target_mg = j["target_mg"];
    d.position = j["target_position"];
    d.state = j["state"];
    d.cell_s = j["cell_duration_s"];
    if (!j["dispensed_mg"].is_null()) d.dispensed_mg = j["dispensed_mg"];
    if (!j["true_dispensed_mg"].is_null()) d.true_mg = j["true_dispensed_mg"];
    const double tol = j["tolerance_mg"];
    d.within_by_scale = d.state == "done";
    d.within_by_truth = d.true_mg && std::abs(*d.true_mg - d.target_mg) <= tol;
    r.within_by_truth += d.within_by_truth ? 1 : 0;
    r.within_by_scale += d.within_by_scale ? 1 : 0;
    r.rows.push_back(d);
  }
  srv.stop();
  const store::TrialStore st(store_path);
  const store::RecordsVerification v = st.verify_records();
  r.records = v.records;
  r.records_verified = v.ok();
  r.records_problem = v.problem;
  return r;
}

std::string to_text(const QueueBenchResult& r) {
  std::string out = fmt::format("{:<9} {:>3} {:>9} {:>12} {:>11} {:>8}  {}\n", "sample", "pos",
                                "target", "scale", "truth", "cell s", "state");
  for (const QueueDose& d : r.rows)
    out += fmt::format("{:<9} {:>3} {:>6.1f} mg {:>9} mg {:>8} mg {:>8.1f}  {}\n", d.sample_id,
                       d.position, d.target_mg,
                       d.dispensed_mg ? fmt::format("{:.2f}", *d.dispensed_mg) : "-",
                       d.true_mg ? fmt::format("{:.2f}", *d.true_mg) : "-", d.cell_s, d.state);
  const double per_hour = r.cell_s > 0 ? r.doses * 3600.0 / r.cell_s : 0.0;
  out += fmt::format(
      "\n{} doses in {:.0f} s of simulated time ({:.1f} s a dose): {:.1f} doses per hour "
      "(the commercial reference: about 100 an hour, ~35 s a dose)\n",
      r.doses, r.cell_s, r.cell_s / std::max(1, r.doses), per_hour);
  out += fmt::format("source: {:.0f} mg at the start\n", r.source_mg);
  out += fmt::format("within tolerance: {}/{} by the world's truth, {}/{} by the scale\n",
                     r.within_by_truth, r.doses, r.within_by_scale, r.doses);
  out += fmt::format("dosing records: {} {}\n", r.records,
                     r.records_verified ? "verified (every hash and link holds)"
                                        : "DO NOT VERIFY: " + r.records_problem);
  out += fmt::format("wall time: {:.0f} s\n", r.wall_s);
  return out;
}

nlohmann::json to_json(const QueueBenchResult& r) {
  nlohmann::json rows = nlohmann::json::array();
  for (const QueueDose& d : r.rows)
    rows.push_back(
        {{"sample_id", d.sample_id},
         {"target_position", d.position},
         {"target_mg", d.target_mg},
         {"dispensed_mg", d.dispensed_mg ? nlohmann::json(*d.dispensed_mg) : nlohmann::json()},
         {"true_dispensed_mg", d.true_mg ? nlohmann::json(*d.true_mg) : nlohmann::json()},
         {"state", d.state},
         {"cell_s", d.cell_s},
         {"within_tolerance_by_truth", d.within_by_truth}});
  return {{"doses", r.doses},
          {"source_mg", r.source_mg},
          {"cell_s", r.cell_s},
          {"doses_per_hour", r.cell_s > 0 ? r.doses * 3600.0 / r.cell_s : 0.0},
          {"within_tolerance_by_truth", r.within_by_truth},
          {"within_tolerance_by_scale", r.within_by_scale},
          {"records", r.records},
          {"records_verified", r.records_verified},
          {"wall_s", r.wall_s},
          {"rows", rows}};
}

}  // namespace granular::eval
