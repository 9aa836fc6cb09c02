#pragma once
// RobotPort over the EGM client and host/motion's primitives: each port call plans one
// primitive from the joints the robot is at and streams it with EgmClient::execute (paced
// by the robot's packets). The same adapter drives the in-process simulated controller, the
// HIL rig's and a real IRC5. Between calls the client's keepalive answers the robot's
// packets with a hold reference (the end of the last motion), so the robot's EGM session
// survives the waits for the scale and the camera.
#include <vector>

#include "granular/egm/client.hpp"
#include "granular/motion/primitives.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/ports.hpp"

namespace granular::adapters {
using supervisor::PlanningRefused;
using supervisor::PourParams;
using supervisor::RobotPort;
using supervisor::ScoopDive;
using supervisor::ScoopPath;
using supervisor::Stroke;

struct EgmRobotSettings {
  double scoop_pitch_deg = 25.0;  ///< scooping pitch (the world's best capture)
  /// Scooping pitch of ScoopDive::keep_load (a part-full scoop gathering more). Its
  /// contents start to pour at a lower tilt the more it holds (silica: from 30 deg empty to
  /// 16 deg full), so at 25 deg a part-full scoop poured out about what each dive took and
  /// a thin source's re-scoops stalled near 150 mg; at 15 deg they keep gaining.
  double rescoop_pitch_deg = 15.0;
  /// Scooping pitch of ScoopDive::pile (an empty scoop into a pile the strokes built; the
  /// supervisor's pile_dive setting chooses it). On thin:50 (silica, 100 training cycles)
  /// 10, 15 and 20 deg all left one or two requests that gave up after 30 scoops
  /// (docs/evaluation.md, "Thin sources").
  double pile_pitch_deg = 15.0;
  /// A scoop path the arm cannot follow within its rate limits is tried turned by these
  /// angles about the container's centre (deg, in this order) before it is refused.
  std::vector<double> scoop_turns_deg{12.0, -12.0, 24.0, -24.0};
  double shake_amplitude_deg = 1.0;
  double shake_frequency_hz = 3.0;
  double empty_angle_deg = 80.0;  ///< crash recovery: pour everything back into the source
  /// The EGM keepalive's period between motions (EgmClient::start_keepalive); 0: none.
  Nanoseconds keepalive_period{std::chrono::milliseconds(2)};
  /// Cooperative (the clock's activity: the in-process cell) or a thread of the client
  /// (real time: real cells and the rig, where planning a motion can take seconds).
  egm::EgmClient::KeepaliveMode keepalive_mode = egm::EgmClient::KeepaliveMode::cooperative;
  /// Safe operation (cell_safety() fills these from a cell file): every planned motion is
  /// replayed at this speed scale (0.1..1; motion_safety.hpp) and refused before anything
  /// is sent when a point of the tool would enter a keep-out box; the scoop's dimensions
  /// give the points checked.
  double speed_scale = 1.0;
  std::vector<supervisor::KeepOutBox> keep_out;
  supervisor::ScooperConfig scooper{30.0, 18.0, 8.0, 140.0, 800.0};
};

/// `settings` with the cell's speed scale, keep-out boxes and scoop dimensions.
[[nodiscard]] EgmRobotSettings cell_safety(EgmRobotSettings settings,
                                           const supervisor::CellConfig& cell);

class EgmRobot final : public RobotPort {
 public:
  /// Reads the robot's joints (Throws CellFault if no feedback arrives) and starts the
  /// client's keepalive (settings.keepalive_period). Precondition: client and primitives
  /// outlive the adapter.
  EgmRobot(egm::EgmClient& client, const motion::Primitives& primitives,
           EgmRobotSettings settings = {});
  /// Stops the keepalive: the robot's session then ends after its comm timeout.
  ~EgmRobot() override;
  EgmRobot(const EgmRobot&) = delete;
  EgmRobot& operator=(const EgmRobot&) = delete;
  void go_home() override;
  void stroke(const Stroke& stroke) override;
  void scoop(const ScoopPath& path, ScoopDive dive) override;
  void pour(const PourParams& params) override;
  /// The motions above planned without exceptions: the refusal when no candidate plans.
  supervisor::Refusal try_stroke(const Stroke& stroke) override;
  supervisor::Refusal try_scoop(const ScoopPath& path, ScoopDive dive) override;
  supervisor::Refusal try_pour(const PourParams& params) override;
  void tilt_and_hold(double tilt_deg, Nanoseconds hold) override;
  void hold(Nanoseconds hold) override;
  void transfer_to_target() override;
  void empty_into_source() override;
  [[nodiscard]] const motion::JointsDeg& joints() const { return q_; }
  /// Motions refused for a keep-out box so far (nothing of them was sent).
  [[nodiscard]] int keep_out_refusals() const { return keep_out_refusals_; }

 private:
  /// Plans and streams a motion. Returns the refusal (naming `what`) when it cannot be
  /// planned (a PlanFailure, or an error of a throwing primitive such as UsageError) or a
  /// point of the tool would enter a keep-out box: nothing moved. The plan is replayed at
  /// settings.speed_scale. A stop request (granular::Aborted) during the motion holds the
  /// arm where it is (the hold reference becomes the feedback) and propagates. EGM errors throw
  /// CellFault naming `what`; after a failed motion the joints the next plan starts from are the
  /// hold reference the robot was left converging to.
  supervisor::Refusal try_run(
      const char* what, const std::function<motion::Planned<motion::JointTrajectory>()>& plan);
  /// try_run() that throws the refusal as PlanningRefused.
  void run(const char* what, const std::function<motion::Planned<motion::JointTrajectory>()>& plan);
  egm::EgmClient& client_;
  const motion::Primitives& primitives_;
  EgmRobotSettings settings_;
  motion::JointsDeg q_{};
  int keep_out_refusals_ = 0;
};

/// The motion primitives of a cell: its source and target containers (floor centre in the
/// robot base frame, inner diameter, wall height), its scooper (the TCP from tcp_offset_mm,
/// the scoop's floor length, width and wall height) and the other primitive settings of
/// default_motion_data_dir()/primitives.yaml (with the cell's robot.home_height_mm when it
/// sets one). Throws granular::UsageError when the settings cannot be read or home cannot be
/// reached with this geometry.
[[nodiscard]] motion::Primitives primitives_for(const supervisor::CellConfig& cell);

}  // namespace granular::adapters
