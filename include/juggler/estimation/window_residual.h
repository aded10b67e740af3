#pragma once
// The least-squares problem behind the ball-state estimator (docs/estimation.md,
// "Estimator"): a window of camera frames since the last impact, fitted by one flight of
// the flight model (docs/model.md section 1: drag, Magnus, constant spin).
//
// Parameters: the correction theta (9) to an anchor state x_a = (p, v, w) at the
// reference time t_ref (the newest frame of the window), in the units `scale`
// (x = x_a + scale .* theta; defaults 1 mm, 1 cm/s, 1 rad/s, so every parameter is O(1)
// and the LM's relative step criterion is meaningful for components near zero).
// Residuals: per frame k (oldest first) the whitened error W_k (p(t_k) - z_k), W_k = L_k^-1
// with L_k L_k^T the frame's covariance, then the spin prior W_w (w - w_prior).
// The flight is integrated backwards from t_ref through the frame times with fixed
// Dormand-Prince steps (each frame interval split into ceil(|dt| / max_step) equal steps)
// together with its sensitivities d(p, v)(t_k) / d(v, w)(t_ref) (the variational equations
// on the same Runge-Kutta stages: the exact derivative of the discrete flight), so the
// analytic Jacobian is consistent with the residuals. No allocation, no throw.
//
// The functor follows the residual concept of juggler::nls (nls/residual_function.h) and
// is public so that a benchmark peer (Ceres) can evaluate the very same problem.
#include <Eigen/Core>

#include <juggler/ball/aerodynamics.h>
#include <juggler/ball/state.h>
#include <juggler/core/types.h>

namespace juggler::estimation {

/// Compile-time capacity of a window (frames); EstimatorOptions::max_frames <= this.
inline constexpr int kMaxWindowFrames = 128;

/// One frame as the fit sees it.
struct WindowFrame {
  double t = 0.0;                    ///< exposure time, s
  Vec3 world_p = Vec3::Zero();       ///< measured ball centre, m
  Mat3 whitening = Mat3::Identity(); ///< L^-1, L L^T = covariance of world_p (lower triangular)
};

/// The data of one window fit (pointers into the estimator's buffers).
struct WindowProblem {
  const ball::FlightModel<>* model = nullptr;
  const WindowFrame* frames = nullptr;  ///< oldest first; frames[count - 1].t is t_ref
  int count = 0;                        ///< in [1, kMaxWindowFrames]
  double max_step = 0.005;              ///< s, > 0
  ball::BallVector anchor = ball::BallVector::Zero();  ///< x_a = (p, v, w) at t_ref
  ball::BallVector scale = ball::BallVector::Ones();   ///< units of theta
  Vec3 prior_mean = Vec3::Zero();                      ///< spin prior
  Mat3 prior_whitening = Mat3::Identity();             ///< L_w^-1 of the prior covariance
};

/// r(theta) and J(theta) of a WindowProblem (see the file comment).
class WindowResidual {
 public:
  static constexpr int NUM_PARAMETERS = 9;
  static constexpr int NUM_RESIDUALS = Eigen::Dynamic;
  static constexpr int MAX_RESIDUALS = 3 * kMaxWindowFrames + 3;

  explicit WindowResidual(const WindowProblem* problem = nullptr) : problem_(problem) {}
  int NumParameters() const { return NUM_PARAMETERS; }
  int NumResiduals() const { return problem_ != nullptr ? 3 * problem_->count + 3 : 0; }

  /// Residuals r (3 count + 3) and, when J is not null, the column-major Jacobian
  /// (leading dimension 3 count + 3). False when the flight is not finite.
  bool operator()(const double* theta, double* r, double* J) const;

  const WindowProblem* problem() const { return problem_; }

 private:
  const WindowProblem* problem_;
};

/// The flight of x0 over `duration` (either sign) with fixed Dormand-Prince steps of at
/// most max_step, and its state-transition matrix phi = d x(t0 + duration) / d x(t0)
/// (9 x 9, [p; v; w]; spin constant) when phi is not null. False on a non-finite result or
/// bad arguments (x1 = x0 then). No allocation, no throw.
bool propagate(const ball::FlightModel<>& model, const ball::BallState& x0, double duration, double max_step,
               ball::BallState& x1, Eigen::Matrix<double, 9, 9>* phi = nullptr);

}  // namespace juggler::estimation
