#include "granular/eval/seed_streams.hpp"

#include <fmt/format.h>

#include "granular/common/errors.hpp"

namespace granular::eval {

const char* to_string(SeedStream s) {
  switch (s) {
    case SeedStream::training:
      return "training";
    case SeedStream::tuning:
      return "tuning";
    case SeedStream::paper:
      return "paper";
    case SeedStream::random:
      return "random";
    case SeedStream::heldout:
      return "heldout";
    case SeedStream::thin:
      return "thin";
    case SeedStream::small:
      return "small";
    case SeedStream::transfer:
      return "transfer";
  }
  return "?";
}

std::uint64_t world_seed(SeedStream stream, std::uint64_t stream_seed, std::uint64_t index) {
  if (stream_seed > kMaxStreamSeed)
    throw UsageError(fmt::format("{} seed {}: must be at most {}", to_string(stream), stream_seed,
                                 kMaxStreamSeed));
  if (index > kMaxStreamIndex)
    throw UsageError(
        fmt::format("{} world {}: must be at most {}", to_string(stream), index, kMaxStreamIndex));
  return (static_cast<std::uint64_t>(stream) << 56) | (stream_seed << 24) | index;
}

}  // namespace granular::eval
