// libFuzzer target: the protocol decoder on arbitrary frames.
// Input bytes: [id lo, id hi, length, data...]; the id and length are NOT clamped (a
// transport bug could deliver anything), the data is zero-padded to 8 bytes.
// Properties checked besides the sanitizers:
//   - validate(), dispatch() and reencode() agree on the Result;
//   - a frame that decodes re-encodes, and its canonical form decodes to itself;
//   - every decoded raw signal lies inside its declared range.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "granular/protocol/protocol.hpp"

using namespace granular::protocol;

namespace {
void require(bool condition) {
  if (!condition) __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 3) return 0;
  CanFrame frame{};
  frame.id = static_cast<std::uint16_t>(data[0] | (data[1] << 8));
  frame.length = data[2];
  const std::size_t n = size - 3 < kMaxDataLength ? size - 3 : kMaxDataLength;
  std::memcpy(frame.data, data + 3, n);

  const Result checked = validate(frame);
  int calls = 0;
  const Result dispatched = dispatch(frame, [&](std::uint8_t node, const auto& message) {
    ++calls;
    require(node <= kMaxNodeId);
    CanFrame out{};
    require(encode(message, node, out) == Result::ok);
  });
  require(checked == dispatched);
  require((calls == 1) == (checked == Result::ok));

  CanFrame canonical{};
  const Result re = reencode(frame, canonical);
  require(re == checked);
  if (re == Result::ok) {
    require(canonical.id == frame.id && canonical.length == frame.length);
    CanFrame twice{};
    require(reencode(canonical, twice) == Result::ok);
    require(std::memcmp(twice.data, canonical.data, kMaxDataLength) == 0);

    ParsedId id{};
    require(parse_id(frame.id, id) == Result::ok);
    const MessageDescriptor& d = descriptor(id.kind);
    std::int64_t raw[kMaxSignals] = {};
    std::uint8_t node = 0;
    require(decode_raw(d, frame, raw, node) == Result::ok);
    for (std::size_t i = 0; i < d.signal_count; ++i)
      require(raw[i] >= d.signals[i].min_raw && raw[i] <= d.signals[i].max_raw);
  }
  return 0;
}
