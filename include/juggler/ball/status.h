#pragma once
// Status codes of the ball module, KDL sign convention: 0 ok, > 0 degraded but usable,
// < 0 failure (the output is not to be used).

#include <type_traits>

#include <juggler/core/status.h>

namespace juggler::ball {

enum class FlightStatus : int {
  ok = 0,                    ///< integrated over the whole duration
  event = 1,                 ///< stopped early at an event (state and time are the event's)
  zero_duration = 2,         ///< duration 0: the state is returned unchanged
  invalid_state = -1,        ///< NaN or infinite initial state
  invalid_duration = -2,     ///< NaN/infinite duration, or negative with backward disallowed
  invalid_options = -3,      ///< options out of range (see the options' validate())
  invalid_model = -4,        ///< non-finite or non-physical model parameters
  step_size_underflow = -5,  ///< the error control asked for a step below min_step
  max_steps_exceeded = -6,   ///< more than max_steps attempted steps
  non_finite = -7,           ///< the state or its derivative became NaN/infinite in flight
};

inline constexpr StatusName<FlightStatus> kFlightStatusNames[] = {
    {FlightStatus::ok, "ok"},
    {FlightStatus::event, "event: stopped at an event"},
    {FlightStatus::zero_duration, "zero duration: state unchanged"},
    {FlightStatus::invalid_state, "invalid state: NaN or infinite component"},
    {FlightStatus::invalid_duration, "invalid duration: NaN/infinite, or negative with backward integration disallowed"},
    {FlightStatus::invalid_options, "invalid options: out of range"},
    {FlightStatus::invalid_model, "invalid model: non-finite or non-physical parameters"},
    {FlightStatus::step_size_underflow, "step size underflow"},
    {FlightStatus::max_steps_exceeded, "maximum number of steps exceeded"},
    {FlightStatus::non_finite, "state became non-finite during integration"},
};
inline const char* to_string(FlightStatus s) { return status_name(kFlightStatusNames, s); }


enum class ReboundStatus : int {
  ok = 0,
  least_squares = 1,  ///< I - Avv singular: minimum-norm paddle velocity, v+ met in least squares
  not_approaching = 2,///< table model: the ball does not move into the surface (no impact)
  invalid_input = -1, ///< NaN or infinite input
};

inline constexpr StatusName<ReboundStatus> kReboundStatusNames[] = {
    {ReboundStatus::ok, "ok"},
    {ReboundStatus::least_squares, "least squares: I - Avv is singular, minimum-norm paddle velocity"},
    {ReboundStatus::not_approaching, "not approaching: the ball does not move into the surface"},
    {ReboundStatus::invalid_input, "invalid input: NaN or infinite component"},
};
inline const char* to_string(ReboundStatus s) { return status_name(kReboundStatusNames, s); }

}  // namespace juggler::ball

template <>
struct juggler::is_status_enum<juggler::ball::FlightStatus> : std::true_type {};

template <>
struct juggler::is_status_enum<juggler::ball::ReboundStatus> : std::true_type {};

namespace juggler::ball {
using juggler::is_degraded;
using juggler::is_failure;
using juggler::is_ok;
using juggler::usable;
}  // namespace juggler::ball
