#pragma once
// Adaptive Dormand-Prince 5(4) flight integration (double) with error control, dense
// output, event location and optional sensitivities; forward and backward in time.
// No heap allocation, no throw (options are checked and reported through the status).
//
//   Dopri5Options opt;                      // rtol = atol = 1e-10
//   FlightResult r = integrate_dopri5(model, x0, 0.0, 0.5, opt);
//   FlightResult c = integrate_dopri5(model, x0, 0.0, 2.0, opt,
//                                     plane_contact_event(Vec3::Zero(), Vec3::UnitZ(), 0.02));
//
// Method: the FSAL Dormand-Prince pair (Dormand & Prince 1980) with the PI step-size
// controller, the starting-step heuristic and the order-4 continuous extension of
// Hairer, Norsett & Wanner, "Solving ODEs I", sec. II.4-II.6 (code DOPRI5). Error norm:
// RMS (default) or max of err_i / (atol + rtol max(|y0_i|, |y1_i|)) over (p, v).
// Events: sign changes of g(t, state) at step ends, located on the dense output by
// Brent's method to event_tolerance (the bracket end past the crossing); the returned
// state is the dense output there (order 4: within a few tolerances of the solution),
// so g at it has the post-crossing sign. A sign change that starts and
// ends inside one step (two roots) is not seen: bound max_step if that can happen.
// Sensitivities: the variational equations d/dt Phi = F Phi + G are integrated with the
// state (same steps; error control on the state), Phi = d(p, v)(t) / d(p, v, w)(0).
// At an event, the sensitivity is that of the state at the (fixed) event time.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include <juggler/ball/aerodynamics.h>
#include <juggler/ball/events.h>
#include <juggler/ball/state.h>
#include <juggler/ball/status.h>

namespace juggler::ball {

enum class ErrorNorm : int { kRms = 0, kMax = 1 };

struct Dopri5Options {
  double rtol = 1e-10;         ///< relative tolerance, in [0, 1); rtol + atol > 0
  double atol = 1e-10;         ///< absolute tolerance (m, m/s), >= 0
  ErrorNorm norm = ErrorNorm::kRms;
  double initial_step = 0.0;   ///< s, >= 0; 0 = automatic (Hairer's heuristic, 1 extra evaluation)
  double max_step = 0.0;       ///< s, >= 0; 0 = |duration|
  double min_step = 0.0;       ///< s, >= 0; smaller requested steps fail (0: 16 eps |t|)
  int max_steps = 100000;      ///< attempted steps (accepted + rejected), >= 1
  double safety = 0.9;         ///< step-size safety factor, in (0, 1]
  double min_factor = 0.2;     ///< smallest step-size ratio, in (0, 1]
  double max_factor = 10.0;    ///< largest step-size ratio, >= 1
  double beta = 0.0;           ///< PI stabilisation, in [0, 0.2]; 0 = I controller, 0.04 = Hairer PI
  double event_tolerance = 1e-12;  ///< s, > 0: event time located to this
  int event_max_iterations = 100;  ///< Brent iterations per event, >= 1
  bool allow_backward = true;  ///< false: negative durations are invalid_duration
  bool sensitivities = false;  ///< also integrate d state / d state(0) (FlightResult::sensitivity)

  /// nullptr when every field is in range, else a message naming the field and its range.
  const char* check() const noexcept {
    auto finite = [](double x) { return std::isfinite(x); };
    if (!finite(rtol) || rtol < 0.0 || rtol >= 1.0) return "Dopri5Options.rtol: expected a finite value in [0, 1)";
    if (!finite(atol) || atol < 0.0) return "Dopri5Options.atol: expected a finite value >= 0";
    if (!(rtol + atol > 0.0)) return "Dopri5Options.rtol/atol: expected rtol + atol > 0";
    if (norm != ErrorNorm::kRms && norm != ErrorNorm::kMax) return "Dopri5Options.norm: expected rms or max";
    if (!finite(initial_step) || initial_step < 0.0) return "Dopri5Options.initial_step: expected a finite value >= 0 (0 = automatic)";
    if (!finite(max_step) || max_step < 0.0) return "Dopri5Options.max_step: expected a finite value >= 0 (0 = |duration|)";
    if (!finite(min_step) || min_step < 0.0) return "Dopri5Options.min_step: expected a finite value >= 0";
    if (max_steps < 1) return "Dopri5Options.max_steps: expected >= 1";
    if (!finite(safety) || safety <= 0.0 || safety > 1.0) return "Dopri5Options.safety: expected a value in (0, 1]";
    if (!finite(min_factor) || min_factor <= 0.0 || min_factor > 1.0) return "Dopri5Options.min_factor: expected a value in (0, 1]";
    if (!finite(max_factor) || max_factor < 1.0) return "Dopri5Options.max_factor: expected a finite value >= 1";
    if (!finite(beta) || beta < 0.0 || beta > 0.2) return "Dopri5Options.beta: expected a value in [0, 0.2]";
    if (!finite(event_tolerance) || event_tolerance <= 0.0) return "Dopri5Options.event_tolerance: expected a finite value > 0 (s)";
    if (event_max_iterations < 1) return "Dopri5Options.event_max_iterations: expected >= 1";
    return nullptr;
  }
  /// Throws std::invalid_argument naming the bad field and the expected range.
  void validate() const {
    if (const char* msg = check()) throw std::invalid_argument(std::string("juggler::ball::") + msg);
  }
};

/// Outcome of one adaptive integration.
struct FlightResult {
  FlightStatus status = FlightStatus::kOk;
  BallState state;            ///< at time t (the end, the event, or the last accepted point)
  double t = 0.0;             ///< time reached (absolute, s)
  int event_index = -1;       ///< which event component fired (-1: none, see event_hit())
  double event_value = 0.0;   ///< g at the returned state (when event_hit())
  int steps = 0;              ///< accepted steps (the iterations)
  int rejected = 0;           ///< rejected steps
  int evaluations = 0;        ///< right-hand-side evaluations
  double error = 0.0;         ///< scaled error estimate of the last accepted step (<= 1)
  double seconds = 0.0;       ///< wall time of the call
  bool has_sensitivity = false;
  BallJacobian sensitivity = BallJacobian::Identity();  ///< d state(t) / d state(t0)
  /// The flight stopped early at an event (state and time are the event's); with kOk.
  /// A duration of 0 is kOk too: the state returned unchanged, t = t0.
  bool event_hit() const { return event_index >= 0; }
};

namespace detail {
template <int N> using VecN = Eigen::Matrix<double, N, 1>;

struct Dopri5Tableau {
  static constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
  static constexpr double a21 = 1.0 / 5;
  static constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
  static constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
  static constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                          a54 = -212.0 / 729;
  static constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                          a64 = 49.0 / 176, a65 = -5103.0 / 18656;
  static constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192,
                          b5 = -2187.0 / 6784, b6 = 11.0 / 84;
  static constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                          e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;
  static constexpr double d1 = -12715105075.0 / 11282082432, d3 = 87487479700.0 / 32700410799,
                          d4 = -10690763975.0 / 1880347072, d5 = 701980252875.0 / 199316789632,
                          d6 = -1453857185.0 / 822651844, d7 = 69997945.0 / 29380423;
};

/// (p, v) system with constant spin: y = [p; v].
// The systems hold a copy of the (small) model so the compiler can keep its
// coefficients in registers (a reference could alias the stage buffers).
template <typename Model>
struct PlainSystem {
  static constexpr int N = 6;
  static constexpr int first_input = 3;  // f reads only v = y[3..5] (the flight is autonomous
                                         // and independent of p): stage positions are skipped
  Model model;
  Vec3 w;
  void operator()(const VecN<6>& y, VecN<6>& dy) const {
    const Vec3 v = y.template tail<3>();
    dy.template head<3>() = v;
    dy.template tail<3>() = model.template acceleration<double>(v, w);
  }
};

/// (p, v) with the variational equations: y = [p; v; vec(Phi)], Phi 6x9 column-major.
template <typename Model>
struct VariationalSystem {
  static constexpr int N = 60;
  static constexpr int first_input = 0;
  Model model;
  Vec3 w;
  void operator()(const VecN<60>& y, VecN<60>& dy) const {
    const Vec3 v = y.template segment<3>(3);
    dy.template head<3>() = v;
    dy.template segment<3>(3) = model.template acceleration<double>(v, w);
    Mat3 dadv, dadw;
    model.acceleration_jacobian(v, w, dadv, dadw);
    Eigen::Map<const Eigen::Matrix<double, 6, 9>> phi(y.data() + 6);
    Eigen::Map<Eigen::Matrix<double, 6, 9>> dphi(dy.data() + 6);
    dphi.template topRows<3>() = phi.template bottomRows<3>();
    dphi.template bottomRows<3>().noalias() = dadv * phi.template bottomRows<3>();
    dphi.template block<3, 3>(3, 6) += dadw;
  }
};

/// Stage buffers of one step. y0/k1 (start of the step, k1 = f(y0)) and y1/k7 (end)
/// live in ping-pong buffers: accepting a step swaps them (FSAL) instead of copying.
template <int N>
struct Dopri5Stages {
  VecN<N> yb[2], kb[2];
  VecN<N> k2, k3, k4, k5, k6;
  VecN<6> err;
  int cur = 0;
  VecN<N>& y0() { return yb[cur]; }
  VecN<N>& y1() { return yb[1 - cur]; }
  VecN<N>& k1() { return kb[cur]; }
  VecN<N>& k7() { return kb[1 - cur]; }
  const VecN<N>& y0() const { return yb[cur]; }
  const VecN<N>& y1() const { return yb[1 - cur]; }
  const VecN<N>& k1() const { return kb[cur]; }
  const VecN<N>& k7() const { return kb[1 - cur]; }
  void advance() { cur = 1 - cur; }
};

/// One Dormand-Prince step of size h from s.y0() (s.k1() = f(y0) on entry) to s.y1(),
/// with s.k7() = f(y1) and the error estimate s.err (state part).
// Written as element loops rather than Eigen packet expressions: the right-hand side
// stores its result element by element, and reloading those as 16-byte packets stalls
// store forwarding (measured ~1.3x slower on this 6-state problem).
template <typename Sys, int N>
inline void dopri5_step(const Sys& f, double h, Dopri5Stages<N>& s) {
  using T = Dopri5Tableau;
  constexpr int i0 = Sys::first_input;
  // Coefficients pre-multiplied by h, and the newest stage added last: the chain from
  // one right-hand side to the next is then one multiply-add per element.
  const double c21 = h * T::a21, c31 = h * T::a31, c32 = h * T::a32, c41 = h * T::a41,
               c42 = h * T::a42, c43 = h * T::a43, c51 = h * T::a51, c52 = h * T::a52,
               c53 = h * T::a53, c54 = h * T::a54, c61 = h * T::a61, c62 = h * T::a62,
               c63 = h * T::a63, c64 = h * T::a64, c65 = h * T::a65, b1 = h * T::b1,
               b3 = h * T::b3, b4 = h * T::b4, b5 = h * T::b5, b6 = h * T::b6;
  VecN<N> yt;
  for (int i = 0; i < i0; ++i) yt[i] = 0.0;  // unused by f
  const double* y = s.y0().data();
  const double *k1 = s.k1().data(), *k2 = s.k2.data(), *k3 = s.k3.data(), *k4 = s.k4.data(),
               *k5 = s.k5.data(), *k6 = s.k6.data(), *k7 = s.k7().data();
  double* t = yt.data();
  for (int i = i0; i < N; ++i) t[i] = y[i] + c21 * k1[i];
  f(yt, s.k2);
  for (int i = i0; i < N; ++i) t[i] = (y[i] + c31 * k1[i]) + c32 * k2[i];
  f(yt, s.k3);
  for (int i = i0; i < N; ++i) t[i] = (y[i] + c41 * k1[i] + c42 * k2[i]) + c43 * k3[i];
  f(yt, s.k4);
  for (int i = i0; i < N; ++i)
    t[i] = (y[i] + c51 * k1[i] + c52 * k2[i] + c53 * k3[i]) + c54 * k4[i];
  f(yt, s.k5);
  for (int i = i0; i < N; ++i)
    t[i] = (y[i] + c61 * k1[i] + c62 * k2[i] + c63 * k3[i] + c64 * k4[i]) + c65 * k5[i];
  f(yt, s.k6);
  double* y1 = s.y1().data();
  for (int i = 0; i < N; ++i)
    y1[i] = (y[i] + b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i]) + b6 * k6[i];
  f(s.y1(), s.k7());
  for (int i = 0; i < 6; ++i)
    s.err[i] = h * (T::e1 * k1[i] + T::e3 * k3[i] + T::e4 * k4[i] + T::e5 * k5[i] +
                    T::e6 * k6[i] + T::e7 * k7[i]);
}

/// x^(-1/5) for x > 0 to ~2e-2 relative, without a division or a libm call (bit-level
/// first guess, one Newton step y <- y (6 - x y^5) / 5): the step-size ratio needs no more
/// (it is scaled by a 0.9 safety factor), and it sits on the step-to-step critical path.
/// Returns +inf for x <= 0 (the caller clamps the ratio).
inline double inverse_fifth_root(double x) {
  if (!(x > 1e-250)) return std::numeric_limits<double>::infinity();
  if (!(x < 1e250)) return std::pow(x, -0.2);
  std::int64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  constexpr std::int64_t one = 0x3FF0000000000000ll;
  bits = one + (one - bits) / 5;
  double y;
  std::memcpy(&y, &bits, sizeof y);
  for (int i = 0; i < 1; ++i) {
    const double y2 = y * y;
    y = y * (1.2 - 0.2 * x * (y2 * y2 * y));
  }
  return y;
}

inline double scaled_error(const VecN<6>& err, const VecN<6>& y0, const VecN<6>& y1,
                           const Dopri5Options& o) {
  double acc = 0.0;  // element loop: the inputs were just stored element-wise (see above)
  bool nan = false;
  for (int i = 0; i < 6; ++i) {
    const double q = err[i] / (o.atol + o.rtol * std::max(std::abs(y0[i]), std::abs(y1[i])));
    nan |= std::isnan(q);
    acc = o.norm == ErrorNorm::kRms ? acc + q * q : std::max(acc, std::abs(q));
  }
  if (nan) return std::numeric_limits<double>::quiet_NaN();
  return o.norm == ErrorNorm::kRms ? std::sqrt(acc / 6.0) : acc;
}

/// Hairer's starting step (DOPRI5 HINIT), order 5. One evaluation of f.
template <typename Sys, int N>
inline double initial_step(const Sys& f, const VecN<N>& y0, const VecN<N>& f0, double hmax,
                           double dir, const Dopri5Options& o) {
  const VecN<6> sk = (o.atol + o.rtol * y0.template head<6>().cwiseAbs().array()).matrix();
  const double dnf = f0.template head<6>().cwiseQuotient(sk).squaredNorm() / 6.0;
  const double dny = y0.template head<6>().cwiseQuotient(sk).squaredNorm() / 6.0;
  double h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : std::sqrt(dny / dnf) * 0.01;
  h = std::min(h, hmax);
  VecN<N> y1 = y0 + (dir * h) * f0, f1;
  f(y1, f1);
  const double der2 =
      std::sqrt((f1 - f0).template head<6>().cwiseQuotient(sk).squaredNorm() / 6.0) / h;
  const double der12 = std::max(std::abs(der2), std::sqrt(dnf));
  const double h1 = der12 <= 1e-15 ? std::max(1e-6, h * 1e-3) : std::pow(0.01 / der12, 0.2);
  return std::min({100.0 * h, h1, hmax});
}

/// Brent's root finder on [a, b] with f(a) fa, f(b) fb of opposite signs (or fb == 0).
/// Returns the end of the final bracket (width <= tol) on the side where f no longer has
/// the sign of fa (so the root has been crossed).
template <typename F>
inline double brent_crossing(const F& f, double a, double b, double fa, double fb, double tol,
                             int max_iterations) {
  const double sign_start = fa;
  double c = a, fc = fa, d = b - a, e = d;
  const double eps = std::numeric_limits<double>::epsilon();
  for (int it = 0; it < max_iterations; ++it) {
    if ((fb > 0 && fc > 0) || (fb < 0 && fc < 0)) {
      c = a; fc = fa; d = e = b - a;
    }
    if (std::abs(fc) < std::abs(fb)) {
      a = b; b = c; c = a; fa = fb; fb = fc; fc = fa;
    }
    const double tol1 = 2.0 * eps * std::abs(b) + 0.5 * tol;
    const double xm = 0.5 * (c - b);
    if (std::abs(xm) <= tol1 || fb == 0.0) break;
    if (std::abs(e) >= tol1 && std::abs(fa) > std::abs(fb)) {
      const double s = fb / fa;
      double p, q;
      if (a == c) {
        p = 2.0 * xm * s;
        q = 1.0 - s;
      } else {
        const double qq = fa / fc, r = fb / fc;
        p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
        q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
      }
      if (p > 0) q = -q; else p = -p;
      if (2.0 * p < std::min(3.0 * xm * q - std::abs(tol1 * q), std::abs(e * q))) {
        e = d; d = p / q;
      } else {
        d = xm; e = d;
      }
    } else {
      d = xm; e = d;
    }
    a = b; fa = fb;
    b += std::abs(d) > tol1 ? d : (xm > 0 ? tol1 : -tol1);
    fb = f(b);
  }
  if (fb == 0.0 || (fb > 0) != (sign_start > 0)) return b;
  return c;
}

inline bool crossed(double g0, double g1, EventDirection d) {
  const bool rising = g0 < 0 && g1 >= 0, falling = g0 > 0 && g1 <= 0;
  switch (d) {
    case EventDirection::kRising: return rising;
    case EventDirection::kFalling: return falling;
    default: return rising || falling;
  }
}
}  // namespace detail

/// One accepted step's continuous extension (order 4); valid for t in [t_begin, t_end]
/// (t_end is the event time when the integration stopped inside the step).
struct DenseStep {
  double t0 = 0.0, h = 0.0;
  double t_last = 0.0;  ///< end of the valid range (t0 + h, or the event time)
  detail::VecN<6> r1, r2, r3, r4, r5;
  Vec3 w = Vec3::Zero();

  double t_begin() const { return t0; }
  double t_end() const { return t_last; }
  /// [p; v] at time t (theta = (t - t0) / h in [0, 1]).
  detail::VecN<6> y_at(double t) const {
    const double th = (t - t0) / h, th1 = 1.0 - th;
    return r1 + th * (r2 + th1 * (r3 + th * (r4 + th1 * r5)));
  }
  BallState at(double t) const {
    const detail::VecN<6> y = y_at(t);
    return BallState(y.head<3>(), y.tail<3>(), w);
  }

  template <int N>
  void set(double t_start, double step, const detail::Dopri5Stages<N>& s, const Vec3& spin) {
    using T = detail::Dopri5Tableau;
    t0 = t_start;
    h = step;
    t_last = t_start + step;
    w = spin;
    r1 = s.y0().template head<6>();
    r2 = s.y1().template head<6>() - r1;
    r3 = h * s.k1().template head<6>() - r2;
    r4 = r2 - h * s.k7().template head<6>() - r3;
    r5 = h * (T::d1 * s.k1().template head<6>() + T::d3 * s.k3.template head<6>() +
              T::d4 * s.k4.template head<6>() + T::d5 * s.k5.template head<6>() +
              T::d6 * s.k6.template head<6>() + T::d7 * s.k7().template head<6>());
  }
};

/// No observer (the default).
struct NoObserver {
  void operator()(const DenseStep&) const {}
};

/// A time-stamped state.
struct BallSample {
  double t = 0.0;
  BallState state;
};

/// Observer that writes samples into a caller-owned buffer (no allocation): the state at
/// every step end (sample_dt = 0), or every sample_dt seconds along the integration
/// (from the start time, through the dense output). Keeps the first `capacity` samples
/// and counts the ones that did not fit in `dropped`.
struct SampleRecorder {
  BallSample* data = nullptr;
  int capacity = 0;
  double sample_dt = 0.0;  ///< s, >= 0 (0: step ends)
  int count = 0;
  int dropped = 0;

  SampleRecorder(BallSample* buffer, int cap, double dt = 0.0) : data(buffer), capacity(cap), sample_dt(dt) {}
  void push(double t, const BallState& x) {
    if (count < capacity) data[count++] = BallSample{t, x};
    else ++dropped;
  }
  void operator()(const DenseStep& s) {
    if (!started_) {
      started_ = true;
      t_start_ = s.t_begin();
      push(s.t_begin(), s.at(s.t_begin()));
      next_ = 1;
    }
    if (!(sample_dt > 0.0)) {
      push(s.t_end(), s.at(s.t_end()));
      return;
    }
    const double dir = s.h >= 0 ? 1.0 : -1.0;
    for (;;) {
      const double t = t_start_ + dir * sample_dt * next_;
      if (dir * (t - s.t_end()) > 0) break;
      push(t, s.at(t));
      ++next_;
      if (next_ > 100000000) break;
    }
  }

 private:
  bool started_ = false;
  double t_start_ = 0.0;
  long next_ = 0;
};

namespace detail {
template <typename Sys, typename Events, typename Observer>
void dopri5_run(const Sys& f, const BallState& x0, double t0, double duration,
                const Dopri5Options& o, const Events& events, Observer&& observer,
                FlightResult& r) {
  constexpr int N = Sys::N;
  constexpr int K = Events::size;
  const double dir = duration > 0 ? 1.0 : -1.0;
  const double tend = t0 + duration;
  const double hmax = o.max_step > 0.0 ? std::min(o.max_step, std::abs(duration)) : std::abs(duration);
  const double hmin = std::max(o.min_step, 16.0 * std::numeric_limits<double>::epsilon() *
                                               std::max(std::abs(t0), std::abs(tend)));
  const Vec3 w = x0.w;

  Dopri5Stages<N> s;
  VecN<N>& y = s.y0();  // start state (the ping-pong buffers move on as steps are accepted)
  y.setZero();
  y.template head<3>() = x0.p;
  y.template segment<3>(3) = x0.v;
  if constexpr (N > 6) {
    Eigen::Map<Eigen::Matrix<double, 6, 9>> phi(y.data() + 6);
    phi.setZero();
    phi.template leftCols<6>().setIdentity();
  }
  auto write_state = [&](const VecN<N>& yy, double t) {
    r.state = BallState(yy.template head<3>(), yy.template segment<3>(3), w);
    r.t = t;
    if constexpr (N > 6) {
      r.has_sensitivity = true;
      r.sensitivity.setIdentity();
      r.sensitivity.template topRows<6>() = Eigen::Map<const Eigen::Matrix<double, 6, 9>>(yy.data() + 6);
    }
  };
  write_state(y, t0);

  f(s.y0(), s.k1());
  r.evaluations = 1;
  if (!s.k1().allFinite()) {
    r.status = FlightStatus::kNonFinite;
    return;
  }
  double t = t0;
  double h = o.initial_step > 0.0 ? std::min(o.initial_step, hmax)
                                  : initial_step<Sys, N>(f, s.y0(), s.k1(), hmax, dir, o);
  if (o.initial_step <= 0.0) ++r.evaluations;
  h *= dir;

  Eigen::Matrix<double, (K > 0 ? K : 1), 1> g_prev, g_new;
  if constexpr (K > 0) g_prev = events.values(t0, x0);

  const bool pi = o.beta > 0.0;
  const double expo1 = 0.2 - o.beta * 0.75;
  // options copied to locals: stores into r could otherwise alias them in the loop
  const double safety = o.safety, min_factor = o.min_factor, max_factor = o.max_factor;
  const double beta = o.beta;
  const int max_steps = o.max_steps;
  double log_facold = std::log(1e-4);
  bool reject = false;
  int attempts = 0;
  DenseStep dense;

  for (;;) {
    if (attempts >= max_steps || std::abs(h) < hmin) {  // report the last accepted point
      write_state(s.y0(), t);
      r.status = attempts >= max_steps ? FlightStatus::kMaxStepsExceeded
                                         : FlightStatus::kStepSizeUnderflow;
      return;
    }
    bool last = false;
    if (dir * (t + 1.01 * h - tend) >= 0.0) {
      h = tend - t;
      last = true;
    }
    ++attempts;
    dopri5_step<Sys, N>(f, h, s);
    r.evaluations += 6;
    const double err = scaled_error(s.err, s.y0().template head<6>(), s.y1().template head<6>(), o);
    if (!std::isfinite(err) || (N > 6 && !s.y1().allFinite())) {
      h *= min_factor;  // a non-finite trial: shrink and retry (max_steps bounds it)
      ++r.rejected;
      reject = true;
      continue;
    }
    // err^-expo1: a division-free Newton root for the I controller, else exp/log
    const double inv11 = pi ? std::exp(-expo1 * std::log(err)) : inverse_fifth_root(err);
    if (err <= 1.0) {
      // step ratio = safety / fac with fac = err^expo1 / err_old^beta (PI control)
      const double ratio = pi ? inv11 * std::exp(beta * log_facold) : inv11;
      double hnew = h * std::clamp(safety * ratio, min_factor, max_factor);
      if (pi) log_facold = std::log(std::max(err, 1e-4));
      const double tnew = last ? tend : t + h;
      ++r.steps;
      r.error = err;

      if constexpr (K > 0) {
        const BallState x1(s.y1().template head<3>(), s.y1().template segment<3>(3), w);
        g_new = events.values(tnew, x1);
        int fired = -1;
        double t_event = tnew;
        bool dense_ready = false;
        for (int i = 0; i < K; ++i) {
          if (!crossed(g_prev[i], g_new[i], events.direction[i])) continue;
          if (!dense_ready) {
            dense.set<N>(t, tnew - t, s, w);
            dense_ready = true;
          }
          auto gi = [&](double tt) { return events.values(tt, dense.at(tt))[i]; };
          const double ti = g_new[i] == 0.0
                                ? tnew
                                : brent_crossing(gi, t, tnew, g_prev[i], g_new[i],
                                                 o.event_tolerance, o.event_max_iterations);
          if (fired < 0 || dir * (ti - t_event) < 0) {
            fired = i;
            t_event = ti;
          }
        }
        if (fired >= 0) {
          // The state at the event comes from the same dense output the root was located
          // on, so g at the returned state has the post-crossing sign (or is 0) and a
          // flight restarted there does not stop again at once.
          const BallState xe = dense.at(t_event);
          if constexpr (N > 6) {  // the sensitivity at t_event: a fresh step from t
            dopri5_step<Sys, N>(f, t_event - t, s);
            r.evaluations += 6;
          }
          dense.t_last = t_event;
          if constexpr (!std::is_same_v<std::decay_t<Observer>, NoObserver>) observer(static_cast<const DenseStep&>(dense));
          write_state(s.y1(), t_event);
          r.state = xe;
          r.event_index = fired;
          r.event_value = events.values(t_event, r.state)[fired];
          r.status = r.state.is_finite() ? FlightStatus::kOk : FlightStatus::kNonFinite;
          return;
        }
        g_prev = g_new;
      }
      if constexpr (!std::is_same_v<std::decay_t<Observer>, NoObserver>) {
        dense.set<N>(t, tnew - t, s, w);
        observer(static_cast<const DenseStep&>(dense));
      }
      s.advance();
      t = tnew;
      if (last) {
        write_state(s.y0(), t);
        r.status = FlightStatus::kOk;
        return;
      }
      if (std::abs(hnew) > hmax) hnew = dir * hmax;
      if (reject) hnew = dir * std::min(std::abs(hnew), std::abs(h));
      reject = false;
      h = hnew;
    } else {
      h *= std::max(min_factor, safety * inv11);
      ++r.rejected;
      reject = true;
    }
  }
}
}  // namespace detail

/// Integrate the flight of x0 from time t0 over `duration` (s, any sign; negative =
/// backward), stopping early at the first event of `events` (NoEvents: none). The
/// observer is called with every accepted step's dense output. See the file comment.
template <typename Coeffs, typename Events = NoEvents, typename Observer = NoObserver>
FlightResult integrate_dopri5(const FlightModel<Coeffs>& model, const BallState& x0, double t0,
                              double duration, const Dopri5Options& options = Dopri5Options(),
                              const Events& events = Events(), Observer&& observer = Observer()) {
  const auto start = std::chrono::steady_clock::now();
  FlightResult r;  // every path returns r itself (no copy)
  r.state = x0;
  r.t = t0;
  r.has_sensitivity = options.sensitivities;
  FlightStatus bad = FlightStatus::kOk;
  if (options.check() != nullptr) bad = FlightStatus::kInvalidOptions;
  else if (!model.valid()) bad = FlightStatus::kInvalidModel;
  else if (!std::isfinite(t0) || !std::isfinite(duration) || !std::isfinite(t0 + duration) ||
           (duration < 0.0 && !options.allow_backward))
    bad = FlightStatus::kInvalidDuration;
  else if (!x0.is_finite()) bad = FlightStatus::kInvalidState;
  if (bad != FlightStatus::kOk || duration == 0.0) {  // duration 0: kOk, the state unchanged
    r.status = bad;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  }

  if (options.sensitivities) {
    const detail::VariationalSystem<FlightModel<Coeffs>> sys{model, x0.w};
    detail::dopri5_run(sys, x0, t0, duration, options, events,
                       std::forward<Observer>(observer), r);
  } else {
    const detail::PlainSystem<FlightModel<Coeffs>> sys{model, x0.w};
    detail::dopri5_run(sys, x0, t0, duration, options, events,
                       std::forward<Observer>(observer), r);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

/// Fixed-step Dormand-Prince (fifth-order solution, no error control): `steps` equal
/// steps over a signed duration. For convergence studies and fixed-rate loops. Status as
/// integrate_rk4.
template <typename Coeffs>
FlightStatus integrate_dopri5_fixed(const FlightModel<Coeffs>& model, const BallState& x0,
                                    double duration, int steps, BallState& x1) {
  x1 = x0;
  if (!model.valid()) return FlightStatus::kInvalidModel;
  if (steps < 1) return FlightStatus::kInvalidOptions;
  if (!std::isfinite(duration)) return FlightStatus::kInvalidDuration;
  if (!x0.is_finite()) return FlightStatus::kInvalidState;
  if (duration == 0.0) return FlightStatus::kOk;  // the state unchanged
  const detail::PlainSystem<FlightModel<Coeffs>> f{model, x0.w};
  detail::VecN<6> y;
  y << x0.p, x0.v;
  detail::Dopri5Stages<6> s;
  s.y0() = y;
  const double h = duration / steps;
  f(s.y0(), s.k1());
  for (int i = 0; i < steps; ++i) {  // FSAL: k7 of a step is k1 of the next
    detail::dopri5_step<detail::PlainSystem<FlightModel<Coeffs>>, 6>(f, h, s);
    s.advance();
  }
  y = s.y0();
  x1.p = y.head<3>();
  x1.v = y.tail<3>();
  return x1.is_finite() ? FlightStatus::kOk : FlightStatus::kNonFinite;
}

// The default flight model's integrations are compiled once, in src/ball/dopri5.cpp (a
// consumer's call does not instantiate the integrator again); any other model, event set
// or observer instantiates from the templates above.
extern template FlightResult integrate_dopri5<ConstantCoefficients, NoEvents, NoObserver>(
    const FlightModel<ConstantCoefficients>&, const BallState&, double, double, const Dopri5Options&,
    const NoEvents&, NoObserver&&);
extern template FlightResult integrate_dopri5<ConstantCoefficients, EventSet<1, PlaneClearance>, NoObserver>(
    const FlightModel<ConstantCoefficients>&, const BallState&, double, double, const Dopri5Options&,
    const EventSet<1, PlaneClearance>&, NoObserver&&);
extern template FlightResult integrate_dopri5<ConstantCoefficients, NoEvents, SampleRecorder&>(
    const FlightModel<ConstantCoefficients>&, const BallState&, double, double, const Dopri5Options&,
    const NoEvents&, SampleRecorder&);
extern template FlightResult integrate_dopri5<ConstantCoefficients, EventSet<1, PlaneClearance>, SampleRecorder&>(
    const FlightModel<ConstantCoefficients>&, const BallState&, double, double, const Dopri5Options&,
    const EventSet<1, PlaneClearance>&, SampleRecorder&);
extern template FlightStatus integrate_dopri5_fixed<ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                                          const BallState&, double, int, BallState&);

}  // namespace juggler::ball
