// NIST StRD nonlinear regression suite through juggler::nls::LevenbergMarquardt: every
// problem in data/nist from both start points, ONE set of default options.
// Score: LRE = -log10(|x - c| / |c|), minimum over the parameters. The covariance at each
// solution is scored the same way against the certified standard deviations of the files
// (NIST's sd = sqrt of the diagonal of s2 (J^T J)^-1, s2 = RSS / (m - n)).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>

#include "juggler/nls/levenberg_marquardt.h"
#include "nist_problems.h"

namespace {

using juggler::nls::CovarianceResult;
using juggler::nls::CovarianceStatus;
using juggler::nls::LevenbergMarquardt;
using juggler::nls::LmOptions;
using juggler::nls::LmStatus;
using juggler::nls::LmSummary;

const std::string kDir = std::string(JUGGLER_DATA_DIR) + "/nist";

struct Outcome {
  std::string name;
  int start;
  LmSummary summary;
  double lre_params;
  double lre_rss;
  CovarianceResult cov;
  double lre_sd;  // min over the parameters of the LRE of the standard deviations
};

template <typename Model>
Outcome solve_one(const juggler::nist::Problem& p, int start, const LmOptions& options) {
  using F = juggler::nist::Residual<Model>;
  F f{&p};
  LevenbergMarquardt<F> solver(options);
  typename LevenbergMarquardt<F>::ParameterVector x;
  for (int j = 0; j < p.n; ++j) x[j] = p.start(start)[static_cast<size_t>(j)];
  Outcome o{p.name, start, solver.solve(f, x), 0, 0, {}, 0};
  o.lre_params = juggler::nist::min_lre(x, p.certified);
  o.lre_rss = juggler::nist::lre(2.0 * o.summary.final_cost, p.certified_rss);
  typename LevenbergMarquardt<F>::SquareMatrix cov;
  o.cov = solver.covariance(cov);
  o.lre_sd = juggler::nist::min_lre(juggler::nls::standard_deviations(cov), p.certified_sd);
  return o;
}

std::vector<Outcome> run_suite(const LmOptions& options) {
  std::vector<Outcome> out;
  for (const auto& p : juggler::nist::load_all(kDir)) {
    for (int start = 1; start <= 2; ++start) {
      const bool known = juggler::nist::visit_model(p.name, [&](auto tag) {
        out.push_back(solve_one<typename decltype(tag)::type>(p, start, options));
      });
      EXPECT_TRUE(known) << p.name;
    }
  }
  return out;
}

TEST(NistParser, ReadsEveryFileConsistently) {
  const auto problems = juggler::nist::load_all(kDir);
  ASSERT_EQ(problems.size(), 21u);
  std::map<std::string, const juggler::nist::Problem*> by_name;
  for (const auto& p : problems) {
    by_name[p.name] = &p;
    EXPECT_EQ(p.start1.size(), static_cast<size_t>(p.n));
    EXPECT_EQ(p.certified.size(), static_cast<size_t>(p.n));
    EXPECT_EQ(p.y.size(), static_cast<size_t>(p.m));
    EXPECT_GT(p.certified_rss, 0.0) << p.name;
  }
  // Spot values against the file text (parsed, compared with what the file shows).
  const auto& box = *by_name.at("BoxBOD");
  EXPECT_EQ(box.n, 2);
  EXPECT_EQ(box.m, 6);
  EXPECT_DOUBLE_EQ(box.start1[0], 1.0);
  EXPECT_DOUBLE_EQ(box.start2[1], 0.75);
  EXPECT_DOUBLE_EQ(box.certified[0], 2.1380940889E+02);
  EXPECT_DOUBLE_EQ(box.certified_rss, 1.1680088766E+03);
  EXPECT_DOUBLE_EQ(box.y[5], 224.0);
  EXPECT_DOUBLE_EQ(box.x1[5], 10.0);
  const auto& nelson = *by_name.at("Nelson");
  EXPECT_EQ(nelson.m, 128);
  EXPECT_NEAR(nelson.certified[1], 5.6177717026E-09, 1e-20);
  // The certified RSS is reproduced by the coded model at the certified parameters:
  // this checks the parser and each model's transcription together.
  for (const auto& p : problems) {
    juggler::nist::visit_model(p.name, [&](auto tag) {
      using F = juggler::nist::Residual<typename decltype(tag)::type>;
      F f{&p};
      std::vector<double> r(static_cast<size_t>(p.m));
      ASSERT_TRUE(f(p.certified.data(), r.data()));
      double rss = 0;
      for (double v : r) rss += v * v;
      EXPECT_GT(juggler::nist::lre(rss, p.certified_rss), 6.0) << p.name << " rss " << rss;
    });
  }
}

TEST(NistParser, RejectsMissingFile) {
  EXPECT_THROW(juggler::nist::parse_file(kDir + "/NoSuch.dat", "NoSuch"), std::runtime_error);
}

TEST(Nist, DefaultOptionsSolveTheSuite) {
  const LmOptions options;  // ONE set of options, the defaults
  const auto outcomes = run_suite(options);
  ASSERT_EQ(outcomes.size(), 42u);
  int solved6 = 0;
  for (const auto& o : outcomes) {
    const bool ok = o.lre_params >= 6.0;
    solved6 += ok;
    std::printf("%-9s start %d  %-22s LRE %5.2f  RSS-LRE %5.2f  it %3d  acc %3d  fev %3d  jev %3d  %7.1f us\n",
                o.name.c_str(), o.start, juggler::nls::to_string(o.summary.status), o.lre_params, o.lre_rss,
                o.summary.iterations, o.summary.accepted_steps, o.summary.residual_evaluations,
                o.summary.jacobian_evaluations, o.summary.solve_time_s * 1e6);
    // Every solve converges, and a solve that claims convergence is at the certified
    // optimum (MGH17 from start 1 walks its valley for ~400 iterations: within the cap).
    EXPECT_TRUE(juggler::nls::is_ok(o.summary.status)) << o.name << " start " << o.start << ": "
                                                          << juggler::nls::to_string(o.summary.status);
    EXPECT_GE(o.lre_params, 6.0) << o.name << " start " << o.start << " claims "
                                 << juggler::nls::to_string(o.summary.status);
    // The returned cost is the cost of the returned parameters, and never above the start.
    EXPECT_LE(o.summary.final_cost, o.summary.initial_cost) << o.name;
  }
  std::printf("solved6 = %d / 42\n", solved6);
  std::printf("RESULT nist solves=%zu solved6=%d\n", outcomes.size(), solved6);
  EXPECT_EQ(solved6, 42);
}

// The standard deviations at every solution against the certified ones: s2 (J^T J)^-1 from
// the solver's own QR factor, at LRE >= 4 (NIST certifies them to ~6 digits; the solution
// is certified-accurate to LRE >= 6, and the sd moves with it to first order).
TEST(Nist, StandardDeviationsMatchTheCertifiedOnes) {
  const auto outcomes = run_suite(LmOptions());
  ASSERT_EQ(outcomes.size(), 42u);
  double min_sd_lre = 11.0;
  std::string worst;
  double min_rcond = 1.0;
  std::printf("%-9s %-5s %-4s %-6s %-7s %-13s %s\n", "problem", "start", "rank", "status", "sd-LRE", "s2", "1/cond(J)");
  for (const auto& o : outcomes) {
    std::printf("%-9s %-5d %-4d %-6s %-7.2f %.6e  %.2e\n", o.name.c_str(), o.start, o.cov.rank,
                o.cov.status == CovarianceStatus::kOk ? "ok" : juggler::nls::to_string(o.cov.status), o.lre_sd,
                o.cov.residual_variance, o.cov.reciprocal_condition);
    min_rcond = std::min(min_rcond, o.cov.reciprocal_condition);
    EXPECT_EQ(o.cov.status, CovarianceStatus::kOk) << o.name << " start " << o.start;
    EXPECT_GE(o.lre_sd, 4.0) << o.name << " start " << o.start;
    if (o.lre_sd < min_sd_lre) {
      min_sd_lre = o.lre_sd;
      worst = o.name + "/" + std::to_string(o.start);
    }
  }
  // The default rank_tolerance (1e-10) leaves a margin over the worst-conditioned problem.
  std::printf("smallest 1/cond of the equilibrated Jacobian: %.2e\n", min_rcond);
  EXPECT_GT(min_rcond, 100 * juggler::nls::CovarianceOptions().rank_tolerance);
  std::printf("RESULT nist_sd solves=%zu min_sd_lre=%.2f worst=%s\n", outcomes.size(), min_sd_lre, worst.c_str());
}

}  // namespace
