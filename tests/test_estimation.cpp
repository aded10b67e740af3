// The ball-state estimator (include/juggler/estimation/, docs/estimation.md):
//  - the fixed-step flight and its state-transition matrix against the adaptive
//    Dormand-Prince at 1e-12 (and its sensitivities), the window Jacobian against
//    central differences;
//  - consistency: the mean NEES (docs/model.md section 8) of position and velocity at the
//    end of 1,000 seeded juggling flights within [0.9 d, 1.1 d], printed beside the 95 %
//    chi-square band of chi2(N d) / N;
//  - robustness: with 5 % outliers at 5 cm the position error at the impact time within
//    1.5 x of the outlier-free error on the same flights and noise;
//  - impacts detected as breaks, spin held by the prior on short windows and estimated on
//    long ones, bad input (statuses, state untouched), no allocation in update/state_at.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <vector>

#include <juggler/ball/dopri5.h>
#include <juggler/estimation/ball_estimator.h>
#include <juggler/nls/levenberg_marquardt.h>

#include "alloc_counter.h"

// Eigen and other C code allocate through malloc, not operator new: count those too
// (glibc's own entry points do the work), so that the allocation-free claims cover the
// compiled library code as well.
// Under AddressSanitizer, which owns malloc (interposing it crashes ASan's
// start-up), the count comes from ASan's allocation hook instead (as tests/malloc_counter.h).
#if defined(__SANITIZE_ADDRESS__)
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*)(const volatile void*, std::size_t),
                                                          void (*)(const volatile void*));
namespace {
void count_malloc_hook(const volatile void*, std::size_t) {
  if (juggler::test::allocation_counting()) ++juggler::test::allocation_count();
}
void ignore_free_hook(const volatile void*) {}
[[maybe_unused]] const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(count_malloc_hook, ignore_free_hook);
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* malloc(std::size_t n) {
  if (juggler::test::allocation_counting()) ++juggler::test::allocation_count();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  if (juggler::test::allocation_counting()) ++juggler::test::allocation_count();
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  if (juggler::test::allocation_counting()) ++juggler::test::allocation_count();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t a, std::size_t n) {
  if (juggler::test::allocation_counting()) ++juggler::test::allocation_count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) { return memalign(a, n); }
int posix_memalign(void** p, std::size_t a, std::size_t n) {
  *p = memalign(a, n);
  return *p != nullptr ? 0 : 12;  // ENOMEM
}
}
#endif

using namespace juggler;
using estimation::BallEstimator;
using estimation::EstimatorOptions;
using estimation::EstimatorStatus;
using estimation::Mat9;
using ::testing::HasSubstr;

namespace {
constexpr double kSigma = 1e-3;  // camera noise, m
constexpr double kRate = 200.0;

const ball::FlightModel<>& model() {
  static const ball::FlightModel<> m = ball::make_flight_model(ball::BallParams());
  return m;
}

// The truth at time t of a flight from x0 at t0 (adaptive Dormand-Prince, 1e-12).
ball::BallState truth_at(const ball::BallState& x0, double t0, double t) {
  ball::Dopri5Options o;
  o.rtol = o.atol = 1e-12;
  if (t == t0) return x0;
  const ball::FlightResult r = ball::integrate_dopri5(model(), x0, t0, t - t0, o);
  EXPECT_EQ(r.status, ball::FlightStatus::kOk);
  return r.state;
}

// A juggling flight like the case studies': from near one paddle (0, 0, 0) to near the
// other (0.7, -0.05, 0.1) or back, 0.3-0.6 s, spin uniform in the ball |w| <= 50 rad/s.
struct Flight {
  ball::BallState x0;  // at t = 0, right after the impact
  double T = 0.5;      // to the next impact
  std::vector<double> t;               // frame times: 10 ms after the start to 10 ms before the end
  std::vector<ball::BallState> truth;  // at the frame times
  std::vector<Vec3> z;                 // measurements
  std::vector<bool> outlier;
  ball::BallState end;                 // at T
};

Flight make_flight(std::mt19937_64& rng, int index, double outlier_rate = 0.0, double outlier_radius = 0.05) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  auto jitter = [&](double a) { return Vec3(a * (2 * u(rng) - 1), a * (2 * u(rng) - 1), a * (2 * u(rng) - 1)); };
  const Vec3 A(0, 0, 0), B(0.7, -0.05, 0.1);
  const bool forward = index % 2 == 0;
  Flight f;
  f.T = 0.3 + 0.3 * u(rng);
  const Vec3 p0 = (forward ? A : B) + jitter(0.03);
  const Vec3 target = (forward ? B : A) + jitter(0.05);
  Vec3 v0 = (target - p0) / f.T;
  v0.z() += 0.5 * kGravity * f.T;
  v0.head<2>() *= 1.04;  // about the drag loss
  Vec3 dir(g(rng), g(rng), g(rng));
  dir.normalize();
  const Vec3 w = 50.0 * std::cbrt(u(rng)) * dir;
  f.x0 = ball::BallState(p0, v0, w);
  // the noise and the outliers are drawn for every frame whatever the outlier rate, so
  // flights with and without outliers share their noise
  ball::BallState x = f.x0;
  double tx = 0.0;
  for (int k = 0;; ++k) {
    const double t = 0.010 + k / kRate;
    if (t > f.T - 0.010 + 1e-12) break;
    x = truth_at(x, tx, t);
    tx = t;
    const Vec3 n(g(rng), g(rng), g(rng));
    const double uo = u(rng), ur = u(rng);
    Vec3 od(g(rng), g(rng), g(rng));
    od.normalize();
    f.t.push_back(t);
    f.truth.push_back(x);
    const bool out = uo < outlier_rate;
    f.outlier.push_back(out);
    f.z.push_back(out ? Vec3(x.p + outlier_radius * std::cbrt(ur) * od) : Vec3(x.p + kSigma * n));
  }
  f.end = truth_at(x, tx, f.T);
  return f;
}

Mat3 camera_cov() { return Mat3::Identity() * kSigma * kSigma; }

// Runs the estimator through a flight frame by frame; returns the last status.
EstimatorStatus run_flight(BallEstimator& e, const Flight& f, const estimation::SpinPrior& prior, int* breaks = nullptr,
                           double* half_nees = nullptr) {
  e.reset();
  e.set_spin_prior(prior);
  EstimatorStatus last = EstimatorStatus::kOk;
  for (std::size_t k = 0; k < f.t.size(); ++k) {
    if (half_nees != nullptr && k == f.t.size() / 2) {  // predict the impact from mid-flight
      ball::BallState x;
      Mat9 P;
      EXPECT_EQ(e.state_at(f.T, x, &P), EstimatorStatus::kOk);
      const Vec3 d = x.p - f.end.p;
      *half_nees = d.dot(P.topLeftCorner<3, 3>().ldlt().solve(d));
    }
    last = e.update(f.t[k], f.z[k], camera_cov());
    EXPECT_TRUE(estimation::usable(last)) << estimation::to_string(last) << " at frame " << k;
    if (breaks != nullptr && e.new_window()) {
      ++*breaks;
      std::printf("break at frame %zu of %zu (outliers before it:", k, f.t.size());
      for (std::size_t j = 0; j <= k; ++j)
        if (f.outlier[j]) std::printf(" %zu", j);
      std::printf(")\n");
    }
  }
  return last;
}

// Two-sided 95 % band of chi2(k) / N (Wilson-Hilferty).
void chi2_band(double k, double N, double& lo, double& hi) {
  const double c = 2.0 / (9.0 * k), z = 1.959963984540054;
  lo = k * std::pow(1 - c - z * std::sqrt(c), 3) / N;
  hi = k * std::pow(1 - c + z * std::sqrt(c), 3) / N;
}

double nees6(const estimation::BallEstimate& e, const ball::BallState& truth) {
  Vec6 err;
  err << e.state.p - truth.p, e.state.v - truth.v;
  const Mat6 P = e.covariance.topLeftCorner<6, 6>();
  return err.dot(P.ldlt().solve(err));
}
}  // namespace

// ---- the flight and its derivatives -------------------------------------------------------

TEST(EstimationFlight, FixedStepsMatchTheAdaptiveIntegrator) {
  // 5 ms steps (one per frame at 200 Hz) over 0.5 s, with spin: the fifth-order solution
  // is within 1e-10 m of the adaptive one at 1e-12; the state-transition matrix matches
  // the adaptive integrator's variational equations.
  const ball::BallState x0(Vec3(0.02, -0.01, 0.03), Vec3(1.5, -0.1, 2.6), Vec3(20, -35, 10));
  for (double T : {0.5, -0.4}) {
    ball::BallState x1;
    Mat9 phi;
    ASSERT_TRUE(estimation::propagate(model(), x0, T, 0.005, x1, &phi));
    ball::Dopri5Options o;
    o.rtol = o.atol = 1e-13;
    o.sensitivities = true;
    const ball::FlightResult r = ball::integrate_dopri5(model(), x0, 0.0, T, o);
    ASSERT_EQ(r.status, ball::FlightStatus::kOk);
    EXPECT_LT((x1.p - r.state.p).norm(), 1e-10) << T;
    EXPECT_LT((x1.v - r.state.v).norm(), 1e-10) << T;
    EXPECT_LT((phi - r.sensitivity).cwiseAbs().maxCoeff(), 1e-8) << T;
  }
  // bad arguments leave x1 = x0
  ball::BallState x1;
  EXPECT_FALSE(estimation::propagate(model(), x0, std::numeric_limits<double>::quiet_NaN(), 0.005, x1));
  EXPECT_EQ(x1.p, x0.p);
  EXPECT_FALSE(estimation::propagate(model(), x0, 0.5, 0.0, x1));
}

TEST(EstimationFlight, WindowJacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(5);
  const Flight f = make_flight(rng, 0);
  std::vector<estimation::WindowFrame> frames;
  for (std::size_t k = 0; k < 30; ++k) {
    estimation::WindowFrame w;
    w.t = f.t[k];
    w.world_p = f.z[k];
    w.whitening = Mat3::Identity() / kSigma;
    w.whitening(1, 0) = 50.0;  // a non-diagonal whitening
    frames.push_back(w);
  }
  estimation::WindowProblem pb;
  pb.model = &model();
  pb.frames = frames.data();
  pb.count = static_cast<int>(frames.size());
  pb.anchor = f.truth[29].vector();
  pb.scale << Vec3::Constant(1e-3), Vec3::Constant(1e-2), Vec3::Constant(1.0);
  pb.prior_mean = Vec3(5, 5, 5);
  pb.prior_whitening = Mat3::Identity() / 10.0;
  const estimation::WindowResidual fn(&pb);
  const int m = fn.NumResiduals();
  ASSERT_EQ(m, 93);
  Eigen::Matrix<double, 9, 1> th;
  th << 0.3, -0.2, 0.1, 0.5, 0.4, -0.3, 2.0, -1.0, 0.5;
  Eigen::VectorXd r(m), rp(m), rm(m);
  Eigen::MatrixXd J(m, 9);
  ASSERT_TRUE(fn(th.data(), r.data(), J.data()));
  Eigen::VectorXd r_only(m);
  ASSERT_TRUE(fn(th.data(), r_only.data(), nullptr));
  EXPECT_LT((r - r_only).cwiseAbs().maxCoeff(), 1e-12);
  for (int j = 0; j < 9; ++j) {
    const double h = 1e-5;
    auto tp = th, tm = th;
    tp[j] += h;
    tm[j] -= h;
    ASSERT_TRUE(fn(tp.data(), rp.data(), nullptr));
    ASSERT_TRUE(fn(tm.data(), rm.data(), nullptr));
    const Eigen::VectorXd fd = (rp - rm) / (2 * h);
    EXPECT_LT((fd - J.col(j)).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, J.col(j).cwiseAbs().maxCoeff())) << j;
  }
}

// ---- statistics over 1,000 flights --------------------------------------------------------

TEST(EstimatorStatistics, MeanNeesWithinTenPercentAndRobustToOutliers) {
  const int N = 1000, d = 6;
  EstimatorOptions o;
  BallEstimator clean(o), dirty(o);
  std::mt19937_64 rng(20240601), prior_rng(77);
  std::normal_distribution<double> g(0.0, 1.0);
  const double prior_sd = 10.0;  // the reset map's spin prediction, rad/s
  double nees_sum = 0.0, nees_sum_free = 0.0, nees_impact_sum = 0.0, nees_half_sum = 0.0;
  double err2_clean = 0.0, err2_dirty = 0.0;
  int breaks = 0, frames = 0, spin_dirs = 0, flagged = 0, outliers_total = 0;
  long suspects = 0;
  int breaks_dirty = 0;
  BallEstimator free_spin(o);
  for (int i = 0; i < N; ++i) {
    // the same flight (and noise) twice: without and with 5 % outliers at 5 cm
    std::mt19937_64 fork = rng;
    const Flight f = make_flight(rng, i);
    const Flight fo = make_flight(fork, i, 0.05, 0.05);
    estimation::SpinPrior prior;
    prior.mean = f.x0.w + prior_sd * Vec3(g(prior_rng), g(prior_rng), g(prior_rng));
    prior.covariance = Mat3::Identity() * prior_sd * prior_sd;
    double half = 0.0;
    run_flight(clean, f, prior, &breaks, &half);
    nees_half_sum += half;
    const estimation::BallEstimate& e = clean.estimate();
    // the newest fitted frame (the last one unless it was held as suspect)
    const std::size_t last = static_cast<std::size_t>(std::find(f.t.begin(), f.t.end(), e.t) - f.t.begin());
    ASSERT_LT(last, f.t.size());
    EXPECT_GE(last + 2, f.t.size());
    nees_sum += nees6(e, f.truth[last]);
    suspects += clean.counters().suspects;
    frames += e.frames;
    spin_dirs += e.spin_directions;
    // the default prior: spin 0 +- 30 rad/s
    run_flight(free_spin, f, o.default_spin_prior, &breaks);
    const std::size_t last_free =
        static_cast<std::size_t>(std::find(f.t.begin(), f.t.end(), free_spin.estimate().t) - f.t.begin());
    ASSERT_LT(last_free, f.t.size());
    nees_sum_free += nees6(free_spin.estimate(), f.truth[last_free]);
    // position error at the impact time
    ball::BallState x;
    Mat9 P;
    ASSERT_EQ(clean.state_at(f.T, x, &P), EstimatorStatus::kOk);
    err2_clean += (x.p - f.end.p).squaredNorm();
    const Vec3 dp = x.p - f.end.p;
    nees_impact_sum += dp.dot(P.topLeftCorner<3, 3>().ldlt().solve(dp));
    run_flight(dirty, fo, prior, &breaks_dirty);
    ASSERT_EQ(dirty.state_at(f.T, x), EstimatorStatus::kOk);
    err2_dirty += (x.p - fo.end.p).squaredNorm();
    flagged += static_cast<int>(dirty.counters().gated);
    outliers_total += static_cast<int>(std::count(fo.outlier.begin(), fo.outlier.end(), true));
  }
  double lo, hi;
  chi2_band(N * d, N, lo, hi);
  const double nees = nees_sum / N, nees_free = nees_sum_free / N;
  const double rms_clean = std::sqrt(err2_clean / N), rms_dirty = std::sqrt(err2_dirty / N);
  std::printf("estimator NEES (d = 6, N = %d flights, %d frames on average): mean %.3f (95%% band of chi2(Nd)/N: "
              "[%.3f, %.3f]; required [%.1f, %.1f]); with the default spin prior (0 +- 30 rad/s): %.3f\n",
              N, frames / N, nees, lo, hi, 0.9 * d, 1.1 * d, nees_free);
  double lo3, hi3;
  chi2_band(N * 3, N, lo3, hi3);
  std::printf("predicted impact position (d = 3): NEES %.3f from the window's end (10 ms ahead), %.3f from mid-flight "
              "(band [%.3f, %.3f])\n",
              nees_impact_sum / N, nees_half_sum / N, lo3, hi3);
  std::printf("spin directions estimated: %.2f of 3 on average; %ld suspect frames (gate p = 1e-3) in %d clean frames\n",
              static_cast<double>(spin_dirs) / N, suspects, frames);
  std::printf("position error at impact (RMS): %.3f mm without outliers, %.3f mm with 5%% outliers at 5 cm "
              "(ratio %.3f, required <= 1.5); %d frames gated for %d outliers\n",
              1e3 * rms_clean, 1e3 * rms_dirty, rms_dirty / rms_clean, flagged, outliers_total);
  EXPECT_GE(nees, 0.9 * d);
  EXPECT_LE(nees, 1.1 * d);
  EXPECT_GE(nees_free, 0.9 * d);
  EXPECT_LE(nees_free, 1.1 * d);
  EXPECT_LE(rms_dirty, 1.5 * rms_clean);
  // no false impact in the 2,000 clean runs; with outliers, a window may restart when a
  // moderate outlier among its first frames passed the first fit's test: rarely
  std::printf("false breaks: %d in %d clean runs, %d in %d runs with outliers\n", breaks, 2 * N, breaks_dirty, N);
  EXPECT_EQ(breaks, 0);
  EXPECT_LE(breaks_dirty, N / 500);
}

// ---- impacts, suspects, spin --------------------------------------------------------------

namespace {
// Flight A, an impact at its end (a new velocity and spin, as a reset map gives), flight B;
// the camera loses the ball within 10 ms of the impact (the paddle hides it).
struct TwoFlights {
  Flight a, b;
  double t_impact = 0.0;
  std::vector<double> t;
  std::vector<Vec3> z;
  std::vector<int> which;  // 0: A, 1: B
};
TwoFlights make_two(std::mt19937_64& rng, int index) {
  TwoFlights s;
  s.a = make_flight(rng, index);
  s.t_impact = s.a.T;
  Flight nb = make_flight(rng, index + 1);  // B starts where A ends
  const Vec3 shift = s.a.end.p - nb.x0.p;
  nb.x0.p += shift;
  std::normal_distribution<double> g(0.0, 1.0);
  ball::BallState x = nb.x0;
  double tx = 0.0;
  for (std::size_t k = 0; k < s.a.t.size(); ++k) {
    s.t.push_back(s.a.t[k]);
    s.z.push_back(s.a.z[k]);
    s.which.push_back(0);
  }
  for (std::size_t k = 0; k < nb.t.size(); ++k) {
    x = truth_at(x, tx, nb.t[k]);
    tx = nb.t[k];
    nb.truth[k] = x;
    nb.z[k] = x.p + kSigma * Vec3(g(rng), g(rng), g(rng));
    s.t.push_back(s.t_impact + nb.t[k]);
    s.z.push_back(nb.z[k]);
    s.which.push_back(1);
  }
  s.b = nb;
  return s;
}
}  // namespace

TEST(Estimator, ImpactsAreDetectedAsBreaks) {
  EstimatorOptions o;
  BallEstimator e(o);
  std::mt19937_64 rng(99);
  int detected = 0, false_breaks = 0;
  double worst_nees = 0.0;
  const int impacts = 60;
  for (int i = 0; i < impacts; ++i) {
    const TwoFlights s = make_two(rng, 2 * i);
    e.reset();
    e.set_spin_prior({s.a.x0.w, Mat3::Identity() * 100.0});
    estimation::SpinPrior next{s.b.x0.w + Vec3(3.0, -2.0, 1.0), Mat3::Identity() * 100.0};
    e.set_next_spin_prior(next);
    int breaks_here = 0;
    for (std::size_t k = 0; k < s.t.size(); ++k) {
      const EstimatorStatus st = e.update(s.t[k], s.z[k], camera_cov());
      ASSERT_TRUE(estimation::usable(st)) << estimation::to_string(st);
      if (!e.new_window()) continue;
      ++breaks_here;
      const std::size_t first_b = static_cast<std::size_t>(std::find(s.which.begin(), s.which.end(), 1) - s.which.begin());
      if (s.which[k] == 1 && k == first_b + static_cast<std::size_t>(o.break_frames) - 1) {
        ++detected;
        EXPECT_LT(e.last_break_before(), s.t_impact);
        EXPECT_GT(e.last_break_after(), s.t_impact);
        EXPECT_EQ(e.estimate().frames, o.break_frames);
        EXPECT_DOUBLE_EQ(e.estimate().window_start, s.t[first_b]);
        // three frames say nothing about the spin: it is the next prior's
        EXPECT_LT((e.estimate().state.w - next.mean).norm(), 1.0);
        EXPECT_EQ(e.estimate().spin_directions, 0);
      } else {
        ++false_breaks;
      }
    }
    EXPECT_EQ(breaks_here, 1) << "impact " << i;
    EXPECT_EQ(e.estimate().windows, 2);
    // the new flight is estimated consistently by the end
    const std::size_t last = static_cast<std::size_t>(
        std::find(s.b.t.begin(), s.b.t.end(), e.estimate().t - s.t_impact) - s.b.t.begin());
    if (last < s.b.t.size()) worst_nees = std::max(worst_nees, nees6(e.estimate(), s.b.truth[last]));
  }
  EXPECT_EQ(detected, impacts);
  EXPECT_EQ(false_breaks, 0);
  EXPECT_LT(worst_nees, 35.0);  // chi2(6) beyond 35 has probability 3e-6
  EXPECT_EQ(e.counters().breaks, 1);
}

TEST(Estimator, ImpactKnownToTheCallerStartsAWindow) {
  std::mt19937_64 rng(7);
  const TwoFlights s = make_two(rng, 0);
  BallEstimator e;
  std::size_t k = 0;
  for (; s.which[k] == 0; ++k) e.update(s.t[k], s.z[k], camera_cov());
  e.start_window();  // the loop knows the impact happened
  EXPECT_FALSE(e.has_estimate());
  EXPECT_EQ(e.window_frames(), 0);
  ball::BallState x;
  EXPECT_EQ(e.state_at(s.t[k], x), EstimatorStatus::kEmptyWindow);
  // collecting is kOk (a normal outcome), with no estimate yet
  EXPECT_EQ(e.update(s.t[k], s.z[k], camera_cov()), EstimatorStatus::kOk);
  EXPECT_FALSE(e.has_estimate());
  EXPECT_EQ(e.update(s.t[k + 1], s.z[k + 1], camera_cov()), EstimatorStatus::kOk);
  EXPECT_FALSE(e.has_estimate());
  EXPECT_EQ(e.state_at(s.t[k], x), EstimatorStatus::kWindowTooShort);
  EXPECT_EQ(e.update(s.t[k + 2], s.z[k + 2], camera_cov()), EstimatorStatus::kOk);
  EXPECT_TRUE(e.has_estimate());
  EXPECT_FALSE(e.new_window());  // started by the caller, not by a break
  EXPECT_EQ(e.estimate().windows, 2);
  EXPECT_EQ(e.counters().breaks, 0);
}

TEST(Estimator, SuspectFramesAreHeldThenDiscarded) {
  std::mt19937_64 rng(3);
  const Flight f = make_flight(rng, 0);
  BallEstimator e;
  for (std::size_t k = 0; k < 40; ++k) ASSERT_TRUE(estimation::usable(e.update(f.t[k], f.z[k], camera_cov())));
  const estimation::BallEstimate before = e.estimate();
  const int frames = e.window_frames();
  // a 5 cm outlier: held, the estimate untouched
  EXPECT_EQ(e.update(f.t[40], f.truth[40].p + Vec3(0.03, -0.04, 0.0), camera_cov()), EstimatorStatus::kSuspect);
  EXPECT_EQ(e.pending_frames(), 1);
  EXPECT_EQ(e.estimate().t, before.t);
  EXPECT_EQ(e.estimate().state.p, before.state.p);
  // the next frame fits: it joins the window, the outlier is discarded
  EXPECT_EQ(e.update(f.t[41], f.z[41], camera_cov()), EstimatorStatus::kOk);
  EXPECT_EQ(e.pending_frames(), 0);
  EXPECT_EQ(e.window_frames(), frames + 1);
  EXPECT_EQ(e.counters().gated, 1);
  // three wild outliers in a row do not fit one flight: no break
  for (std::size_t k = 42; k < 45; ++k) {
    const Vec3 wild = f.truth[k].p + 0.05 * Vec3(std::cos(2.0 * k), std::sin(3.0 * k), std::cos(5.0 * k)).normalized();
    EXPECT_EQ(e.update(f.t[k], wild, camera_cov()), EstimatorStatus::kSuspect) << k;
  }
  EXPECT_EQ(e.counters().breaks, 0);
  EXPECT_EQ(e.pending_frames(), 2);  // the oldest of the three was discarded
  EXPECT_EQ(e.update(f.t[45], f.z[45], camera_cov()), EstimatorStatus::kOk);
  EXPECT_EQ(e.pending_frames(), 0);
  EXPECT_EQ(e.counters().gated, 4);
  EXPECT_EQ(e.window_frames(), frames + 2);
}

TEST(Estimator, SpinFromThePriorOnShortWindowsFromTheDataOnLongOnes) {
  std::mt19937_64 rng(21);
  int estimated = 0, within = 0;
  const int flights = 40;
  for (int i = 0; i < flights; ++i) {
    const Flight f = make_flight(rng, i);
    const estimation::SpinPrior prior{f.x0.w + Vec3(8.0, -8.0, 8.0), Mat3::Identity() * 400.0};  // off by 14 rad/s
    BallEstimator e;
    e.set_spin_prior(prior);
    for (std::size_t k = 0; k < 5; ++k) e.update(f.t[k], f.z[k], camera_cov());
    // 5 frames (20 ms): the spin stays at the prior
    EXPECT_EQ(e.estimate().spin_directions, 0);
    EXPECT_LT((e.estimate().state.w - prior.mean).norm(), 0.1 * 20.0);
    for (std::size_t k = 5; k < f.t.size(); ++k) e.update(f.t[k], f.z[k], camera_cov());
    // the whole flight: the data determine the spin (but along the velocity)
    estimated += e.estimate().spin_directions >= 2 ? 1 : 0;
    const Vec3 dw = e.estimate().state.w - f.x0.w;
    const Mat3 Pw = e.estimate().covariance.block<3, 3>(6, 6);
    within += dw.dot(Pw.ldlt().solve(dw)) < 16.27 ? 1 : 0;  // chi2(3) at p = 1e-3
  }
  EXPECT_EQ(estimated, flights);
  EXPECT_GE(within, flights - 1);
}

TEST(Estimator, SlidingWindowKeepsTheNewestFrames) {
  std::mt19937_64 rng(8);
  const Flight f = make_flight(rng, 0);
  EstimatorOptions o;
  o.max_frames = 20;
  BallEstimator e(o);
  for (std::size_t k = 0; k < 50; ++k) ASSERT_TRUE(estimation::usable(e.update(f.t[k], f.z[k], camera_cov())));
  EXPECT_EQ(e.window_frames(), 20);
  EXPECT_EQ(e.estimate().frames, 20);
  EXPECT_DOUBLE_EQ(e.estimate().window_start, f.t[30]);
  EXPECT_LT(nees6(e.estimate(), f.truth[49]), 35.0);
}

TEST(Estimator, WindowSpanAndGapsAreBounded) {
  // The window keeps the frames within max_prediction of the newest (so a fit integrates
  // a bounded flight), and a frame longer than max_prediction after the newest starts a
  // new window (the ball was lost).
  std::mt19937_64 rng(9);
  const Flight f = make_flight(rng, 0);
  EstimatorOptions o;
  o.max_prediction = 0.2;
  BallEstimator e(o);
  std::size_t k = 0;
  for (; k < f.t.size(); ++k) ASSERT_TRUE(estimation::usable(e.update(f.t[k], f.z[k], camera_cov())));
  EXPECT_LE(e.estimate().t - e.estimate().window_start, 0.2 + 1e-12);
  EXPECT_GE(e.estimate().t - e.estimate().window_start, 0.2 - 0.005 - 1e-12);
  EXPECT_EQ(e.window_frames(), e.estimate().frames);
  EXPECT_EQ(e.estimate().windows, 1);
  EXPECT_EQ(e.update(f.t.back() + 0.25, f.z.back(), camera_cov()), EstimatorStatus::kOk);  // collecting again
  EXPECT_EQ(e.window_frames(), 1);
  EXPECT_FALSE(e.has_estimate());
  EXPECT_EQ(e.estimate().windows, 2);
}

TEST(Estimator, CopiesAreIndependent) {
  std::mt19937_64 rng(4);
  const Flight f = make_flight(rng, 0);
  BallEstimator a;
  for (std::size_t k = 0; k < 30; ++k) a.update(f.t[k], f.z[k], camera_cov());
  BallEstimator b = a;
  for (std::size_t k = 30; k < 40; ++k) {
    const EstimatorStatus sa = a.update(f.t[k], f.z[k], camera_cov());
    const EstimatorStatus sb = b.update(f.t[k], f.z[k], camera_cov());
    EXPECT_TRUE(estimation::usable(sa)) << estimation::to_string(sa) << " at frame " << k;
    EXPECT_EQ(sb, sa) << "frame " << k;  // the copy answers as the original
  }
  EXPECT_EQ(a.estimate().state.p, b.estimate().state.p);
  EXPECT_EQ(a.estimate().covariance, b.estimate().covariance);
  BallEstimator c(std::move(b));
  a.reset();
  EXPECT_FALSE(a.has_estimate());
  EXPECT_TRUE(c.has_estimate());
  EXPECT_EQ(c.update(f.t[40], f.z[40], camera_cov()), EstimatorStatus::kOk);
}

TEST(Estimator, CovarianceIsTheLmsGaussNewtonCovariance) {
  // The estimator's covariance divided by its variance factor is (J~^T J~)^-1 at the
  // solution, J~ corrected for the Huber loss: what nls::LevenbergMarquardt::covariance
  // gives for the same problem (from its own QR factor).
  std::mt19937_64 rng(12);
  const Flight f = make_flight(rng, 0);
  const estimation::SpinPrior prior{f.x0.w + Vec3(5, -5, 2), Mat3::Identity() * 100.0};
  BallEstimator e;
  e.set_spin_prior(prior);
  std::vector<estimation::WindowFrame> frames;
  for (std::size_t k = 0; k < 60; ++k) {
    Vec3 z = f.z[k];
    if (k % 15 == 7) z = f.truth[k].p + Vec3(3.6e-3, 0, 0);  // beyond the loss scale, inside the gate
    ASSERT_EQ(e.update(f.t[k], z, camera_cov()), EstimatorStatus::kOk) << k;
    ASSERT_EQ(e.has_estimate(), k >= 2) << k;  // collecting over the first two frames
    estimation::WindowFrame w;
    w.t = f.t[k];
    w.world_p = z;
    w.whitening = Mat3::Identity() / kSigma;
    frames.push_back(w);
  }
  const estimation::BallEstimate& est = e.estimate();
  EXPECT_GE(est.outliers, 2);  // some blocks are down-weighted
  estimation::WindowProblem pb;
  pb.model = &model();
  pb.frames = frames.data();
  pb.count = 60;
  pb.anchor = est.state.vector();
  pb.scale << Vec3::Constant(1e-3), Vec3::Constant(1e-2), Vec3::Constant(1.0);
  pb.prior_mean = prior.mean;
  pb.prior_whitening = Mat3::Identity() / 10.0;
  nls::LmOptions lo;
  lo.jacobian = nls::JacobianMode::kAnalytic;
  lo.loss.kind = nls::LossKind::kHuber;
  lo.loss.scale = 3.0;
  lo.loss_block_size = 3;
  nls::LevenbergMarquardt<estimation::WindowResidual> lm(lo);
  Eigen::Matrix<double, 9, 1> theta = Eigen::Matrix<double, 9, 1>::Zero();
  ASSERT_TRUE(nls::usable(lm.solve(estimation::WindowResidual(&pb), theta).status));
  nls::CovarianceOptions co;
  co.scale_by_residual_variance = false;
  Mat9 P;
  ASSERT_EQ(lm.covariance(P, co).status, nls::CovarianceStatus::kOk);
  const Mat9 Plm = pb.scale.asDiagonal() * P * pb.scale.asDiagonal();
  const Mat9 Pest = est.covariance / est.variance_factor;
  EXPECT_LT((Pest - Plm).norm() / Plm.norm(), 1e-3);
  // and the estimate is that solve's optimum, to the update tolerance (0.05 standard errors)
  const ball::BallVector x = pb.anchor + pb.scale.cwiseProduct(theta);
  EXPECT_LT((x - est.state.vector()).cwiseQuotient(est.covariance.diagonal().cwiseSqrt()).cwiseAbs().maxCoeff(), 0.05);
}

// ---- bad input --------------------------------------------------------------------------

namespace {
// Everything the estimator reports, to compare bitwise before and after a rejected call.
struct Snapshot {
  estimation::BallEstimate est;
  int window = 0, pending = 0;
  bool has = false;
  explicit Snapshot(const BallEstimator& e)
      : est(e.estimate()), window(e.window_frames()), pending(e.pending_frames()), has(e.has_estimate()) {}
  bool operator==(const Snapshot& o) const {
    return est.t == o.est.t && est.state.p == o.est.state.p && est.state.v == o.est.state.v &&
           est.state.w == o.est.state.w && est.covariance == o.est.covariance && est.frames == o.est.frames &&
           window == o.window && pending == o.pending && has == o.has;
  }
};
}  // namespace

TEST(Estimator, BadInputGetsAStatusAndLeavesTheStateUnchanged) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::mt19937_64 rng(6);
  const Flight f = make_flight(rng, 0);
  BallEstimator e;
  ball::BallState x;
  Mat9 P;
  // empty window, window too short
  EXPECT_EQ(e.state_at(0.1, x, &P), EstimatorStatus::kEmptyWindow);
  EXPECT_EQ(e.refit(), EstimatorStatus::kEmptyWindow);
  e.update(f.t[0], f.z[0], camera_cov());
  e.update(f.t[1], f.z[1], camera_cov());
  EXPECT_EQ(e.state_at(0.1, x, &P), EstimatorStatus::kWindowTooShort);
  EXPECT_EQ(e.refit(), EstimatorStatus::kWindowTooShort);
  // a fit that cannot be made (a position at 1e300 m): the frame is discarded
  EXPECT_EQ(e.update(f.t[2], Vec3(1e300, 0, 0), camera_cov()), EstimatorStatus::kFitFailed);
  EXPECT_EQ(e.window_frames(), 2);
  EXPECT_FALSE(e.has_estimate());
  for (std::size_t k = 2; k < 20; ++k) ASSERT_TRUE(estimation::usable(e.update(f.t[k], f.z[k], camera_cov())));
  const Snapshot before(e);
  const double t = f.t[20];
  Mat3 asym = camera_cov();
  asym(0, 1) += 1e-7;
  Mat3 indefinite = camera_cov();
  indefinite(2, 2) = -1e-6;
  struct Case { double t; Vec3 p; Mat3 R; EstimatorStatus expected; };
  const Case cases[] = {
      {nan, f.z[20], camera_cov(), EstimatorStatus::kNonFiniteInput},
      {inf, f.z[20], camera_cov(), EstimatorStatus::kNonFiniteInput},
      {t, Vec3(0, nan, 0), camera_cov(), EstimatorStatus::kNonFiniteInput},
      {t, f.z[20], camera_cov() * inf, EstimatorStatus::kNonFiniteInput},
      {t, f.z[20], asym, EstimatorStatus::kInvalidCovariance},
      {t, f.z[20], indefinite, EstimatorStatus::kInvalidCovariance},
      {t, f.z[20], Mat3::Zero(), EstimatorStatus::kInvalidCovariance},
      {f.t[19], f.z[20], camera_cov(), EstimatorStatus::kTimeNotIncreasing},  // the newest frame's time
      {f.t[5], f.z[20], camera_cov(), EstimatorStatus::kTimeNotIncreasing},   // backwards
  };
  for (const Case& c : cases) {
    EXPECT_EQ(e.update(c.t, c.p, c.R), c.expected) << estimation::to_string(c.expected);
    EXPECT_TRUE(Snapshot(e) == before) << estimation::to_string(c.expected);
  }
  EXPECT_EQ(e.counters().rejected, 9);
  EXPECT_EQ(e.state_at(nan, x, &P), EstimatorStatus::kInvalidQuery);
  EXPECT_EQ(e.state_at(f.t[19] + 2.5, x, &P), EstimatorStatus::kInvalidQuery);  // beyond max_prediction
  EXPECT_TRUE(Snapshot(e) == before);
  // and the estimator goes on
  EXPECT_EQ(e.update(t, f.z[20], camera_cov()), EstimatorStatus::kOk);
  EXPECT_EQ(e.window_frames(), 21);
  EXPECT_STREQ(estimation::to_string(EstimatorStatus::kTimeNotIncreasing),
               "time not increasing: exposure not after the newest frame");
}

TEST(Estimator, OptionsValidationNamesTheField) {
  struct Case { const char* field; void (*set)(EstimatorOptions&); };
  const Case cases[] = {
      {"EstimatorOptions.max_frames", [](EstimatorOptions& o) { o.max_frames = 129; }},
      {"EstimatorOptions.min_frames", [](EstimatorOptions& o) { o.min_frames = 2; }},
      {"EstimatorOptions.max_step", [](EstimatorOptions& o) { o.max_step = 0.0; }},
      {"EstimatorOptions.loss", [](EstimatorOptions& o) { o.loss = static_cast<estimation::RobustLossKind>(9); }},
      {"EstimatorOptions.loss_scale", [](EstimatorOptions& o) { o.loss_scale = std::numeric_limits<double>::quiet_NaN(); }},
      {"EstimatorOptions.gate", [](EstimatorOptions& o) { o.gate = 1.0; }},
      {"EstimatorOptions.break_frames", [](EstimatorOptions& o) { o.break_frames = 9; }},
      {"EstimatorOptions.break_probability", [](EstimatorOptions& o) { o.break_probability = 0.9; }},
      {"EstimatorOptions.default_spin_prior.covariance", [](EstimatorOptions& o) { o.default_spin_prior.covariance(0, 0) = -1; }},
      {"EstimatorOptions.default_spin_prior.mean", [](EstimatorOptions& o) { o.default_spin_prior.mean.x() = std::numeric_limits<double>::infinity(); }},
      {"EstimatorOptions.covariance_scaling", [](EstimatorOptions& o) { o.covariance_scaling = static_cast<estimation::CovarianceScaling>(5); }},
      {"EstimatorOptions.scale_prior_dof", [](EstimatorOptions& o) { o.scale_prior_dof = -1.0; }},
      {"EstimatorOptions.spin_estimated_ratio", [](EstimatorOptions& o) { o.spin_estimated_ratio = 1.0; }},
      {"EstimatorOptions.max_iterations", [](EstimatorOptions& o) { o.max_iterations = 0; }},
      {"EstimatorOptions.update_tolerance", [](EstimatorOptions& o) { o.update_tolerance = 0.0; }},
      {"EstimatorOptions.step_tolerance", [](EstimatorOptions& o) { o.step_tolerance = 0.5; }},
      {"EstimatorOptions.max_prediction", [](EstimatorOptions& o) { o.max_prediction = 11.0; }},
      {"EstimatorOptions.model", [](EstimatorOptions& o) { o.model.coefficients.drag = -1.0; }},
  };
  for (const Case& c : cases) {
    EstimatorOptions o;
    c.set(o);
    try {
      BallEstimator e(o);
      ADD_FAILURE() << "expected std::invalid_argument for " << c.field;
    } catch (const std::invalid_argument& ex) {
      EXPECT_THAT(ex.what(), HasSubstr(c.field)) << ex.what();
    }
  }
  // a bad prior at run time: a status, nothing changed
  BallEstimator e;
  EXPECT_EQ(e.set_spin_prior({Vec3::Zero(), Mat3::Zero()}), EstimatorStatus::kInvalidCovariance);
  EXPECT_EQ(e.set_next_spin_prior({Vec3::Constant(std::numeric_limits<double>::quiet_NaN()), Mat3::Identity()}),
            EstimatorStatus::kNonFiniteInput);
  EXPECT_EQ(e.set_spin_prior({Vec3(1, 2, 3), Mat3::Identity()}), EstimatorStatus::kOk);
  try {
    estimation::SpinPrior{Vec3::Zero(), -Mat3::Identity()}.validate();
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& ex) {
    EXPECT_THAT(ex.what(), HasSubstr("SpinPrior.covariance"));
  }
}

// ---- real time ---------------------------------------------------------------------------

TEST(Estimator, UpdateAndQueryDoNotAllocate) {
  {  // the counter sees malloc as well as operator new (else this test could pass vacuously)
    test::AllocationCounter c;
    void* p = std::malloc(64);
    std::free(p);
    std::vector<int> v(10);
    EXPECT_GE(c.count(), 2u);
  }
  std::mt19937_64 rng(10);
  const TwoFlights s = make_two(rng, 0);
  BallEstimator e;
  e.update(s.t[0], s.z[0], camera_cov());
  ball::BallState x;
  Mat9 P;
  int statuses[8] = {};
  int new_windows = 0;
  test::AllocationCounter counter;
  for (std::size_t k = 1; k < s.t.size(); ++k) {
    Vec3 z = s.z[k];
    if (k % 17 == 0) z += Vec3(0.04, 0.0, 0.0);  // outliers: suspects, discarded
    const EstimatorStatus st = e.update(s.t[k], z, camera_cov());
    ++statuses[static_cast<int>(st) >= 0 ? static_cast<int>(st) : 7];
    new_windows += e.new_window();
    e.state_at(s.t[k] + 0.2, x, &P);
    e.update(s.t[k], z, camera_cov());  // rejected: time not increasing
    if (k == 40) e.set_next_spin_prior({s.b.x0.w, Mat3::Identity() * 100.0});
    if (k == 41) e.set_spin_prior({s.a.x0.w, Mat3::Identity() * 100.0});
  }
  e.start_window();
  e.refit();
  const unsigned long allocations = counter.count();
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(statuses[static_cast<int>(EstimatorStatus::kOk)], 50);
  EXPECT_GT(statuses[static_cast<int>(EstimatorStatus::kSuspect)], 3);
  EXPECT_EQ(new_windows, 1);
  EXPECT_EQ(statuses[7], 0);
}
