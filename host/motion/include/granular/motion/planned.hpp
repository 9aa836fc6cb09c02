#pragma once
// Planning results. A try_* planning function returns Planned<T>: the plan, or a
// PlanFailure saying why there is none. Searches over candidates (slower replays, other
// pitches, yaw offsets, reaches, turned paths, nudged IK samples) test the result and go
// on to the next candidate; exceptions stay at the boundaries: the throwing functions
// (Primitives::scoop(), TrajectoryPlanner::tool_path(), Irb120::inverse(), ...) are thin
// wrappers that throw the failure, for the CLI and for the robot port, which reports
// PlanningRefused.
//
// C++20 has no std::expected; this is the small part of it the planner needs.
#include <string>
#include <utility>
#include <variant>

namespace granular::motion {

/// Why a motion cannot be planned.
enum class PlanFailureKind {
  kUnreachable,          ///< a pose out of the arm's reach (or not finite)
  kSingular,             ///< only wrist- or shoulder-singular solutions
  kOutsideLimits,        ///< solutions or samples only outside the joint position limits
  kConfigurationSwitch,  ///< the inverse kinematics switched configuration along a path
  kRateLimit,            ///< reachable, but breaks the rate limits at its timing: a slower
                         ///< replay may hold them (thrown as RateLimitError)
  kLimitsUnmet,          ///< a straight move that no slower timing brings within the limits
  kClearance,            ///< the scoop would touch a container or go below the floor clearance
  kInvalidPath,          ///< a path that does not start at the start joints, a bad duration
  kNoCandidate,          ///< a search tried every candidate and none plans
};

/// A failed plan: what kind of failure, and the message an exception would carry (which
/// sample, which limit, where).
struct PlanFailure {
  PlanFailureKind kind = PlanFailureKind::kUnreachable;
  std::string reason;
};

/// Throws the exception a failure stands for: RateLimitError for kRateLimit, PlanningError
/// (trajectory.hpp) for every other kind; what() is `failure.reason`.
[[noreturn]] void throw_plan_failure(const PlanFailure& failure);

/// Either a planned T or the PlanFailure that prevented it.
template <class T>
class Planned {
 public:
  Planned(T value) : v_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit
  Planned(PlanFailure failure) : v_(std::in_place_index<1>, std::move(failure)) {}  // NOLINT

  /// True when it holds a plan.
  [[nodiscard]] bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  /// The plan. Precondition: ok() (otherwise std::bad_variant_access).
  [[nodiscard]] const T& value() const& { return std::get<0>(v_); }
  [[nodiscard]] T& value() & { return std::get<0>(v_); }
  [[nodiscard]] T&& value() && { return std::get<0>(std::move(v_)); }
  [[nodiscard]] const T& operator*() const& { return value(); }
  [[nodiscard]] T& operator*() & { return value(); }
  [[nodiscard]] const T* operator->() const { return &value(); }

  /// Why there is no plan. Precondition: !ok() (otherwise std::bad_variant_access).
  [[nodiscard]] const PlanFailure& failure() const { return std::get<1>(v_); }

  /// The plan; throws the failure (throw_plan_failure) if there is none. For boundaries.
  [[nodiscard]] T value_or_throw() && {
    if (!ok()) throw_plan_failure(failure());
    return std::get<0>(std::move(v_));
  }

 private:
  std::variant<T, PlanFailure> v_;
};

}  // namespace granular::motion
