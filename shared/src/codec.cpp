#include "granular/protocol/codec.hpp"

namespace granular::protocol {
namespace {

constexpr std::uint64_t low_bits(unsigned n) {
  return (std::uint64_t{1} << n) - 1U;
}

std::uint64_t frame_bits(const CanFrame& f) {
  std::uint64_t v = 0;
  for (unsigned i = 0; i < kMaxDataLength; ++i) v |= std::uint64_t{f.data[i]} << (8U * i);
  return v;
}

std::int64_t extract(std::uint64_t bits, const SignalDescriptor& s) {
  const std::uint64_t field = (bits >> s.start_bit) & low_bits(s.bit_length);
  if (s.is_signed && ((field >> (s.bit_length - 1U)) & 1U) != 0U) {
    // Sign-extend without shifting negative values: field - 2^len.
    return static_cast<std::int64_t>(field) - static_cast<std::int64_t>(low_bits(s.bit_length)) - 1;
  }
  return static_cast<std::int64_t>(field);
}

bool in_range(std::int64_t raw, const SignalDescriptor& s) {
  return raw >= s.min_raw && raw <= s.max_raw;
}

}  // namespace

const MessageDescriptor* find_by_function_code(std::uint8_t function_code) {
  for (const MessageDescriptor& d : kMessages)
    if (d.function_code == function_code) return &d;
  return nullptr;
}

Result parse_id(std::uint16_t id, ParsedId& out) {
  if (id > kMaxStandardId) return Result::unknown_id;
  const MessageDescriptor* d = find_by_function_code(static_cast<std::uint8_t>(id >> kNodeIdBits));
  if (d == nullptr) return Result::unknown_id;
  out.kind = d->kind;
  out.node_id = static_cast<std::uint8_t>(id & kMaxNodeId);
  return Result::ok;
}

Result encode_raw(const MessageDescriptor& d, std::uint8_t node_id, const std::int64_t* raw,
                  CanFrame& out) {
  if (node_id > kMaxNodeId) return Result::out_of_range;
  std::uint64_t bits = 0;
  for (std::size_t i = 0; i < d.signal_count; ++i) {
    const SignalDescriptor& s = d.signals[i];
    if (!in_range(raw[i], s)) return Result::out_of_range;
    // Two's complement of the raw value, truncated to the signal's width.
    const std::uint64_t field = static_cast<std::uint64_t>(raw[i]) & low_bits(s.bit_length);
    bits |= field << s.start_bit;
  }
  CanFrame f{};
  f.id = make_id(d.kind, node_id);
  f.length = d.length;
  for (unsigned i = 0; i < d.length; ++i) f.data[i] = static_cast<std::uint8_t>(bits >> (8U * i));
  out = f;
  return Result::ok;
}

Result decode_raw(const MessageDescriptor& d, const CanFrame& frame, std::int64_t* raw,
                  std::uint8_t& node_id) {
  if (frame.id > kMaxStandardId || (frame.id >> kNodeIdBits) != d.function_code)
    return Result::unknown_id;
  if (frame.length != d.length) return Result::wrong_length;
  const std::uint64_t bits = frame_bits(frame);
  std::int64_t values[kMaxSignals] = {};
  for (std::size_t i = 0; i < d.signal_count && i < kMaxSignals; ++i) {
    values[i] = extract(bits, d.signals[i]);
    if (!in_range(values[i], d.signals[i])) return Result::out_of_range;
  }
  for (std::size_t i = 0; i < d.signal_count && i < kMaxSignals; ++i) raw[i] = values[i];
  node_id = static_cast<std::uint8_t>(frame.id & kMaxNodeId);
  return Result::ok;
}

Result validate(const CanFrame& frame) {
  ParsedId id{};
  const Result r = parse_id(frame.id, id);
  if (r != Result::ok) return r;
  std::int64_t raw[kMaxSignals] = {};
  std::uint8_t node = 0;
  return decode_raw(descriptor(id.kind), frame, raw, node);
}

Result reencode(const CanFrame& frame, CanFrame& out) {
  Result encoded = Result::ok;
  const Result decoded = dispatch(frame, [&](std::uint8_t node_id, const auto& message) {
    encoded = encode(message, node_id, out);
  });
  return decoded != Result::ok ? decoded : encoded;
}

}  // namespace granular::protocol
