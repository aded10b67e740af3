#pragma once
// Piecewise minimum-acceleration trajectory of one paddle, in absolute time: a sequence
// of MinAccelSegment where each segment starts at the end state of the previous one, so
// pose and twist are continuous (acceleration is not, in general).
//
//   PaddleTrajectory traj;
//   traj.reset(0.0, rest);                        // start time and state
//   traj.append(impact_state, 0.3);               // [0, 0.3]
//   traj.append(rest, 0.5);                       // [0.3, 0.8]
//   traj.sample(t, sample);                       // any t; no allocation
//
// Appending plans a segment (setup; may allocate). Sampling looks the time up by binary
// search over the segment end times (no allocation); outside [start, end] the sample of
// the first or last segment at its end is returned (pose, twist and acceleration of that
// end) with status kTimeClamped. Compiled in src/planning/.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <juggler/planning/min_accel_segment.h>

namespace juggler::planning {

class PaddleTrajectory {
 public:
  /// Clear the segments; the trajectory starts at `start_time` in `state`.
  /// Returns kNonFiniteInput for a non-finite time or state, kNotRotation for a bad
  /// rotation (the trajectory is then left empty and unusable).
  PlanStatus reset(double start_time, const MotionState& state,
                   double orthonormal_tolerance = 1e-9);

  /// Reserve room for n segments (so later appends do not reallocate the list).
  void reserve(std::size_t n);

  /// Plan a segment from the current end state to `goal` over `duration`, appended at the
  /// current end time. On failure nothing is appended and the status says why.
  SegmentResult append(const MotionState& goal, double duration,
                       const SegmentOptions& options = SegmentOptions());

  /// Sample at absolute time t. kNotPlanned if reset() was never called successfully;
  /// kNonFiniteInput for NaN t; kTimeClamped outside [start_time, end_time].
  PlanStatus sample(double t, MotionSample& out) const;

  /// Index of the segment that covers t (the first whose end time is >= t; the last one
  /// for t past the end). Requires at least one segment.
  std::size_t segment_index(double t) const;

  double start_time() const { return start_time_; }
  double end_time() const { return end_times_.empty() ? start_time_ : end_times_.back(); }
  std::size_t size() const { return segments_.size(); }
  bool empty() const { return segments_.empty(); }
  const MinAccelSegment& segment(std::size_t i) const { return segments_[i]; }
  double segment_start_time(std::size_t i) const { return i == 0 ? start_time_ : end_times_[i - 1]; }
  /// The state at end_time() (the last goal, or the start state).
  const MotionState& end_state() const {
    return segments_.empty() ? start_state_ : segments_.back().end();
  }
  /// Sum of the segment costs.
  double cost() const;

 private:
  static void hold(const MotionState& s, MotionSample& out);

  std::vector<MinAccelSegment> segments_;
  std::vector<double> end_times_;
  MotionState start_state_;
  double start_time_ = 0;
  bool has_start_ = false;
};

}  // namespace juggler::planning
