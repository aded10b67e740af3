#pragma once
// Status codes of the ball module, KDL sign convention: 0 ok, > 0 degraded but usable,
// < 0 failure (the output is not to be used). See core/status.h.

#include <juggler/core/status.h>

namespace juggler::ball {

/// Outcome of a flight integration. Stopping at an event, and a duration of 0 (the state
/// returned unchanged), are kOk: FlightResult::event_hit() says which.
enum class FlightStatus : int {
  kOk = 0,                  ///< integrated over the whole duration, or up to the first event
  kInvalidState = -1,       ///< NaN or infinite initial state
  kInvalidDuration = -2,    ///< NaN/infinite duration, or negative with backward disallowed
  kInvalidOptions = -3,     ///< options out of range (see the options' validate())
  kInvalidModel = -4,       ///< non-finite or non-physical model parameters
  kStepSizeUnderflow = -5,  ///< the error control asked for a step below min_step
  kMaxStepsExceeded = -6,   ///< more than max_steps attempted steps
  kNonFinite = -7,          ///< the state or its derivative became NaN/infinite in flight
};
JUGGLER_STATUS_NAMES(FlightStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kInvalidState, "invalid state: NaN or infinite component"),
    JUGGLER_STATUS_ROW(kInvalidDuration, "invalid duration: NaN/infinite, or negative with backward integration disallowed"),
    JUGGLER_STATUS_ROW(kInvalidOptions, "invalid options: out of range"),
    JUGGLER_STATUS_ROW(kInvalidModel, "invalid model: non-finite or non-physical parameters"),
    JUGGLER_STATUS_ROW(kStepSizeUnderflow, "step size underflow"),
    JUGGLER_STATUS_ROW(kMaxStepsExceeded, "maximum number of steps exceeded"),
    JUGGLER_STATUS_ROW(kNonFinite, "state became non-finite during integration"));

/// Outcome of an inverse reset map or of the table rebound.
enum class ReboundStatus : int {
  kOk = 0,
  kLeastSquares = 1,    ///< I - Avv singular: minimum-norm paddle velocity, v+ met in least squares
  /// Table model: the ball does not move into the surface, so there is no impact and the
  /// output is the incoming state. Degraded, not ok: what was asked (a rebound) is not
  /// what is returned, and the caller must know it.
  kNotApproaching = 2,
  kInvalidInput = -1,   ///< NaN or infinite input
};
JUGGLER_STATUS_NAMES(ReboundStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kLeastSquares, "least squares: I - Avv is singular, minimum-norm paddle velocity"),
    JUGGLER_STATUS_ROW(kNotApproaching, "not approaching: the ball does not move into the surface"),
    JUGGLER_STATUS_ROW(kInvalidInput, "invalid input: NaN or infinite component"));

}  // namespace juggler::ball
