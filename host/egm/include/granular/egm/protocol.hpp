#pragma once
// The EGM sensor protocol, free of sockets and clocks so recorded packets can drive it:
// what to answer to each EgmRobot packet.
//
// Rules (docs/reference/egm.md): one reply per robot packet at most; the reply's seqno
// counts from 0 per robot session (a robot seqno that goes back to 0 or below the last one
// by more than the reorder window starts a new session); the first reply of a session is
// the robot's own feedback; MSGTYPE_CORRECTION with planned joints.
#include <cstdint>
#include <optional>
#include <string>

#include "granular/egm/egm.pb.h"
#include "granular/motion/irb120.hpp"

namespace granular::egm {

using motion::JointsDeg;

/// What a parsed robot packet says.
struct RobotStatus {
  std::uint32_t seqno = 0;
  std::uint32_t tm_ms = 0;
  JointsDeg feedback_deg{};
  bool motors_on = false;
  bool mci_running = false;
  bool mci_error = false;
  bool rapid_running = false;
  /// mciConvergenceMet: every joint inside its convergence band (EGMActJoint's \J1..\J6).
  bool convergence_met = false;
};

/// Parses and checks an EgmRobot datagram. nullopt if it is not a valid EgmRobot with a
/// header and 6 feedback joints.
[[nodiscard]] std::optional<RobotStatus> parse_robot(const std::string& bytes);

/// Builds an EgmSensor correction with planned joints.
[[nodiscard]] abb::egm::EgmSensor make_sensor(std::uint32_t seqno, std::uint32_t tm_ms,
                                              const JointsDeg& joints_deg);
/// Builds an EgmRobot (for the simulated controller and scripted peers).
struct RobotMessage {
  std::uint32_t seqno = 0, tm_ms = 0;
  JointsDeg joints_deg{};
  JointsDeg planned_deg{};
  Eigen::Isometry3d tool0_in_base = Eigen::Isometry3d::Identity();
  abb::egm::EgmMotorState::MotorStateType motors = abb::egm::EgmMotorState::MOTORS_ON;
  abb::egm::EgmMCIState::MCIStateType mci = abb::egm::EgmMCIState::MCI_RUNNING;
  abb::egm::EgmRapidCtrlExecState::RapidCtrlExecStateType rapid =
      abb::egm::EgmRapidCtrlExecState::RAPID_RUNNING;
  bool convergence_met = false;
};
[[nodiscard]] abb::egm::EgmRobot make_robot(const RobotMessage& m);

/// Per-packet classification.
enum class PacketKind { kNext, kNewSession, kDuplicate, kStale };

/// Tracks the robot's sequence numbers and numbers the replies.
class SensorSequencer {
 public:
  /// Classifies a robot seqno: kNewSession for the first packet ever, seqno 0 after others,
  /// or a seqno below the last by more than `reorder_window`; kDuplicate for the last
  /// seqno again; kStale for an older one (reordered); kNext otherwise (gaps = lost
  /// packets, counted in lost()).
  PacketKind classify(std::uint32_t robot_seqno);
  /// The seqno of the next reply (0 at a session start), then advances.
  std::uint32_t next_reply_seqno() { return reply_seqno_++; }
  [[nodiscard]] std::uint64_t lost() const { return lost_; }
  [[nodiscard]] std::uint32_t last_robot_seqno() const { return last_; }

 private:
  bool started_ = false;
  std::uint32_t last_ = 0, reply_seqno_ = 0;
  std::uint64_t lost_ = 0;
  std::uint32_t reorder_window_ = 50;
};

}  // namespace granular::egm
