#pragma once
// Clearance checks (docs/patterns.md, "Clearance"): the smallest distance between two
// ball flights over a time interval, and between a paddle's planned motion (a disk on
// planning::PaddleTrajectory) and a ball flight. Pure functions: sampled at most
// `max_sample_step` apart, then the smallest sample refined by a golden-section search
// on its two neighbouring intervals; a margin says whether the pair comes too close.
//
//   juggling::BallFlight a{state_a, t_a, 0.02}, b{state_b, t_b, 0.02};
//   juggling::ClearanceResult r = juggling::ball_clearance(model, a, b, t0, t1, {0.03});
//   if (r.violates) ...          // the surfaces come within 3 cm at r.time
//
// The flights are free flights of the model (no impact, no floor); the paddle is the
// disk of radius `paddle_radius` in its frame's xy plane (normal: the rotation's third
// column, as the world's contact, docs/model.md section 2), sampled as the trajectory
// gives it (held at its ends outside [start, end]). No allocation, no throw.
#include <juggler/ball/aerodynamics.h>
#include <juggler/ball/state.h>
#include <juggler/core/status.h>
#include <juggler/planning/paddle_trajectory.h>

namespace juggler::juggling {

enum class ClearanceStatus : int {
  kOk = 0,
  kInvalidInput = -1,   ///< a non-finite state, time or radius, an empty interval, bad options
  kFlightFailed = -2,   ///< the flight integration failed (the model or the state)
  kPaddleFailed = -3,   ///< the paddle trajectory could not be sampled (not planned)
};
JUGGLER_STATUS_NAMES(ClearanceStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kInvalidInput, "invalid input: non-finite state, time or radius, empty interval or bad options"),
    JUGGLER_STATUS_ROW(kFlightFailed, "ball flight integration failed"),
    JUGGLER_STATUS_ROW(kPaddleFailed, "paddle trajectory not sampled"));

/// A ball in free flight: its state at `time`, and its radius.
struct BallFlight {
  ball::BallState state;
  double time = 0.0;     ///< s
  double radius = 0.02;  ///< m
};

struct ClearanceOptions {
  double margin = 0.0;             ///< m: a gap below it violates
  double max_sample_step = 0.005;  ///< s between samples (the interval is split evenly)
  double integration_step = 1e-3;  ///< s: the longest RK4 step of a flight
  int refine_iterations = 60;      ///< golden-section steps on the smallest sample's neighbourhood
};

struct ClearanceResult {
  ClearanceStatus status = ClearanceStatus::kInvalidInput;
  double time = 0.0;       ///< when the gap is smallest (s)
  double distance = 0.0;   ///< then: centre to centre (balls) or ball centre to disk (paddle), m
  double gap = 0.0;        ///< distance minus the radii (surface to surface; < 0: they overlap), m
  bool violates = false;   ///< gap < margin
  int samples = 0;         ///< distance evaluations
};

/// The smallest gap between flights a and b over [t0, t1].
ClearanceResult ball_clearance(const ball::FlightModel<>& model, const BallFlight& a, const BallFlight& b, double t0,
                               double t1, const ClearanceOptions& options = ClearanceOptions());

/// The distance from point p to the disk of radius R centred at c with unit normal n.
double point_disk_distance(const Vec3& p, const Vec3& c, const Vec3& n, double R);

/// The smallest gap between the paddle (disk of `paddle_radius` on `paddle`) and flight b
/// over [t0, t1].
ClearanceResult paddle_clearance(const planning::PaddleTrajectory& paddle, double paddle_radius,
                                 const ball::FlightModel<>& model, const BallFlight& b, double t0, double t1,
                                 const ClearanceOptions& options = ClearanceOptions());

}  // namespace juggler::juggling
