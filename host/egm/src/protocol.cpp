#include "granular/egm/protocol.hpp"

namespace granular::egm {

std::optional<RobotStatus> parse_robot(const std::string& bytes) {
  abb::egm::EgmRobot m;
  if (!m.ParseFromString(bytes) || !m.has_header() || !m.has_feedback() ||
      !m.feedback().has_joints() || m.feedback().joints().joints_size() != 6)
    return std::nullopt;
  RobotStatus s;
  s.seqno = m.header().seqno();
  s.tm_ms = m.header().tm();
  for (int i = 0; i < 6; ++i)
    s.feedback_deg[static_cast<std::size_t>(i)] = m.feedback().joints().joints(i);
  s.motors_on = m.has_motorstate() && m.motorstate().state() == abb::egm::EgmMotorState::MOTORS_ON;
  s.mci_running = m.has_mcistate() && m.mcistate().state() == abb::egm::EgmMCIState::MCI_RUNNING;
  s.mci_error = m.has_mcistate() && m.mcistate().state() == abb::egm::EgmMCIState::MCI_ERROR;
  s.rapid_running = !m.has_rapidexecstate() ||
                    m.rapidexecstate().state() == abb::egm::EgmRapidCtrlExecState::RAPID_RUNNING;
  s.convergence_met = m.has_mciconvergencemet() && m.mciconvergencemet();
  return s;
}

abb::egm::EgmSensor make_sensor(std::uint32_t seqno, std::uint32_t tm_ms, const JointsDeg& q) {
  abb::egm::EgmSensor s;
  auto* h = s.mutable_header();
  h->set_seqno(seqno);
  h->set_tm(tm_ms);
  h->set_mtype(abb::egm::EgmHeader::MSGTYPE_CORRECTION);
  auto* j = s.mutable_planned()->mutable_joints();
  for (double v : q) j->add_joints(v);
  return s;
}

abb::egm::EgmRobot make_robot(const RobotMessage& m) {
  abb::egm::EgmRobot r;
  auto* h = r.mutable_header();
  h->set_seqno(m.seqno);
  h->set_tm(m.tm_ms);
  h->set_mtype(abb::egm::EgmHeader::MSGTYPE_DATA);
  auto* fb = r.mutable_feedback();
  for (double v : m.joints_deg) fb->mutable_joints()->add_joints(v);
  const Eigen::Vector3d p = m.tool0_in_base.translation();
  const Eigen::Quaterniond q(m.tool0_in_base.linear());
  auto* pos = fb->mutable_cartesian()->mutable_pos();
  pos->set_x(p.x());
  pos->set_y(p.y());
  pos->set_z(p.z());
  auto* o = fb->mutable_cartesian()->mutable_orient();
  o->set_u0(q.w());
  o->set_u1(q.x());
  o->set_u2(q.y());
  o->set_u3(q.z());
  for (double v : m.planned_deg) r.mutable_planned()->mutable_joints()->add_joints(v);
  r.mutable_motorstate()->set_state(m.motors);
  r.mutable_mcistate()->set_state(m.mci);
  r.mutable_rapidexecstate()->set_state(m.rapid);
  r.set_mciconvergencemet(m.convergence_met);
  return r;
}

PacketKind SensorSequencer::classify(std::uint32_t s) {
  if (!started_ || (s == 0 && last_ != 0) || (s < last_ && last_ - s > reorder_window_)) {
    started_ = true;
    last_ = s;
    reply_seqno_ = 0;
    return PacketKind::kNewSession;
  }
  if (s == last_) return PacketKind::kDuplicate;
  if (s < last_) return PacketKind::kStale;
  lost_ += s - last_ - 1;
  last_ = s;
  return PacketKind::kNext;
}

}  // namespace granular::egm
