#pragma once
// The simulated IRB120 controller: the host's EGM peer. Every 4 ms (a periodic Clock
// activity) it takes the newest EgmSensor reference received, moves the joints toward it
// with a first-order servo lag under per-joint speed and acceleration limits, and sends an
// EgmRobot (feedback joints, tool0 pose, planned, motor / MCI / RAPID states).
//
// Like a real controller: a reference outside the joint limits ends the session with an
// error (MCI_ERROR until reset_error()); no reply for comm_timeout ends the session
// (ERR_UDPUC_COMM), after which the RAPID loop restarts it (seqno 0) if auto_restart; with
// motors off references are ignored; with RAPID stopped nothing is sent.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

#include "granular/common/clock.hpp"
#include "granular/egm/protocol.hpp"
#include "granular/egm/transport.hpp"
#include "granular/motion/irb120.hpp"

namespace granular::robot_sim {

using motion::JointsDeg;

struct SimulatedControllerConfig {
  JointsDeg initial_joints_deg{0, 0, 0, 0, 60, 0};
  motion::JointLimits limits{};  // positions + max speeds; accelerations below
  motion::JointsDeg max_accel_deg_per_s2{1500, 1500, 1500, 2500, 2500, 3000};
  double servo_time_constant_s = 0.024;  // first-order lag toward the reference
  Nanoseconds comm_timeout{std::chrono::seconds(1)};
  bool auto_restart = true;
  double convergence_band_deg = 0.5;  // mciConvergenceMet
};

class SimulatedController {
 public:
  /// Precondition: clock and transport outlive the controller. `host` is where EgmRobot
  /// packets go (the sensor's address and port).
  SimulatedController(Clock& clock, egm::EgmTransport& transport, egm::Endpoint host,
                      SimulatedControllerConfig config = {});
  ~SimulatedController();
  SimulatedController(const SimulatedController&) = delete;
  SimulatedController& operator=(const SimulatedController&) = delete;

  /// Schedules the 4 ms cycle on the clock (idempotent); stop() cancels it.
  void start();
  void stop();
  /// One control cycle at `now` (what the activity runs; tests may call it directly).
  void step(Nanoseconds now);

  [[nodiscard]] JointsDeg joints_deg() const { return q_; }
  void set_motors_on(bool on) { motors_on_ = on; }
  void set_rapid_running(bool on) { rapid_running_ = on; }
  /// Operator acknowledges an EGM error: the next cycle starts a new session.
  void reset_error();

  enum class Mci { kStopped, kRunning, kError };
  [[nodiscard]] Mci mci_state() const { return mci_; }
  [[nodiscard]] bool motors_on() const { return motors_on_; }
  [[nodiscard]] const std::string& last_error() const { return last_error_; }
  [[nodiscard]] std::uint64_t sessions_started() const { return sessions_; }
  [[nodiscard]] std::uint64_t comm_timeouts() const { return comm_timeouts_; }
  [[nodiscard]] std::uint64_t references_received() const { return references_; }

 private:
  void start_session(Nanoseconds now);
  Clock& clock_;
  egm::EgmTransport& transport_;
  egm::Endpoint host_;
  SimulatedControllerConfig cfg_;
  motion::Irb120 robot_;
  JointsDeg q_{}, v_{}, reference_{};
  bool motors_on_ = true, rapid_running_ = true;
  Mci mci_ = Mci::kStopped;
  std::uint32_t seqno_ = 0;
  Nanoseconds last_reply_{0};
  std::string last_error_;
  std::uint64_t sessions_ = 0, comm_timeouts_ = 0, references_ = 0;
  std::optional<Clock::ActivityId> activity_;
};

/// The controller as a stand-alone UDP peer for the HIL rig: binds `local` (e.g.
/// 127.0.0.1:6512), streams to `host` (e.g. 127.0.0.1:6510) in real time.
class UdpRobotSimulator {
 public:
  /// Throws std::system_error if the socket cannot be bound.
  UdpRobotSimulator(const egm::Endpoint& local, const egm::Endpoint& host,
                    SimulatedControllerConfig config = {});
  /// Runs until `stop` becomes true (checked every cycle) or `duration` has passed.
  void run(const std::atomic<bool>& stop, Nanoseconds duration = Nanoseconds::max());
  [[nodiscard]] SimulatedController& controller() { return controller_; }
  [[nodiscard]] egm::Endpoint local() const { return transport_.local(); }

 private:
  SteadyClock clock_;
  egm::UdpTransport transport_;
  SimulatedController controller_;
};

}  // namespace granular::robot_sim
