#pragma once
// The simulated IRB120 controller: the host's EGM peer, running the state machine of the
// shipped RAPID module (host/hardware/controller/rapid/GranularEgm.mod). Every 4 ms (a
// periodic Clock activity) it takes the newest EgmSensor reference that has arrived, moves
// the joints toward it with a first-order servo lag under per-joint speed and acceleration
// limits, and sends an EgmRobot (feedback joints, tool0 pose, planned, motor / MCI / RAPID
// states, convergence flag).
//
// Like the module on a real controller:
//  - a session is one EGMRunJoint: it ends when every joint has stayed inside its
//    convergence band for cond_time (once the host has sent a reference); RAPID loops
//    (EGMActJoint, EGMRunJoint) and after session_gap a new session starts, its sequence
//    numbers from 0. During the gap the packets say MCI_STOPPED;
//  - no reference for comm_timeout raises ERR_UDPUC_COMM; the ERROR handler sets EGM up
//    again (nothing is sent for recovery_time) and a new session starts (if auto_restart);
//  - a reference outside the joint limits ends the session with an error (MCI_ERROR until
//    reset_error());
//  - motors off ends everything: the session ends, the program stops (reported in the
//    packets of motors_off_report, then nothing is sent), and nothing resumes until the
//    motors are on and the program is started again (set_rapid_running(true));
//  - with RAPID stopped nothing is sent.
// The network between host and controller adds transport_delay (end to end: half on each
// direction) and up to transport_jitter more per packet and direction (order kept).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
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
  /// RAPID's \CommTimeout of EGMSetupUC.
  Nanoseconds comm_timeout{std::chrono::seconds(1)};
  /// The ERROR handler's recovery (EGMReset, EGMGetId, EGMSetupUC, TRYNEXT to a new
  /// EGMActJoint and EGMRunJoint): nothing is sent for this long.
  Nanoseconds recovery_time{std::chrono::milliseconds(40)};
  bool auto_restart = true;  // the module's loop and ERROR handler; false: one session only
  /// EGMActJoint's \J1..\J6 bands, +/- deg: mciConvergenceMet and the session's end.
  std::array<double, 6> convergence_band_deg{0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
  /// EGMRunJoint's \CondTime: every joint inside its band this long ends the session.
  Nanoseconds cond_time{std::chrono::seconds(600)};
  /// From a session's end by convergence to the next session's first packet (ramp out,
  /// the loop's EGMActJoint and EGMRunJoint); MCI_STOPPED packets meanwhile.
  Nanoseconds session_gap{std::chrono::milliseconds(20)};
  /// How long a controller whose motors went off still reports it before going quiet.
  Nanoseconds motors_off_report{std::chrono::milliseconds(100)};
  /// End-to-end transport delay (0..200 ms; half on the way to the controller, half back)
  /// and the most extra delay per packet and direction (uniform, order kept).
  Nanoseconds transport_delay{0};
  Nanoseconds transport_jitter{0};
  std::uint64_t jitter_seed = 1;

  /// Throws std::invalid_argument naming a setting outside its range.
  void validate() const;
};

class SimulatedController {
 public:
  /// Precondition: clock and transport outlive the controller. `host` is where EgmRobot
  /// packets go (the sensor's address and port). Throws std::invalid_argument for a bad
  /// config (SimulatedControllerConfig::validate).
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
  /// Motors off ends the session and stops the program; on again does not restart it.
  void set_motors_on(bool on);
  /// Stops the program (nothing sent) or starts it from main (a new session follows).
  void set_rapid_running(bool on);
  /// Operator acknowledges an EGM error: the next cycle starts a new session.
  void reset_error();

  enum class Mci { kStopped, kRunning, kError };
  [[nodiscard]] Mci mci_state() const { return mci_; }
  [[nodiscard]] bool motors_on() const { return motors_on_; }
  [[nodiscard]] bool rapid_running() const { return rapid_running_; }
  [[nodiscard]] const std::string& last_error() const { return last_error_; }
  [[nodiscard]] std::uint64_t sessions_started() const { return sessions_; }
  /// Sessions that ended by convergence (EGMRunJoint's \CondTime).
  [[nodiscard]] std::uint64_t sessions_converged() const { return converged_ends_; }
  [[nodiscard]] std::uint64_t comm_timeouts() const { return comm_timeouts_; }
  [[nodiscard]] std::uint64_t references_received() const { return references_; }
  [[nodiscard]] const SimulatedControllerConfig& config() const { return cfg_; }

 private:
  void start_session(Nanoseconds now);
  void end_session(Nanoseconds now, Nanoseconds restart_after);
  /// When a packet sent (or received) now reaches the other side.
  Nanoseconds arrival(Nanoseconds now, Nanoseconds& last);
  void apply_reference(Nanoseconds now, const JointsDeg& ref);
  void send_feedback(Nanoseconds now);
  Clock& clock_;
  egm::EgmTransport& transport_;
  egm::Endpoint host_;
  SimulatedControllerConfig cfg_;
  motion::Irb120 robot_;
  JointsDeg q_{}, v_{}, reference_{};
  bool motors_on_ = true, rapid_running_ = true;
  Mci mci_ = Mci::kStopped;
  std::optional<Nanoseconds> next_session_at_{Nanoseconds{0}};  // nullopt: none will start
  std::optional<Nanoseconds> converged_since_;
  std::optional<Nanoseconds> quiet_after_;  // motors off: report until then
  bool program_started_ = false;            // set_rapid_running(true) since the last step
  bool referenced_ = false;                 // a reference arrived in this session
  bool recovering_ = false;                 // after ERR_UDPUC_COMM, until the next session
  std::uint32_t seqno_ = 0;
  Nanoseconds last_reply_{0};
  std::string last_error_;
  std::uint64_t sessions_ = 0, converged_ends_ = 0, comm_timeouts_ = 0, references_ = 0;
  std::optional<Clock::ActivityId> activity_;
  // The network: references on their way in, feedback on its way out (arrival time first).
  std::deque<std::pair<Nanoseconds, JointsDeg>> inbound_;
  std::deque<std::pair<Nanoseconds, std::string>> outbound_;
  Nanoseconds last_in_{0}, last_out_{0};
  std::mt19937_64 jitter_rng_;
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
