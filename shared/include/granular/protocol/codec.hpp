#pragma once
// Encoding and decoding of the messages, derived from the table in descriptors.hpp.
//
//   CanFrame f;
//   if (encode(ScaleTelemetry{...}, node_id, f) == Result::ok) bus.send(f);
//
//   dispatch(frame, [&](std::uint8_t node_id, const auto& msg) { handle(node_id, msg); });
//
// Every function is total: any frame (any id, any length, any bytes) yields a Result, and a
// rejected frame leaves the output untouched. No heap, no exceptions; O(signals) time;
// reentrant (no state), so safe from an interrupt handler. Freestanding.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <tuple>
#include <type_traits>
#include <utility>

#include "granular/protocol/can_frame.hpp"
#include "granular/protocol/descriptors.hpp"
#include "granular/protocol/messages.hpp"

namespace granular::protocol {

/// Most signals any message has.
inline constexpr std::size_t kMaxSignals = 8;

/// CAN identifier of `kind` for board `node_id`. Precondition: node_id <= kMaxNodeId
/// (higher bits are masked off).
[[nodiscard]] constexpr std::uint16_t make_id(MessageKind kind, std::uint8_t node_id) {
  return static_cast<std::uint16_t>((descriptor(kind).function_code << kNodeIdBits) |
                                    (node_id & kMaxNodeId));
}

struct ParsedId {
  MessageKind kind;
  std::uint8_t node_id;
};

/// Splits an identifier into message kind and node id. Result::unknown_id if the id exceeds
/// 11 bits or its function code is no message (out is then unchanged).
[[nodiscard]] Result parse_id(std::uint16_t id, ParsedId& out);

/// The descriptor with this function code, or null.
[[nodiscard]] const MessageDescriptor* find_by_function_code(std::uint8_t function_code);

/// Packs raw signal values (raw[i] for signal i of `d`) into `out` with id
/// make_id(d.kind, node_id) and length d.length. Result::out_of_range (out unchanged) if
/// node_id > kMaxNodeId or a raw value lies outside its signal's [min_raw, max_raw].
[[nodiscard]] Result encode_raw(const MessageDescriptor& d, std::uint8_t node_id,
                                const std::int64_t* raw, CanFrame& out);

/// Unpacks `frame` as message `d`: Result::unknown_id if the frame's id is not d's message
/// (any node), Result::wrong_length if frame.length != d.length, Result::out_of_range if
/// a signal's raw value lies outside its range. On ok, raw[i] holds signal i and node_id
/// the sender's/addressee's node id; otherwise raw and node_id are unchanged.
[[nodiscard]] Result decode_raw(const MessageDescriptor& d, const CanFrame& frame,
                                std::int64_t* raw, std::uint8_t& node_id);

/// Checks a frame without decoding it into a type: the Result decode() would return.
[[nodiscard]] Result validate(const CanFrame& frame);

/// Decodes any frame of the protocol into its typed message and encodes that again into
/// `out`: the canonical form of the frame (bits outside signals cleared, bytes past the
/// length zero). Returns the decode Result; `out` is unchanged unless ok.
[[nodiscard]] Result reencode(const CanFrame& frame, CanFrame& out);

namespace detail {
template <typename T>
constexpr bool type_holds(std::int64_t lo, std::int64_t hi) {
  if constexpr (std::is_same_v<T, bool>) {
    return lo >= 0 && hi <= 1;
  } else if constexpr (std::is_enum_v<T>) {
    using U = std::underlying_type_t<T>;
    return lo >= static_cast<std::int64_t>(std::numeric_limits<U>::min()) &&
           hi <= static_cast<std::int64_t>(std::numeric_limits<U>::max());
  } else {
    return lo >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
           hi <= static_cast<std::int64_t>(std::numeric_limits<T>::max());
  }
}

template <typename M, std::size_t I>
using field_type = std::remove_cvref_t<decltype(std::declval<M&>().*std::get<I>(M::fields()))>;

template <typename M, std::size_t... I>
constexpr bool fields_match(std::index_sequence<I...>) {
  constexpr const MessageDescriptor& d = descriptor(M::kKind);
  return sizeof...(I) == d.signal_count &&
         (type_holds<field_type<M, I>>(d.signals[I].min_raw, d.signals[I].max_raw) && ...);
}

/// True when M's fields correspond one to one to its descriptor's signals and each field's
/// type can hold its signal's raw range.
template <typename M>
constexpr bool fields_match() {
  constexpr std::size_t n = std::tuple_size_v<decltype(M::fields())>;
  static_assert(n <= kMaxSignals);
  return fields_match<M>(std::make_index_sequence<n>{});
}

template <typename T>
constexpr std::int64_t to_raw(T v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? 1 : 0;
  } else if constexpr (std::is_enum_v<T>) {
    return static_cast<std::int64_t>(static_cast<std::underlying_type_t<T>>(v));
  } else {
    return static_cast<std::int64_t>(v);
  }
}

/// Precondition: raw is within the range fields_match() proved T can hold.
template <typename T>
constexpr T from_raw(std::int64_t raw) {
  if constexpr (std::is_same_v<T, bool>) {
    return raw != 0;
  } else if constexpr (std::is_enum_v<T>) {
    return static_cast<T>(static_cast<std::underlying_type_t<T>>(raw));
  } else {
    return static_cast<T>(raw);
  }
}
}  // namespace detail

/// Encodes `m` for board `node_id` into `out`. Result::out_of_range (out unchanged) if
/// node_id > kMaxNodeId or a field lies outside its signal's range (e.g. duty_pct 0 or 101,
/// an enum value not defined).
template <typename M>
[[nodiscard]] Result encode(const M& m, std::uint8_t node_id, CanFrame& out) {
  static_assert(detail::fields_match<M>(), "fields() disagree with the message descriptor");
  std::int64_t raw[kMaxSignals] = {};
  std::apply(
      [&](auto... member) {
        std::size_t i = 0;
        ((raw[i++] = detail::to_raw(m.*member)), ...);
      },
      M::fields());
  return encode_raw(descriptor(M::kKind), node_id, raw, out);
}

/// Decodes `frame` as M. Result::unknown_id if the frame is not an M (wrong function code
/// or id beyond 11 bits), Result::wrong_length, Result::out_of_range; `out` (and *node_id)
/// unchanged unless ok. node_id, if given, receives the node id in the identifier.
template <typename M>
[[nodiscard]] Result decode(const CanFrame& frame, M& out, std::uint8_t* node_id = nullptr) {
  static_assert(detail::fields_match<M>(), "fields() disagree with the message descriptor");
  std::int64_t raw[kMaxSignals] = {};
  std::uint8_t node = 0;
  const Result r = decode_raw(descriptor(M::kKind), frame, raw, node);
  if (r != Result::ok) return r;
  std::apply(
      [&](auto... member) {
        std::size_t i = 0;
        ((out.*member = detail::from_raw<std::remove_cvref_t<decltype(out.*member)>>(raw[i++])),
         ...);
      },
      M::fields());
  if (node_id != nullptr) *node_id = node;
  return Result::ok;
}

/// Decodes any frame of the protocol and calls handler(node_id, const M& message) with the
/// typed message (handler must accept every message type: a generic lambda, or overloads
/// plus a catch-all). Returns the decode Result; the handler runs only on Result::ok.
template <typename Handler>
[[nodiscard]] Result dispatch(const CanFrame& frame, Handler&& handler) {
  ParsedId id{};
  Result r = parse_id(frame.id, id);
  if (r != Result::ok) return r;
  with_message_type(id.kind, [&](auto tag) {
    using M = decltype(tag);
    M message{};
    std::uint8_t node = 0;
    r = decode(frame, message, &node);
    if (r == Result::ok) handler(node, static_cast<const M&>(message));
  });
  return r;
}

/// The Ack a board sends for a command of kind `command` with `sequence`.
[[nodiscard]] constexpr Ack make_ack(MessageKind command, std::uint8_t sequence, Result result,
                                     std::int32_t detail = 0) {
  Ack a;
  a.command = descriptor(command).function_code;
  a.sequence = sequence;
  a.result = result;
  a.detail = detail;
  return a;
}

// Every typed message agrees with its descriptor (field count and field ranges).
static_assert(detail::fields_match<Emergency>() && detail::fields_match<BoardHeartbeat>() &&
              detail::fields_match<Ack>() && detail::fields_match<ScaleTelemetry>() &&
              detail::fields_match<ScaleSettled>() && detail::fields_match<RawSamplesHeader>() &&
              detail::fields_match<RawSamplesData>() && detail::fields_match<Identity>() &&
              detail::fields_match<FilterConfig>() && detail::fields_match<FaultStatus>() &&
              detail::fields_match<HostHeartbeat>() && detail::fields_match<VibrateStop>() &&
              detail::fields_match<Tare>() && detail::fields_match<Zero>() &&
              detail::fields_match<Calibrate>() && detail::fields_match<VibratePulseTrain>() &&
              detail::fields_match<VibrateTap>() && detail::fields_match<VibrateContinuous>() &&
              detail::fields_match<FilterConfigSet>() && detail::fields_match<FilterConfigGet>() &&
              detail::fields_match<RawSamplesRequest>() &&
              detail::fields_match<IdentityRequest>() &&
              detail::fields_match<FaultStatusRequest>() && detail::fields_match<ClearFaults>() &&
              detail::fields_match<CalibrationInfo>() && detail::fields_match<PanDynamicsSet>() &&
              detail::fields_match<CalibrationDateSet>() &&
              detail::fields_match<CalibrationInfoRequest>());

}  // namespace granular::protocol
