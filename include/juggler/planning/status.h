#pragma once
// Status codes of the planning module, with the KDL sign convention:
// 0 ok, > 0 degraded but usable, < 0 failure (the output must not be used).
#include <type_traits>

#include <juggler/core/status.h>

namespace juggler::planning {

enum class PlanStatus : int {
  kOk = 0,
  /// Sampling: the time was outside the planned interval and was clamped to it.
  kTimeClamped = 1,
  /// Planning: the boundary value solver stopped with a boundary residual above the
  /// requested tolerance but below 1e-6 (rad); the segment is usable.
  kToleranceNotReached = 2,
  /// Duration not finite or not > 0 (or a trajectory append with such a duration).
  kInvalidDuration = -1,
  /// A position, velocity, rotation entry or sample time is NaN or infinite.
  kNonFiniteInput = -2,
  /// A boundary rotation is not orthonormal with determinant +1 (to the tolerance).
  kNotRotation = -3,
  /// The boundary value solver did not converge (residual above 1e-6 rad).
  kNotConverged = -4,
  /// Sampling a segment or trajectory that has not been planned successfully.
  kNotPlanned = -5,
};

inline constexpr StatusName<PlanStatus> kPlanStatusNames[] = {
    {PlanStatus::kOk, "ok"},
    {PlanStatus::kTimeClamped, "time outside the planned interval, clamped"},
    {PlanStatus::kToleranceNotReached, "boundary residual above tolerance (below 1e-6)"},
    {PlanStatus::kInvalidDuration, "duration must be finite and > 0"},
    {PlanStatus::kNonFiniteInput, "non-finite input (NaN or inf)"},
    {PlanStatus::kNotRotation, "rotation not orthonormal with det +1"},
    {PlanStatus::kNotConverged, "boundary value solver did not converge"},
    {PlanStatus::kNotPlanned, "nothing planned"},
};
inline const char* to_string(PlanStatus s) { return status_name(kPlanStatusNames, s); }


}  // namespace juggler::planning

template <>
struct juggler::is_status_enum<juggler::planning::PlanStatus> : std::true_type {};

namespace juggler::planning {
using juggler::is_degraded;
using juggler::is_failure;
using juggler::is_ok;
using juggler::usable;
}  // namespace juggler::planning
