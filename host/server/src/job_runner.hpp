#pragma once
// The worker that owns the cell (internal to the server): claims queued jobs from the
// store one at a time, runs each through the supervisor on the cell's thread, writes its
// dosing record and publishes what happens. See server.hpp for the threading.
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "granular/server/cell_stop.hpp"
#include "granular/server/event_hub.hpp"
#include "granular/server/server.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/session.hpp"

namespace granular::server::detail {

/// What the HTTP side may read of the worker (copied under the runner's mutex).
struct RunnerStatus {
  std::string worker = "starting";  ///< starting, idle, running, error, stopped
  std::string error;                ///< why the cell could not be opened
  std::optional<std::int64_t> job_id;
  std::string phase;  ///< of the running job
  double cell_time_s = 0.0;
  std::vector<std::pair<std::string, std::string>> parts;  ///< the cell's status lines
  bool models_ready = false;
};

/// The newest frame perception analysed, with its overlay (what GET /api/v1/camera/latest.png
/// serves), and where it came from.
struct CameraFrame {
  supervisor::PerceivedFrame frame;
  std::uint64_t seq = 0;  ///< 1, 2, ... since the server started
  std::optional<std::int64_t> job_id;
  double t_s = 0.0;  ///< the cell's time of the analysis
};

class JobRunner {
 public:
  JobRunner(const ServeOptions& options, const supervisor::CellBackends& backends,
            supervisor::CellConfig config, CellStop& stop, EventHub& hub);
  ~JobRunner();
  JobRunner(const JobRunner&) = delete;
  JobRunner& operator=(const JobRunner&) = delete;

  void start();
  /// Wakes the worker: a job was queued.
  void notify();
  /// Ends the worker: a running job is stopped at its next safe point; joins.
  void shutdown();
  [[nodiscard]] RunnerStatus status() const;
  /// The newest perceived frame; null before the first.
  [[nodiscard]] std::shared_ptr<const CameraFrame> latest_frame() const;

 private:
  void main();
  void open_cell();
  void run_job(store::Job job);
  void set_phase(const std::string& phase);
  void publish_job(const store::Job& job);
  void publish_frame(const supervisor::PerceivedFrame& frame);

  const ServeOptions& options_;
  const supervisor::CellBackends& backends_;
  supervisor::CellConfig config_;
  CellStop& stop_;
  EventHub& hub_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool work_pending_ = true;  // look at the queue once at start
  bool shutting_down_ = false;
  RunnerStatus status_;
  std::shared_ptr<const CameraFrame> latest_frame_;
  std::thread thread_;

  // The worker thread's own (never touched by another thread).
  std::unique_ptr<store::TrialStore> store_;
  std::unique_ptr<supervisor::CellSession> session_;
  std::unique_ptr<supervisor::ModelSet> models_;
  bool needs_reset_ = false;  // a job ended mid-way: empty the scoop before the next
};

}  // namespace granular::server::detail
