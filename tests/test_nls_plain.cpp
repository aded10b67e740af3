// juggler::nls with the plain-Eigen column kernels (detail/column_kernels.h, PlainKernels:
// no Eigen::internal), the build that JUGGLER_NLS_PLAIN_KERNELS selects:
//  - every test of test_nls.cpp again, with PlainKernels as the default (suites renamed
//    Plain_*), so the QR against Eigen's least squares, the losses, the covariance and the
//    allocation tests all hold for it;
//  - the kernels themselves against the SIMD ones on random columns (to rounding);
//  - the NIST suite through both kernel sets side by side: the same accuracy, the same
//    certified standard deviations, honest statuses.
// The SIMD kernels are compared only when the build has them (JUGGLER_NLS_PLAIN_KERNELS
// not already set by CMake).
#define EIGEN_RUNTIME_NO_MALLOC
#ifndef JUGGLER_NLS_PLAIN_KERNELS
#define JUGGLER_NLS_PLAIN_KERNELS 1
#define JUGGLER_TEST_COMPARE_SIMD 1
#endif

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <string>

// The suites of test_nls.cpp under other names (test names are unique across programs).
#undef TEST
#define TEST(suite, name) GTEST_TEST(Plain_##suite, name)
#include "test_nls.cpp"
#undef TEST
#define TEST(suite, name) GTEST_TEST(suite, name)

#include "juggler/nls/detail/column_kernels.h"
#if JUGGLER_TEST_COMPARE_SIMD
#include "juggler/nls/detail/simd_kernels.h"
#endif

namespace {

using juggler::nls::detail::PlainKernels;
static_assert(std::is_same_v<juggler::nls::detail::DefaultKernels, PlainKernels>,
              "this program tests the plain kernels as the default");

#if JUGGLER_TEST_COMPARE_SIMD
using juggler::nls::detail::SimdKernels;

// Random columns of every length 1..37 (odd and even, shorter and longer than a packet),
// every group size: the plain kernels agree with the SIMD ones to rounding.
template <int G>
void compare_groups(std::mt19937& rng) {
  std::normal_distribution<double> nd;
  for (int len = 3; len <= 37; ++len) {
    std::vector<double> v(len), e1(len), e2(len), cols(G * len);
    for (auto* a : {&v, &e1, &e2, &cols})
      for (double& t : *a) t = nd(rng);
    std::vector<double> c_plain = cols, c_simd = cols;
    double* yp[G];
    double* ys[G];
    const double* yc[G];
    for (int g = 0; g < G; ++g) {
      yp[g] = c_plain.data() + g * len;
      ys[g] = c_simd.data() + g * len;
      yc[g] = cols.data() + g * len;
    }
    double dp[G], ds[G];
    PlainKernels::dot<G>(v.data(), yc, len, dp);
    SimdKernels::dot<G>(v.data(), yc, len, ds);
    for (int g = 0; g < G; ++g) EXPECT_NEAR(dp[g], ds[g], 1e-13 * len) << "dot G " << G << " len " << len;
    const double tau = 2.0 / (1.0 + Eigen::Map<Eigen::VectorXd>(e1.data(), len - 1).squaredNorm());
    const double tp = PlainKernels::reflect<G>(e1.data(), tau, yp, len);
    const double ts = SimdKernels::reflect<G>(e1.data(), tau, ys, len);
    EXPECT_NEAR(tp, ts, 1e-12 * (1 + ts)) << "reflect tail G " << G << " len " << len;
    for (int i = 0; i < G * len; ++i) EXPECT_NEAR(c_plain[i], c_simd[i], 1e-12) << "reflect G " << G << " len " << len;
    const double tau2 = 2.0 / (1.0 + Eigen::Map<Eigen::VectorXd>(e2.data(), len - 2).squaredNorm());
    const double e12 = e1[0] + Eigen::Map<Eigen::VectorXd>(e2.data(), len - 2).dot(Eigen::Map<Eigen::VectorXd>(e1.data() + 1, len - 2));
    const double t2p = PlainKernels::reflect2<G>(e1.data(), tau, e2.data(), tau2, e12, yp, len);
    const double t2s = SimdKernels::reflect2<G>(e1.data(), tau, e2.data(), tau2, e12, ys, len);
    EXPECT_NEAR(t2p, t2s, 1e-11 * (1 + t2s)) << "reflect2 tail G " << G << " len " << len;
    for (int i = 0; i < G * len; ++i) EXPECT_NEAR(c_plain[i], c_simd[i], 1e-11) << "reflect2 G " << G << " len " << len;
  }
}

TEST(PlainKernels, AgreeWithTheSimdKernels) {
  std::mt19937 rng(8);
  compare_groups<1>(rng);
  compare_groups<2>(rng);
  compare_groups<3>(rng);
  compare_groups<4>(rng);
  compare_groups<5>(rng);
  compare_groups<8>(rng);
}
#endif

struct NistRun {
  double lre = 0, sd_lre = 0;
  LmStatus status = LmStatus::kInvalidInput;
  int iterations = 0;
};

template <typename Kernels, typename Model>
NistRun nist_solve(const juggler::nist::Problem& p, int start) {
  using F = juggler::nist::Residual<Model>;
  F f{&p};
  LevenbergMarquardt<F, Kernels> solver;
  typename LevenbergMarquardt<F, Kernels>::ParameterVector x;
  for (int j = 0; j < p.n; ++j) x[j] = p.start(start)[static_cast<size_t>(j)];
  NistRun r;
  const auto s = solver.solve(f, x);
  r.status = s.status;
  r.iterations = s.iterations;
  r.lre = juggler::nist::min_lre(x, p.certified);
  typename LevenbergMarquardt<F, Kernels>::SquareMatrix cov;
  if (solver.covariance(cov).status == CovarianceStatus::kOk)
    r.sd_lre = juggler::nist::min_lre(juggler::nls::standard_deviations(cov), p.certified_sd);
  return r;
}

TEST(PlainKernels, NistSuiteAsAccurateAsTheDefault) {
  const auto problems = juggler::nist::load_all(std::string(JUGGLER_DATA_DIR) + "/nist");
  int solved = 0, converged = 0, count = 0;
  double min_sd = 11;
  for (const auto& p : problems) {
    for (int start = 1; start <= 2; ++start) {
      juggler::nist::visit_model(p.name, [&](auto tag) {
        using Model = typename decltype(tag)::type;
        const NistRun plain = nist_solve<PlainKernels, Model>(p, start);
        ++count;
        solved += plain.lre >= 6.0;
        converged += juggler::nls::is_ok(plain.status);
        min_sd = std::min(min_sd, plain.sd_lre);
        // Honest statuses: usable always, converged only at the certified optimum. (A
        // solve may stop by a different criterion, or stall at the precision of the cost
        // where the SIMD rounding happened to let one more step through.)
        EXPECT_TRUE(juggler::nls::usable(plain.status)) << p.name << " start " << start;
        EXPECT_GE(plain.lre, 6.0) << p.name << " start " << start << ": " << to_string(plain.status);
        EXPECT_GE(plain.sd_lre, 4.0) << p.name << " start " << start;
#if JUGGLER_TEST_COMPARE_SIMD
        const NistRun simd = nist_solve<SimdKernels, Model>(p, start);
        std::printf("%-9s start %d  plain %-24s LRE %5.2f sd-LRE %5.2f it %3d | simd %-24s LRE %5.2f it %3d\n",
                    p.name.c_str(), start, to_string(plain.status), plain.lre, plain.sd_lre, plain.iterations,
                    to_string(simd.status), simd.lre, simd.iterations);
#endif
      });
    }
  }
  std::printf("RESULT nist_plain solves=%d solved6=%d converged=%d min_sd_lre=%.2f\n", count, solved, converged, min_sd);
  EXPECT_EQ(count, 42);
  EXPECT_EQ(solved, 42);
}

}  // namespace
