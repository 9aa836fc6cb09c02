#include "granular/server/cell_stop.hpp"

namespace granular::server {

void AbortAtSafePoint::request(const std::string& /*why*/) {
  pending_.store(true);
}

void AbortAtSafePoint::check() {
  if (pending_.load()) throw StopRequested("stopped by the operator (POST /api/v1/stop)");
}

void AbortAtSafePoint::make_safe(supervisor::CellPorts ports) {
  if (ports.scale) ports.scale->stop_vibration();
  pending_.store(false);
}

}  // namespace granular::server
