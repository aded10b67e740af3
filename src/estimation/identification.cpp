// Online identification (see include/juggler/estimation/identification.h and
// docs/identification.md).
#include "juggler/estimation/identification.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Cholesky>

#include "juggler/core/validate.h"
#include "juggler/estimation/window_residual.h"  // propagate
#include "juggler/nls/levenberg_marquardt.h"

namespace juggler::estimation {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMm = 1e-3, kCmS = 1e-2;  // units of the flight fit's state parameters

struct Frame {
  double t = 0.0;
  Vec3 p = Vec3::Zero();
  Mat3 W = Mat3::Identity();  // whitening: L^-1, L L^T = covariance
};

/// One flight: frames[0..count) fitted from the state at frames[0].t (anchor + scaled
/// corrections), drag k_d = kd_unit * x[6], and (fit_lift) k_l = kl_unit * x[7]; the
/// spin held.
struct FlightData {
  const Frame* frames = nullptr;
  int count = 0;
  Vec3 p_anchor = Vec3::Zero(), v_anchor = Vec3::Zero(), w = Vec3::Zero();
  double kd_unit = 1.0, kl_unit = 1.0, kl_fixed = 0.0, gravity = kGravity, max_step = 0.005;
  bool fit_lift = false;
};

ball::BallState start_state(const FlightData& d, const double* x) {
  ball::BallState s;
  s.p = d.p_anchor + kMm * Vec3(x[0], x[1], x[2]);
  s.v = d.v_anchor + kCmS * Vec3(x[3], x[4], x[5]);
  s.w = d.w;
  return s;
}
ball::FlightModel<> flight_model(const FlightData& d, const double* x) {
  return ball::FlightModel<>(ball::ConstantCoefficients(d.kd_unit * x[6], d.fit_lift ? d.kl_unit * x[7] : d.kl_fixed),
                             d.gravity);
}

struct FlightResidual {
  static constexpr int NUM_PARAMETERS = Eigen::Dynamic;
  static constexpr int MAX_PARAMETERS = 8;
  static constexpr int NUM_RESIDUALS = Eigen::Dynamic;
  static constexpr int MAX_RESIDUALS = 3 * kMaxFlightFrames;
  const FlightData* d = nullptr;
  int NumParameters() const { return d->fit_lift ? 8 : 7; }
  int NumResiduals() const { return 3 * d->count; }
  bool operator()(const double* x, double* r) const {
    const ball::FlightModel<> model = flight_model(*d, x);
    if (!model.valid()) return false;
    ball::BallState s = start_state(*d, x);
    double t = d->frames[0].t;
    for (int k = 0; k < d->count; ++k) {
      const Frame& f = d->frames[k];
      if (f.t > t && !propagate(model, s, f.t - t, d->max_step, s)) return false;
      t = f.t;
      const Vec3 e = f.W * (s.p - f.p);
      r[3 * k] = e[0];
      r[3 * k + 1] = e[1];
      r[3 * k + 2] = e[2];
    }
    return true;
  }
};

/// One impact, for the rebound fit: r = L^-1 (v+(e, k_p) - v+ measured).
struct ImpactDatum {
  Mat3 R = Mat3::Identity();
  Vec3 v_c = Vec3::Zero(), v_minus = Vec3::Zero(), w_minus = Vec3::Zero(), v_plus = Vec3::Zero();
  Mat3 W = Mat3::Identity();
};

/// v+ of the elastic racket (ball/rebound.h: tangential_impulse_rebound) with
/// alpha = k_p / m, written out so that a residual evaluation builds no matrix.
Vec3 racket_v_plus(const ImpactDatum& d, double alpha, double e, double radius) {
  const Vec3 u = d.R.transpose() * (d.v_minus - d.v_c);
  const Vec3 wl = d.R.transpose() * d.w_minus;
  const Vec3 out((1.0 - alpha) * u.x() + alpha * radius * wl.y(), (1.0 - alpha) * u.y() - alpha * radius * wl.x(),
                 -e * u.z());
  return d.v_c + d.R * out;
}

struct ImpactResidual {
  static constexpr int NUM_PARAMETERS = 2;  // e, k_p / k_p nominal
  static constexpr int NUM_RESIDUALS = Eigen::Dynamic;
  static constexpr int MAX_RESIDUALS = 3 * kMaxIdentificationWindow;
  const ImpactDatum* data = nullptr;  // a ring: count entries from `first`
  int count = 0, first = 0, capacity = 1;
  double alpha_unit = 1.0, radius = 0.02;
  int NumParameters() const { return 2; }
  int NumResiduals() const { return 3 * count; }
  bool operator()(const double* x, double* r) const {
    for (int i = 0; i < count; ++i) {
      const ImpactDatum& d = data[(first + i) % capacity];
      const Vec3 e = d.W * (racket_v_plus(d, alpha_unit * x[1], x[0], radius) - d.v_plus);
      r[3 * i] = e[0];
      r[3 * i + 1] = e[1];
      r[3 * i + 2] = e[2];
    }
    return true;
  }
};

nls::LmOptions fit_options(double loss_scale, bool robust) {
  nls::LmOptions o;
  o.jacobian = nls::JacobianMode::kCentralDifference;
  o.max_iterations = 40;
  o.step_tolerance = 1e-9;
  o.function_tolerance = 1e-10;
  if (robust) {
    o.loss.kind = nls::LossKind::kHuber;
    o.loss.scale = loss_scale;
    o.loss_block_size = 3;
  }
  return o;
}

/// A pooled estimate from per-flight values and variances: the inverse-variance mean, its
/// sd scaled up by the scatter when the values disagree beyond their sd (Birge ratio).
void pool(const double* value, const double* var, int n, double& mean, double& sd) {
  double sw = 0.0, swx = 0.0;
  for (int i = 0; i < n; ++i) {
    sw += 1.0 / var[i];
    swx += value[i] / var[i];
  }
  mean = swx / sw;
  double chi2 = 0.0;
  for (int i = 0; i < n; ++i) chi2 += (value[i] - mean) * (value[i] - mean) / var[i];
  const double birge = n > 1 ? std::max(1.0, chi2 / (n - 1)) : 1.0;
  sd = std::sqrt(birge / sw);
}

/// Moves `current` towards `target` (clamped to [lo, hi]) by at most max_change of itself.
bool step_towards(double& current, double target, double lo, double hi, double max_change) {
  target = std::clamp(target, lo, hi);
  const double limit = max_change * std::abs(current);
  const double next = current + std::clamp(target - current, -limit, limit);
  if (next == current) return false;
  current = next;
  return true;
}

/// A ring of per-flight or per-impact values.
struct Ring {
  std::array<double, kMaxIdentificationWindow> value{}, var{};
  int count = 0, next = 0, size = 1;
  void push(double x, double v) {
    value[static_cast<std::size_t>(next)] = x;
    var[static_cast<std::size_t>(next)] = v;
    next = (next + 1) % size;
    count = std::min(count + 1, size);
  }
};

}  // namespace

void IdentificationOptions::validate() const {
  const Validator v("IdentificationOptions");
  v.require(window_flights >= 1 && window_flights <= kMaxIdentificationWindow, "window_flights", window_flights,
            "in [1, 64] flights");
  v.require(window_impacts >= 1 && window_impacts <= kMaxIdentificationWindow, "window_impacts", window_impacts,
            "in [1, 64] impacts");
  v.require(min_flights >= 1 && min_flights <= window_flights, "min_flights", min_flights, "in [1, window_flights]");
  v.require(min_impacts >= 1 && min_impacts <= window_impacts, "min_impacts", min_impacts, "in [1, window_impacts]");
  v.require(std::isfinite(max_relative_sd) && max_relative_sd > 0 && max_relative_sd <= 1, "max_relative_sd",
            max_relative_sd, "in (0, 1]");
  v.require(std::isfinite(max_change) && max_change > 0 && max_change <= 1, "max_change", max_change, "in (0, 1]");
  const auto factor_bounds = [&v](const char* field, const std::array<double, 2>& b) {
    v.require(std::isfinite(b[0]) && std::isfinite(b[1]) && b[0] > 0 && b[0] <= 1 && b[1] >= 1 && b[1] <= 100, field,
              b[0], "[lo, hi] factors of the nominal value with 0 < lo <= 1 <= hi <= 100");
  };
  factor_bounds("drag_bounds", drag_bounds);
  factor_bounds("lift_bounds", lift_bounds);
  factor_bounds("tangential_bounds", tangential_bounds);
  v.require(std::isfinite(restitution_bounds[0]) && std::isfinite(restitution_bounds[1]) &&
                restitution_bounds[0] > 0 && restitution_bounds[0] < restitution_bounds[1] &&
                restitution_bounds[1] <= 1,
            "restitution_bounds", restitution_bounds[0], "[lo, hi] with 0 < lo < hi <= 1");
  v.require(min_flight_frames >= 8 && min_flight_frames <= kMaxFlightFrames, "min_flight_frames", min_flight_frames,
            "in [8, 256] frames");
  v.range("impact_margin", impact_margin, 0.0, 0.2, "a margin in [0, 0.2] s");
  v.range("loss_scale", loss_scale, 0.5, 100.0, "a scale in [0.5, 100] standard deviations");
  v.require(std::isfinite(max_step) && max_step > 0 && max_step <= 0.05, "max_step", max_step, "in (0, 0.05] s");
}

struct ModelIdentifier::Impl {
  IdentificationOptions o;
  ball::BallParams ball;
  double kd0, kl0, kp0, e0, gravity;
  ModelEstimate est;
  bool changed = false;
  bool lift_observable = false;  // the flights show the Magnus force: fit k_l from now on

  std::vector<Frame> frames;  // the current flight's (capacity kMaxFlightFrames)
  int count = 0;
  double t_start = 0.0;       // the flight's start (the previous impact, or t0)
  Vec3 w_flight = Vec3::Zero();
  bool have_previous = false; // an impact whose incoming velocity is known
  ImpactDatum pending;        // that impact (v+ still missing)
  Mat3 pending_cov = Mat3::Identity();  // its incoming velocity's covariance
  bool pending_valid = false;

  Ring drag, lift_value;      // per-flight k_d (and k_l when fitted)
  Ring lift_info;             // per-flight Fisher information of k_l (value; var unused)
  std::vector<ImpactDatum> impacts;  // ring of window_impacts
  int impact_count = 0, impact_next = 0;

  FlightData fd;
  nls::LevenbergMarquardt<FlightResidual> flight_lm;
  nls::LevenbergMarquardt<ImpactResidual> impact_lm;
  nls::LevenbergMarquardt<FlightResidual>::SquareMatrix flight_cov;
  nls::LevenbergMarquardt<ImpactResidual>::SquareMatrix impact_cov;
  std::vector<double> r0, r1;  // residual scratch (3 kMaxFlightFrames)

  Impl(const IdentificationOptions& opt, const ball::BallParams& b, double k_p, double e, double g)
      : o((opt.validate(), opt)),
        ball((b.validate(), b)),
        kd0(b.kd()),
        kl0(b.kl()),
        kp0(k_p),
        e0(e),
        gravity(g),
        flight_lm(fit_options(opt.loss_scale, true)),
        impact_lm(fit_options(opt.loss_scale, false)) {
    const Validator v("ModelIdentifier");
    v.require(std::isfinite(k_p) && k_p > 0, "k_p", k_p, "a finite value > 0 (kg)");
    v.require(std::isfinite(e) && e > 0 && e <= 1, "restitution", e, "in (0, 1]");
    v.require(std::isfinite(g) && g >= 0, "gravity", g, "a finite value >= 0 (m/s^2)");
    v.require(kd0 > 0, "ball.kd()", kd0, "> 0: drag is identified relative to a nominal k_d");
    frames.resize(kMaxFlightFrames);
    impacts.resize(static_cast<std::size_t>(o.window_impacts));
    r0.resize(3 * kMaxFlightFrames);
    r1.resize(3 * kMaxFlightFrames);
    drag.size = lift_value.size = lift_info.size = o.window_flights;
    reset(0.0, Vec3::Zero());
  }

  void reset(double t0, const Vec3& w0) {
    est = ModelEstimate();
    est.drag = {kd0, kInf, false, 0};
    est.lift = {kl0, kInf, false, 0};
    est.restitution = {e0, kInf, false, 0};
    est.tangential = {kp0, kInf, false, 0};
    est.model_kd = kd0;
    est.model_kl = kl0;
    est.model_e = e0;
    est.model_kp = kp0;
    changed = false;
    lift_observable = false;
    count = 0;
    t_start = t0;
    w_flight = w0.allFinite() ? w0 : Vec3::Zero();
    have_previous = pending_valid = false;
    drag.count = drag.next = lift_value.count = lift_value.next = 0;
    lift_info.count = lift_info.next = 0;
    impact_count = impact_next = 0;
  }

  void add_frame(double t, const Vec3& p, const Mat3& cov) {
    if (!std::isfinite(t) || !p.allFinite() || !cov.allFinite()) return;
    if (count > 0 && !(t > frames[static_cast<std::size_t>(count - 1)].t)) return;
    if (count == kMaxFlightFrames) return;
    const Eigen::LLT<Mat3> llt(0.5 * (cov + cov.transpose()));
    if (llt.info() != Eigen::Success) return;
    Frame& f = frames[static_cast<std::size_t>(count++)];
    f.t = t;
    f.p = p;
    f.W = llt.matrixL().solve(Mat3::Identity());
  }

  /// Fits frames[first, first + n) of the flight; the state at t_a and t_b (with the
  /// velocities' covariances) from the fit.
  bool fit_flight(int first, int n, double t_a, double t_b, Vec3& v_a, Mat3& cov_a, Vec3& v_b, Mat3& cov_b,
                  double& kd, double& kd_var, double& kl, double& kl_var, double& lift_information) {
    const Frame* f = frames.data() + first;
    // Start: the gravity-only parabola through the frames (unweighted linear least squares).
    const double t0 = f[0].t;
    Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
    Eigen::Matrix<double, 2, 3> b = Eigen::Matrix<double, 2, 3>::Zero();
    for (int k = 0; k < n; ++k) {
      const double s = f[k].t - t0;
      Vec3 z = f[k].p;
      z.z() += 0.5 * gravity * s * s;
      A(0, 0) += 1;
      A(0, 1) += s;
      A(1, 1) += s * s;
      b.row(0) += z.transpose();
      b.row(1) += s * z.transpose();
    }
    A(1, 0) = A(0, 1);
    const Eigen::Matrix<double, 2, 3> pv = A.ldlt().solve(b);
    fd.frames = f;
    fd.count = n;
    fd.p_anchor = pv.row(0).transpose();
    fd.v_anchor = pv.row(1).transpose();
    fd.w = w_flight;
    fd.kd_unit = kd0;
    fd.kl_unit = kl0 > 0 ? kl0 : 1.0;
    fd.kl_fixed = est.model_kl;
    fd.gravity = gravity;
    fd.max_step = o.max_step;
    fd.fit_lift = lift_observable && kl0 > 0;
    const FlightResidual residual{&fd};
    const int np = residual.NumParameters();
    nls::LevenbergMarquardt<FlightResidual>::ParameterVector x(np), lo(np), hi(np);
    x.setZero();
    lo.setConstant(-kInf);
    hi.setConstant(kInf);
    x[6] = est.model_kd / kd0;
    lo[6] = 0.05;
    hi[6] = 20.0;
    if (fd.fit_lift) {
      x[7] = est.model_kl / fd.kl_unit;
      lo[7] = -20.0;
      hi[7] = 20.0;
    }
    flight_lm.set_bounds(lo, hi);
    const nls::LmSummary s = flight_lm.solve(residual, x);
    if (!nls::usable(s.status)) return false;
    const nls::CovarianceResult c = flight_lm.covariance(flight_cov);
    if (!nls::usable(c.status) || !flight_cov.allFinite()) return false;
    kd = kd0 * x[6];
    kd_var = kd0 * kd0 * flight_cov(6, 6);
    if (fd.fit_lift) {
      kl = fd.kl_unit * x[7];
      kl_var = fd.kl_unit * fd.kl_unit * flight_cov(7, 7);
    }
    // The end velocities and their covariance G C G^T (central differences of the flight).
    const auto velocity_at = [this](const double* xx, double t, Vec3& v) {
      ball::BallState st = start_state(fd, xx), out;
      if (!propagate(flight_model(fd, xx), st, t - fd.frames[0].t, o.max_step, out)) return false;
      v = out.v;
      return true;
    };
    Eigen::Matrix<double, 3, 8> Ga, Gb;
    if (!velocity_at(x.data(), t_a, v_a) || !velocity_at(x.data(), t_b, v_b)) return false;
    for (int j = 0; j < np; ++j) {
      const double h = 1e-4 * std::max(1.0, std::abs(x[j]));
      auto xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      Vec3 ap, am, bp, bm;
      if (!velocity_at(xp.data(), t_a, ap) || !velocity_at(xm.data(), t_a, am) || !velocity_at(xp.data(), t_b, bp) ||
          !velocity_at(xm.data(), t_b, bm))
        return false;
      Ga.col(j) = (ap - am) / (2 * h);
      Gb.col(j) = (bp - bm) / (2 * h);
    }
    cov_a = Ga.leftCols(np) * flight_cov * Ga.leftCols(np).transpose();
    cov_b = Gb.leftCols(np) * flight_cov * Gb.leftCols(np).transpose();
    // Lift evidence: the Fisher information of k_l given the fitted parameters, from the
    // Jacobian of the whitened residuals (central differences; k_l in the units of kl0).
    lift_information = 0.0;
    if (!fd.fit_lift && kl0 > 0) {
      const int m = 3 * n;
      Eigen::Map<Eigen::VectorXd> ra(r0.data(), m), rb(r1.data(), m);
      Eigen::Matrix<double, Eigen::Dynamic, 8, 0, 3 * kMaxFlightFrames, 8> J(m, 8);
      FlightData lifted = fd;
      lifted.fit_lift = true;
      const FlightResidual with_lift{&lifted};
      double xl[8];
      for (int j = 0; j < 7; ++j) xl[j] = x[j];
      xl[7] = est.model_kl / lifted.kl_unit;
      for (int j = 0; j < 8; ++j) {
        const double h = 1e-4 * std::max(1.0, std::abs(xl[j]));
        const double keep = xl[j];
        xl[j] = keep + h;
        if (!with_lift(xl, ra.data())) return false;
        xl[j] = keep - h;
        if (!with_lift(xl, rb.data())) return false;
        xl[j] = keep;
        J.col(j) = (ra - rb) / (2 * h);
      }
      const Eigen::Matrix<double, 8, 8> N = J.transpose() * J;
      const Eigen::Matrix<double, 7, 7> N77 = N.topLeftCorner<7, 7>();
      const Eigen::Matrix<double, 7, 1> n7 = N.block<7, 1>(0, 7);
      const Eigen::LDLT<Eigen::Matrix<double, 7, 7>> ldlt(N77);
      const double schur = N(7, 7) - n7.dot(ldlt.solve(n7));
      // per unit of k_l squared, in whitened residual units
      lift_information = std::isfinite(schur) ? std::max(0.0, schur) / (lifted.kl_unit * lifted.kl_unit) : 0.0;
    }
    return true;
  }

  void end_flight(double t_impact, const PaddleAtImpact& paddle) {
    if (!std::isfinite(t_impact)) return;
    // the frames of the ended flight, away from its two impacts
    int first = 0;
    while (first < count && frames[static_cast<std::size_t>(first)].t < t_start + o.impact_margin) ++first;
    int last = first;
    while (last < count && frames[static_cast<std::size_t>(last)].t <= t_impact - o.impact_margin) ++last;
    int split = last;  // frames from here on belong to the next flight
    while (split < count && frames[static_cast<std::size_t>(split)].t <= t_impact) ++split;
    const int n = last - first;

    Vec3 v_a, v_b;
    Mat3 cov_a, cov_b;
    double kd = 0, kd_var = 0, kl = 0, kl_var = 0, lift_information = 0;
    const bool fitted = n >= o.min_flight_frames &&
                        fit_flight(first, n, t_start, t_impact, v_a, cov_a, v_b, cov_b, kd, kd_var, kl, kl_var,
                                   lift_information) &&
                        kd_var > 0 && std::isfinite(kd_var);
    if (fitted) {
      ++est.flights_fitted;
      drag.push(kd, kd_var);
      if (fd.fit_lift && kl_var > 0 && std::isfinite(kl_var)) lift_value.push(kl, kl_var);
      lift_info.push(lift_information, 0.0);
      // the impact that started this flight: its outgoing velocity is now known
      if (pending_valid && have_previous) {
        ImpactDatum& d = pending;
        d.v_plus = v_a;
        // covariance of v+ - A v-, A = dv+/dv- of the nominal racket (the two fits are
        // independent)
        const Mat3 A = d.R * Vec3(1.0 - kp0 / ball.mass, 1.0 - kp0 / ball.mass, -e0).asDiagonal() * d.R.transpose();
        const Mat3 S = cov_a + A * pending_cov * A.transpose() + Mat3::Identity() * 1e-12;
        const Eigen::LLT<Mat3> llt(0.5 * (S + S.transpose()));
        if (llt.info() == Eigen::Success) {
          d.W = llt.matrixL().solve(Mat3::Identity());
          impacts[static_cast<std::size_t>(impact_next)] = d;
          impact_next = (impact_next + 1) % o.window_impacts;
          impact_count = std::min(impact_count + 1, o.window_impacts);
          ++est.impacts_fitted;
        }
      }
    } else {
      ++est.flights_skipped;
    }
    // this impact: its incoming velocity (from this flight's fit), its paddle
    pending_valid = fitted && paddle.world_R_paddle.allFinite() && paddle.world_v_contact.allFinite() &&
                    paddle.w_minus.allFinite();
    have_previous = pending_valid;
    if (pending_valid) {
      pending.R = paddle.world_R_paddle;
      pending.v_c = paddle.world_v_contact;
      pending.w_minus = paddle.w_minus;
      pending.v_minus = v_b;
      pending_cov = cov_b;
    }
    // the next flight: the frames after the impact move to the front
    const int keep = count - split;
    for (int k = 0; k < keep; ++k) frames[static_cast<std::size_t>(k)] = frames[static_cast<std::size_t>(split + k)];
    count = keep;
    t_start = t_impact;
    if (paddle.w_plus.allFinite()) w_flight = paddle.w_plus;

    update_estimates();
  }

  void update_estimates() {
    // drag
    if (drag.count > 0) {
      double m, sd;
      pool(drag.value.data(), drag.var.data(), drag.count, m, sd);
      est.drag = {m, sd, drag.count >= o.min_flights && sd <= o.max_relative_sd * std::abs(m), drag.count};
    }
    // lift: its evidence from the information of the window's flights, its value from the
    // flights fitted with it free (once identified)
    double info = 0.0;
    for (int i = 0; i < lift_info.count; ++i) info += lift_info.value[static_cast<std::size_t>(i)];
    if (lift_value.count > 0) {
      double m, sd;
      pool(lift_value.value.data(), lift_value.var.data(), lift_value.count, m, sd);
      est.lift = {m, sd, lift_value.count >= o.min_flights && sd <= o.max_relative_sd * std::abs(m),
                  lift_value.count};
    } else {
      const double sd = info > 0 ? 1.0 / std::sqrt(info) : kInf;
      // the evidence would suffice: the next flights are fitted with k_l free (and k_l is
      // identified once min_flights of them agree within the rule)
      est.lift = {est.model_kl, sd, false, 0};
      if (lift_info.count >= o.min_flights && sd <= o.max_relative_sd * kl0) lift_observable = true;
    }
    // restitution and tangential gain, over the window of impacts
    if (impact_count > 0) {
      ImpactResidual residual;
      residual.data = impacts.data();
      residual.count = impact_count;
      residual.capacity = o.window_impacts;
      residual.first = impact_count < o.window_impacts ? 0 : impact_next;
      residual.alpha_unit = kp0 / ball.mass;
      residual.radius = ball.radius;
      Eigen::Vector2d x(est.model_e, est.model_kp / kp0), lo(0.01, 0.01), hi(1.0, 50.0);
      impact_lm.set_bounds(lo, hi);
      const nls::LmSummary s = impact_lm.solve(residual, x);
      if (nls::usable(s.status) && impact_count >= 2 &&
          nls::usable(impact_lm.covariance(impact_cov).status) && impact_cov.allFinite()) {
        const double sd_e = std::sqrt(impact_cov(0, 0)), sd_k = kp0 * std::sqrt(impact_cov(1, 1));
        est.restitution = {x[0], sd_e, impact_count >= o.min_impacts && sd_e <= o.max_relative_sd, impact_count};
        est.tangential = {kp0 * x[1], sd_k,
                          impact_count >= o.min_impacts && sd_k <= o.max_relative_sd * std::abs(kp0 * x[1]),
                          impact_count};
      }
    }
    if (!o.update_model) return;
    // the safeguards: evidence, bounds, change rate
    bool c = false;
    if (est.drag.identified)
      c |= step_towards(est.model_kd, est.drag.value, o.drag_bounds[0] * kd0, o.drag_bounds[1] * kd0, o.max_change);
    if (est.lift.identified && lift_value.count > 0)
      c |= step_towards(est.model_kl, est.lift.value, o.lift_bounds[0] * kl0, o.lift_bounds[1] * kl0, o.max_change);
    if (est.restitution.identified)
      c |= step_towards(est.model_e, est.restitution.value, o.restitution_bounds[0], o.restitution_bounds[1],
                        o.max_change);
    if (est.tangential.identified)
      c |= step_towards(est.model_kp, est.tangential.value, o.tangential_bounds[0] * kp0,
                        o.tangential_bounds[1] * kp0, o.max_change);
    if (c) {
      ++est.updates;
      changed = true;
    }
  }

};

ModelIdentifier::ModelIdentifier(const IdentificationOptions& options, const ball::BallParams& ball, double k_p,
                                 double restitution, double gravity)
    : impl_(std::make_unique<Impl>(options, ball, k_p, restitution, gravity)) {}
ModelIdentifier::~ModelIdentifier() = default;
ModelIdentifier::ModelIdentifier(const ModelIdentifier& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
ModelIdentifier& ModelIdentifier::operator=(const ModelIdentifier& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
ModelIdentifier::ModelIdentifier(ModelIdentifier&&) noexcept = default;
ModelIdentifier& ModelIdentifier::operator=(ModelIdentifier&&) noexcept = default;

void ModelIdentifier::reset(double t0, const Vec3& w0) { impl_->reset(t0, w0); }
void ModelIdentifier::add_frame(double t, const Vec3& p, const Mat3& c) { impl_->add_frame(t, p, c); }
void ModelIdentifier::end_flight(double t_impact, const PaddleAtImpact& paddle) {
  impl_->end_flight(t_impact, paddle);
}
bool ModelIdentifier::take_update(ball::FlightModel<>& flight, ball::ReboundModel& rebound) {
  if (!impl_->changed) return false;
  impl_->changed = false;
  const ModelEstimate& e = impl_->est;
  flight = ball::FlightModel<>(ball::ConstantCoefficients(e.model_kd, e.model_kl), impl_->gravity);
  rebound = ball::tangential_impulse_rebound(e.model_kp / impl_->ball.mass, e.model_e, impl_->ball);
  return true;
}
const ModelEstimate& ModelIdentifier::estimate() const { return impl_->est; }
const IdentificationOptions& ModelIdentifier::options() const { return impl_->o; }

}  // namespace juggler::estimation
