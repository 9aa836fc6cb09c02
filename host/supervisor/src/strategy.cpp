#include "granular/supervisor/strategy.hpp"

#include "granular/common/errors.hpp"

namespace granular::supervisor {

const char* to_string(Strategy s) {
  switch (s) {
    case Strategy::gpr:
      return "gpr";
    case Strategy::baseline:
      return "baseline";
    case Strategy::oracle:
      return "oracle";
  }
  return "?";
}

Strategy strategy_from_string(const std::string& name) {
  if (name == "gpr") return Strategy::gpr;
  if (name == "baseline") return Strategy::baseline;
  if (name == "oracle") return Strategy::oracle;
  throw UsageError("unknown strategy '" + name + "' (expected gpr, baseline or oracle)");
}

}  // namespace granular::supervisor
