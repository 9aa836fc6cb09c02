// Typed messages: byte layouts written out by hand from PROTOCOL.md (little-endian, bit 0 of
// byte 0 first), typed range checks, and helpers.
#include <gtest/gtest.h>

#include <array>

#include "granular/protocol/protocol.hpp"

namespace granular::protocol {
namespace {

std::array<std::uint8_t, 8> bytes(const CanFrame& f) {
  std::array<std::uint8_t, 8> b{};
  for (int i = 0; i < 8; ++i) b[static_cast<std::size_t>(i)] = f.data[i];
  return b;
}

TEST(Messages, ScaleTelemetryLayout) {
  ScaleTelemetry t;
  t.mass_ug = 123456789;  // 0x075BCD15
  t.stable = true;
  t.tared = true;
  t.sequence = 0xAB;
  t.timestamp_ms = 0x1234;
  CanFrame f;
  ASSERT_EQ(encode(t, 1, f), Result::ok);
  EXPECT_EQ(f.id, 0x081);
  EXPECT_EQ(f.length, 8);
  EXPECT_EQ(bytes(f),
            (std::array<std::uint8_t, 8>{0x15, 0xCD, 0x5B, 0x07, 0x09, 0xAB, 0x34, 0x12}));
  t.mass_ug = -1;
  ASSERT_EQ(encode(t, 1, f), Result::ok);
  EXPECT_EQ(f.data[0], 0xFF);
  EXPECT_EQ(f.data[3], 0xFF);
  ScaleTelemetry back;
  ASSERT_EQ(decode(f, back), Result::ok);
  EXPECT_EQ(back.mass_ug, -1);
  EXPECT_TRUE(back.stable && back.tared && !back.overload && !back.adc_fault);
}

TEST(Messages, RawSamplesDataSignExtends24Bits) {
  RawSamplesData d;
  d.index = 6;
  d.sample_a = -8388608;  // most negative 24-bit
  d.sample_b = 8388607;
  CanFrame f;
  ASSERT_EQ(encode(d, 2, f), Result::ok);
  EXPECT_EQ(bytes(f),
            (std::array<std::uint8_t, 8>{0x06, 0x00, 0x00, 0x00, 0x80, 0xFF, 0xFF, 0x7F}));
  RawSamplesData back;
  ASSERT_EQ(decode(f, back), Result::ok);
  EXPECT_EQ(back.sample_a, -8388608);
  EXPECT_EQ(back.sample_b, 8388607);
  d.sample_a = 8388608;  // beyond 24 bits
  EXPECT_EQ(encode(d, 2, f), Result::out_of_range);
}

TEST(Messages, VibratePulseTrainLayoutAndRanges) {
  VibratePulseTrain p;
  p.sequence = 5;
  p.duty_pct = 80;
  p.on_time_100us = 25;     // 2.5 ms
  p.off_time_100us = 1000;  // 100 ms
  p.count = 3;
  CanFrame f;
  ASSERT_EQ(encode(p, 1, f), Result::ok);
  EXPECT_EQ(f.id, 0x131);
  EXPECT_EQ(bytes(f), (std::array<std::uint8_t, 8>{5, 80, 25, 0, 0xE8, 0x03, 3, 0}));
  p.duty_pct = 0;
  EXPECT_EQ(encode(p, 1, f), Result::out_of_range);
  p.duty_pct = 101;
  EXPECT_EQ(encode(p, 1, f), Result::out_of_range);
  p.duty_pct = 100;
  p.count = 0;
  EXPECT_EQ(encode(p, 1, f), Result::out_of_range);
  p.count = 1;
  p.on_time_100us = 0;
  EXPECT_EQ(encode(p, 1, f), Result::out_of_range);
}

TEST(Messages, ContinuousVibrationNeedsATimeout) {
  VibrateContinuous c;
  c.duty_pct = 50;
  CanFrame f;
  for (std::uint16_t t :
       {std::uint16_t{0}, static_cast<std::uint16_t>(kMaxContinuousTimeoutMs + 1)}) {
    c.timeout_ms = t;
    EXPECT_EQ(encode(c, 1, f), Result::out_of_range) << t;
  }
  c.timeout_ms = kMaxContinuousTimeoutMs;
  ASSERT_EQ(encode(c, 1, f), Result::ok);
  EXPECT_EQ(f.length, 4);
  f.data[2] = 0;
  f.data[3] = 0;  // timeout 0 on the wire
  VibrateContinuous back;
  EXPECT_EQ(decode(f, back), Result::out_of_range);
}

TEST(Messages, EnumsOutsideTheirDefinitionAreRejected) {
  Emergency e;
  e.error_code = static_cast<ErrorCode>(0);
  CanFrame f;
  EXPECT_EQ(encode(e, 1, f), Result::out_of_range);
  e.error_code = static_cast<ErrorCode>(kMaxErrorCode + 1);
  EXPECT_EQ(encode(e, 1, f), Result::out_of_range);
  e.error_code = ErrorCode::heartbeat_lost;
  e.node_state = NodeState::failsafe;
  e.uptime_ms = 0xFFFFFFFF;
  ASSERT_EQ(encode(e, 1, f), Result::ok);
  EXPECT_EQ(bytes(f), (std::array<std::uint8_t, 8>{1, 3, 0, 0, 0xFF, 0xFF, 0xFF, 0xFF}));
  f.data[1] = kMaxNodeState + 1;
  Emergency back;
  EXPECT_EQ(decode(f, back), Result::out_of_range);

  Ack a = make_ack(MessageKind::tare, 77, Result::not_stable, -5);
  ASSERT_EQ(encode(a, 1, f), Result::ok);
  EXPECT_EQ(bytes(f), (std::array<std::uint8_t, 8>{0x10, 77, 6, 0, 0xFB, 0xFF, 0xFF, 0xFF}));
  f.data[2] = kMaxResult + 1;
  Ack ab;
  EXPECT_EQ(decode(f, ab), Result::out_of_range);
}

TEST(Messages, IdentityPacksKindAndSerialIntoTwoBytes) {
  Identity id;
  id.sequence = 1;
  id.firmware_major = 2;
  id.firmware_minor = 3;
  id.firmware_patch = 4;
  id.protocol_major = kProtocolVersionMajor;
  id.protocol_minor = kProtocolVersionMinor;
  id.board_kind = BoardKind::stm32g474;
  id.board_serial = 0xABC;
  CanFrame f;
  ASSERT_EQ(encode(id, 1, f), Result::ok);
  EXPECT_EQ(f.data[6], 0xC2);  // kind in the low nibble, serial's low nibble above it
  EXPECT_EQ(f.data[7], 0xAB);
  id.board_serial = 4096;
  EXPECT_EQ(encode(id, 1, f), Result::out_of_range);
}

TEST(Messages, FaultBitsFollowErrorCodes) {
  EXPECT_EQ(fault_bit(ErrorCode::heartbeat_lost), 0x001);
  EXPECT_EQ(fault_bit(ErrorCode::internal), 0x100);
  EXPECT_EQ(kAllFaultBits, 0x1FF);
  ClearFaults c;
  c.mask = 0x200;  // bit of no defined error code
  CanFrame f;
  EXPECT_EQ(encode(c, 1, f), Result::out_of_range);
}

TEST(Messages, EveryKindHasATypedStructOfThatKind) {
  for (const MessageDescriptor& d : kMessages) {
    bool ok = false;
    EXPECT_TRUE(with_message_type(d.kind, [&](auto m) { ok = decltype(m)::kKind == d.kind; }));
    EXPECT_TRUE(ok) << d.name;
  }
}

TEST(Messages, NamesOfCodes) {
  EXPECT_STREQ(to_string(Result::actuators_disabled), "actuators_disabled");
  EXPECT_STREQ(to_string(static_cast<Result>(200)), "unknown");
  EXPECT_STREQ(to_string(NodeState::failsafe), "failsafe");
  EXPECT_STREQ(to_string(ErrorCode::can_bus_off), "can_bus_off");
}

}  // namespace
}  // namespace granular::protocol
