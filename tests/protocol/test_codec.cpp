// The generic codec against the message table: every message round-trips at the bounds of
// every signal; every malformed case (length, range, id) is rejected with its result code.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "bits.hpp"
#include "granular/protocol/protocol.hpp"

namespace granular::protocol {
namespace {

using test::get_bits;
using test::put_bits;

std::vector<std::int64_t> values_at(const MessageDescriptor& d, int which) {
  std::vector<std::int64_t> raw(kMaxSignals, 0);
  for (std::size_t i = 0; i < d.signal_count; ++i) {
    const SignalDescriptor& s = d.signals[i];
    raw[i] = which == 0 ? s.min_raw : which == 1 ? s.max_raw : (s.min_raw + s.max_raw) / 2;
  }
  return raw;
}

std::string name_of(const MessageDescriptor& d) {
  return d.name;
}

TEST(Codec, EveryMessageRoundTripsAtMinMaxAndMidOfEverySignal) {
  for (const MessageDescriptor& d : kMessages) {
    for (int which = 0; which < 3; ++which) {
      for (std::uint8_t node = 0; node <= kMaxNodeId; node = static_cast<std::uint8_t>(node + 5)) {
        const auto raw = values_at(d, which);
        CanFrame f;
        ASSERT_EQ(encode_raw(d, node, raw.data(), f), Result::ok) << name_of(d);
        EXPECT_EQ(f.id, (d.function_code << 4) | node) << name_of(d);
        EXPECT_EQ(f.length, d.length) << name_of(d);
        // The bits sit where the table says (checked with the test's own bit reader).
        for (std::size_t i = 0; i < d.signal_count; ++i) {
          const SignalDescriptor& s = d.signals[i];
          const std::uint64_t mask = (std::uint64_t{1} << s.bit_length) - 1;
          EXPECT_EQ(get_bits(f, s.start_bit, s.bit_length),
                    static_cast<std::uint64_t>(raw[i]) & mask)
              << name_of(d) << "." << s.name;
        }
        std::vector<std::int64_t> back(kMaxSignals, 99);
        std::uint8_t node_back = 200;
        ASSERT_EQ(decode_raw(d, f, back.data(), node_back), Result::ok) << name_of(d);
        EXPECT_EQ(node_back, node);
        for (std::size_t i = 0; i < d.signal_count; ++i) EXPECT_EQ(back[i], raw[i]) << name_of(d);
        // And through the typed struct.
        CanFrame again;
        ASSERT_EQ(reencode(f, again), Result::ok) << name_of(d);
        EXPECT_EQ(again.id, f.id);
        EXPECT_EQ(again.length, f.length);
        EXPECT_EQ(std::memcmp(again.data, f.data, kMaxDataLength), 0) << name_of(d);
      }
    }
  }
}

TEST(Codec, RandomValuesInRangeRoundTripThroughTypedStructs) {
  std::mt19937_64 rng(12345);
  for (const MessageDescriptor& d : kMessages) {
    for (int n = 0; n < 200; ++n) {
      std::vector<std::int64_t> raw(kMaxSignals, 0);
      for (std::size_t i = 0; i < d.signal_count; ++i) {
        std::uniform_int_distribution<std::int64_t> dist(d.signals[i].min_raw,
                                                         d.signals[i].max_raw);
        raw[i] = dist(rng);
      }
      CanFrame f;
      ASSERT_EQ(encode_raw(d, 3, raw.data(), f), Result::ok);
      CanFrame again;
      ASSERT_EQ(reencode(f, again), Result::ok) << d.name;
      EXPECT_EQ(std::memcmp(again.data, f.data, kMaxDataLength), 0) << d.name;
    }
  }
}

TEST(Codec, WrongLengthIsRejectedForEveryMessage) {
  for (const MessageDescriptor& d : kMessages) {
    const auto raw = values_at(d, 2);
    CanFrame good;
    ASSERT_EQ(encode_raw(d, 1, raw.data(), good), Result::ok);
    for (unsigned len = 0; len <= 15; ++len) {
      if (len == d.length) continue;
      CanFrame f = good;
      f.length = static_cast<std::uint8_t>(len);
      EXPECT_EQ(validate(f), Result::wrong_length) << d.name << " length " << len;
      std::vector<std::int64_t> out(kMaxSignals, 7);
      std::uint8_t node = 9;
      EXPECT_EQ(decode_raw(d, f, out.data(), node), Result::wrong_length);
      EXPECT_EQ(out[0], 7) << "output untouched on failure";
      EXPECT_EQ(node, 9);
    }
  }
}

TEST(Codec, ValuesJustOutsideEachSignalRangeAreRejected) {
  int cases = 0;
  for (const MessageDescriptor& d : kMessages) {
    for (std::size_t i = 0; i < d.signal_count; ++i) {
      const SignalDescriptor& s = d.signals[i];
      const std::int64_t type_lo = s.is_signed ? -(std::int64_t{1} << (s.bit_length - 1)) : 0;
      const std::int64_t type_hi = s.is_signed ? (std::int64_t{1} << (s.bit_length - 1)) - 1
                                               : (std::int64_t{1} << s.bit_length) - 1;
      for (std::int64_t bad : {s.min_raw - 1, s.max_raw + 1, type_lo, type_hi}) {
        if (bad >= s.min_raw && bad <= s.max_raw) continue;
        if (bad < type_lo || bad > type_hi) continue;  // not representable in the bits
        ++cases;
        auto raw = values_at(d, 2);
        CanFrame f;
        ASSERT_EQ(encode_raw(d, 1, raw.data(), f), Result::ok);
        put_bits(f, s.start_bit, s.bit_length, static_cast<std::uint64_t>(bad));
        EXPECT_EQ(validate(f), Result::out_of_range) << d.name << "." << s.name << " = " << bad;
        raw[i] = bad;
        CanFrame untouched{};
        EXPECT_EQ(encode_raw(d, 1, raw.data(), untouched), Result::out_of_range);
        EXPECT_EQ(untouched.id, 0) << "encode leaves the frame untouched on failure";
      }
    }
  }
  EXPECT_GT(cases, 40);  // the table has many bounded signals
}

TEST(Codec, UnknownIdentifiersAreRejected) {
  int unknown = 0;
  for (unsigned id = 0; id <= 0x7FF; ++id) {
    CanFrame f{};
    f.id = static_cast<std::uint16_t>(id);
    f.length = 8;
    const bool known = find_by_function_code(static_cast<std::uint8_t>(id >> 4)) != nullptr;
    ParsedId p{MessageKind::ack, 99};
    const Result r = parse_id(f.id, p);
    if (known) {
      EXPECT_EQ(r, Result::ok);
      EXPECT_EQ(p.node_id, id & 0xF);
      EXPECT_EQ(descriptor(p.kind).function_code, id >> 4);
    } else {
      ++unknown;
      EXPECT_EQ(r, Result::unknown_id) << id;
      EXPECT_EQ(p.node_id, 99) << "untouched";
      EXPECT_EQ(validate(f), Result::unknown_id);
    }
  }
  EXPECT_EQ(unknown, (128 - static_cast<int>(kMessageCount)) * 16);
  for (unsigned id : {0x800U, 0x1234U, 0xFFFFU}) {
    CanFrame f{};
    f.id = static_cast<std::uint16_t>(id);
    f.length = 1;
    EXPECT_EQ(validate(f), Result::unknown_id) << id;
  }
}

TEST(Codec, TypedDecodeOfAnotherMessageIsUnknownId) {
  CanFrame f;
  ASSERT_EQ(encode(Tare{7}, 1, f), Result::ok);
  Zero z{42};
  EXPECT_EQ(decode(f, z), Result::unknown_id);
  EXPECT_EQ(z.sequence, 42);
  Tare t{};
  std::uint8_t node = 0;
  EXPECT_EQ(decode(f, t, &node), Result::ok);
  EXPECT_EQ(t.sequence, 7);
  EXPECT_EQ(node, 1);
}

TEST(Codec, EncodeRejectsNodeIdAbove15) {
  CanFrame f{};
  EXPECT_EQ(encode(Tare{1}, 16, f), Result::out_of_range);
  EXPECT_EQ(encode(Tare{1}, 15, f), Result::ok);
  EXPECT_EQ(f.id, 0x10F);
}

TEST(Codec, BitsOutsideSignalsAreIgnoredAndClearedByReencode) {
  BoardHeartbeat hb;
  hb.node_state = NodeState::operational;
  hb.actuators_enabled = true;
  hb.uptime_ms = 1234;
  CanFrame f;
  ASSERT_EQ(encode(hb, 2, f), Result::ok);
  CanFrame dirty = f;
  put_bits(dirty, 11, 5, 0x1F);  // bits 11..15 are reserved
  BoardHeartbeat back;
  ASSERT_EQ(decode(dirty, back), Result::ok);
  EXPECT_EQ(back.uptime_ms, 1234u);
  CanFrame clean;
  ASSERT_EQ(reencode(dirty, clean), Result::ok);
  EXPECT_EQ(std::memcmp(clean.data, f.data, 8), 0);
}

TEST(Codec, DispatchCallsTheHandlerWithTheTypedMessage) {
  ScaleTelemetry t;
  t.mass_ug = -12345;
  t.stable = true;
  t.sequence = 9;
  t.timestamp_ms = 65535;
  CanFrame f;
  ASSERT_EQ(encode(t, 4, f), Result::ok);
  int calls = 0;
  const Result r = dispatch(f, [&](std::uint8_t node, const auto& m) {
    using M = std::remove_cvref_t<decltype(m)>;
    if constexpr (std::is_same_v<M, ScaleTelemetry>) {
      ++calls;
      EXPECT_EQ(node, 4);
      EXPECT_EQ(m.mass_ug, -12345);
      EXPECT_TRUE(m.stable);
      EXPECT_FALSE(m.overload);
      EXPECT_EQ(m.timestamp_ms, 65535);
    } else {
      ADD_FAILURE() << "wrong type";
    }
  });
  EXPECT_EQ(r, Result::ok);
  EXPECT_EQ(calls, 1);
  f.length = 7;
  calls = 0;
  EXPECT_EQ(dispatch(f, [&](std::uint8_t, const auto&) { ++calls; }), Result::wrong_length);
  EXPECT_EQ(calls, 0);
}

TEST(Codec, MakeIdAndFunctionCodesAreUnique) {
  for (const MessageDescriptor& a : kMessages)
    for (const MessageDescriptor& b : kMessages)
      if (&a != &b) {
        EXPECT_NE(a.function_code, b.function_code);
      }
  EXPECT_EQ(make_id(MessageKind::emergency, 1), 0x011);
  EXPECT_EQ(make_id(MessageKind::clear_faults, 15), 0x1BF);
}

}  // namespace
}  // namespace granular::protocol
