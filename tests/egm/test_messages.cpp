// Every message of our abb.egm schema encodes and decodes; the wire layout matches the
// field numbers of docs/reference/egm.md; the protocol's sequence rules.
#include <gtest/gtest.h>

#include "granular/egm/protocol.hpp"

using namespace granular::egm;

TEST(EgmMessages, RobotRoundTripsWithEveryField) {
  RobotMessage m;
  m.seqno = 42;
  m.tm_ms = 123456;
  m.joints_deg = {1, 2, 3, 4, 5, 6};
  m.planned_deg = {6, 5, 4, 3, 2, 1};
  m.tool0_in_base.translation() = Eigen::Vector3d(300, 10, 400);
  m.motors = abb::egm::EgmMotorState::MOTORS_OFF;
  m.mci = abb::egm::EgmMCIState::MCI_ERROR;
  m.rapid = abb::egm::EgmRapidCtrlExecState::RAPID_STOPPED;
  m.convergence_met = true;
  abb::egm::EgmRobot r = make_robot(m);
  r.mutable_testsignals()->add_signals(0.5);
  r.mutable_measuredforce()->add_force(1.5);
  r.set_utilizationrate(12.5);
  r.mutable_feedback()->mutable_time()->set_sec(7);
  r.mutable_feedback()->mutable_time()->set_usec(8);
  r.mutable_feedback()->mutable_cartesian()->mutable_euler()->set_x(1);
  r.mutable_feedback()->mutable_cartesian()->mutable_euler()->set_y(2);
  r.mutable_feedback()->mutable_cartesian()->mutable_euler()->set_z(3);
  ASSERT_TRUE(r.IsInitialized());
  const std::string bytes = r.SerializeAsString();
  // Field 1 (header), length-delimited: tag 0x0A first on the wire.
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0x0A);
  abb::egm::EgmRobot back;
  ASSERT_TRUE(back.ParseFromString(bytes));
  EXPECT_EQ(back.SerializeAsString(), bytes);
  EXPECT_EQ(back.header().seqno(), 42U);
  EXPECT_EQ(back.header().mtype(), abb::egm::EgmHeader::MSGTYPE_DATA);
  EXPECT_EQ(back.feedback().joints().joints(5), 6);
  EXPECT_EQ(back.planned().joints().joints(0), 6);
  EXPECT_DOUBLE_EQ(back.feedback().cartesian().pos().x(), 300);
  EXPECT_EQ(back.motorstate().state(), abb::egm::EgmMotorState::MOTORS_OFF);
  EXPECT_EQ(back.mcistate().state(), abb::egm::EgmMCIState::MCI_ERROR);
  EXPECT_EQ(back.rapidexecstate().state(), abb::egm::EgmRapidCtrlExecState::RAPID_STOPPED);
  EXPECT_TRUE(back.mciconvergencemet());
  EXPECT_DOUBLE_EQ(back.utilizationrate(), 12.5);
  EXPECT_EQ(back.feedback().time().usec(), 8U);
  const auto s = parse_robot(bytes);
  ASSERT_TRUE(s);
  EXPECT_FALSE(s->motors_on);
  EXPECT_TRUE(s->mci_error);
  EXPECT_FALSE(s->rapid_running);
  EXPECT_EQ(s->feedback_deg[2], 3);
}

TEST(EgmMessages, SensorAndPathCorrectionRoundTrip) {
  const abb::egm::EgmSensor s = make_sensor(3, 99, {10, 20, 30, 40, 50, 60});
  abb::egm::EgmSensor back;
  ASSERT_TRUE(back.ParseFromString(s.SerializeAsString()));
  EXPECT_EQ(back.header().mtype(), abb::egm::EgmHeader::MSGTYPE_CORRECTION);
  EXPECT_EQ(back.header().seqno(), 3U);
  ASSERT_EQ(back.planned().joints().joints_size(), 6);
  EXPECT_EQ(back.planned().joints().joints(4), 50);
  abb::egm::EgmSensor speed;
  for (int i = 0; i < 6; ++i) speed.mutable_speedref()->mutable_cartesians()->add_value(i);
  speed.mutable_speedref()->mutable_joints()->add_joints(1);
  ASSERT_TRUE(back.ParseFromString(speed.SerializeAsString()));
  EXPECT_EQ(back.speedref().cartesians().value(5), 5);
  abb::egm::EgmSensorPathCorr pc;
  pc.mutable_header()->set_mtype(abb::egm::EgmHeader::MSGTYPE_PATH_CORRECTION);
  pc.mutable_pathcorr()->mutable_pos()->set_x(1);
  pc.mutable_pathcorr()->mutable_pos()->set_y(2);
  pc.mutable_pathcorr()->mutable_pos()->set_z(3);
  EXPECT_FALSE(pc.IsInitialized());  // age is required
  pc.mutable_pathcorr()->set_age(4);
  abb::egm::EgmSensorPathCorr pb;
  ASSERT_TRUE(pb.ParseFromString(pc.SerializeAsString()));
  EXPECT_EQ(pb.pathcorr().age(), 4U);
  // Required fields: a Cartesian without z is not initialised (serialisation would fail).
  abb::egm::EgmCartesian c;
  c.set_x(1);
  c.set_y(2);
  EXPECT_FALSE(c.IsInitialized());
  abb::egm::EgmPlanned planned;
  planned.mutable_time()->set_sec(1);
  EXPECT_FALSE(planned.IsInitialized());
  planned.mutable_time()->set_usec(2);
  planned.mutable_externaljoints()->add_joints(1);
  planned.mutable_cartesian()->mutable_orient()->set_u0(1);
  planned.mutable_cartesian()->mutable_orient()->set_u1(0);
  planned.mutable_cartesian()->mutable_orient()->set_u2(0);
  planned.mutable_cartesian()->mutable_orient()->set_u3(0);
  EXPECT_TRUE(planned.IsInitialized());
  abb::egm::EgmPlanned pl2;
  ASSERT_TRUE(pl2.ParseFromString(planned.SerializeAsString()));
  EXPECT_EQ(pl2.cartesian().orient().u0(), 1);
}

TEST(EgmMessages, GarbageIsNotARobotPacket) {
  EXPECT_FALSE(parse_robot("not a protobuf \xff\xff"));
  abb::egm::EgmRobot r;
  r.mutable_header()->set_seqno(1);
  EXPECT_FALSE(parse_robot(r.SerializeAsString()));  // no feedback joints
}

TEST(EgmSequencer, ClassifiesSessionsDuplicatesReorderingAndLoss) {
  SensorSequencer s;
  EXPECT_EQ(s.classify(0), PacketKind::kNewSession);
  EXPECT_EQ(s.next_reply_seqno(), 0U);
  EXPECT_EQ(s.classify(1), PacketKind::kNext);
  EXPECT_EQ(s.next_reply_seqno(), 1U);
  EXPECT_EQ(s.classify(1), PacketKind::kDuplicate);
  EXPECT_EQ(s.classify(4), PacketKind::kNext);
  EXPECT_EQ(s.lost(), 2U);
  EXPECT_EQ(s.classify(3), PacketKind::kStale);
  EXPECT_EQ(s.classify(0), PacketKind::kNewSession);
  EXPECT_EQ(s.next_reply_seqno(), 0U);
}
