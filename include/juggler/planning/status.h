#pragma once
// Status codes of the planning module, with the KDL sign convention (core/status.h):
// 0 ok, > 0 degraded but usable, < 0 failure (the output must not be used).
#include <juggler/core/status.h>

namespace juggler::planning {

enum class PlanStatus : int {
  kOk = 0,
  /// Sampling: the time was outside the planned interval and was clamped to it. A genuine
  /// degradation, not a normal outcome: the sample returned is the interval's end, not
  /// the motion at the time asked for.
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
JUGGLER_STATUS_NAMES(PlanStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kTimeClamped, "time outside the planned interval, clamped"),
    JUGGLER_STATUS_ROW(kToleranceNotReached, "boundary residual above tolerance (below 1e-6)"),
    JUGGLER_STATUS_ROW(kInvalidDuration, "duration must be finite and > 0"),
    JUGGLER_STATUS_ROW(kNonFiniteInput, "non-finite input (NaN or inf)"),
    JUGGLER_STATUS_ROW(kNotRotation, "rotation not orthonormal with det +1"),
    JUGGLER_STATUS_ROW(kNotConverged, "boundary value solver did not converge"),
    JUGGLER_STATUS_ROW(kNotPlanned, "nothing planned"));

}  // namespace juggler::planning
