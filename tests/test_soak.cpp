// Long runs (docs/soak.md): sim::ErrorWindows against closed forms and a sorted
// oracle, and a few hundred kinematic-paddle impacts whose per-impact state stays bounded
// (the SimResult's vectors at SimOptions::keep_impacts, allocations per impact not growing)
// while the streamed statistics match the errors a recorder saw.
#include <gtest/gtest.h>
#include <malloc.h>  // glibc's mallinfo2: the heap's bytes in use

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <juggler/sim/error_windows.h>
#include <juggler/sim/recorder.h>
#include <juggler/config/scenario.h>

#include "alloc_counter.h"

namespace {
using juggler::sim::ErrorWindow;
using juggler::sim::ErrorWindows;

/// numpy's default quantile ("linear", type 7) of a sorted copy: the test's own oracle.
double oracle_quantile(std::vector<double> x, double q) {
  std::sort(x.begin(), x.end());
  const double h = q * static_cast<double>(x.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(h);
  if (lo + 1 >= x.size()) return x.back();
  return x[lo] + (h - static_cast<double>(lo)) * (x[lo + 1] - x[lo]);
}

TEST(ErrorWindows, ClosedFormOfOneToHundred) {
  std::vector<double> v(100);
  std::iota(v.begin(), v.end(), 1.0);
  std::shuffle(v.begin(), v.end(), std::mt19937(4));
  ErrorWindows w(100);
  for (const double x : v) w.add(1e-3 * x);
  ASSERT_EQ(w.windows(), 1u);
  const ErrorWindow& a = w.window(0);
  EXPECT_EQ(a.first, 1);
  EXPECT_EQ(a.count, 100);
  // Type 7: h = q (n - 1); p50 = (50 + 51) / 2, p95 = x[94] + 0.05 (x[95] - x[94]) = 95.05.
  EXPECT_NEAR(a.p50, 50.5e-3, 1e-15);
  EXPECT_NEAR(a.p95, 95.05e-3, 1e-15);
  EXPECT_DOUBLE_EQ(a.max, 100e-3);
  EXPECT_NEAR(a.mean, 50.5e-3, 1e-15);
  EXPECT_EQ(w.partial().count, 0);
  EXPECT_DOUBLE_EQ(w.max(), 0.1);
  EXPECT_DOUBLE_EQ(w.min(), 1e-3);
}

TEST(ErrorWindows, WindowsAndWholeRunAgainstSortedOracle) {
  std::mt19937 rng(11);
  std::lognormal_distribution<double> dist(std::log(2e-3), 1.0);  // errors of a few mm, a long tail
  const int n = 1037;
  std::vector<double> all(n);
  for (double& x : all) x = dist(rng);
  ErrorWindows w(100);
  for (const double x : all) w.add(x);
  ASSERT_EQ(w.windows(), 10u);
  EXPECT_EQ(w.completed_windows(), 10);
  EXPECT_EQ(w.dropped_windows(), 0);
  double worst = 0.0;
  for (std::size_t i = 0; i < 10; ++i) {
    const std::vector<double> part(all.begin() + 100 * static_cast<long>(i), all.begin() + 100 * static_cast<long>(i + 1));
    const ErrorWindow& a = w.window(i);
    EXPECT_EQ(a.first, 100 * static_cast<long>(i) + 1);
    EXPECT_DOUBLE_EQ(a.p50, oracle_quantile(part, 0.5)) << i;
    EXPECT_DOUBLE_EQ(a.p95, oracle_quantile(part, 0.95)) << i;
    EXPECT_DOUBLE_EQ(a.max, *std::max_element(part.begin(), part.end())) << i;
    EXPECT_NEAR(a.mean, std::accumulate(part.begin(), part.end(), 0.0) / 100.0, 1e-15) << i;
    worst = std::max(worst, a.p95);
  }
  EXPECT_DOUBLE_EQ(w.worst().p95, worst);
  // The window in progress: the last 37.
  const std::vector<double> tail(all.begin() + 1000, all.end());
  const ErrorWindow p = w.partial();
  EXPECT_EQ(p.count, 37);
  EXPECT_EQ(p.first, 1001);
  EXPECT_DOUBLE_EQ(p.p50, oracle_quantile(tail, 0.5));
  EXPECT_DOUBLE_EQ(p.p95, oracle_quantile(tail, 0.95));
  // Whole run: exact count, mean, max; quantiles within half a log bin (10^(1/200)) of the
  // order statistic x_(round(q (n - 1))).
  EXPECT_EQ(w.count(), n);
  EXPECT_NEAR(w.mean(), std::accumulate(all.begin(), all.end(), 0.0) / n, 1e-15);
  std::vector<double> sorted = all;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_DOUBLE_EQ(w.max(), sorted.back());
  const double factor = std::pow(10.0, 1.0 / 200.0) * (1 + 1e-12);
  for (const double q : {0.0, 0.05, 0.5, 0.9, 0.95, 0.99, 1.0}) {
    const double x = sorted[static_cast<std::size_t>(std::lround(q * (n - 1)))];
    const double got = w.quantile(q);
    EXPECT_LE(got, x * factor) << q;
    EXPECT_GE(got, x / factor) << q;
  }
}

TEST(ErrorWindows, RingKeepsTheNewestAndWorstOfAll) {
  ErrorWindows w(10, 3);
  for (int i = 0; i < 100; ++i) w.add(i >= 20 && i < 30 ? 1.0 : 1e-3);  // window 3 is the worst
  EXPECT_EQ(w.windows(), 3u);
  EXPECT_EQ(w.completed_windows(), 10);
  EXPECT_EQ(w.dropped_windows(), 7);
  EXPECT_EQ(w.window(0).first, 71);
  EXPECT_EQ(w.window(2).first, 91);
  EXPECT_EQ(w.worst().first, 21);
  EXPECT_DOUBLE_EQ(w.worst().p95, 1.0);
  EXPECT_DOUBLE_EQ(w.max(), 1.0);
  EXPECT_THROW(w.window(3), std::out_of_range);
}

TEST(ErrorWindows, NonFiniteErrorsAreCountedAndLeftOut) {
  ErrorWindows w(2);
  w.add(1e-3);
  w.add(std::numeric_limits<double>::quiet_NaN());
  w.add(std::numeric_limits<double>::infinity());
  w.add(3e-3);
  EXPECT_EQ(w.non_finite(), 2);
  EXPECT_EQ(w.count(), 2);
  ASSERT_EQ(w.windows(), 1u);
  EXPECT_DOUBLE_EQ(w.window(0).max, 3e-3);
  EXPECT_DOUBLE_EQ(w.window(0).p50, 2e-3);
  EXPECT_DOUBLE_EQ(w.mean(), 2e-3);
  EXPECT_TRUE(std::isfinite(w.quantile(std::numeric_limits<double>::quiet_NaN())));
}

TEST(ErrorWindows, BadSizesAreNamed) {
  try {
    ErrorWindows w(0);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ErrorWindows.window = 0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ErrorWindows(10, 0), std::invalid_argument);
}

TEST(ErrorWindows, AddDoesNotAllocate) {
  ErrorWindows w(100, 10);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.0, 0.01);
  std::vector<double> v(10000);
  for (double& x : v) x = u(rng);
  double sink = 0.0;
  juggler::test::AllocationCounter counter;
  for (const double x : v) w.add(x);  // 100 windows through a ring of 10
  sink += w.partial().p95 + w.quantile(0.95);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(sink, 0.0);
  EXPECT_EQ(w.dropped_windows(), 90);
}

// ---- a few hundred kinematic-paddle impacts --------------------------------------------
const char* kSoakKinematic = R"(
name: soak_kinematic
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05], spin: [0, 0, 0]}
pattern:
  first_interval: 0.3
  impacts: 300
  throws:
    - {hand: left, target: [0.0, 0.0, 0.0], interval: 0.5}
    - {hand: right, target: [0.7, 0.0, 0.0], interval: 0.5}
rest:
  right: {position: [0.0, 0.0, -0.1], rpy: [0, 0, 0]}
  left:  {position: [0.7, 0.0, -0.1], rpy: [0, 0, 0]}
paddles: kinematic
sensor: {position_sigma: 0.0005, velocity_sigma: 0.005, latency: 0.0, seed: 3}
simulator: {keep_impacts: 50}
)";

/// Sees every impact's error (into storage reserved up front), the allocation count and
/// the heap's bytes in use at impacts 100, 200 and 300.
class Probe final : public juggler::sim::Recorder {
 public:
  Probe() { errors.reserve(400); }
  std::vector<double> errors;
  unsigned long at[4] = {0, 0, 0, 0};
  /// The least heap in use at the impacts of each hundred (1-100, 101-200, 201-300): the
  /// persistent state, without what happens to be alive in a caller at one impact.
  long heap[3] = {0, 0, 0};
  void row(const juggler::sim::TraceRow&) override {}
  void impact(const juggler::sim::ImpactOutcome& o) override {
    errors.push_back(o.error);
    if (o.index % 100 == 0 && o.index <= 300) at[o.index / 100] = juggler::test::allocation_count().load();
    if (o.index <= 300) {
      long& h = heap[(o.index - 1) / 100];
      const long now = static_cast<long>(mallinfo2().uordblks);
      h = (o.index - 1) % 100 == 0 ? now : std::min(h, now);
    }
  }
};

TEST(Soak, KinematicImpactsKeepMemoryPerImpactFlat) {
  const juggler::sim::Scenario s = juggler::sim::parse_scenario(kSoakKinematic);
  juggler::sim::Simulator simulator = juggler::sim::make_simulator(s);
  Probe probe;
  juggler::sim::SimResult r;
  {
    juggler::test::AllocationCounter counter;
    r = simulator.run(s.initial, &probe, s.name);
  }
  ASSERT_EQ(r.impact_count, 300) << r.message;
  EXPECT_EQ(r.drops, 0);
  ASSERT_TRUE(r.completed()) << r.message;
  ASSERT_EQ(probe.errors.size(), 300u);
  // The per-impact vectors hold the last keep_impacts, whatever the run's length.
  EXPECT_EQ(r.impacts.size(), 50u);
  EXPECT_EQ(r.errors.size(), 50u);
  EXPECT_LE(r.errors.capacity(), 50u);
  EXPECT_LE(r.impacts.capacity(), 100u);
  EXPECT_EQ(r.impacts.front().index, 251);
  EXPECT_EQ(r.impacts.back().index, 300);
  for (std::size_t i = 0; i < 50; ++i) EXPECT_DOUBLE_EQ(r.errors[i], probe.errors[250 + i]);
  // After the warm-up (the first hundred) the heap in use does not grow with the impacts:
  // keeping one ImpactOutcome or one error per impact past the ring would add 100 x 8
  // bytes or more.
  const unsigned long second = probe.at[2] - probe.at[1], third = probe.at[3] - probe.at[2];
  std::printf("allocations: impacts 101-200 %lu, 201-300 %lu; least heap in use over impacts 1-100, 101-200, "
              "201-300: %ld, %ld, %ld bytes\n", second, third, probe.heap[0], probe.heap[1], probe.heap[2]);
  // (The first hundred fills the keep_impacts ring of ~50 x 0.6 kB; the juggler's record
  // ring, the trajectories, the sensor and the recorder's storage are sized by then.)
  EXPECT_LE(probe.heap[2] - probe.heap[1], 256);
  // Fewer than one allocation per impact (transient ones: messages, the timing's scratch).
  EXPECT_LT(second, 100u);
  EXPECT_LT(third, 100u);
  // The streamed statistics are those of every error the recorder saw.
  const juggler::sim::ErrorWindows& w = r.error_windows;
  EXPECT_EQ(w.count(), 300);
  EXPECT_EQ(w.non_finite(), 0);
  ASSERT_EQ(w.windows(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const std::vector<double> part(probe.errors.begin() + 100 * static_cast<long>(i),
                                   probe.errors.begin() + 100 * static_cast<long>(i + 1));
    EXPECT_DOUBLE_EQ(w.window(i).p50, oracle_quantile(part, 0.5)) << i;
    EXPECT_DOUBLE_EQ(w.window(i).p95, oracle_quantile(part, 0.95)) << i;
    EXPECT_DOUBLE_EQ(w.window(i).max, *std::max_element(part.begin(), part.end())) << i;
  }
  EXPECT_DOUBLE_EQ(r.max_error, *std::max_element(probe.errors.begin(), probe.errors.end()));
  EXPECT_NEAR(r.mean_error, std::accumulate(probe.errors.begin(), probe.errors.end(), 0.0) / 300.0, 1e-15);
  EXPECT_GT(w.window(2).p95, 0.0);  // the noisy sensor: errors to measure
  EXPECT_LT(w.window(2).p95, 0.05);
}

// The soak scenario itself (examples/scenarios/soak_alternating_camera.yaml: robot, camera,
// matched model), its first 200 impacts: no drop, no NaN, each window's 95th percentile
// inside the envelope's 10 mm target bound (soak_study's 1,000 impacts: 2.65-3.22 mm).
TEST(Soak, SoakScenarioHoldsItsFirstTwoHundredImpacts) {
  juggler::sim::Scenario s = juggler::sim::load_scenario(std::string(JUGGLER_SOURCE_DIR) +
                                                         "/examples/scenarios/soak_alternating_camera.yaml");
  ASSERT_TRUE(s.camera_sensor);
  ASSERT_EQ(s.mode, juggler::sim::PaddleMode::kRobot);
  EXPECT_EQ(s.options.keep_impacts, 100);
  s.options.max_impacts = 200;
  s.output_dir.clear();
  juggler::sim::Simulator simulator = juggler::sim::make_simulator(s);
  EXPECT_EQ(simulator.loop().total_impacts(), 1000);
  const juggler::sim::SimResult r = simulator.run(s.initial);
  ASSERT_EQ(r.impact_count, 200) << r.message;
  EXPECT_EQ(r.drops, 0);
  EXPECT_EQ(r.error_windows.non_finite(), 0);
  ASSERT_EQ(r.error_windows.windows(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_LT(r.error_windows.window(i).p95, s.options.envelope.target_error) << i;
    EXPECT_LT(r.error_windows.window(i).p50, 0.5 * s.options.envelope.target_error) << i;
  }
  EXPECT_EQ(r.impacts.size(), 100u);
}

}  // namespace

// Model mismatch and online identification (docs/identification.md): the soak's pattern in
// a world with 20 % more drag and restitution 0.72 (planner: 0.8), kinematic paddles, the
// camera and the estimator, 150 impacts.
TEST(Mismatch, IdentificationRecoversTheModelAndTheAccuracy) {
  juggler::sim::Scenario s = juggler::sim::load_scenario(std::string(JUGGLER_SOURCE_DIR) +
                                                         "/examples/scenarios/soak_mismatch_camera.yaml");
  ASSERT_TRUE(s.camera.identification.enabled);
  const double kd_true = s.world.ball.kd(), e_true = s.world.rebound[0].restitution;
  EXPECT_NEAR(kd_true, 1.2 * s.planner.ball.kd(), 1e-12);
  EXPECT_EQ(e_true, 0.72);
  s.mode = juggler::sim::PaddleMode::kKinematic;
  s.options.max_impacts = 150;
  s.output_dir.clear();
  const auto errors_after = [](const juggler::sim::SimResult& r, int first) {
    std::vector<double> e;
    for (const auto& o : r.impacts)
      if (o.index >= first) e.push_back(o.error);
    std::sort(e.begin(), e.end());
    return e;
  };
  {  // identification off: the planner's model stays wrong, every throw misses by ~0.13 m
    juggler::sim::Scenario off = s;
    off.camera.identification.enabled = false;
    const juggler::sim::SimResult r = juggler::sim::make_simulator(off).run(off.initial);
    ASSERT_EQ(r.impact_count, 150) << r.message;
    EXPECT_FALSE(r.identifying);
    const std::vector<double> e = errors_after(r, 101);
    ASSERT_EQ(e.size(), 50u);
    EXPECT_GT(e[e.size() / 2], 0.05);  // median error of impacts 101-150 above 50 mm
  }
  const juggler::sim::SimResult r = juggler::sim::make_simulator(s).run(s.initial);
  ASSERT_EQ(r.impact_count, 150) << r.message;
  EXPECT_EQ(r.drops, 0);
  ASSERT_TRUE(r.identifying);
  const juggler::estimation::ModelEstimate& id = r.identification;
  EXPECT_TRUE(id.drag.identified);
  EXPECT_TRUE(id.restitution.identified);
  EXPECT_FALSE(id.lift.identified);  // spin-free juggling: held
  EXPECT_LT(std::abs(id.drag.value / kd_true - 1.0), 0.03) << id.drag.value;
  EXPECT_LT(std::abs(id.restitution.value / e_true - 1.0), 0.03) << id.restitution.value;
  EXPECT_LT(std::abs(id.model_kd / kd_true - 1.0), 0.03);
  EXPECT_LT(std::abs(id.model_e / e_true - 1.0), 0.03);
  EXPECT_GT(r.model_updates, 0);
  EXPECT_EQ(r.model_updates_refused, 0);
  // the accuracy is back: impacts 101-150 within the target envelope (10 mm), as matched
  const std::vector<double> e = errors_after(r, 101);
  ASSERT_EQ(e.size(), 50u);
  EXPECT_LT(e[47], s.options.envelope.target_error);  // the 95th percentile of 50
  // per impact: the estimates as they were then. The kept outcomes are impacts 51-150
  // (keep_impacts 100): the model has moved off the nominal well before impact 51, and
  // the evidence behind the estimates grows to the window (20 flights).
  ASSERT_EQ(r.impacts.size(), 100u);
  EXPECT_TRUE(r.impacts.front().identifying);
  EXPECT_GT(r.impacts.front().identification.model_kd, 1.1 * s.planner.ball.kd());
  EXPECT_EQ(r.impacts.back().identification.drag.evidence, 20);
  // one flight ended (fitted or skipped) per detected impact between the two outcomes
  const auto& first = r.impacts.front().identification;
  const auto& last = r.impacts.back().identification;
  EXPECT_EQ(last.flights_fitted + last.flights_skipped - first.flights_fitted - first.flights_skipped, 99);
  EXPECT_GT(last.impacts_fitted, first.impacts_fitted);
}

TEST(Mismatch, IdentificationNeedsTheCameraAndTheRacket) {
  const std::string base = std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios";
  const std::string yaml = R"(
name: bad_identification
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05]}
schedule: {intervals: [0.3, 0.5], rule: previous_impact, first_target: [0, 0, 0]}
paddles: kinematic
sensor: {position_sigma: 0.0, identification: true}
)";
  try {
    (void)juggler::sim::parse_scenario(yaml, base);
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("sensor"), std::string::npos) << e.what();
  }
  std::string camera = yaml;
  camera.replace(camera.find("sensor: {position_sigma: 0.0, identification: true}"),
                 std::string("sensor: {position_sigma: 0.0, identification: true}").size(),
                 "sensor: {kind: camera, identification: {window_flights: 4, min_flights: 9}}");
  try {
    (void)juggler::sim::parse_scenario(camera, base);
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("min_flights"), std::string::npos) << e.what();
  }
}
