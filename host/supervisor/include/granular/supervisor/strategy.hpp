#pragma once
#include <string>

namespace granular::supervisor {

/// How a dispense decides.
///   gpr:      the paper's method (GPR inverse for the pile score and the bulk pour, chosen
///             by expected time, then fine tuning);
///   baseline: the paper's benchmark (section 8.3): the same perception and scooping path,
///             pile building until the score stops improving, then only closed-loop shaking;
///   oracle:   the gpr decisions taken on the world's true state (simulated cell only): no
///             scale waits before a decision; a lower bound on time.
enum class Strategy { gpr, baseline, oracle };

[[nodiscard]] const char* to_string(Strategy s);
/// Throws granular::UsageError naming the accepted values.
[[nodiscard]] Strategy strategy_from_string(const std::string& name);

}  // namespace granular::supervisor
