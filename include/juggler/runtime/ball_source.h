#pragma once
// What the executive learns of the ball (docs/runtime.md, "The ball-source contract"):
// reports of the ball's state, late and imperfect, and nothing else. No truth enters
// here: a source is what a robot has (a camera pipeline, a motion-capture tracker), and
// the simulator feeds the same sources through the same calls a robot driver makes.
//
//  - kAfterImpact: the ball state after impact j (at t_state, the impact instant or
//    later): the executive plans impact j + 1;
//  - kEstimate: a better estimate of the current flight (j: the flight's index): the
//    executive re-plans the coming impact.
//
// The executive calls, off the control thread (Executive::service):
//   reset(t0, initial)       once, at the start;
//   poll(t_now, report)      until false: the reports due by t_now, in delivery order;
//   on_plan(record)          after every usable plan of the coming impact (its time, its spin);
//   take_model_update(...)   the identification changed the planner's model.
// Sources:
//  - runtime::ReportQueue (below): states pushed by an external tracker;
//  - runtime::CameraPipeline (runtime/camera_pipeline.h): camera frames in, the
//    estimator's fits out, with impact detection and identification.
#include <array>
#include <atomic>
#include <cstddef>
#include <limits>

#include <juggler/ball/aerodynamics.h>
#include <juggler/ball/rebound.h>
#include <juggler/ball/state.h>
#include <juggler/core/types.h>
#include <juggler/estimation/identification.h>

namespace juggler::juggling {
struct ImpactRecord;  // juggling/loop.h
}  // namespace juggler::juggling

namespace juggler::runtime {

struct BallReport {
  enum class Kind : int { kAfterImpact = 0, kEstimate = 1 };
  Kind kind = Kind::kAfterImpact;
  int impact = 0;            ///< the impact this flight follows (0: the initial flight)
  double t_impact = 0.0;     ///< when the source believes that impact happened (s)
  double t_impact_sd = 0.0;  ///< its standard deviation (s; 0 when exact, NaN when unknown)
  double t_state = 0.0;      ///< time of `state` (s)
  double t_deliver = 0.0;    ///< when the report reaches the executive (s)
  ball::BallState state;
  Mat6 covariance = Mat6::Zero();  ///< of (p, v), when the source knows it
};

class BallSource {
 public:
  virtual ~BallSource() = default;
  /// Start of a run at t0; `initial` is the state the executive starts the loop from.
  virtual void reset(double t0, const ball::BallState& initial) = 0;
  /// The next report due at or before t_now (in delivery order); false when none.
  virtual bool poll(double t_now, BallReport& out) = 0;
  /// The executive has planned (or re-planned) impact record.index: what it predicts.
  virtual void on_plan(const juggling::ImpactRecord& record) { (void)record; }
  /// Online identification (docs/identification.md): the planner's model when the
  /// source's identification changed it since the last call (true), else false.
  virtual bool take_model_update(ball::FlightModel<>& flight, ball::ReboundModel& rebound) {
    (void)flight;
    (void)rebound;
    return false;
  }
  /// The identification's estimates, or nullptr when the source identifies nothing.
  virtual const estimation::ModelEstimate* identification() const { return nullptr; }
  /// When the source last received anything (a camera's newest frame, seen or not; s), or
  /// NaN for a source with no regular input (the executive's silence watchdog is off then).
  virtual double last_input_time() const { return std::numeric_limits<double>::quiet_NaN(); }
  /// When the ball was last seen (a camera's newest detection; s), or NaN when the source
  /// cannot tell (the executive then watches the planned impacts alone).
  virtual double last_detection_time() const { return std::numeric_limits<double>::quiet_NaN(); }
};

/// Ball states pushed by an external tracker (or the simulator's exact state sensor),
/// delivered in delivery-time order. Bounded: a push onto a full queue is refused and
/// counted (overflows()), never silent. push() and poll() never allocate.
class ReportQueue final : public BallSource {
 public:
  static constexpr std::size_t kCapacity = 16;
  void reset(double t0, const ball::BallState& initial) override;
  bool poll(double t_now, BallReport& out) override;
  /// Queues a report (false when the queue is full or the report is not finite).
  bool push(const BallReport& report);
  long overflows() const { return overflows_; }
  long refused() const { return refused_; }
  std::size_t size() const { return count_; }

 private:
  std::array<BallReport, kCapacity> pending_{};
  std::size_t count_ = 0;
  long overflows_ = 0, refused_ = 0;
};

}  // namespace juggler::runtime
