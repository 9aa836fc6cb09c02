#pragma once
// Bench suites: the dispensing requests `granular bench` runs.
//
// A suite is a list of requests (target mass, source container mass, world seed). It comes
// from a CSV file with the header `target_mg,container_mg,seed` (columns in any order, extra
// columns ignored, blank lines and lines starting with '#' skipped), from the paper's
// Table 3 (`paper`), or is drawn at random: `random:N[:SEED]` (development and CI runs),
// `heldout:N` (the held-out suite: a seed stream no test and no tuning uses) and
// `tuning:N[:SEED]` (worlds for tuning the baselines), `thin:N[:SEED]` (thin sources) and
// `small:N[:SEED]` (small targets). Each has its own seed stream (seed_streams.hpp), as do the
// training cycles.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace granular::eval {

struct BenchRequest {
  int index = 0;              ///< 1-based position in the suite ("case" of Table 3)
  double target_mg = 0.0;     ///< mass to dispense
  double container_mg = 0.0;  ///< material in the source container at the start
  std::uint64_t seed = 1;     ///< the simulated world's seed
};

/// The ten requests of the paper's Table 3 (Kang et al., section 8.2: targets and container
/// masses), world seeds 1..10 of the paper stream.
[[nodiscard]] std::vector<BenchRequest> paper_suite();

/// The paper's measured results for the paper suite, same order as paper_suite().
struct PaperResult {
  double result_mg, t_o_s, t_p_s, t_s_s, t_d_s;
};
[[nodiscard]] const std::vector<PaperResult>& paper_results();

/// `n` requests drawn with `seed`: targets uniform 20-200 mg, containers uniform
/// 1000-3000 mg, and one in five a regular case (container 3000-3500 mg); world seeds from the
/// random stream. Reproducible. Throws granular::UsageError unless 1 <= n <= 100000 and the
/// seed is within the stream's range.
[[nodiscard]] std::vector<BenchRequest> random_suite(int n, std::uint64_t seed);
/// The held-out suite: `n` requests drawn as random_suite draws them, from the held-out
/// stream. Used by no test and no tuning.
[[nodiscard]] std::vector<BenchRequest> heldout_suite(int n);
/// `n` requests drawn as random_suite draws them, from the tuning stream (the baseline's
/// threshold sweep).
[[nodiscard]] std::vector<BenchRequest> tuning_suite(int n, std::uint64_t seed);

/// The thin-source suite: `n` requests with targets uniform 100-200 mg from sources uniform
/// 1000-1400 mg (every one an edge case: the material spread thin, a pile to build), world
/// seeds from the thin stream. Reproducible; throws granular::UsageError as random_suite.
[[nodiscard]] std::vector<BenchRequest> thin_suite(int n, std::uint64_t seed);
/// The small-target suite: `n` requests with targets uniform 5-20 mg from sources drawn as
/// random_suite draws them (1000-3000 mg, one in five 3000-3500 mg), world seeds from the
/// small stream. Reproducible; throws granular::UsageError as random_suite.
[[nodiscard]] std::vector<BenchRequest> small_suite(int n, std::uint64_t seed);
/// The transfer bench's requests (`granular bench --suite transfer:N`): `n` requests drawn
/// as random_suite draws them, world seeds from the transfer stream; every held-out
/// material is measured on the same ones. Throws granular::UsageError as random_suite.
[[nodiscard]] std::vector<BenchRequest> transfer_suite(int n);
/// The N of a suite named "PREFIXN" (the queue and transfer benches: "queue:20"), 1..max_n;
/// nullopt if `suite` does not start with `prefix`. Throws UsageError naming the suite for a
/// bad N.
[[nodiscard]] std::optional<int> counted_suite(const std::string& suite, const std::string& prefix,
                                               int max_n);
/// Parses suite CSV text. `origin` names the file in messages. Throws granular::UsageError
/// naming the file, line and column: missing header column, a value that is not a number,
/// not finite, not > 0, a seed that is not a non-negative integer, a row with too few
/// fields, or no request at all.
[[nodiscard]] std::vector<BenchRequest> parse_suite_csv(const std::string& text,
                                                        const std::string& origin);

/// `paper`, `random:N[:SEED]`, `heldout:N`, `tuning:N[:SEED]`, `thin:N[:SEED]`,
/// `small:N[:SEED]` or the path of a CSV file. Throws granular::UsageError for a file that cannot
/// be read or parsed, or a malformed random spec.
[[nodiscard]] std::vector<BenchRequest> load_suite(const std::string& spec);

/// The suite as CSV (header target_mg,container_mg,seed); parse_suite_csv reads it back.
[[nodiscard]] std::string to_csv(const std::vector<BenchRequest>& suite);

}  // namespace granular::eval
