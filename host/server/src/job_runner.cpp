#include "job_runner.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "granular/common/errors.hpp"
#include "granular/supervisor/supervisor.hpp"
#include "json_views.hpp"

namespace granular::server::detail {

namespace {

using supervisor::PourParams;
using supervisor::Refusal;
using supervisor::ScoopDive;
using supervisor::ScoopPath;
using supervisor::Stroke;

/// The robot port with the server's safe points: before every motion the stop is checked
/// and the job's phase noted. Forwards everything else unchanged.
class GuardedRobot final : public supervisor::RobotPort {
 public:
  GuardedRobot(supervisor::RobotPort& inner, std::function<void(const char*)> enter)
      : inner_(inner), enter_(std::move(enter)) {}
  Refusal try_stroke(const Stroke& s) override {
    enter_("pile");
    return inner_.try_stroke(s);
  }
  Refusal try_scoop(const ScoopPath& p, ScoopDive d) override {
    enter_("scoop");
    return inner_.try_scoop(p, d);
  }
  Refusal try_pour(const PourParams& p) override {
    enter_("pour");
    return inner_.try_pour(p);
  }
  void go_home() override {
    enter_(nullptr);
    inner_.go_home();
  }
  void stroke(const Stroke& s) override {
    enter_("pile");
    inner_.stroke(s);
  }
  void scoop(const ScoopPath& p, ScoopDive d) override {
    enter_("scoop");
    inner_.scoop(p, d);
  }
  void pour(const PourParams& p) override {
    enter_("pour");
    inner_.pour(p);
  }
  void tilt_and_hold(double tilt_deg, Nanoseconds hold) override {
    enter_("shake");
    inner_.tilt_and_hold(tilt_deg, hold);
  }
  void hold(Nanoseconds hold) override {
    enter_("consolidate");
    inner_.hold(hold);
  }
  void transfer_to_target() override {
    enter_("transfer");
    inner_.transfer_to_target();
  }
  void empty_into_source() override {
    enter_("recover");
    inner_.empty_into_source();
  }

 private:
  supervisor::RobotPort& inner_;
  std::function<void(const char*)> enter_;
};

/// The scale port with safe points before the commands that start something (tare, a
/// vibration). A reading and stopping the motor are never refused: the supervisor's fault
/// path stops the motor through it.
class GuardedScale final : public supervisor::ScalePort {
 public:
  GuardedScale(supervisor::ScalePort& inner, CellStop& stop) : inner_(inner), stop_(stop) {}
  double settled_mass_mg() override { return inner_.settled_mass_mg(); }
  void tare() override {
    stop_.check();
    inner_.tare();
  }
  void start_vibration(double duty_0_1, Nanoseconds duration) override {
    stop_.check();
    inner_.start_vibration(duty_0_1, duration);
  }
  void stop_vibration() override { inner_.stop_vibration(); }

 private:
  supervisor::ScalePort& inner_;
  CellStop& stop_;
};

}  // namespace

JobRunner::JobRunner(const ServeOptions& options, const supervisor::CellBackends& backends,
                     supervisor::CellConfig config, CellStop& stop, EventHub& hub)
    : options_(options), backends_(backends), config_(std::move(config)), stop_(stop), hub_(hub) {}

JobRunner::~JobRunner() {
  shutdown();
}

void JobRunner::start() {
  thread_ = std::thread([this] { main(); });
}

void JobRunner::notify() {
  {
    std::lock_guard lock(mutex_);
    work_pending_ = true;
  }
  wake_.notify_all();
}

void JobRunner::shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (shutting_down_ && !thread_.joinable()) return;
    shutting_down_ = true;
    if (status_.job_id) stop_.request("server shutdown");
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

RunnerStatus JobRunner::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

void JobRunner::set_phase(const std::string& phase) {
  std::optional<std::int64_t> job;
  {
    std::lock_guard lock(mutex_);
    if (status_.phase == phase) return;
    status_.phase = phase;
    job = status_.job_id;
  }
  nlohmann::json e = {{"phase", phase}, {"t_s", session_ ? session_->clock().now_s() : 0.0}};
  e["job_id"] = job ? nlohmann::json(*job) : nlohmann::json();
  hub_.publish("phase", e.dump());
}

std::shared_ptr<const CameraFrame> JobRunner::latest_frame() const {
  std::lock_guard lock(mutex_);
  return latest_frame_;
}

void JobRunner::publish_frame(const supervisor::PerceivedFrame& frame) {
  auto f = std::make_shared<CameraFrame>();
  f->frame = frame;
  f->t_s = session_ ? session_->clock().now_s() : 0.0;
  {
    std::lock_guard lock(mutex_);
    f->job_id = status_.job_id;
    f->seq = latest_frame_ ? latest_frame_->seq + 1 : 1;
    latest_frame_ = f;
  }
  nlohmann::json e = {{"seq", f->seq},
                      {"t_s", f->t_s},
                      {"width_px", frame.width_px},
                      {"height_px", frame.height_px},
                      {"score", frame.score},
                      {"covered_fraction", frame.covered_fraction},
                      {"url", "/api/v1/camera/latest.png?seq=" + std::to_string(f->seq)}};
  e["job_id"] = f->job_id ? nlohmann::json(*f->job_id) : nlohmann::json();
  hub_.publish("camera", e.dump());
}

void JobRunner::publish_job(const store::Job& job) {
  hub_.publish("job", job_json(job).dump());
}

void JobRunner::open_cell() {
  store_ = std::make_unique<store::TrialStore>(options_.store_file);
  if (config_.simulated()) {
    if (!backends_.open_simulated) throw CellFault("this build has no simulated cell");
    session_ = backends_.open_simulated(config_, options_.simulated);
  } else {
    if (!backends_.open_hardware) throw CellFault("this build has no drivers for a hardware cell");
    session_ = backends_.open_hardware(config_);
  }
  if (backends_.make_models) models_ = backends_.make_models(*store_, session_->config());
  // Every frame perception analyses (on this thread), overlaid, for the operator page.
  if (supervisor::PerceptionPort* perception = session_->ports().perception)
    perception->set_frame_sink(
        [this](const supervisor::PerceivedFrame& frame) { publish_frame(frame); });
  auto parts = session_->status();
  std::lock_guard lock(mutex_);
  status_.parts = std::move(parts);
  status_.models_ready = models_ && models_->scoop().ready() && models_->pour().ready();
  status_.cell_time_s = session_->clock().now_s();
}

void JobRunner::main() {
  try {
    open_cell();
  } catch (const std::exception& e) {
    {
      std::lock_guard lock(mutex_);
      status_.worker = "error";
      status_.error = e.what();
    }
    hub_.publish("status", nlohmann::json({{"worker", "error"}, {"error", e.what()}}).dump());
    std::unique_lock lock(mutex_);
    wake_.wait(lock, [&] { return shutting_down_; });
    status_.worker = "stopped";
    return;
  }
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      status_.worker = "idle";
      wake_.wait(lock, [&] { return shutting_down_ || work_pending_; });
      if (shutting_down_) break;
      work_pending_ = false;
    }
    while (std::optional<store::Job> job = store_->claim_next_job()) {
      run_job(*job);
      std::lock_guard lock(mutex_);
      if (shutting_down_) break;
    }
  }
  std::lock_guard lock(mutex_);
  status_.worker = "stopped";
  if (session_)
    if (supervisor::PerceptionPort* perception = session_->ports().perception)
      perception->set_frame_sink({});
  session_.reset();
}

void JobRunner::run_job(store::Job job) {
  Clock& clock = session_->clock();
  {
    std::lock_guard lock(mutex_);
    status_.worker = "running";
    status_.job_id = job.id;
    status_.phase.clear();
  }
  publish_job(job);
  const double started_s = clock.now_s();
  const std::size_t dispenses_before = store_->dispenses().size();
  supervisor::CellPorts ports = session_->ports();
  GuardedRobot robot(*ports.robot, [this](const char* phase) {
    stop_.check();
    if (phase) set_phase(phase);
  });
  GuardedScale scale(*ports.scale, stop_);
  ports.robot = &robot;
  ports.scale = &scale;
  if (models_) {
    ports.scoop_model = &models_->scoop();
    ports.pour_model = &models_->pour();
  }
  supervisor::TruthProbe* referee = session_->referee();
  std::optional<double> truth_before;
  // The live view: scale readings (and every fifth time the joints) on the cell's clock.
  int tick = 0;
  const auto period = std::chrono::duration_cast<Nanoseconds>(
      std::chrono::duration<double>(options_.scale_event_period_s));
  const Clock::ActivityId live = clock.schedule_periodic("server-events", period, [&](Nanoseconds) {
    const supervisor::CellSnapshot snap = session_->snapshot();
    const double t_s = clock.now_s();
    if (snap.scale_mg)
      hub_.publish(
          "scale",
          nlohmann::json({{"job_id", job.id}, {"t_s", t_s}, {"mass_mg", *snap.scale_mg}}).dump());
    if (snap.joints_deg && tick++ % 5 == 0)
      hub_.publish(
          "joints",
          nlohmann::json({{"job_id", job.id}, {"t_s", t_s}, {"joints_deg", *snap.joints_deg}})
              .dump());
  });
  try {
    session_->select_target(job.target_position);
    if (referee) truth_before = referee->in_target_at_mg(job.target_position);
    if (needs_reset_) {
      // The last job ended mid-way: what the scoop holds goes back to the source.
      robot.empty_into_source();
      robot.go_home();
      needs_reset_ = false;
    }
    set_phase("assess");
    const supervisor::CellConfig cell = session_->config();
    // The job's tolerance drives the dispense (its rules, plans and shakes) and its record.
    const supervisor::DispenseRequest request{
        job.target_mg, supervisor::strategy_from_string(job.strategy), job.tolerance_mg};
    const supervisor::DispenseResult r = supervisor::dispense_refereed(
        *session_, ports, cell, *store_, request, {}, [&](const std::string& line) {
          stop_.check();
          hub_.publish("progress", nlohmann::json({{"job_id", job.id}, {"line", line}}).dump());
        });
    job.dispense_id = r.dispense_id;
    job.dispensed_mg = r.dispensed_mg;
    job.true_dispensed_mg = r.true_dispensed_mg;
    job.within_tolerance = r.within_tolerance;
    job.state = r.within_tolerance ? store::JobState::done : store::JobState::failed;
    job.message = r.within_tolerance ? r.message : "outside tolerance. " + r.message;
  } catch (const StopRequested& e) {
    job.state = store::JobState::aborted;
    job.message = e.what();
    needs_reset_ = true;
  } catch (const UsageError& e) {
    job.state = store::JobState::failed;
    job.message = e.what();
  } catch (const std::exception& e) {
    job.state = store::JobState::failed;
    job.message = e.what();
    needs_reset_ = true;
  }
  clock.cancel(live);
  if (job.state == store::JobState::aborted) {
    try {
      stop_.make_safe(session_->ports());
    } catch (const std::exception& e) {
      job.message += std::string("; making the cell safe failed: ") + e.what();
    }
  }
  // A dispense that began and failed: its id and what the target holds (the portions).
  if (!job.dispense_id) {
    const auto dispenses = store_->dispenses();
    if (dispenses.size() > dispenses_before) {
      job.dispense_id = dispenses.back().id;
      job.dispensed_mg = dispenses.back().dispensed_mg;
    }
  }
  // The referee's view of this vial (simulated cell): what its own container gained.
  if (referee && truth_before) {
    if (const auto after = referee->in_target_at_mg(job.target_position))
      job.true_dispensed_mg = *after - *truth_before;
  }
  job.cell_duration_s = clock.now_s() - started_s;

  store::DosingRecord record;
  record.sample_id = job.sample_id;
  record.operator_name = job.operator_name;
  record.lot = job.lot;
  record.material = session_->config().material.name;
  record.target_mg = job.target_mg;
  record.tolerance_mg = job.tolerance_mg;
  record.target_position = job.target_position;
  record.dispensed_mg = job.dispensed_mg;
  record.within_tolerance = job.state == store::JobState::done && job.within_tolerance;
  record.started_at = job.started_at;
  record.strategy = job.strategy;
  const supervisor::BalanceInfo balance = session_->balance_info();
  record.balance_identity = balance.identity;
  record.balance_calibration_date = balance.calibration_date;
  record.software_version = options_.software_version;
  store_->finish_job(job, record);
  std::vector<std::pair<std::string, std::string>> parts;
  try {
    parts = session_->status();
  } catch (const std::exception& e) {
    parts = {{"status", e.what()}};
  }
  {
    std::lock_guard lock(mutex_);
    status_.job_id.reset();
    status_.phase.clear();
    status_.parts = std::move(parts);
    status_.cell_time_s = clock.now_s();
    status_.models_ready = models_ && models_->scoop().ready() && models_->pour().ready();
  }
  publish_job(*store_->job(job.id));
}

}  // namespace granular::server::detail
