#pragma once
// RobotPort over the EGM client and host/motion's primitives: each port call plans one
// primitive from the joints the robot is at and streams it with EgmClient::execute (paced
// by the robot's packets). The same adapter drives the in-process simulated controller, the
// HIL rig's and a real IRC5.
#include "granular/egm/client.hpp"
#include "granular/motion/primitives.hpp"
#include "granular/supervisor/ports.hpp"

namespace granular::supervisor {

struct EgmRobotSettings {
  double scoop_pitch_deg = 25.0;   ///< scooping pitch (the world's best capture)
  double shake_amplitude_deg = 1.0;
  double shake_frequency_hz = 3.0;
  double empty_angle_deg = 80.0;   ///< crash recovery: pour everything back into the source
};

class EgmRobot final : public RobotPort {
 public:
  /// Reads the robot's joints (Throws CellFault if no feedback arrives).
  EgmRobot(egm::EgmClient& client, const motion::Primitives& primitives, EgmRobotSettings settings = {});
  void go_home() override;
  void stroke(const Stroke& stroke) override;
  void scoop(const ScoopPath& path) override;
  void pour(const PourParams& params) override;
  void tilt_and_hold(double tilt_deg, Nanoseconds hold) override;
  void hold(Nanoseconds hold) override;
  void transfer_to_target() override;
  void empty_into_source() override;
  [[nodiscard]] const motion::JointsDeg& joints() const { return q_; }

 private:
  /// Streams `t`; planning and EGM errors become CellFault naming `what`.
  void run(const char* what, const std::function<motion::JointTrajectory()>& plan);
  egm::EgmClient& client_;
  const motion::Primitives& primitives_;
  EgmRobotSettings settings_;
  motion::JointsDeg q_{};
};

}  // namespace granular::supervisor
