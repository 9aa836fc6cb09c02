#include "granular/supervisor/session.hpp"

#include <fmt/format.h>

#include "granular/common/errors.hpp"

namespace granular::supervisor {

void CellSession::select_target(int position) {
  if (position != 0)
    throw UsageError(fmt::format("target position {}: cell {} has one target position (0)",
                                 position, config().name));
}

}  // namespace granular::supervisor
