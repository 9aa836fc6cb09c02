#include "granular/robot_sim/simulated_controller.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace granular::robot_sim {

SimulatedController::SimulatedController(Clock& clock, egm::EgmTransport& transport,
                                         egm::Endpoint host, SimulatedControllerConfig config)
    : clock_(clock),
      transport_(transport),
      host_(std::move(host)),
      cfg_(config),
      q_(config.initial_joints_deg),
      reference_(config.initial_joints_deg) {}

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

void SimulatedController::reset_error() {
  if (mci_ == Mci::kError) mci_ = Mci::kStopped;
  last_error_.clear();
}

void SimulatedController::start_session(Nanoseconds now) {
  mci_ = Mci::kRunning;
  seqno_ = 0;
  last_reply_ = now;
  reference_ = q_;
  ++sessions_;
}

void SimulatedController::step(Nanoseconds now) {
  if (mci_ == Mci::kStopped && rapid_running_ && (sessions_ == 0 || cfg_.auto_restart))
    start_session(now);
  // Newest reference of this cycle.
  std::optional<JointsDeg> ref;
  while (auto d = transport_.receive()) {
    abb::egm::EgmSensor s;
    if (!s.ParseFromString(d->bytes) || !s.has_planned() || !s.planned().has_joints() ||
        s.planned().joints().joints_size() != 6)
      continue;
    JointsDeg r{};
    for (int i = 0; i < 6; ++i) r[static_cast<std::size_t>(i)] = s.planned().joints().joints(i);
    ref = r;
  }
  if (mci_ == Mci::kRunning) {
    if (ref) {
      last_reply_ = now;
      ++references_;
      bool finite = true;
      for (double v : *ref) finite = finite && std::isfinite(v);
      if (!finite || !cfg_.limits.within(*ref)) {
        mci_ = Mci::kError;
        std::size_t bad = 0;
        for (std::size_t i = 0; i < 6; ++i)
          if (!finite || (*ref)[i] < cfg_.limits.min_deg[i] || (*ref)[i] > cfg_.limits.max_deg[i])
            bad = i;
        last_error_ = fmt::format("reference outside the joint limits: joint {} = {:.3f} deg",
                                  bad + 1, (*ref)[bad]);
      } else if (motors_on_) {
        reference_ = *ref;
      }
    } else if (now - last_reply_ > cfg_.comm_timeout) {
      ++comm_timeouts_;
      last_error_ = "ERR_UDPUC_COMM: no data from the UdpUc device (41822)";
      mci_ = Mci::kStopped;
      if (cfg_.auto_restart && rapid_running_) start_session(now);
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
  if (!rapid_running_) return;  // no EGM without the RAPID program
  egm::RobotMessage m;
  m.seqno = seqno_++;
  m.tm_ms = static_cast<std::uint32_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(now).count());
  m.joints_deg = q_;
  m.planned_deg = reference_;
  m.tool0_in_base = robot_.forward(q_);
  m.motors = motors_on_ ? abb::egm::EgmMotorState::MOTORS_ON : abb::egm::EgmMotorState::MOTORS_OFF;
  m.mci = mci_ == Mci::kRunning ? abb::egm::EgmMCIState::MCI_RUNNING
          : mci_ == Mci::kError ? abb::egm::EgmMCIState::MCI_ERROR
                                : abb::egm::EgmMCIState::MCI_STOPPED;
  m.convergence_met = motion::max_joint_distance_deg(q_, reference_) < cfg_.convergence_band_deg;
  transport_.send(egm::make_robot(m).SerializeAsString(), host_);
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
