#pragma once
// Calibration of the planner's model against a MuJoCo setting (docs/mujoco.md,
// "Calibration"): impacts on a fixed paddle (normal drops, oblique and spinning impacts)
// and free flights, measured in MuJoCo, then the planner's parameters fitted with the
// library's Levenberg-Marquardt, with their covariance:
//  - impacts: the reset map ball::elastic_racket(k_p, e) (ball/rebound.h), parameters
//    (e, k_p), residuals the measured minus the predicted (v+, r w+) of every impact;
//  - flights: a = -g e3 - k_d |v| v + k_l (w x v) (ball/aerodynamics.h), parameters
//    (k_d, k_l), residuals the measured minus the modelled accelerations (MuJoCo's
//    velocity change over one step / the timestep, at samples 1 ms apart); and the same
//    parameters fitted to whole flights (positions every 10 ms against the planner's
//    flight from the flight's start), the values a planner with constant spin should use.
// Impact measurement: the states of the last step before the contact and the first step
// after it, carried by gravity to the instant of deepest penetration (the impact instant
// of the soft contact, docs/mujoco.md): the reset map's v- and v+ at one instant.
#include <limits>
#include <vector>

#include <Eigen/Core>

#include <juggler/core/status.h>
#include <juggler/core/types.h>
#include <juggler/mujoco/model.h>
#include <juggler/mujoco/world.h>

namespace juggler::mujoco {

/// One impact of the ball on the fixed paddle (world frame = paddle frame, normal +z).
struct ImpactSample {
  bool found = false;       ///< a contact began and ended within the time allowed
  Vec3 v_minus = Vec3::Zero(), w_minus = Vec3::Zero();  ///< at the impact instant, before
  Vec3 v_plus = Vec3::Zero(), w_plus = Vec3::Zero();    ///< at the impact instant, after
  double t_impact = 0.0;    ///< s, the instant of deepest penetration
  double duration = 0.0;    ///< s, from the first to the last step in contact (+1 step)
  double penetration = 0.0; ///< m, the deepest
};

/// Drops the ball (world frame) from p0 with (v0, w0) onto the mocap paddle of a model
/// from generate_mjcf(setting) and measures its first impact (found = false when none
/// within 3 s). Resets the model's data first.
ImpactSample simulate_impact(const Model& model, const Vec3& p0, const Vec3& v0, const Vec3& w0);

/// One sample of a free flight: the state and its acceleration (central difference).
struct FlightSample {
  double t = 0.0;
  Vec3 p = Vec3::Zero(), v = Vec3::Zero(), w = Vec3::Zero(), a = Vec3::Zero();
};
/// A free flight from (p0, v0, w0), sampled every `dt` for `duration` s (no contact: the
/// caller keeps the ball off the paddle, e.g. starting it far beside it).
std::vector<FlightSample> simulate_flight(const Model& model, const Vec3& p0, const Vec3& v0, const Vec3& w0,
                                          double duration, double dt);

enum class CalibrationStatus : int {
  kFitFailed = -2,     ///< an LM fit did not converge
  kNoImpact = -1,      ///< an experiment found no contact
  kOk = 0,
  kCovarianceDegraded = 1,  ///< fitted, but a covariance is rank deficient
};
JUGGLER_STATUS_NAMES(CalibrationStatus,
                     JUGGLER_STATUS_ROW(kFitFailed, "fit failed"),
                     JUGGLER_STATUS_ROW(kNoImpact, "no impact found"),
                     JUGGLER_STATUS_ROW(kOk, "ok"),
                     JUGGLER_STATUS_ROW(kCovarianceDegraded, "covariance rank deficient"));

struct CalibrationOptions {
  WorldSetting world;            ///< the setting measured (world.fluid included)
  double impact_speed_min = 2.0; ///< m/s, normal speeds of the impacts
  double impact_speed_max = 5.0;
  int normal_impacts = 4;        ///< straight drops
  int oblique_impacts = 4;       ///< incoming at 20-45 degrees, no spin
  int spinning_impacts = 4;      ///< vertical, spin 20-100 rad/s about a horizontal axis
  int flights = 6;               ///< free flights of 0.5 s (half of them spinning)
  /// Throws std::invalid_argument naming a bad field.
  void validate() const;
};

struct Calibration {
  CalibrationStatus status = CalibrationStatus::kFitFailed;
  std::vector<ImpactSample> impacts;
  std::vector<FlightSample> flight_samples;
  double restitution_measured = 0.0;   ///< mean -v+_z / v-_z of the normal drops
  double restitution_spread = 0.0;     ///< their max - min
  double contact_time_measured = 0.0;  ///< mean duration of the normal drops (s)
  double penetration_max = 0.0;        ///< m
  // fits (planner parameters) and their covariance
  double e = 0.0, kp = 0.0;            ///< reset map elastic_racket(k_p, e)
  Eigen::Matrix2d impact_cov = Eigen::Matrix2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double impact_rms = 0.0;             ///< m/s, rms residual of the impact fit
  double kd = 0.0, kl = 0.0;           ///< flight model
  Eigen::Matrix2d flight_cov = Eigen::Matrix2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double flight_rms = 0.0;             ///< m/s^2
  /// The planner's flight model with the fitted (k_d, k_l), spin constant, integrated over
  /// each measured flight from its start: the largest end-point distance to MuJoCo's (m).
  /// It grows with MuJoCo's spin decay (fluid.angular_drag), which the planner lacks.
  double flight_prediction_error = 0.0;
  double flight_duration = 0.0;        ///< s, of each flight
  /// The planner's best constant (k_d, k_l) over whole flights: positions every 10 ms
  /// against the planner's flight (ball::integrate_dopri5, spin constant) from each
  /// flight's start. Equal to (kd, kl) when the spin keeps; with MuJoCo's angular drag the
  /// lift that fits the decaying spin on average.
  double kd_flight = 0.0, kl_flight = 0.0;
  Eigen::Matrix2d trajectory_cov = Eigen::Matrix2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double trajectory_rms = 0.0;               ///< m
  double trajectory_prediction_error = 0.0;  ///< m, as flight_prediction_error with these
  SphereAero truth;                    ///< the closed form of world.h for the setting
};

/// Runs the experiments and the fits. Throws std::invalid_argument on bad options.
Calibration calibrate(const CalibrationOptions& options);

}  // namespace juggler::mujoco
