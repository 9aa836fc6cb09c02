#include "granular/supervisor/session.hpp"

#include <fmt/format.h>

#include "granular/common/errors.hpp"

namespace granular::supervisor {

void CellSession::select_target(int position) {
  if (position != 0)
    throw UsageError(fmt::format("target position {}: cell {} has one target position (0)",
                                 position, config().name));
}

namespace {
std::string scoop_model_names(const CellBackends& backends) {
  std::string names;
  for (const auto& [name, make] : backends.scoop_models)
    names += (names.empty() ? "" : ", ") + name;
  return names;
}
}  // namespace

CellBackends with_scoop_model(CellBackends backends, const std::string& name) {
  if (name.empty()) return backends;
  for (const auto& [choice, make] : backends.scoop_models) {
    if (choice != name) continue;
    backends.make_models = make;
    return backends;
  }
  throw UsageError(fmt::format(
      "--scoop-model: '{}' (this build offers: {})", name,
      backends.scoop_models.empty() ? std::string("none") : scoop_model_names(backends)));
}

std::string scoop_model_help(const CellBackends& backends) {
  if (backends.scoop_models.empty()) return "The scoop model (this build offers none to choose)";
  return fmt::format(
      "The scoop model: {} (default {}); paper: the paper's inputs (pile score, source mass), "
      "seen: those and what the mass map shows under the planned path (host/adapters/README.md)",
      scoop_model_names(backends), backends.scoop_models.front().first);
}

}  // namespace granular::supervisor
