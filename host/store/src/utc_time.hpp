#pragma once
// The store's wall-clock dates (internal). For the records only: no control decision
// depends on them, so they come from the calendar clock, not from the cell's Clock.
#include <ctime>
#include <string>

namespace granular::store::detail {

/// Now as ISO 8601 UTC, to the second: "2026-12-20T23:17:50Z".
inline std::string utc_now_iso() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace granular::store::detail
