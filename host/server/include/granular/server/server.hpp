#pragma once
// The cell as a lab instrument: one process that owns the cell and runs dosing jobs one at
// a time from a queue in the store, with an HTTP API (JSON, versioned under /api/v1, its
// OpenAPI 3 document at /api/v1/openapi.json) and server-sent events.
//
// Threads and clocks: the cell (its Clock, virtual on the simulated cell, and everything
// that runs inside that clock's sleeps) belongs to one worker thread, which opens the cell,
// claims the oldest queued job from the store, runs it and writes its record, then waits
// for the next. The HTTP threads (cpp-httplib's pool, real time) never touch the cell:
// they read and write the store through their own connection (SQLite serialises it with
// the worker's), wake the worker when a job is queued, raise the stop flag (CellStop) that
// the worker checks at safe points, and read what the worker publishes: the status
// snapshot (under a mutex) and the events (EventHub). On the simulated cell virtual time
// runs as fast as the machine computes it, so its events carry the cell's time `t_s`
// besides arriving in real time, and the dosing records' dates are wall-clock UTC.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "granular/server/cell_stop.hpp"
#include "granular/server/event_hub.hpp"
#include "granular/supervisor/session.hpp"

namespace granular::server {

struct ServeOptions {
  std::string cell_file;  ///< empty: the built-in simulated cell
  std::filesystem::path store_file;
  std::string listen = "127.0.0.1:8080";  ///< HOST:PORT; port 0 picks a free one
  std::filesystem::path token_file;       ///< empty: default_token_path()
  supervisor::SimulatedCellOptions simulated;
  int train_trials = 100;  ///< collected at start when a model strategy has no models
  std::string software_version;
  /// The cell's time between two scale events while a job runs (>= 10 a second).
  double scale_event_period_s = 0.1;
  /// Where the operator page's files are (index.html ...); empty: not served.
  std::filesystem::path web_dir;
};

/// The job request's limits (the cell's target range comes from the cell file; the
/// tolerance's range is the one every request has, supervisor::kMinToleranceMg..kMaxToleranceMg).
inline constexpr double kMinToleranceMg = supervisor::kMinToleranceMg;
inline constexpr double kMaxToleranceMg = supervisor::kMaxToleranceMg;
inline constexpr std::size_t kMaxSampleIdLength = 64;
inline constexpr std::size_t kMaxTextLength = 128;  ///< operator, lot
inline constexpr std::size_t kMaxBodyBytes = std::size_t{64} * 1024;

/// $XDG_STATE_HOME/granular/token, else ~/.local/state/granular/token.
[[nodiscard]] std::filesystem::path default_token_path();
/// Reads the token at `path`, creating it (32 random bytes as hex, mode 0600, its directory
/// 0700) if missing. Throws UsageError if it exists but others may read it, or is empty.
[[nodiscard]] std::string load_or_create_token(const std::filesystem::path& path);

class DosingServer {
 public:
  /// Opens the store (marking jobs a crash left running `interrupted`, each with its
  /// record), loads the cell file and the token. The cell itself is opened by the worker
  /// when start() runs. Throws UsageError for bad options (listen address, cell file).
  DosingServer(ServeOptions options, supervisor::CellBackends backends,
               std::unique_ptr<CellStop> stop = std::make_unique<AbortAtSafePoint>());
  ~DosingServer();
  DosingServer(const DosingServer&) = delete;
  DosingServer& operator=(const DosingServer&) = delete;

  /// Binds the listening socket (throws UsageError if it cannot) and starts the worker and
  /// the HTTP threads. Returns at once.
  void start();
  /// Blocks until stop() is called (from another thread or a signal handler's thread).
  void wait();
  /// Stops accepting requests, lets a running job reach its next safe point (aborted) and
  /// joins the threads. Idempotent.
  void stop();

  [[nodiscard]] int port() const;
  [[nodiscard]] std::string url() const;
  [[nodiscard]] const std::filesystem::path& token_file() const;
  /// The OpenAPI 3 document of the routes this server answers.
  [[nodiscard]] std::string openapi_json() const;
  /// How many jobs were found running at start (now interrupted).
  [[nodiscard]] int interrupted_at_start() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace granular::server
