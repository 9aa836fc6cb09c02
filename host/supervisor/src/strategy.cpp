#include "granular/supervisor/strategy.hpp"

#include <algorithm>

#include "granular/common/errors.hpp"

namespace granular::supervisor {

const char* to_string(Strategy s) {
  switch (s) {
    case Strategy::gpr:
      return "gpr";
    case Strategy::baseline:
      return "baseline";
    case Strategy::baseline_saturate:
      return "baseline-saturate";
    case Strategy::gpr_no_pour:
      return "gpr-no-pour";
    case Strategy::oracle:
      return "oracle";
  }
  return "?";
}

const std::vector<Strategy>& all_strategies() {
  static const std::vector<Strategy> all{Strategy::gpr, Strategy::baseline,
                                         Strategy::baseline_saturate, Strategy::gpr_no_pour,
                                         Strategy::oracle};
  return all;
}

Strategy strategy_from_string(const std::string& name) {
  const auto& all = all_strategies();
  const auto it =
      std::find_if(all.begin(), all.end(), [&](Strategy s) { return name == to_string(s); });
  if (it != all.end()) return *it;
  throw UsageError("unknown strategy '" + name +
                   "' (expected gpr, baseline, baseline-saturate, gpr-no-pour or oracle)");
}

bool uses_models(Strategy s) {
  return s == Strategy::gpr || s == Strategy::gpr_no_pour || s == Strategy::oracle;
}

bool bulk_pours(Strategy s) {
  return s == Strategy::gpr || s == Strategy::oracle;
}

bool reads_truth(Strategy s) {
  return s == Strategy::oracle;
}

bool is_comparison(Strategy s) {
  return s == Strategy::baseline || s == Strategy::baseline_saturate || s == Strategy::gpr_no_pour;
}

}  // namespace granular::supervisor
