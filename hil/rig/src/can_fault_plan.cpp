#include "granular/rig/can_fault_plan.hpp"

#include <CLI/CLI.hpp>

#include <cmath>
#include <sstream>

#include "granular/common/errors.hpp"

namespace granular::rig {
namespace {

std::string number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

void probability(const char* option, double p) {
  if (!(p >= 0.0 && p <= 1.0)) {
    throw UsageError(std::string(option) + " must be a probability in [0, 1], not " + number(p));
  }
}

}  // namespace

bool CanFaultPlan::any() const {
  return drop > 0 || truncate > 0 || duplicate > 0 || delay > 0 || bus_off_at_s.has_value();
}

void CanFaultPlan::validate() const {
  probability("--can-drop", drop);
  probability("--can-truncate", truncate);
  probability("--can-duplicate", duplicate);
  probability("--can-delay", delay);
  if (!(delay_ms >= 0.0 && delay_ms <= 10000.0)) {
    throw UsageError("--can-delay-ms must be in [0, 10000] ms, not " + number(delay_ms));
  }
  if (delay > 0 && delay_ms <= 0)
    throw UsageError("--can-delay needs --can-delay-ms (the longest hold)");
  if (delay_ms > 0 && delay <= 0)
    throw UsageError("--can-delay-ms needs --can-delay (the fraction of frames held)");
  if (bus_off_at_s && !(*bus_off_at_s >= 0.0 && *bus_off_at_s <= 86400.0)) {
    throw UsageError("--can-bus-off-at-s must be in [0, 86400] s, not " + number(*bus_off_at_s));
  }
  if (!(bus_off_s > 0.0 && bus_off_s <= 60.0)) {
    throw UsageError("--can-bus-off-s must be in (0, 60] s, not " + number(bus_off_s));
  }
}

std::vector<std::string> CanFaultPlan::to_args() const {
  std::vector<std::string> a;
  auto add = [&](const char* option, double v) { a.insert(a.end(), {option, number(v)}); };
  if (drop > 0) add("--can-drop", drop);
  if (truncate > 0) add("--can-truncate", truncate);
  if (duplicate > 0) add("--can-duplicate", duplicate);
  if (delay > 0) {
    add("--can-delay", delay);
    add("--can-delay-ms", delay_ms);
  }
  if (bus_off_at_s) {
    add("--can-bus-off-at-s", *bus_off_at_s);
    add("--can-bus-off-s", bus_off_s);
  }
  if (!a.empty()) a.insert(a.end(), {"--can-fault-seed", std::to_string(seed)});
  return a;
}

void add_can_fault_options(CLI::App& app, CanFaultPlan& plan) {
  const char* group = "CAN faults (between host and MCU; counted in the MCU's log)";
  app.add_option(
         "--can-drop", plan.drop,
         "Probability that a frame (either direction) is lost; a frame corrupted on the wire "
         "fails CAN's CRC and is lost the same way")
      ->group(group);
  app.add_option("--can-truncate", plan.truncate,
                 "Probability that a frame arrives with a shorter data length (malformed)")
      ->group(group);
  app.add_option("--can-duplicate", plan.duplicate, "Probability that a frame arrives twice")
      ->group(group);
  app.add_option(
         "--can-delay", plan.delay,
         "Probability that a frame is held up to --can-delay-ms (later frames wait behind it)")
      ->group(group);
  app.add_option("--can-delay-ms", plan.delay_ms,
                 "Longest hold of a delayed frame, ms (needs --can-delay)")
      ->group(group);
  app.add_option("--can-bus-off-at-s", plan.bus_off_at_s,
                 "The board's controller goes bus-off this many seconds after the MCU serves")
      ->group(group);
  app.add_option("--can-bus-off-s", plan.bus_off_s,
                 "How long that bus-off lasts (the bus stays disturbed), s; default 1")
      ->group(group);
  app.add_option("--can-fault-seed", plan.seed, "Seed of the fault draws; default 1")->group(group);
}

}  // namespace granular::rig
