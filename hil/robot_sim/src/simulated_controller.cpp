#include "granular/robot_sim/simulated_controller.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace granular::robot_sim {

void SimulatedControllerConfig::validate() const {
  using std::chrono::milliseconds;
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("simulated controller: ") + what);
  };
  require(servo_time_constant_s > 0, "servo_time_constant_s must be > 0");
  require(comm_timeout > Nanoseconds{0}, "comm_timeout must be > 0");
  require(recovery_time >= Nanoseconds{0}, "recovery_time must be >= 0");
  require(cond_time > Nanoseconds{0}, "cond_time must be > 0");
  require(session_gap >= Nanoseconds{0}, "session_gap must be >= 0");
  require(motors_off_report >= Nanoseconds{0}, "motors_off_report must be >= 0");
  require(transport_delay >= Nanoseconds{0} && transport_delay <= milliseconds(200),
          "transport_delay must be in 0..200 ms");
  require(transport_jitter >= Nanoseconds{0} && transport_jitter <= milliseconds(100),
          "transport_jitter must be in 0..100 ms");
  for (const double band : convergence_band_deg)
    require(band > 0 && band <= 5, "convergence_band_deg must be in (0, 5] per joint");
}

SimulatedController::SimulatedController(Clock& clock, egm::EgmTransport& transport,
                                         egm::Endpoint host, SimulatedControllerConfig config)
    : clock_(clock),
      transport_(transport),
      host_(std::move(host)),
      cfg_(config),
      q_(config.initial_joints_deg),
      reference_(config.initial_joints_deg),
      jitter_rng_(config.jitter_seed) {
  cfg_.validate();
}

SimulatedController::~SimulatedController() {
  stop();
}

void SimulatedController::start() {
  if (activity_) return;
  activity_ = clock_.schedule_periodic("robot_sim", std::chrono::milliseconds(4),
                                       [this](Nanoseconds now) { step(now); });
}

void SimulatedController::stop() {
  if (activity_) clock_.cancel(*activity_);
  activity_.reset();
}

void SimulatedController::set_motors_on(bool on) {
  motors_on_ = on;  // off: the next cycle ends the session and stops the program
}

void SimulatedController::set_rapid_running(bool on) {
  if (on && !rapid_running_) program_started_ = true;
  if (!on) {
    mci_ = Mci::kStopped;
    next_session_at_.reset();
  }
  rapid_running_ = on;
}

void SimulatedController::reset_error() {
  if (mci_ == Mci::kError) {
    mci_ = Mci::kStopped;
    next_session_at_ = Nanoseconds{0};  // at the next cycle
  }
  last_error_.clear();
}

void SimulatedController::start_session(Nanoseconds now) {
  mci_ = Mci::kRunning;
  seqno_ = 0;
  last_reply_ = now;
  reference_ = q_;
  referenced_ = false;
  recovering_ = false;
  converged_since_.reset();
  next_session_at_.reset();
  ++sessions_;
}

void SimulatedController::end_session(Nanoseconds now, Nanoseconds restart_after) {
  mci_ = Mci::kStopped;
  converged_since_.reset();
  if (cfg_.auto_restart && rapid_running_)
    next_session_at_ = now + restart_after;
  else
    next_session_at_.reset();
}

Nanoseconds SimulatedController::arrival(Nanoseconds now, Nanoseconds& last) {
  Nanoseconds t = now + cfg_.transport_delay / 2;
  if (cfg_.transport_jitter > Nanoseconds{0}) {
    std::uniform_int_distribution<std::int64_t> extra(0, cfg_.transport_jitter.count());
    t += Nanoseconds{extra(jitter_rng_)};
  }
  last = std::max(last, t);  // one link: packets keep their order
  return last;
}

void SimulatedController::apply_reference(Nanoseconds now, const JointsDeg& ref) {
  last_reply_ = now;
  ++references_;
  referenced_ = true;
  bool finite = true;
  for (double v : ref) finite = finite && std::isfinite(v);
  if (!finite || !cfg_.limits.within(ref)) {
    mci_ = Mci::kError;
    next_session_at_.reset();
    std::size_t bad = 0;
    for (std::size_t i = 0; i < 6; ++i)
      if (!finite || ref[i] < cfg_.limits.min_deg[i] || ref[i] > cfg_.limits.max_deg[i]) bad = i;
    last_error_ =
        fmt::format("reference outside the joint limits: joint {} = {:.3f} deg", bad + 1, ref[bad]);
  } else if (motors_on_) {
    reference_ = ref;
  }
}

void SimulatedController::step(Nanoseconds now) {
  if (program_started_) {  // the operator started the program from main: EGM set up afresh
    program_started_ = false;
    if (mci_ != Mci::kError) next_session_at_ = now;
    quiet_after_.reset();
  }
  if (!motors_on_ && rapid_running_) {
    // Motors off (emergency stop, enabling device, the operator): the program stops; EGM
    // does not resume by itself (MOC.cfg's do_not_restart_after_motors_off).
    rapid_running_ = false;
    mci_ = Mci::kStopped;
    next_session_at_.reset();
    quiet_after_ = now + cfg_.motors_off_report;
    last_error_ = "motors off: the program stopped";
  }
  if (mci_ == Mci::kStopped && rapid_running_ && next_session_at_ && now >= *next_session_at_)
    start_session(now);
  // References on their way in; the newest one that has arrived by now counts.
  while (auto d = transport_.receive()) {
    abb::egm::EgmSensor s;
    if (!s.ParseFromString(d->bytes) || !s.has_planned() || !s.planned().has_joints() ||
        s.planned().joints().joints_size() != 6)
      continue;
    JointsDeg r{};
    for (int i = 0; i < 6; ++i) r[static_cast<std::size_t>(i)] = s.planned().joints().joints(i);
    inbound_.emplace_back(arrival(now, last_in_), r);
  }
  std::optional<JointsDeg> ref;
  while (!inbound_.empty() && inbound_.front().first <= now) {
    ref = inbound_.front().second;
    inbound_.pop_front();
  }
  if (mci_ == Mci::kRunning) {
    if (ref) {
      apply_reference(now, *ref);
    } else if (now - last_reply_ > cfg_.comm_timeout) {
      ++comm_timeouts_;
      last_error_ = "ERR_UDPUC_COMM: no data from the UdpUc device (41822)";
      end_session(now, cfg_.recovery_time);
      // The ERROR handler sets EGM up again: nothing is sent until the new session.
      recovering_ = next_session_at_.has_value();
    }
  }
  // Servo: first-order lag toward the reference, speed and acceleration limited.
  const double dt = 0.004;
  if (!motors_on_) {
    v_ = {};
    reference_ = q_;
  } else {
    for (std::size_t i = 0; i < 6; ++i) {
      double v = (reference_[i] - q_[i]) / cfg_.servo_time_constant_s;
      v = std::clamp(v, -cfg_.limits.max_speed_deg_per_s[i], cfg_.limits.max_speed_deg_per_s[i]);
      const double dv = cfg_.max_accel_deg_per_s2[i] * dt;
      v = std::clamp(v, v_[i] - dv, v_[i] + dv);
      v_[i] = v;
      q_[i] = std::clamp(q_[i] + v * dt, cfg_.limits.min_deg[i], cfg_.limits.max_deg[i]);
    }
  }
  bool converged = true;
  for (std::size_t i = 0; i < 6; ++i)
    converged = converged && std::abs(q_[i] - reference_[i]) <= cfg_.convergence_band_deg[i];
  if (mci_ == Mci::kRunning) {
    // EGMRunJoint returns when every joint has been inside its band for \CondTime.
    if (!converged || !referenced_) {
      converged_since_.reset();
    } else if (!converged_since_) {
      converged_since_ = now;
    } else if (now - *converged_since_ >= cfg_.cond_time) {
      ++converged_ends_;
      end_session(now, cfg_.session_gap);
    }
  }
  const bool reporting = quiet_after_ ? now < *quiet_after_ : rapid_running_ && !recovering_;
  if (reporting) {
    egm::RobotMessage m;
    m.seqno = seqno_++;
    m.tm_ms = static_cast<std::uint32_t>(
        std::chrono::duration_cast<std::chrono::milliseconds>(now).count());
    m.joints_deg = q_;
    m.planned_deg = reference_;
    m.tool0_in_base = robot_.forward(q_);
    m.motors =
        motors_on_ ? abb::egm::EgmMotorState::MOTORS_ON : abb::egm::EgmMotorState::MOTORS_OFF;
    m.mci = mci_ == Mci::kRunning ? abb::egm::EgmMCIState::MCI_RUNNING
            : mci_ == Mci::kError ? abb::egm::EgmMCIState::MCI_ERROR
                                  : abb::egm::EgmMCIState::MCI_STOPPED;
    m.rapid = rapid_running_ ? abb::egm::EgmRapidCtrlExecState::RAPID_RUNNING
                             : abb::egm::EgmRapidCtrlExecState::RAPID_STOPPED;
    m.convergence_met = converged;
    outbound_.emplace_back(arrival(now, last_out_), egm::make_robot(m).SerializeAsString());
  }
  while (!outbound_.empty() && outbound_.front().first <= now) {
    transport_.send(outbound_.front().second, host_);
    outbound_.pop_front();
  }
}

UdpRobotSimulator::UdpRobotSimulator(const egm::Endpoint& local, const egm::Endpoint& host,
                                     SimulatedControllerConfig config)
    : transport_(local.address, local.port), controller_(clock_, transport_, host, config) {}

void UdpRobotSimulator::run(const std::atomic<bool>& stop, Nanoseconds duration) {
  controller_.start();
  const Nanoseconds end =
      duration == Nanoseconds::max() ? Nanoseconds::max() : clock_.now() + duration;
  while (!stop.load() && clock_.now() < end)
    clock_.sleep_until(std::min(end, clock_.now() + std::chrono::milliseconds(4)));
  controller_.stop();
}

}  // namespace granular::robot_sim
