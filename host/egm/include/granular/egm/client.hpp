#pragma once
// The host's EGM client: streams a JointTrajectory to the robot, one reference per robot
// packet (the robot sets the 4 ms pace), and blocks until the robot has followed it.
//
// While waiting it calls Clock::wait_for_activity, so on a VirtualClock the simulated
// controller (a periodic activity) runs in between and the whole exchange is
// deterministic; on a SteadyClock it polls the socket.
//
// Between motions a real controller still needs one reply per packet, or its session ends
// after \CommTimeout (about 1 s; docs/reference/egm.md). start_keepalive() schedules a
// periodic activity on the same clock that answers every robot packet while no motion
// runs, with a hold reference: the last reference the client sent (the end of the last
// motion), never the lagging feedback. Two modes:
//  - cooperative (the in-process cell, any Clock): like the board's heartbeat it runs
//    inside the owner's sleeps and waits (the scale, the camera, a VirtualClock's
//    simulation), so a host that hangs stops replying and the controller's timeout sees it;
//  - thread (real cells and the rig, real time): a thread of the client answers on its own
//    SteadyClock, so long computations of the host (motion planning of several seconds)
//    cannot end the session; a hung host then leaves the robot holding still, and the
//    board's heartbeat failsafe still stops the motor. A process that stops (SIGSTOP,
//    crash) stops replying, and the controller times out.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <thread>

#include "granular/common/clock.hpp"
#include "granular/egm/protocol.hpp"
#include "granular/egm/transport.hpp"
#include "granular/motion/trajectory.hpp"

namespace granular::egm {

struct EgmClientConfig {
  /// Accept packets only from this address and port (nullopt: see robot_address).
  std::optional<Endpoint> robot;
  /// Without `robot`: accept packets only from this IPv4 address, from any port (a real
  /// controller sends from a port of its own choosing; the cell file's robot.address).
  /// Neither set: lock on to the first sender.
  std::optional<std::string> robot_address{};
  /// No valid robot packet for this long during a motion: the motion fails.
  Nanoseconds feedback_timeout{std::chrono::milliseconds(200)};
  /// Waiting for the first packet of a motion at most this long.
  Nanoseconds start_timeout{std::chrono::seconds(2)};
  /// The trajectory must start within this of the robot's feedback.
  double start_tolerance_deg = 0.5;
  /// A reference further than this from the feedback (any joint) is refused: not sent,
  /// the motion fails.
  double max_reference_deviation_deg = 10.0;
  /// After the last reference: done when the feedback is within this of it ...
  double final_tolerance_deg = 0.05;
  /// ... within this long, else the motion fails.
  Nanoseconds settle_timeout{std::chrono::seconds(2)};
  /// A session that ended by convergence (the RAPID module's EGMRunJoint returned after
  /// \CondTime) must be followed by a new one within this, else the motion fails.
  Nanoseconds session_restart_timeout{std::chrono::seconds(2)};
};

/// Counters since construction.
struct EgmClientStats {
  std::uint64_t replies = 0;
  std::uint64_t foreign_packets = 0;                     // from an unexpected address: ignored
  std::uint64_t bad_packets = 0;                         // not an EgmRobot with 6 joints: ignored
  std::uint64_t duplicates = 0, stale = 0, skipped = 0;  // skipped: older packets of a burst
  std::uint64_t lost = 0;                                // gaps in the robot's seqno
  std::uint64_t sessions = 0;           // robot sessions seen start (seqno back to 0)
  std::uint64_t sessions_resumed = 0;   // new sessions in a motion, after one ended converged
  std::uint64_t between_sessions = 0;   // packets between two sessions (MCI stopped, converged)
  std::uint64_t keepalive_replies = 0;  // hold references sent between motions
  std::uint64_t keepalive_refused = 0;  // hold reference too far from the feedback: not sent
};

struct ExecuteResult {
  std::size_t references_sent = 0;
  Nanoseconds elapsed{0};
  double final_error_deg = 0;  // max |feedback - last sample| at the end
  JointsDeg final_feedback_deg{};
};

class EgmClient {
 public:
  /// Precondition: clock and transport outlive the client.
  EgmClient(Clock& clock, EgmTransport& transport, EgmClientConfig config = {});

  /// Streams `t` and returns when the robot has followed it. Rides through the end of a
  /// session by convergence (packets with MCI stopped and mciConvergenceMet: it waits, at
  /// most session_restart_timeout, and answers the new session's first packet with the
  /// robot's feedback, then goes on with the trajectory where it was). Throws
  /// granular::CellFault: no packet within start_timeout / feedback_timeout; motors off;
  /// EGM (MCI) not running (and not converged) or in error; RAPID stopped; the robot
  /// restarted its session during the motion after one that did not end converged, or away
  /// from the last reference; the trajectory does not start at the robot's position; a
  /// reference too far from the feedback; no convergence within settle_timeout. Throws
  /// std::invalid_argument for an empty trajectory or one whose period is not 4 ms.
  ExecuteResult execute(const motion::JointTrajectory& t);

  /// The last valid feedback received (nullopt before any).
  [[nodiscard]] std::optional<JointsDeg> last_feedback() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return last_feedback_;
  }
  /// Waits (up to `timeout`) for a robot packet of a running session and returns its
  /// feedback, replying with the hold reference (see hold_reference(); the feedback itself
  /// before any motion or at a session start); packets between two sessions are waited
  /// through. Throws CellFault on timeout or a robot not ready.
  JointsDeg read_feedback(Nanoseconds timeout = std::chrono::seconds(2));
  /// A snapshot of the counters.
  [[nodiscard]] EgmClientStats stats() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return stats_;
  }

  enum class KeepaliveMode { cooperative, thread };
  /// Keeps the robot's EGM session alive between motions: every `period` (default 2 ms,
  /// under half the robot's 4 ms cycle, so each packet is answered before the next cycle),
  /// as a periodic activity of the client's clock (cooperative) or on a thread of its own
  /// (thread: only for a real-time clock and a thread-safe transport such as UdpTransport),
  /// while neither execute() nor read_feedback() runs, drains the robot's packets and
  /// replies once to the newest with the hold reference. At a session start (seqno 0,
  /// e.g. after the host was silent for longer than the robot's timeout) the hold
  /// reference becomes the robot's own feedback. A hold reference further than
  /// max_reference_deviation_deg from the feedback is not sent (counted in
  /// keepalive_refused; the next execute() fails on its start check). A robot that is not
  /// ready is still answered; the next execute() reports it. Idempotent. Throws
  /// std::invalid_argument unless period > 0. Calls from other threads than the owner's are
  /// not supported (the keepalive thread only takes the packets while the owner does not).
  void start_keepalive(Nanoseconds period = std::chrono::milliseconds(2),
                       KeepaliveMode mode = KeepaliveMode::cooperative);
  /// Cancels the keepalive activity (idempotent); the destructor does it too.
  void stop_keepalive();
  [[nodiscard]] bool keepalive_running() const {
    return keepalive_.has_value() || keepalive_thread_.joinable();
  }
  /// What the client answers between motions: the last reference sent (or the feedback
  /// adopted at a session start); nullopt before the first packet.
  [[nodiscard]] std::optional<JointsDeg> hold_reference() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return hold_;
  }

  /// Stops the arm where it is: the hold reference becomes the last feedback received (the
  /// keepalive answers with it from now on), not the end of the motion that was streaming.
  /// For a motion abandoned on a stop request. No-op before any feedback.
  void hold_at_feedback() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (last_feedback_) hold_ = last_feedback_;
  }

  ~EgmClient();
  EgmClient(const EgmClient&) = delete;
  EgmClient& operator=(const EgmClient&) = delete;

 private:
  /// The sample to go on from when a new session starts in a motion: of the samples sent
  /// (up to `last_sent`, at most 8 s back) the latest within final_tolerance_deg of the one
  /// nearest `feedback`.
  [[nodiscard]] std::size_t resume_sample(const motion::JointTrajectory& t, std::size_t last_sent,
                                          const JointsDeg& feedback) const;
  struct Packet {
    RobotStatus status;
    PacketKind kind;
    Endpoint from;
    bool previous_session_converged = false;  // kNewSession: how the last one ended
  };
  /// Drains the transport; returns the newest valid packet, if any.
  std::optional<Packet> poll();
  /// Whether a packet comes from the robot (config's robot, robot_address, or the first).
  bool from_robot(const Endpoint& from);
  /// Throws CellFault for a robot that cannot be guided; false between two sessions (the
  /// last one ended by convergence and the RAPID loop starts the next), true when running.
  bool require_ready(const RobotStatus& s);
  void reply(const Endpoint& to, const JointsDeg& q);
  /// The hold reference for packet `p` (adopts the feedback at a session start or before
  /// any reference was sent).
  const JointsDeg& hold_for(const Packet& p);
  /// One keepalive step (with mutex_ held: the owner is not using the packets).
  void keepalive_tick();
  class BusyScope;

  Clock& clock_;
  EgmTransport& transport_;
  EgmClientConfig config_;
  SensorSequencer sequencer_;
  std::optional<Endpoint> robot_;
  bool session_converged_ = false;  // the newest packet of the current session converged
  std::optional<JointsDeg> last_feedback_;
  std::optional<JointsDeg> hold_;
  std::optional<Clock::ActivityId> keepalive_;
  std::thread keepalive_thread_;
  std::atomic<bool> keepalive_stop_{false};
  // Guards busy_ and, against the keepalive thread, everything poll()/reply() touch while
  // the owner is not busy. execute()/read_feedback() set busy_ under it and then work
  // without it: the thread leaves the packets alone while busy_.
  mutable std::mutex mutex_;
  bool busy_ = false;  // execute() or read_feedback() owns the packets
  EgmClientStats stats_;
};

}  // namespace granular::egm
