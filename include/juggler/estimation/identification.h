#pragma once
// Online identification of the ball's and the rubber's coefficients (docs/identification.md):
// from the camera frames of each flight and the impacts between them, the drag and lift
// coefficients (k_d, k_l) of the flight model (docs/model.md section 1) and the
// restitution e and tangential impulse gain k_p of the elastic racket (section 2).
//
//   estimation::IdentificationOptions o;             // enabled, model updates on, safeguards
//   estimation::ModelIdentifier id(o, planner_ball, planner_k_p, planner_e);
//   id.add_frame(t, p, covariance);                  // every delivered camera frame
//   id.end_flight(t_impact, paddle);                 // an impact ended the current flight
//   ball::FlightModel<> flight; ball::ReboundModel rebound;
//   if (id.take_update(flight, rebound)) ...         // the planner's model changed
//   const estimation::ModelEstimate& e = id.estimate();   // estimates, sd, evidence
//
// Method (the library's LM, nls/levenberg_marquardt.h, twice):
//  - Each flight, once it has ended: its frames (those more than impact_margin from either
//    impact) fitted by one flight of the flight model with the drag free: 7 parameters
//    (position and velocity at the first frame, k_d), the spin held at the plan's
//    prediction, whitened residuals under a Huber loss per frame; k_d's sd from the
//    covariance (nls/covariance.h). The flight's drag estimates over the newest
//    window_flights flights are pooled by inverse variance (scaled up by their scatter
//    when it exceeds their sd). Lift: its evidence is the Fisher information of k_l given
//    the 7 fitted parameters (the k_l column of the Jacobian projected off the others): in
//    spin-free juggling it is ~0, and k_l is held. Once the window's information would
//    give k_l within the rule, the later flights fit k_l too (8 parameters), pooled as k_d.
//  - Each impact, once the flights on both sides of it are fitted: the incoming velocity
//    (the earlier flight's fit at the impact time), the outgoing one (the later flight's),
//    the paddle's planned rotation and contact velocity, the planned incoming spin. The
//    newest window_impacts impacts are fitted by the elastic racket's reset map with e and
//    k_p free (2 parameters, 3 residuals per impact whitened by the velocities' sd).
//  - Safeguards before the planner's model changes: minimum evidence (min_flights /
//    min_impacts data, and a relative sd of at most max_relative_sd), bounds, and a change
//    rate limit (at most max_change relative change per impact). A coefficient short of
//    the evidence is held at the planner's value and reported as not identified.
// Cost: one flight fit and one impact fit per impact (a few ms; not a per-tick path). No
// allocation after construction (every buffer is sized there), no throw after it.
#include <array>
#include <memory>

#include <juggler/ball/aerodynamics.h>
#include <juggler/ball/params.h>
#include <juggler/ball/rebound.h>
#include <juggler/core/types.h>

namespace juggler::estimation {

/// Frames of one flight the identifier keeps (200 Hz: 1.28 s).
inline constexpr int kMaxFlightFrames = 256;
/// Capacity of the flight and impact windows.
inline constexpr int kMaxIdentificationWindow = 64;

struct IdentificationOptions {
  bool enabled = false;        ///< identify (the estimates are reported)
  bool update_model = true;    ///< the switch: accepted estimates replace the planner's (and the estimator's) model
  int window_flights = 20;     ///< in [1, kMaxIdentificationWindow]: flights pooled for k_d (and k_l's evidence)
  int window_impacts = 20;     ///< in [1, kMaxIdentificationWindow]: impacts fitted for e and k_p
  int min_flights = 5;         ///< in [1, window_flights]: minimum evidence for k_d, k_l
  int min_impacts = 5;         ///< in [1, window_impacts]: minimum evidence for e, k_p
  /// In (0, 1]: a coefficient is identified when its sd is at most this fraction of its
  /// value (k_d, k_l, k_p) or of 1 (e).
  double max_relative_sd = 0.02;
  /// In (0, 1]: the largest relative change of a planner coefficient per update (per impact).
  double max_change = 0.03;
  std::array<double, 2> drag_bounds{{0.5, 2.0}};         ///< x the nominal k_d: the estimate is clamped to them
  std::array<double, 2> lift_bounds{{0.5, 2.0}};         ///< x the nominal k_l
  std::array<double, 2> restitution_bounds{{0.3, 1.0}};  ///< e, within [0, 1]
  std::array<double, 2> tangential_bounds{{0.25, 4.0}};  ///< x the nominal k_p
  int min_flight_frames = 20;   ///< in [8, kMaxFlightFrames]: a flight with fewer usable frames is skipped
  double impact_margin = 0.02;  ///< s, in [0, 0.2]: frames this close to an impact are left out of the fits
  double loss_scale = 3.0;      ///< in [0.5, 100]: Huber scale of a frame's whitened residual (outliers)
  double max_step = 0.005;      ///< s, in (0, 0.05]: integration step bound of the fits
  /// Throws std::invalid_argument "IdentificationOptions.<field> = <value>: expected ...".
  void validate() const;
};

/// One coefficient.
struct IdentifiedParameter {
  double value = 0.0;       ///< the estimate (the nominal value before any evidence)
  double sd = 0.0;          ///< its standard deviation (infinite: no evidence)
  bool identified = false;  ///< the evidence passes the minimum-evidence rule
  int evidence = 0;         ///< flights (k_d, k_l) or impacts (e, k_p) behind the estimate
};

/// What the identifier knows after the newest impact.
struct ModelEstimate {
  IdentifiedParameter drag;         ///< k_d, 1/m
  IdentifiedParameter lift;         ///< k_l, m
  IdentifiedParameter restitution;  ///< e
  IdentifiedParameter tangential;   ///< k_p, kg
  /// The planner's model now (the nominal one until an update).
  double model_kd = 0.0, model_kl = 0.0, model_e = 0.0, model_kp = 0.0;
  int flights_fitted = 0;   ///< flights fitted since reset
  int flights_skipped = 0;  ///< flights with too few frames or a failed fit
  int impacts_fitted = 0;   ///< impacts with both flights fitted
  int updates = 0;          ///< changes of the planner's model
};

/// The paddle at an impact, as the loop planned it (the loop's knowledge, not the world's).
struct PaddleAtImpact {
  Mat3 world_R_paddle = Mat3::Identity();
  Vec3 world_v_contact = Vec3::Zero();  ///< velocity of the contact point
  Vec3 w_minus = Vec3::Zero();          ///< the spin the plan predicted before the impact
  Vec3 w_plus = Vec3::Zero();           ///< and after it
};

class ModelIdentifier {
 public:
  /// Nominal model: the planner's ball (k_d, k_l, mass, radius, inertia) and racket
  /// (k_p, e). Validates everything (throws std::invalid_argument naming the field) and
  /// allocates every buffer.
  ModelIdentifier(const IdentificationOptions& options, const ball::BallParams& ball, double k_p, double restitution,
                  double gravity = kGravity);
  ~ModelIdentifier();
  ModelIdentifier(const ModelIdentifier&);
  ModelIdentifier& operator=(const ModelIdentifier&);
  ModelIdentifier(ModelIdentifier&&) noexcept;
  ModelIdentifier& operator=(ModelIdentifier&&) noexcept;

  /// Forgets everything; the first flight starts at t0 with spin w0.
  void reset(double t0, const Vec3& w0);
  /// A camera frame of the current flight (exposure time, world position, its covariance).
  /// Non-finite or out-of-order frames are ignored; a full buffer keeps the first frames.
  void add_frame(double t, const Vec3& world_p, const Mat3& covariance);
  /// An impact at t_impact ended the current flight (frames after it belong to the next).
  /// Fits that flight, the impact before it, and updates the planner's model within the
  /// safeguards.
  void end_flight(double t_impact, const PaddleAtImpact& paddle);
  /// The planner's model when it changed since the last call (true), in `flight` and
  /// `rebound` (the elastic racket of the current k_p, e).
  bool take_update(ball::FlightModel<>& flight, ball::ReboundModel& rebound);
  const ModelEstimate& estimate() const;
  const IdentificationOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace juggler::estimation
