#pragma once
// The world seeds of the evaluation, drawn from separate streams so that no world is both
// learned from and measured on. A world seed packs
//
//   bits 56-63  the stream (training, tuning, paper, random, heldout, thin, small, transfer)
//   bits 44-55  the replicate (`granular bench --seeds K`: replicate k of a request)
//   bits 24-43  the stream's own seed (`random:N:SEED`, `--train-seed`)
//   bits  0-23  the index within it (training cycle, request)
//
// so seeds of different streams, replicates, stream seeds or indices never coincide
// (tests/eval/test_seed_streams.cpp checks it on the suites the bench uses). Seeds of a CSV
// suite are the file's own; they are not in any stream.
#include <cstdint>
#include <string>

namespace granular::eval {

enum class SeedStream : std::uint8_t {
  training = 1,  ///< the training cycles that fill a fresh store
  tuning = 2,    ///< worlds for tuning the baselines (`tuning:N`); never measured on
  paper = 3,     ///< the paper suite
  random = 4,    ///< `random:N[:SEED]`: development and CI runs
  heldout = 5,   ///< `heldout:N`: used by no test and no tuning, only by the held-out bench
  thin = 6,      ///< `thin:N[:SEED]`: thin sources (the edge case the pile is built for)
  small = 7,     ///< `small:N[:SEED]`: small targets (5-20 mg)
  transfer = 8,  ///< `transfer:N`: the requests each held-out material is measured on
};

[[nodiscard]] const char* to_string(SeedStream s);

inline constexpr std::uint64_t kMaxStreamSeed = (1ULL << 20) - 1;
inline constexpr std::uint64_t kMaxStreamIndex = (1ULL << 24) - 1;
inline constexpr std::uint64_t kMaxReplicate = (1ULL << 12) - 1;
/// Added to a request's seed for each further replicate (`--seeds`).
inline constexpr std::uint64_t kReplicateStride = 1ULL << 44;

/// The seed of world `index` of `stream` with the stream's own seed `stream_seed`.
/// Throws granular::UsageError when stream_seed or index is out of its field's range.
[[nodiscard]] std::uint64_t world_seed(SeedStream stream, std::uint64_t stream_seed,
                                       std::uint64_t index);

}  // namespace granular::eval
