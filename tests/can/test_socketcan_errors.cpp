// Error frames as the kernel sends them (constants from linux/can/error.h) -> bus state.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>

#include "granular/can/socketcan_errors.hpp"

namespace granular::can {
namespace {

TEST(SocketCanErrors, BusOffThenRestartedThenPassiveThenActive) {
  BusStatus s;
  std::uint8_t data[8] = {};
  apply_error_frame(s, CAN_ERR_FLAG | CAN_ERR_BUSOFF, data);
  EXPECT_EQ(s.state, BusState::bus_off);
  EXPECT_EQ(s.last_error, "bus-off");
  data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  apply_error_frame(s, CAN_ERR_FLAG | CAN_ERR_CRTL, data);
  EXPECT_EQ(s.state, BusState::bus_off) << "passive does not lift bus-off";
  data[1] = 0;
  apply_error_frame(s, CAN_ERR_FLAG | CAN_ERR_RESTARTED, data);
  EXPECT_EQ(s.state, BusState::active);
  data[1] = CAN_ERR_CRTL_RX_WARNING;
  apply_error_frame(s, CAN_ERR_FLAG | CAN_ERR_CRTL, data);
  EXPECT_EQ(s.state, BusState::error_passive);
  data[1] = CAN_ERR_CRTL_ACTIVE;
  apply_error_frame(s, CAN_ERR_FLAG | CAN_ERR_CRTL, data);
  EXPECT_EQ(s.state, BusState::active);
  EXPECT_EQ(s.error_frames, 5u);
}

TEST(SocketCanErrors, OverflowsAckAndProtocolErrorsAreReported) {
  BusStatus s;
  std::uint8_t data[8] = {};
  data[1] = CAN_ERR_CRTL_RX_OVERFLOW;
  apply_error_frame(s, CAN_ERR_FLAG | CAN_ERR_CRTL, data);
  EXPECT_EQ(s.frames_dropped, 1u);
  EXPECT_EQ(s.state, BusState::active);
  data[1] = 0;
  apply_error_frame(s, CAN_ERR_FLAG | CAN_ERR_ACK, data);
  EXPECT_NE(s.last_error.find("no ACK"), std::string::npos);
  apply_error_frame(s, CAN_ERR_FLAG | CAN_ERR_PROT, data);
  EXPECT_NE(s.last_error.find("protocol"), std::string::npos);
  apply_error_frame(s, CAN_ERR_FLAG | CAN_ERR_TX_TIMEOUT, data);
  EXPECT_EQ(s.last_error, "transmit timeout");
  EXPECT_EQ(s.state, BusState::active);
}

}  // namespace
}  // namespace granular::can
