#pragma once
// The per-impact computation of the paper (docs/model.md section 3, eqs. 2-4):
//
//   stage 1 (eq. 2)  predict the coming impact (p_imp, v-) from the measured ball state:
//                    the point from which the backward flight over dt_in reaches the
//                    measurement (Levenberg-Marquardt, as the paper), or forward
//                    integration of the measurement (its exact solution, the fast path);
//   stage 2 (eq. 3)  the post-impact velocity v+ whose forward flight over dt_out reaches
//                    the target (Levenberg-Marquardt through the same flight model, with
//                    the post-impact spin that the orientation rule predicts);
//   paddle (eq. 4)   the orientation R = R_Y(theta) R_X(phi) from the orientation rule,
//                    the paddle velocity from the inverted reset map (corrected eq. 4a),
//                    the surface centre at p_imp - r n (or p_imp, the paper's choice).
//
//   batting::ImpactSolver<> solver(ball::make_flight_model(ball), ball::elastic_racket(),
//                                  ball);                           // setup: may throw
//   batting::ImpactPlan plan;
//   solver.solve(measured_state, 0.3, 0.5, Vec3::Zero(), plan);     // hot path: never throws
//   if (batting::usable(plan.status)) ... plan.world_R_paddle, plan.world_v_paddle ...
//
// Templated on the flight model (any ball::FlightModel<Coeffs>: the user's aerodynamics)
// and the rebound model (ball::ReboundModelT or a type with the same apply /
// paddle_velocity / cast<T>() interface: the user's rubber). The flights inside the
// least-squares stages are Dormand-Prince on a fixed graded mesh with their exact
// velocity sensitivities (ball/velocity_sensitivity.h, ImpactOptions::flight_tolerance);
// the orientation rules use Jets.
//
// Real time: solve() neither allocates nor throws for the kSpinTarget and kNormalVelocity
// rules (tested); kMinimumSpeed calls NLopt, which allocates its own workspace.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include <Eigen/LU>
#include <nlopt.h>

#include <juggler/ball/aerodynamics.h>
#include <juggler/ball/closed_form.h>
#include <juggler/ball/params.h>
#include <juggler/ball/rebound.h>
#include <juggler/ball/velocity_sensitivity.h>
#include <juggler/batting/impact_plan.h>
#include <juggler/core/types.h>
#include <juggler/core/jet.h>
#include <juggler/nls/levenberg_marquardt.h>

namespace juggler::batting {

/// R_Y(theta) R_X(phi): the paddle orientation of eq. 4, normal
/// n = R e3 = (sin(theta) cos(phi), -sin(phi), cos(theta) cos(phi)).
template <typename S>
Mat3T<S> paddle_rotation(const S& theta, const S& phi) {
  using std::cos;
  using std::sin;
  const S ct = cos(theta), st = sin(theta), cp = cos(phi), sp = sin(phi);
  Mat3T<S> R;
  R << ct, st * sp, st * cp,
       S(0), cp, -sp,
       -st, ct * sp, ct * cp;
  return R;
}

/// The angles of a unit normal: phi = asin(-n_y) in [-pi/2, pi/2], theta = atan2(n_x, n_z)
/// in (-pi, pi].
inline void normal_to_angles(const Vec3& n, double& theta, double& phi) {
  phi = std::asin(std::clamp(-n.y(), -1.0, 1.0));
  theta = std::atan2(n.x(), n.z());
}

/// The fixed step mesh of a least-squares flight of dt (either sign) from velocity v
/// with spin w (graded along the flight, see ball::FlightSteps), for an estimated error
/// of `tolerance` (m), steps at most max_step.
template <typename Model>
ball::FlightSteps flight_mesh(const Model& model, const Vec3& v, const Vec3& w, double dt, double tolerance,
                              double max_step) {
  const double kd = model.coefficients.template kd<double>(v, w), kl = model.coefficients.template kl<double>(v, w);
  return ball::FlightSteps::graded(dt, v, w, model.gravity, kd, kl, tolerance, max_step);
}

/// The mesh of a stage's Jacobian flight (see detail::stage_flights): five times
/// coarser (alpha and the step bound times 5, i.e. a 5^5 larger error estimate).
template <typename Model>
ball::FlightSteps coarse_flight_mesh(const Model& model, const Vec3& v, const Vec3& w, double dt, double tolerance,
                                     double max_step) {
  return flight_mesh(model, v, w, dt, 3125.0 * tolerance, 5.0 * max_step);
}

namespace detail {

// A user's rebound type may declare the structure the solver's fast paths need
// (ImpactSolver::mirror_law_applies, symmetric_about_normal).
template <typename R, typename = void>
struct declares_mirror_law : std::false_type {};
template <typename R>
struct declares_mirror_law<R, std::void_t<decltype(std::declval<const R&>().mirror_law())>> : std::true_type {};
template <typename R, typename = void>
struct declares_symmetry : std::false_type {};
template <typename R>
struct declares_symmetry<R, std::void_t<decltype(std::declval<const R&>().symmetric_about_normal())>>
    : std::true_type {};

/// The flights of one stage-residual evaluation: x1 from the full-accuracy flight on
/// `mesh`, and the Jacobian's velocity sensitivities P = d p / d v0, V = d v / d v0 from
/// the same model on the five times coarser mesh `coarse` (coarse_flight_mesh). Their
/// relative error only slows the quadratic convergence of the least squares
/// imperceptibly; the residual always comes from the accurate flight, so the solution is
/// that of the accurate flight. False if either flight fails.
template <typename Model>
bool stage_flights(const Model& model, const ball::BallState& x0, const ball::FlightSteps& mesh,
                   const ball::FlightSteps& coarse, ball::BallState& x1, Mat3& P, Mat3& V) {
  ball::BallState x_coarse;
  return ball::usable(ball::integrate_dopri5_fixed_dv(model, x0, mesh, x1)) &&
         ball::usable(ball::integrate_dopri5_fixed_dv(model, x0, coarse, x_coarse, &P, &V));
}

/// The flight work of one solve (ImpactOptions::max_solve_work), in units of one plain
/// Dormand-Prince step; a step that also carries the velocity sensitivities costs
/// kSensitivityStepCost (measured 2.5-2.6x). A stage residual takes its flights' work from
/// the budget before flying, and does not fly (reports failure) when it would overrun it.
inline constexpr int kSensitivityStepCost = 3;
/// The rest of a solve in the same units (measured, tests/test_batting.cpp's envelope): an
/// iteration of an orientation rule's least squares (Jets) ~2.5, counting a mesh's steps
/// before a stage ~1/7 per step.
inline constexpr int kOrientationIterationCost = 3;
inline constexpr int kMeshStepsPerCountUnit = 6;
struct WorkBudget {
  int used = 0;
  int limit = std::numeric_limits<int>::max();
  bool exceeded = false;
  void reset(int max_steps) {
    used = 0;
    limit = max_steps;
    exceeded = false;
  }
  bool take(int steps) {
    if (steps > limit - used) {
      exceeded = true;
      return false;
    }
    used += steps;
    return true;
  }
};

/// The steps of a mesh, counted by the mesh itself (at most mesh.max_steps + 1 turns of
/// its step rule, ~20 ns each), or -1 when it has more than mesh.max_steps.
inline int mesh_steps(const ball::FlightSteps& mesh) {
  int n = 0;
  return mesh.for_each([&n](double) { ++n; }) ? n : -1;
}

/// The last evaluation of a stage residual: point, residuals and Jacobian. A solve
/// resets it (valid = false) whenever the residual's data change.
template <int N>
struct FlightCache {
  Eigen::Matrix<double, N, 1> x, r;
  Eigen::Matrix<double, N, N> J;
  bool valid = false, ok = false;
  bool lookup(const double* p) const {
    if (!valid) return false;
    for (int i = 0; i < N; ++i)
      if (x[i] != p[i]) return false;
    return true;
  }
  void store(const double* p) {
    for (int i = 0; i < N; ++i) x[i] = p[i];
    valid = true;
  }
  bool copy(double* out_r, double* out_J) const {
    if (!ok) return false;
    Eigen::Map<Eigen::Matrix<double, N, 1>> rm(out_r);
    rm = r;
    if (out_J) {
      Eigen::Map<Eigen::Matrix<double, N, N>> Jm(out_J);
      Jm = J;
    }
    return true;
  }
};

/// Stage 1 residual: backward flight over dt from x = (p_imp, v-) minus the measurement.
/// Analytic Jacobian from the flight's velocity sensitivities (the flight is invariant to
/// translation: d/dp is the identity).
template <typename Model>
struct PredictionResidual {
  static constexpr int NUM_PARAMETERS = 6;
  static constexpr int NUM_RESIDUALS = 6;
  const Model* model = nullptr;
  ball::BallState measured;
  ball::FlightSteps mesh, coarse;  ///< of the backward flight (duration -dt)
  /// The solve's flight budget and the work of one evaluation (see WorkBudget); no
  /// budget: unlimited.
  WorkBudget* budget = nullptr;
  int work = 0;
  // Every evaluation computes the Jacobian too (a coarse sensitivity flight, see
  // stage_flights) and caches it: the solver asks for the Jacobian at the trial point
  // it has just accepted, which is then free. Near the solution nearly every trial is
  // accepted.
  mutable FlightCache<6> cache;
  bool operator()(const double* x, double* r, double* J) const {
    if (!cache.lookup(x)) {
      const ball::BallState x0(Vec3(x[0], x[1], x[2]), Vec3(x[3], x[4], x[5]), measured.w);
      ball::BallState x1;
      Mat3 P, V;
      cache.store(x);
      cache.ok = (!budget || budget->take(work)) && stage_flights(*model, x0, mesh, coarse, x1, P, V);
      if (cache.ok) {
        cache.r << x1.p - measured.p, x1.v - measured.v;
        cache.J.setZero();
        cache.J.template topLeftCorner<3, 3>().setIdentity();
        cache.J.template topRightCorner<3, 3>() = P;
        cache.J.template bottomRightCorner<3, 3>() = V;
      }
    }
    return cache.copy(r, J);
  }
};

/// Stage 2 residual: forward flight over dt from (p_imp, v+, w+) minus the target.
template <typename Model>
struct ThrowResidual {
  static constexpr int NUM_PARAMETERS = 3;
  static constexpr int NUM_RESIDUALS = 3;
  const Model* model = nullptr;
  Vec3 p_imp = Vec3::Zero(), w_plus = Vec3::Zero(), target = Vec3::Zero();
  ball::FlightSteps mesh, coarse;  ///< of the forward flight
  WorkBudget* budget = nullptr;    ///< see PredictionResidual
  int work = 0, coarse_work = 0;   ///< of an evaluation, and of one on the coarse mesh alone
  /// Residual and Jacobian from the coarse mesh's flight alone (the spin loop's early
  /// passes, see ImpactSolver::throw_and_orient).
  bool coarse_only = false;
  mutable FlightCache<3> cache;  // see PredictionResidual
  bool operator()(const double* x, double* r, double* J) const {
    if (!cache.lookup(x)) {
      const ball::BallState x0(p_imp, Vec3(x[0], x[1], x[2]), w_plus);
      ball::BallState x1;
      Mat3 P, V;
      cache.store(x);
      if (coarse_only)
        cache.ok = (!budget || budget->take(coarse_work)) &&
                   ball::usable(ball::integrate_dopri5_fixed_dv(*model, x0, coarse, x1, &P, &V));
      else
        cache.ok = (!budget || budget->take(work)) && stage_flights(*model, x0, mesh, coarse, x1, P, V);
      if (cache.ok) {
        cache.r = x1.p - target;
        cache.J = P;
      }
    }
    return cache.copy(r, J);
  }
};

/// The rebound model for scalar T: the double model, or its Jet copy made at setup.
template <typename Rebound, typename T, typename R2, typename R3>
const auto& rebound_for(const Rebound& d, const R2& j2, const R3& j3) {
  if constexpr (std::is_same_v<T, double>) return d;
  else if constexpr (std::is_same_v<T, Jet<double, 2>>) return j2;
  else return j3;
}

/// Everything the orientation residuals read: the impact and the rebound model.
template <typename Rebound, typename RJ2, typename RJ3>
struct OrientationData {
  const Rebound* rebound = nullptr;
  const RJ2* rebound2 = nullptr;
  const RJ3* rebound3 = nullptr;
  Vec3 v_minus = Vec3::Zero(), v_plus = Vec3::Zero(), w_minus = Vec3::Zero();
  double target_x = 0.0, target_y = 0.0;
};

/// kSpinTarget residual in (theta, phi): tangential post-impact spin minus the target.
template <typename Data>
struct SpinResidual {
  static constexpr int NUM_PARAMETERS = 2;
  static constexpr int NUM_RESIDUALS = 2;
  const Data* d = nullptr;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const auto& rb = rebound_for<std::decay_t<decltype(*d->rebound)>, T>(*d->rebound, *d->rebound2, *d->rebound3);
    const Mat3T<T> R = paddle_rotation(x[0], x[1]);
    const Vec3T<T> vm = d->v_minus.template cast<T>(), vp = d->v_plus.template cast<T>(),
                   wm = d->w_minus.template cast<T>();
    const Vec3T<T> vc = rb.paddle_velocity(R, vm, vp, wm);
    const Vec3T<T> local_w = R.transpose() * rb.apply(R, vc, vm, wm).w;
    r[0] = local_w.x() - T(d->target_x);
    r[1] = local_w.y() - T(d->target_y);
    return true;
  }
};

/// kNormalVelocity residual in (theta, phi, s): v_ip(theta, phi) - s n(theta, phi).
template <typename Data>
struct NormalVelocityResidual {
  static constexpr int NUM_PARAMETERS = 3;
  static constexpr int NUM_RESIDUALS = 3;
  const Data* d = nullptr;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const auto& rb = rebound_for<std::decay_t<decltype(*d->rebound)>, T>(*d->rebound, *d->rebound2, *d->rebound3);
    const Mat3T<T> R = paddle_rotation(x[0], x[1]);
    const Vec3T<T> vc = rb.paddle_velocity(R, d->v_minus.template cast<T>(), d->v_plus.template cast<T>(),
                                           d->w_minus.template cast<T>());
    const Vec3T<T> e = vc - x[2] * R.col(2);
    for (int i = 0; i < 3; ++i) r[i] = e[i];
    return true;
  }
};

/// Gradient of |v_ip(theta, phi)|^2 (exact, by Jets): zero at an interior minimum. Used
/// to polish NLopt's minimum to machine precision (Newton through the LM solver with a
/// central-difference Hessian).
template <typename Data>
struct SpeedGradientResidual {
  static constexpr int NUM_PARAMETERS = 2;
  static constexpr int NUM_RESIDUALS = 2;
  const Data* d = nullptr;
  bool operator()(const double* x, double* r) const {
    using J = Jet<double, 2>;
    const Mat3T<J> R = paddle_rotation(J(x[0], 0), J(x[1], 1));
    const Vec3T<J> vc = d->rebound2->paddle_velocity(R, d->v_minus.template cast<J>(), d->v_plus.template cast<J>(),
                                                     d->w_minus.template cast<J>());
    const J f = vc.squaredNorm();
    r[0] = f.v[0];
    r[1] = f.v[1];
    return std::isfinite(r[0]) && std::isfinite(r[1]);
  }
};

}  // namespace detail

template <typename Model = ball::FlightModel<>, typename Rebound = ball::ReboundModel>
class ImpactSolver {
  using Rebound2 = std::decay_t<decltype(std::declval<const Rebound&>().template cast<Jet<double, 2>>())>;
  using Rebound3 = std::decay_t<decltype(std::declval<const Rebound&>().template cast<Jet<double, 3>>())>;
  using Data = detail::OrientationData<Rebound, Rebound2, Rebound3>;

 public:
  /// Setup: validates everything and throws std::invalid_argument naming the bad field.
  ImpactSolver(const Model& model, const Rebound& rebound, const ball::BallParams& ball,
               const ImpactOptions& options = ImpactOptions())
      : model_(model), rebound_(rebound), rebound2_(rebound.template cast<Jet<double, 2>>()),
        rebound3_(rebound.template cast<Jet<double, 3>>()), ball_(ball), options_(options),
        stage1_(options.lm), stage2_(options.lm), spin_lm_(options.orientation_lm), normal_lm_(options.orientation_lm),
        polish_lm_(polish_options(options)) {
    ball_.validate();
    options_.validate();
    if (!model_.valid()) throw std::invalid_argument("ImpactSolver: the flight model's parameters are not valid");
    mirror_law_ = mirror_law_applies(rebound_);
    symmetric_ = symmetric_about_normal(rebound_);
    data_.rebound = &rebound_;
    data_.rebound2 = &rebound2_;
    data_.rebound3 = &rebound3_;
  }

  const ImpactOptions& options() const { return options_; }
  /// Replaces the flight model and the rubber the solver plans with, between solves (the
  /// online identification's update, estimation/identification.h). False (nothing
  /// changes) for a flight model that is not valid. The fast-path declarations are
  /// probed again, as at setup.
  bool set_model(const Model& model, const Rebound& rebound) {
    if (!model.valid()) return false;
    model_ = model;
    rebound_ = rebound;
    rebound2_ = rebound.template cast<Jet<double, 2>>();
    rebound3_ = rebound.template cast<Jet<double, 3>>();
    mirror_law_ = mirror_law_applies(rebound_);
    symmetric_ = symmetric_about_normal(rebound_);
    return true;
  }
  const Model& model() const { return model_; }
  const Rebound& rebound() const { return rebound_; }
  const ball::BallParams& ball() const { return ball_; }
  /// Whether the rebound model has the structure under which zero incoming spin and a
  /// zero spin target give the closed-form mirror law (the elastic racket has).
  bool mirror_law() const { return mirror_law_; }

  /// The whole per-impact computation. Never throws; allocation-free except with
  /// OrientationRule::kMinimumSpeed. `plan.status` says whether the plan is usable.
  // (Defined after the class, not inline: the default instantiation is then compiled once,
  // in src/batting/, and a consumer's call does not instantiate the solver again.)
  ImpactStatus solve(const ball::BallState& measured, double dt_in, double dt_out, const Vec3& target,
                     ImpactPlan& plan);

  /// Stage 1 alone: the coming impact (p_imp, v-, w-) from the measurement.
  /// Starts the solve's flight budget (run() calls it first); plan.flight_work says the
  /// work done.
  ImpactStatus predict(const ball::BallState& measured, double dt_in, ImpactPlan& plan) {
    budget_.reset(options_.max_solve_work);
    const ImpactStatus status = predict_stage(measured, dt_in, plan);
    plan.flight_work = budget_.used;
    return status;
  }

 private:
  ImpactStatus predict_stage(const ball::BallState& measured, double dt_in, ImpactPlan& plan) {
    if (!measured.is_finite()) return ImpactStatus::kInvalidMeasurement;
    if (!interval_ok(dt_in)) return ImpactStatus::kInvalidInterval;
    ball::BallState forward;
    if (options_.prediction == PredictionMethod::kForward) {
      const ball::FlightSteps mesh = mesh_for(measured.v, measured.w, dt_in);
      const int steps = detail::mesh_steps(mesh);
      if (steps < 0 || !budget_.take(steps + steps / detail::kMeshStepsPerCountUnit + 1)) return ImpactStatus::kWorkLimit;
      if (!ball::usable(ball::integrate_dopri5_fixed_dv(model_, measured, mesh, forward)))
        return ImpactStatus::kPredictionFailed;
      plan.p_imp = forward.p;
      plan.v_minus = forward.v;
      plan.w_minus = forward.w;
      plan.stage1_status = nls::LmStatus::kOk;  // no solve: the forward flight is the prediction
      return ImpactStatus::kOk;
    }
    const ball::BallState guess = guess_flight(measured, dt_in);
    detail::PredictionResidual<Model> f;
    f.model = &model_;
    f.measured = measured;
    // The backward flight's mesh, graded from the guessed impact state.
    f.mesh = mesh_for(guess.v, measured.w, -dt_in);
    f.coarse = coarse_mesh_for(guess.v, measured.w, -dt_in);
    if (!fund(f)) return ImpactStatus::kWorkLimit;
    Vec6T<double> x;
    x << guess.p, guess.v;
    const nls::LmSummary s = stage1_.solve(f, x);
    plan.stage1_status = s.status;
    plan.stage1_iterations = s.iterations;
    if (!nls::usable(s.status) || !x.allFinite())
      return budget_.exceeded ? ImpactStatus::kWorkLimit : ImpactStatus::kPredictionFailed;
    plan.stage1_residual = std::sqrt(2.0 * s.final_cost);
    plan.p_imp = x.head<3>();
    plan.v_minus = x.tail<3>();
    plan.w_minus = measured.w;
    return stage_outcome(s, plan.stage1_residual,
                         budget_.exceeded ? ImpactStatus::kWorkLimit : ImpactStatus::kPredictionFailed);
  }

  /// Gives a stage residual the solve's budget and its work per evaluation; false when
  /// a mesh has more than max_flight_steps steps (the residual then never flies).
  template <typename F>
  bool fund(F& f) {
    const int fine = detail::mesh_steps(f.mesh), coarse = detail::mesh_steps(f.coarse);
    f.budget = &budget_;
    f.work = fine + detail::kSensitivityStepCost * coarse;
    if constexpr (std::is_same_v<F, detail::ThrowResidual<Model>>) f.coarse_work = detail::kSensitivityStepCost * coarse;
    const int counted = (fine < 0 ? options_.max_flight_steps : fine) + (coarse < 0 ? options_.max_flight_steps : coarse);
    return budget_.take(counted / detail::kMeshStepsPerCountUnit + 1) && fine >= 0 && coarse >= 0;
  }

  bool interval_ok(double dt) const {
    return std::isfinite(dt) && dt > options_.min_interval && dt <= options_.max_interval;
  }

  /// The meshes of a least-squares flight of dt (either sign) from v with spin w.
  /// Each with at most max_flight_steps steps (a longer flight fails before it starts).
  ball::FlightSteps mesh_for(const Vec3& v, const Vec3& w, double dt) const {
    ball::FlightSteps m = flight_mesh(model_, v, w, dt, options_.flight_tolerance, options_.flight_max_step);
    m.max_steps = options_.max_flight_steps;
    return m;
  }
  ball::FlightSteps coarse_mesh_for(const Vec3& v, const Vec3& w, double dt) const {
    ball::FlightSteps m = coarse_flight_mesh(model_, v, w, dt, options_.flight_tolerance, options_.flight_max_step);
    m.max_steps = options_.max_flight_steps;
    return m;
  }

  /// A stage's outcome from its solver summary and its residual (see stage_tolerance).
  ImpactStatus stage_outcome(const nls::LmSummary& s, double residual, ImpactStatus failure) const {
    if (!(residual <= options_.stage_failure)) return failure;
    if (residual <= options_.stage_tolerance || nls::is_ok(s.status)) return ImpactStatus::kOk;
    return ImpactStatus::kNotConverged;
  }

  /// The rebound commutes with every rotation about the paddle normal: each matrix has
  /// the form [[a, -b, 0], [b, a, 0], [0, 0, c]] (true of the elastic racket). A user's
  /// rebound type keeps this fast path by declaring `bool symmetric_about_normal() const`
  /// (docs/architecture.md, "Your own rubber"); the declaration is probed at setup.
  static bool symmetric_about_normal(const Rebound& rb) {
    if constexpr (std::is_same_v<Rebound, ball::ReboundModel>) {
      auto ok = [](const Mat3& M) {
        const double tol = 1e-14 * std::max(1.0, M.cwiseAbs().maxCoeff());
        return std::abs(M(0, 0) - M(1, 1)) <= tol && std::abs(M(0, 1) + M(1, 0)) <= tol &&
               std::abs(M(0, 2)) <= tol && std::abs(M(1, 2)) <= tol && std::abs(M(2, 0)) <= tol &&
               std::abs(M(2, 1)) <= tol;
      };
      return ok(rb.Avv) && ok(rb.Avw) && ok(rb.Awv) && ok(rb.Aww);
    } else if constexpr (detail::declares_symmetry<Rebound>::value) {
      if (!rb.symmetric_about_normal()) return false;
      // Probe: the impact seen from a paddle turned about its normal is the same impact.
      const Mat3 R = paddle_rotation(0.3, -0.2);
      const Mat3 Rz = R * Eigen::AngleAxisd(0.7, Vec3::UnitZ()).toRotationMatrix();
      const Vec3 vc(0.1, -0.2, 0.4), vm(0.8, 0.3, -2.5), wm(5.0, -7.0, 3.0);
      const ball::PostImpact a = rb.apply(R, vc, vm, wm), b = rb.apply(Rz, vc, vm, wm);
      const double scale = 1.0 + vm.norm() + wm.norm();
      if (!((a.v - b.v).norm() <= 1e-9 * scale && (a.w - b.w).norm() <= 1e-9 * scale))
        throw std::invalid_argument(
            "ImpactSolver: the rebound declares symmetric_about_normal() but an impact changes when the paddle "
            "turns about its normal (probe at theta 0.3, phi -0.2, 0.7 rad about n)");
      return true;
    } else {
      return false;
    }
  }

  /// The mirror law: a purely normal relative velocity maps to a purely normal one and
  /// creates no spin, so with no spin in or out the paddle normal is along v+ - v-. A
  /// user's rebound type keeps this fast path by declaring `bool mirror_law() const`;
  /// the declaration is probed at setup.
  static bool mirror_law_applies(const Rebound& rb) {
    if constexpr (std::is_same_v<Rebound, ball::ReboundModel>) {
      // A purely normal relative velocity must map to a purely normal one and create no spin.
      const double tol = 1e-14;
      return std::abs(rb.Avv(0, 2)) < tol && std::abs(rb.Avv(1, 2)) < tol && std::abs(rb.Avv(2, 0)) < tol &&
             std::abs(rb.Avv(2, 1)) < tol && rb.Awv.col(2).norm() < tol && rb.Avv(2, 2) < 0.0 &&
             std::abs(rb.Avv(0, 1)) < tol && std::abs(rb.Avv(1, 0)) < tol;
    } else if constexpr (detail::declares_mirror_law<Rebound>::value) {
      if (!rb.mirror_law()) return false;
      // Probe: normal relative velocities of two sizes, no spin, two paddle poses.
      for (const Mat3& R : {paddle_rotation(0.0, 0.0), paddle_rotation(0.4, 0.25)}) {
        const Vec3 n = R.col(2), vc(0.2, -0.1, 0.3);
        for (const double speed : {0.5, 6.0}) {
          const Vec3 vm = vc - speed * n;
          const ball::PostImpact out = rb.apply(R, vc, vm, Vec3::Zero());
          const Vec3 rel = out.v - vc;
          if (!((rel - rel.dot(n) * n).norm() <= 1e-9 * speed && out.w.norm() <= 1e-9 * speed &&
                rel.dot(n) > 0.0))
            throw std::invalid_argument(
                "ImpactSolver: the rebound declares mirror_law() but a normal impact without spin does not "
                "rebound along the normal without spin (probe at " + std::to_string(speed) + " m/s)");
        }
      }
      return true;
    } else {
      return false;
    }
  }

  /// The simplified free flight of the initial guesses (signed duration).
  ball::BallState guess_flight(const ball::BallState& x0, double dt) const {
    if (options_.initial_guess == InitialGuess::kDragFree)
      return ball::drag_free_flight<double>(x0, dt, model_.gravity);
    const double kd = model_.coefficients.template kd<double>(x0.v, x0.w);
    return ball::linear_drag_flight<double>(x0, dt, kd * x0.v.norm(), model_.gravity);
  }

  /// Closed-form guess for stage 2: the velocity whose simplified flight hits the target.
  Vec3 guess_throw(const Vec3& p0, const Vec3& target, double T) const {
    const double g = model_.gravity;
    Vec3 v = (target - p0) / T;
    v.z() += 0.5 * g * T;  // the parabola through both points
    if (options_.initial_guess == InitialGuess::kDragFree) return v;
    const double c = model_.coefficients.template kd<double>(v, Vec3::Zero()) * v.norm();
    if (!(c > 1e-12)) return v;
    // p(T) = p0 - (g/c) T e3 + (v0 + g/c e3)(1 - e^{-cT}) / c  solved for v0.
    Vec3 u = target - p0;
    u.z() += g / c * T;
    Vec3 v0 = u * (c / -std::expm1(-c * T));
    v0.z() -= g / c;
    return v0;
  }

  ImpactStatus run(const ball::BallState& measured, double dt_in, double dt_out, const Vec3& target,
                   ImpactPlan& plan) {
    if (!measured.is_finite()) return ImpactStatus::kInvalidMeasurement;
    if (!interval_ok(dt_in) || !interval_ok(dt_out)) return ImpactStatus::kInvalidInterval;
    if (!target.allFinite()) return ImpactStatus::kInvalidTarget;
    ImpactStatus status = predict(measured, dt_in, plan);  // starts the flight budget
    if (usable(status)) status = throw_and_orient(target, dt_out, status, plan);
    plan.flight_work = budget_.used;
    return status;
  }

  /// Stage 2 and the orientation rule, after stage 1.
  ImpactStatus throw_and_orient(const Vec3& target, double dt_out, ImpactStatus status, ImpactPlan& plan) {

    // Stage 2 and the orientation rule, iterated on the post-impact spin.
    detail::ThrowResidual<Model> f;
    f.model = &model_;
    f.p_imp = plan.p_imp;
    f.target = target;
    Vec3 v_plus = guess_throw(plan.p_imp, target, dt_out);
    if (!v_plus.allFinite()) return ImpactStatus::kThrowFailed;
    if (v_plus.norm() > 2.0 * options_.max_throw_speed) return ImpactStatus::kUnphysicalThrow;
    Vec3 w_plus = initial_spin_guess(plan);

    bool stage2_converged = true, spin_converged = false;
    Mat3 B = -Mat3::Identity();
    Vec3 w_prev = Vec3::Zero(), F_prev = Vec3::Zero();
    // The early passes, while the spin still moves by more than kAccuratePassSpin, fly
    // stage 2 on the Jacobian's coarse mesh alone (~3x less work; its fixed point lies
    // within ~1e-4 rad/s of the accurate one); the passes that converge fly on the
    // accurate mesh, so the plan is that of the accurate flight. Skipped where one pass
    // is enough (zero spin and the mirror law: the spin stays exactly zero).
    constexpr double kAccuratePassSpin = 1e-3;  // rad/s
    bool coarse_pass = !(mirror_law_ && options_.orientation == OrientationRule::kSpinTarget &&
                         w_plus.squaredNorm() == 0.0 && plan.w_minus.squaredNorm() == 0.0 &&
                         options_.spin_target_x == 0.0 && options_.spin_target_y == 0.0);
    bool update_broyden = true;
    for (int it = 0; it < options_.max_spin_iterations; ++it) {
      plan.spin_iterations = it + 1;
      if (it + 1 == options_.max_spin_iterations) coarse_pass = false;  // the last pass is accurate
      f.w_plus = w_plus;
      f.mesh = mesh_for(v_plus, w_plus, dt_out);
      f.coarse = coarse_mesh_for(v_plus, w_plus, dt_out);
      f.cache.valid = false;
      f.coarse_only = coarse_pass;
      if (!fund(f)) return ImpactStatus::kWorkLimit;
      const nls::LmSummary s = stage2_.solve(f, v_plus);
      plan.stage2_status = s.status;
      plan.stage2_iterations += s.iterations;
      const ImpactStatus failure = budget_.exceeded ? ImpactStatus::kWorkLimit : ImpactStatus::kThrowFailed;
      if (!nls::usable(s.status) || !v_plus.allFinite()) return failure;
      plan.stage2_residual = std::sqrt(2.0 * s.final_cost);
      const ImpactStatus stage = stage_outcome(s, plan.stage2_residual, failure);
      if (!usable(stage)) return stage;
      stage2_converged = stage == ImpactStatus::kOk;
      if (v_plus.norm() > options_.max_throw_speed) return ImpactStatus::kUnphysicalThrow;
      plan.v_plus = v_plus;
      const int orientation_before = plan.orientation_iterations;
      const ImpactStatus os = orient(plan);
      const bool funded = budget_.take(detail::kOrientationIterationCost * (plan.orientation_iterations - orientation_before));
      if (!usable(os)) return os;
      if (os != ImpactStatus::kOk) status = os;
      // Fixed point w = G(w) of "stage 2 flies with w, the rule predicts G(w)", solved by
      // Broyden's method on F(w) = G(w) - w from B = -I (the first step is the plain
      // fixed-point step; later ones are superlinear where plain iteration crawls).
      const Vec3 F = plan.w_plus - w_plus;
      if (!coarse_pass && F.norm() <= options_.spin_tolerance) {
        spin_converged = true;
        break;
      }
      // Out of work: an accurate pass is a plan whose spin has not converged (degraded,
      // as at the pass cap); a coarse one is no plan.
      if (!funded) {
        if (coarse_pass) return ImpactStatus::kWorkLimit;
        break;
      }
      if (it > 0 && update_broyden) {
        const Vec3 s_step = w_plus - w_prev, y = F - F_prev;
        const double ss = s_step.squaredNorm();
        if (ss > 0.0) B += (y - B * s_step) * s_step.transpose() / ss;
      }
      // Across the switch to accurate passes F jumps by the meshes' difference: no update.
      update_broyden = !(coarse_pass && F.norm() <= kAccuratePassSpin);
      if (!update_broyden) coarse_pass = false;
      Vec3 step = -F;  // fixed-point step
      const Eigen::FullPivLU<Mat3> lu(B);
      if (it > 0 && lu.isInvertible()) {
        const Vec3 broyden = -lu.solve(F);
        if (broyden.allFinite() && broyden.norm() <= 10.0 * F.norm() + 1e-12) step = broyden;
        else B = -Mat3::Identity();
      }
      w_prev = w_plus;
      F_prev = F;
      w_plus += step;
    }
    // Not converged on the spin: stage 2 flew with a spin other than the one predicted.
    if ((!stage2_converged || !spin_converged) && status == ImpactStatus::kOk) status = ImpactStatus::kNotConverged;
    return finish(plan, status);
  }

  /// The spin stage 2 starts from: zero incoming spin and a zero target give zero.
  Vec3 initial_spin_guess(const ImpactPlan& plan) const {
    if (plan.w_minus.squaredNorm() == 0.0 && options_.orientation == OrientationRule::kSpinTarget &&
        options_.spin_target_x == 0.0 && options_.spin_target_y == 0.0)
      return Vec3::Zero();
    return plan.w_minus;  // a first pass; the loop converges on the predicted spin
  }

  /// Orientation and paddle velocity for the current (v-, w-, v+); sets w+.
  ImpactStatus orient(ImpactPlan& plan) {
    const Vec3 dv = plan.v_plus - plan.v_minus;
    if (!(dv.norm() > options_.min_velocity_change)) return ImpactStatus::kNoNormal;
    const Vec3 mirror_n = dv.normalized();
    double theta, phi;
    normal_to_angles(mirror_n, theta, phi);
    // The residuals read the rebound models through data_: point it at this object's own
    // copies here, not only in the constructor, so that a copied or moved solver (the
    // juggling loop holds its solver by value) never reads a destroyed one.
    data_.rebound = &rebound_;
    data_.rebound2 = &rebound2_;
    data_.rebound3 = &rebound3_;
    data_.v_minus = plan.v_minus;
    data_.v_plus = plan.v_plus;
    data_.w_minus = plan.w_minus;
    data_.target_x = options_.spin_target_x;
    data_.target_y = options_.spin_target_y;
    ImpactStatus status = ImpactStatus::kOk;
    switch (options_.orientation) {
      case OrientationRule::kSpinTarget: {
        const bool closed = mirror_law_ && plan.w_minus.squaredNorm() == 0.0 && options_.spin_target_x == 0.0 &&
                            options_.spin_target_y == 0.0;
        if (!closed) {
          detail::SpinResidual<Data> f{&data_};
          Eigen::Vector2d x(theta, phi);
          const nls::LmSummary s = spin_lm_.solve(f, x);
          plan.orientation_iterations += s.iterations;
          if (!nls::usable(s.status) || !x.allFinite()) return ImpactStatus::kOrientationFailed;
          theta = x[0];
          phi = x[1];
          plan.orientation_residual = std::sqrt(2.0 * s.final_cost);
          status = stage_outcome(s, plan.orientation_residual, ImpactStatus::kOrientationFailed);
          if (!usable(status)) return status;
        }
        break;
      }
      case OrientationRule::kNormalVelocity: {
        detail::NormalVelocityResidual<Data> f{&data_};
        const Mat3 R0 = paddle_rotation(theta, phi);
        const Vec3 vc0 = rebound_.paddle_velocity(R0, plan.v_minus, plan.v_plus, plan.w_minus);
        Eigen::Vector3d x(theta, phi, vc0.dot(R0.col(2)));
        const nls::LmSummary s = normal_lm_.solve(f, x);
        plan.orientation_iterations += s.iterations;
        if (!nls::usable(s.status) || !x.allFinite()) return ImpactStatus::kOrientationFailed;
        theta = x[0];
        phi = x[1];
        plan.orientation_residual = std::sqrt(2.0 * s.final_cost);
        status = stage_outcome(s, plan.orientation_residual, ImpactStatus::kOrientationFailed);
        if (!usable(status)) return status;
        break;
      }
      case OrientationRule::kMinimumSpeed: {
        if (!minimum_speed(theta, phi, plan)) {
          // No feasible minimum found: out of range when even the mirror normal is too tilted.
          return std::acos(std::clamp(mirror_n.z(), -1.0, 1.0)) > options_.max_tilt
                     ? ImpactStatus::kOrientationOutOfRange
                     : ImpactStatus::kOrientationFailed;
        }
        break;
      }
    }
    // Canonical angles. For a rubber symmetric about its normal only n matters: take
    // the angles of n (the least squares may wander past phi = +-pi/2). Otherwise wrap
    // theta into (-pi, pi] and keep the rotation the solve found.
    if (symmetric_) {
      const Mat3 R = paddle_rotation(theta, phi);
      normal_to_angles(R.col(2), theta, phi);
    } else {
      theta = std::atan2(std::sin(theta), std::cos(theta));
    }
    if (theta <= -kPi) theta = kPi;
    plan.theta = theta;
    plan.phi = phi;
    plan.world_R_paddle = paddle_rotation(theta, phi);
    plan.normal = plan.world_R_paddle.col(2);
    plan.world_v_paddle = rebound_.paddle_velocity(plan.world_R_paddle, plan.v_minus, plan.v_plus, plan.w_minus);
    plan.world_w_paddle.setZero();
    plan.w_plus = rebound_.apply(plan.world_R_paddle, plan.world_v_paddle, plan.v_minus, plan.w_minus).w;
    return status;
  }

  struct SpeedObjective {
    const Data* d;
    const Rebound2* rb;
  };
  static double speed_objective(unsigned n, const double* x, double* grad, void* data) {
    (void)n;
    const SpeedObjective* o = static_cast<const SpeedObjective*>(data);
    using J = Jet<double, 2>;
    const J th(x[0], 0), ph(x[1], 1);
    const Mat3T<J> R = paddle_rotation(th, ph);
    const Vec3T<J> vc = o->rb->paddle_velocity(R, o->d->v_minus.template cast<J>(), o->d->v_plus.template cast<J>(),
                                               o->d->w_minus.template cast<J>());
    const J f = vc.squaredNorm();
    if (grad) {
      grad[0] = f.v[0];
      grad[1] = f.v[1];
    }
    return f.a;
  }

  static double tilt_constraint(unsigned n, const double* x, double* grad, void* data) {
    (void)n;
    const double c = *static_cast<const double*>(data);  // cos(max_tilt)
    if (grad) {
      grad[0] = std::sin(x[0]) * std::cos(x[1]);
      grad[1] = std::cos(x[0]) * std::sin(x[1]);
    }
    return c - std::cos(x[0]) * std::cos(x[1]);
  }

  /// One bounded, tilt-constrained NLopt minimisation of |v_ip|^2 from x.
  bool run_nlopt(nlopt_algorithm algorithm, const double* lb, const double* ub, double cos_max_tilt, double* x,
                 double& fmin, ImpactPlan& plan) {
    nlopt_opt opt = nlopt_create(algorithm, 2);
    if (!opt) return false;
    nlopt_set_lower_bounds(opt, lb);
    nlopt_set_upper_bounds(opt, ub);
    SpeedObjective obj{&data_, &rebound2_};
    nlopt_set_min_objective(opt, &ImpactSolver::speed_objective, &obj);
    // The tilt bound as a constraint: cos(theta) cos(phi) >= cos(max_tilt).
    nlopt_add_inequality_constraint(opt, &ImpactSolver::tilt_constraint, &cos_max_tilt, 1e-12);
    // The minimum is flat (f = |v_ip|^2 is quadratic in the angles): stop on the angles,
    // not on f, whose relative change resolves the angles only to ~sqrt(eps).
    nlopt_set_xtol_abs1(opt, 1e-14);
    nlopt_set_maxeval(opt, 500);
    const nlopt_result r = nlopt_optimize(opt, x, &fmin);
    plan.orientation_iterations += nlopt_get_numevals(opt);
    nlopt_destroy(opt);
    if (r < 0 && r != NLOPT_ROUNDOFF_LIMITED) return false;
    return std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(fmin) &&
           std::cos(x[0]) * std::cos(x[1]) >= cos_max_tilt - 1e-9;
  }

  bool minimum_speed(double& theta, double& phi, ImpactPlan& plan) {
    if (plan.spin_iterations > 1) {  // warm start from the previous pass: keeps the spin loop on one branch
      theta = plan.theta;
      phi = plan.phi;
    }
    const double lb[2] = {options_.theta_min, options_.phi_min}, ub[2] = {options_.theta_max, options_.phi_max};
    const double cos_max_tilt = std::cos(options_.max_tilt);
    const double start[2] = {std::clamp(theta, lb[0], ub[0]), std::clamp(phi, lb[1], ub[1])};
    double x[2] = {start[0], start[1]};
    double fmin = 0.0;
    // SLSQP with the exact gradient; if it fails (it can, far from the mirror normal),
    // derivative-free COBYLA from the same start.
    bool ok = run_nlopt(NLOPT_LD_SLSQP, lb, ub, cos_max_tilt, x, fmin, plan);
    if (!ok) {
      x[0] = start[0];
      x[1] = start[1];
      ok = run_nlopt(NLOPT_LN_COBYLA, lb, ub, cos_max_tilt, x, fmin, plan);
    }
    if (!ok) return false;
    theta = x[0];
    phi = x[1];
    // Polish an interior minimum: the gradient is zero there (NLopt stops on the angles
    // to ~1e-8; the spin after the impact, ~150 rad/s per rad, needs better).
    const double margin = 1e-6;
    const bool interior = x[0] > lb[0] + margin && x[0] < ub[0] - margin && x[1] > lb[1] + margin &&
                          x[1] < ub[1] - margin && std::cos(x[0]) * std::cos(x[1]) > cos_max_tilt + margin;
    if (interior) {
      detail::SpeedGradientResidual<Data> g{&data_};
      Eigen::Vector2d y(x[0], x[1]);
      const nls::LmSummary s = polish_lm_.solve(g, y);
      plan.orientation_iterations += s.iterations;
      if (nls::usable(s.status) && y.allFinite() && std::abs(y[0] - x[0]) < 1e-3 && std::abs(y[1] - x[1]) < 1e-3) {
        theta = y[0];
        phi = y[1];
      }
    }
    plan.orientation_residual = std::sqrt(std::max(0.0, fmin));  // the minimum speed itself
    return true;
  }

  /// Range checks and the paddle placement.
  ImpactStatus finish(ImpactPlan& plan, ImpactStatus status) const {
    if (plan.theta < options_.theta_min - 1e-12 || plan.theta > options_.theta_max + 1e-12 ||
        plan.phi < options_.phi_min - 1e-12 || plan.phi > options_.phi_max + 1e-12)
      return ImpactStatus::kOrientationOutOfRange;
    if (std::acos(std::clamp(plan.normal.z(), -1.0, 1.0)) > options_.max_tilt)
      return ImpactStatus::kOrientationOutOfRange;
    if (!(plan.world_v_paddle.norm() <= options_.max_paddle_speed)) return ImpactStatus::kPaddleTooFast;
    if (!(plan.normal.dot(plan.v_minus - plan.world_v_paddle) < 0.0)) return ImpactStatus::kNotApproaching;
    plan.world_p_paddle = options_.placement == PaddlePlacement::kSurfaceContact
                              ? Vec3(plan.p_imp - ball_.radius * plan.normal)
                              : plan.p_imp;
    return status;
  }

  Model model_;
  Rebound rebound_;
  Rebound2 rebound2_;
  Rebound3 rebound3_;
  ball::BallParams ball_;
  ImpactOptions options_;
  bool mirror_law_ = false;
  bool symmetric_ = false;
  Data data_;
  detail::WorkBudget budget_;
  nls::LevenbergMarquardt<detail::PredictionResidual<Model>> stage1_;
  nls::LevenbergMarquardt<detail::ThrowResidual<Model>> stage2_;
  nls::LevenbergMarquardt<detail::SpinResidual<Data>> spin_lm_;
  nls::LevenbergMarquardt<detail::NormalVelocityResidual<Data>> normal_lm_;
  nls::LevenbergMarquardt<detail::SpeedGradientResidual<Data>> polish_lm_;

  static nls::LmOptions polish_options(const ImpactOptions& o) {
    nls::LmOptions p = o.orientation_lm;
    p.jacobian = nls::JacobianMode::kCentralDifference;
    return p;
  }
};

template <typename Model, typename Rebound>
ImpactStatus ImpactSolver<Model, Rebound>::solve(const ball::BallState& measured, double dt_in, double dt_out,
                                                 const Vec3& target, ImpactPlan& plan) {
  const auto t0 = std::chrono::steady_clock::now();
  plan = ImpactPlan();
  plan.status = run(measured, dt_in, dt_out, target, plan);
  plan.solve_time_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return plan.status;
}

/// The defaults of docs/model.md sections 1-2: the table-tennis ball, constant aerodynamic
/// coefficients and the elastic racket (k_p = 1.9e-3 kg, e = 0.8). Setup: throws
/// std::invalid_argument for bad options or ball parameters. Compiled in src/batting/.
ImpactSolver<> make_default_impact_solver(const ImpactOptions& options = ImpactOptions(),
                                          const ball::BallParams& ball = ball::BallParams());

// The default solver (constant-coefficient flight, ReboundModel) is compiled once, in
// src/batting/impact_solver.cpp. A user's own flight model or rebound type instantiates the
// solver from the templates above, with the same inlining as the default.
extern template class ImpactSolver<ball::FlightModel<>, ball::ReboundModel>;

}  // namespace juggler::batting
