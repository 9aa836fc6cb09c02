#pragma once
#include <string>
#include <vector>

namespace granular::supervisor {

/// How a dispense decides. Every strategy uses the same perception, the same pile strokes,
/// the same scoop tool paths, the same bulk-pour motion and the same closed-loop shaking;
/// they differ only in what decides how far to build the pile and whether to bulk-pour.
///   gpr:               the paper's method: the scoop model's inverse gives the pile score,
///                      the pour model's inverse the bulk pour (both chosen by expected time),
///                      then fine tuning by shaking;
///   baseline:          the paper's benchmark (section 8.3): no model; in an edge case the pile
///                      is built up to a fixed score threshold (SupervisorSettings::
///                      baseline_pile_score, chosen by a sweep on training worlds), one scoop,
///                      then only closed-loop shaking;
///   baseline-saturate: a labelled variant of the baseline: piles are built until the score
///                      stops improving, then only shaking;
///   gpr-no-pour:       the ablation of the bulk pour: gpr's scoop plan, then shaking only;
///   oracle:            the gpr decisions taken on the world's true state (simulated cell only:
///                      it reads the true source and in-scoop masses, so it never waits for the
///                      scale before a decision) with the same motions; a reference for how much
///                      the scale's waits and the models' errors cost, not a bound gpr cannot beat
///                      (the models' online updates and the shakes' randomness differ per run).
enum class Strategy { gpr, baseline, baseline_saturate, gpr_no_pour, oracle };

[[nodiscard]] const char* to_string(Strategy s);
/// Throws granular::UsageError naming the accepted values.
[[nodiscard]] Strategy strategy_from_string(const std::string& name);
/// Every strategy, in the order above.
[[nodiscard]] const std::vector<Strategy>& all_strategies();

/// The strategy needs the scoop and pour models (gpr, gpr-no-pour, oracle).
[[nodiscard]] bool uses_models(Strategy s);
/// The strategy may bulk-pour before shaking (gpr, oracle).
[[nodiscard]] bool bulk_pours(Strategy s);
/// The strategy reads the world's truth (oracle): it needs the simulated cell's truth probe.
[[nodiscard]] bool reads_truth(Strategy s);
/// A comparison strategy of the method (baseline, baseline-saturate, gpr-no-pour): the bench
/// reports gpr's improvement against each.
[[nodiscard]] bool is_comparison(Strategy s);

}  // namespace granular::supervisor
