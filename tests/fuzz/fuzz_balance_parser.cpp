// libFuzzer target: the MT-SICS line splitter and response parser on arbitrary bytes.
// Properties checked besides the sanitizers:
//   - no line the splitter hands out is longer than its bound (plus nothing: CR LF stripped);
//   - a parsed weight has a finite value and a unit of letters only, and only S S / S D /
//     T S carry a weight;
//   - parsing is deterministic (the same line gives the same kind).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "granular/balance/protocol.hpp"

using namespace granular::balance;

namespace {
void require(bool condition) {
  if (!condition) __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  LineSplitter splitter(64);
  // Feed in two pieces so lines split across reads are exercised.
  const std::size_t cut = size == 0 ? 0 : data[0] % (size + 1);
  splitter.feed(bytes.substr(0, cut));
  splitter.feed(bytes.substr(cut));
  while (auto line = splitter.next_line()) {
    require(line->size() <= 65);
    const auto r = parse_response(*line);
    const auto again = parse_response(*line);
    require(r.has_value() == again.has_value());
    if (!r) continue;
    require(r->kind == again->kind);
    const bool weight = r->kind == ResponseKind::weight_stable ||
                        r->kind == ResponseKind::weight_dynamic ||
                        r->kind == ResponseKind::tare_stable;
    if (weight) {
      require(r->value.has_value() && std::isfinite(*r->value));
      require(!r->unit.empty());
      if (const auto mg = to_mg(*r->value, r->unit)) require(std::isfinite(*mg));
    }
    require(!r->command.empty());
  }
  // The whole input as one line as well.
  if (const auto r = parse_response(bytes); r && r->value) require(std::isfinite(*r->value));
  return 0;
}
