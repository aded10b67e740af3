// Monte-Carlo sweeps (docs/sweep.md): parameter parsing, the counter-based
// draws, determinism whatever the thread count, the survival curve, the envelope, the CSV.
// Cheap: a 10-sample sweep of a 12-impact kinematic scenario, run with 1 and 2 threads.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <juggler/study/sweep.h>

namespace {
using namespace juggler;
using sim::SweepParameter;
using sim::SweepRow;
using sim::SweepSpec;

// The soak's alternating pattern, 12 impacts, kinematic paddles, the noisy state sensor.
// world.rebound and world.ball are not set: the world copies the planner's numbers.
const char* kShort = R"(
name: sweep_short
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05], spin: [0, 0, 0]}
pattern:
  first_interval: 0.3
  impacts: 12
  throws:
    - {hand: left, target: [0.0, 0.0, 0.0], interval: 0.5}
    - {hand: right, target: [0.7, 0.0, 0.0], interval: 0.5}
rest:
  right: {position: [0.0, 0.0, -0.1], rpy: [0, 0, 0]}
  left:  {position: [0.7, 0.0, -0.1], rpy: [0, 0, 0]}
paddles: kinematic
sensor: {position_sigma: 0.0005, velocity_sigma: 0.005, latency: 0.0, seed: 3}
simulator: {keep_impacts: 20}
output: should_not_be_written
)";

SweepSpec short_spec(std::vector<std::string> vary, int samples = 10) {
  SweepSpec spec;
  spec.scenario_yaml = kShort;
  for (const std::string& v : vary) spec.vary.push_back(sim::parse_sweep_parameter(v));
  spec.samples = samples;
  spec.seed = 42;
  return spec;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("(not invalid_argument) ") + e.what();
  }
  return "(no error)";
}

// Every field but the wall time, bit for bit.
void expect_same_row(const SweepRow& a, const SweepRow& b) {
  EXPECT_EQ(a.sample, b.sample);
  EXPECT_EQ(a.sensor_seed, b.sensor_seed);
  ASSERT_EQ(a.values.size(), b.values.size());
  EXPECT_EQ(0, std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(double)));
  ASSERT_EQ(a.draws.size(), b.draws.size());
  EXPECT_EQ(0, std::memcmp(a.draws.data(), b.draws.data(), a.draws.size() * sizeof(double)));
  std::vector<std::string> fa = sim::sweep_fields(a), fb = sim::sweep_fields(b);
  const std::size_t wall = fa.size() - 2;  // wall_s, then message
  fa.erase(fa.begin() + static_cast<long>(wall));
  fb.erase(fb.begin() + static_cast<long>(wall));
  EXPECT_EQ(fa, fb);  // shortest round-trip numbers: equal text is equal bits
  EXPECT_EQ(0, std::memcmp(&a.p95_error_mm, &b.p95_error_mm, sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&a.mean_error_mm, &b.mean_error_mm, sizeof(double)));
}

// ---- parameters ------------------------------------------------------------------------
TEST(Sweep, ParsesParameterForms) {
  SweepParameter u = sim::parse_sweep_parameter("world.rebound.restitution=uniform:0.68:0.92");
  EXPECT_EQ(u.path, "world.rebound.restitution");
  EXPECT_EQ(u.kind, SweepParameter::kUniform);
  EXPECT_FALSE(u.relative);
  EXPECT_EQ(u.lo, 0.68);
  EXPECT_EQ(u.hi, 0.92);
  SweepParameter s = sim::parse_sweep_parameter("world.ball.drag_scale=scale:0.85:1.15");
  EXPECT_TRUE(s.relative);
  EXPECT_EQ(s.kind, SweepParameter::kUniform);
  SweepParameter g = sim::parse_sweep_parameter("sensor.noise_sigma=grid:0.5,1,2e-3");
  EXPECT_EQ(g.kind, SweepParameter::kGrid);
  EXPECT_EQ(g.values, (std::vector<double>{0.5, 1.0, 2e-3}));
  SweepParameter n = sim::parse_sweep_parameter("world.paddle_delay=normal:0.001:0.0005");
  EXPECT_EQ(n.kind, SweepParameter::kNormal);
  EXPECT_EQ(n.mean, 0.001);
  EXPECT_EQ(n.sd, 0.0005);
  EXPECT_TRUE(sim::parse_sweep_parameter("a.b=scale_grid:0.9,1.1").relative);
  EXPECT_TRUE(sim::parse_sweep_parameter("a.b=scale_normal:1:0.1").relative);
  // to_string gives the parameter back, bit for bit.
  for (const char* text : {"world.rebound.restitution=uniform:0.1:0.30000000000000004", "x.y=scale:0.85:1.15",
                           "x.y=grid:0.5,1,2", "x.y=normal:1e-3:2", "x.y=scale_grid:3", "x.y=scale_normal:1:0"}) {
    const SweepParameter p = sim::parse_sweep_parameter(text);
    const SweepParameter q = sim::parse_sweep_parameter(sim::to_string(p));
    EXPECT_EQ(q.path, p.path);
    EXPECT_EQ(q.kind, p.kind);
    EXPECT_EQ(q.relative, p.relative);
    EXPECT_EQ(q.lo, p.lo);
    EXPECT_EQ(q.hi, p.hi);
    EXPECT_EQ(q.mean, p.mean);
    EXPECT_EQ(q.sd, p.sd);
    EXPECT_EQ(q.values, p.values);
  }
}

TEST(Sweep, BadParameterErrorsNameWhatIsWrong) {
  const auto parse_error = [](const std::string& t) { return error_of([&] { sim::parse_sweep_parameter(t); }); };
  EXPECT_NE(parse_error("world.ball.drag_scale").find("expected PATH=SPEC"), std::string::npos);
  EXPECT_NE(parse_error("world..drag=uniform:0:1").find("world..drag"), std::string::npos);
  EXPECT_NE(parse_error("world.b-x=uniform:0:1").find("'-'"), std::string::npos);
  EXPECT_NE(parse_error("world.x=gauss:0:1").find("unknown kind 'gauss'"), std::string::npos);
  EXPECT_NE(parse_error("world.x=uniform:0:abc").find("'abc' is not a finite number"), std::string::npos);
  EXPECT_NE(parse_error("world.x=uniform:0").find("expected 2 numbers"), std::string::npos);
  EXPECT_NE(parse_error("world.x=uniform:0:nan").find("'nan'"), std::string::npos);
  EXPECT_NE(parse_error("world.x=uniform:2:1").find("expected lo < hi"), std::string::npos);
  EXPECT_NE(parse_error("world.x=normal:1:-1").find("sd = -1"), std::string::npos);
  EXPECT_NE(parse_error("world.x=grid:").find("no numbers"), std::string::npos);
  EXPECT_NE(parse_error("world.x=grid:1,,2").find("'' is not a finite number"), std::string::npos);
}

TEST(Sweep, BadSpecErrorsNameTheField) {
  const auto spec_error = [](const SweepSpec& s) { return error_of([&] { s.validate(); }); };
  SweepSpec s = short_spec({});
  EXPECT_EQ(spec_error(s), "(no error)");
  s.samples = 0;
  EXPECT_NE(spec_error(s).find("SweepSpec.samples = 0"), std::string::npos);
  s = short_spec({});
  s.impacts = -1;
  EXPECT_NE(spec_error(s).find("SweepSpec.impacts = -1"), std::string::npos);
  s = short_spec({});
  s.impacts = 10;
  s.survive = 11;
  EXPECT_NE(spec_error(s).find("SweepSpec.survive = 11"), std::string::npos);
  // A path the scenario schema does not have: the message names the parameter and the key.
  const std::string bad = spec_error(short_spec({"world.rebound.restitutio=uniform:0.7:0.9"}));
  EXPECT_NE(bad.find("SweepSpec.vary[0] world.rebound.restitutio"), std::string::npos) << bad;
  EXPECT_NE(bad.find("unknown"), std::string::npos) << bad;
  // A bound outside the schema's range (restitution in [0, 1]).
  const std::string range = spec_error(short_spec({"world.rebound.restitution=uniform:0.7:1.2"}));
  EXPECT_NE(range.find("world.rebound.restitution = 1.2"), std::string::npos) << range;
  // A path that holds a map, not a number.
  EXPECT_NE(spec_error(short_spec({"world.ball=uniform:0:1"})).find("world.ball"), std::string::npos);
  // Reserved, duplicate and overlapping paths.
  EXPECT_NE(spec_error(short_spec({"sensor.seed=grid:1,2"})).find("sensor.seed: reserved"), std::string::npos);
  EXPECT_NE(spec_error(short_spec({"world.paddle_delay=uniform:0:0.01", "world.paddle_delay=uniform:0:0.02"}))
                .find("vary[1] world.paddle_delay: the same path as vary[0]"),
            std::string::npos);
  // Relative at an absent path without a known effective value.
  const std::string rel = spec_error(short_spec({"world.paddle_offset.right.position=scale:0.9:1.1"}));
  EXPECT_NE(rel.find("world.paddle_offset.right.position"), std::string::npos) << rel;
  EXPECT_NE(rel.find("no effective value"), std::string::npos) << rel;
  // The scenario itself.
  s = short_spec({});
  s.scenario_yaml.clear();
  EXPECT_NE(spec_error(s).find("SweepSpec.scenario_path: empty"), std::string::npos);
  s.scenario_path = "/nonexistent/sweep.yaml";
  EXPECT_NE(spec_error(s).find("SweepSpec.scenario_path: scenario file '/nonexistent/sweep.yaml': cannot open"), std::string::npos);
  // A schedule with explicit targets is not stretched.
  s = short_spec({});
  s.scenario_yaml = R"(
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05]}
schedule: {intervals: [0.3, 0.5], rule: explicit, targets: [[0, 0, 0], [0.7, 0, 0]]}
paddles: kinematic
)";
  s.impacts = 5;
  EXPECT_NE(spec_error(s).find("SweepSpec.impacts = 5"), std::string::npos) << spec_error(s);
}

// ---- draws -----------------------------------------------------------------------------
TEST(Sweep, DrawsLieInTheirBoundsAndRelativeOnesScaleTheScenariosValue) {
  const SweepSpec spec = short_spec({"world.ball.drag_scale=uniform:0.7:1.3", "world.rebound.restitution=scale:0.85:1.15",
                                     "sensor.position_sigma=scale:0.5:2", "world.paddle_delay=normal:0.05:0.01"},
                                    60);
  const sim::Scenario base = sim::parse_scenario(kShort);
  ASSERT_EQ(base.world.rebound[0].restitution, 0.8);  // absent from the YAML: the planner's, which the world copies
  std::set<std::uint64_t> seeds;
  double sum_u = 0.0, sum_n = 0.0;
  for (int k = 0; k < spec.samples; ++k) {
    std::vector<double> v, d;
    std::uint64_t seed = 0;
    const sim::Scenario s = sim::sweep_sample_scenario(spec, k, &v, &d, &seed);
    ASSERT_EQ(v.size(), 4u);
    ASSERT_EQ(d.size(), 4u);
    // uniform: [lo, hi), the value itself.
    EXPECT_GE(d[0], 0.7);
    EXPECT_LT(d[0], 1.3);
    EXPECT_EQ(v[0], d[0]);
    EXPECT_EQ(s.world.ball.drag_coefficient, base.planner.ball.drag_coefficient * d[0]);  // the run's drag
    EXPECT_EQ(s.planner.ball.drag_coefficient, base.planner.ball.drag_coefficient);     // the planner's untouched
    // relative at an absent key: the factor times the effective value 0.8.
    EXPECT_GE(d[1], 0.85);
    EXPECT_LT(d[1], 1.15);
    EXPECT_EQ(v[1], 0.8 * d[1]);
    EXPECT_EQ(s.world.rebound[0].restitution, v[1]);
    EXPECT_EQ(s.world.rebound[1].restitution, v[1]);
    EXPECT_EQ(s.planner.rebound.restitution, 0.8);
    // relative at a present key: the factor times the scenario's 0.0005.
    EXPECT_GE(d[2], 0.5);
    EXPECT_LT(d[2], 2.0);
    EXPECT_EQ(v[2], 0.0005 * d[2]);
    EXPECT_EQ(s.sensor.position_sigma, v[2]);
    // normal
    EXPECT_EQ(v[3], d[3]);
    EXPECT_EQ(s.world.paddle_delay, v[3]);
    sum_u += d[0];
    sum_n += d[3];
    // seeds: the sample's, set on the sensor; no output folder
    EXPECT_EQ(s.sensor.seed, seed);
    EXPECT_EQ(s.camera.camera.seed, seed);
    EXPECT_TRUE(s.output_dir.empty());
    seeds.insert(seed);
    // The same sample again: the same draws (a function of seed, sample, parameter).
    std::vector<double> v2, d2;
    sim::sweep_sample_scenario(spec, k, &v2, &d2);
    EXPECT_EQ(v2, v);
    EXPECT_EQ(d2, d);
  }
  EXPECT_EQ(seeds.size(), static_cast<std::size_t>(spec.samples));
  // 60 draws: the mean of U(0.7, 1.3) within 4 sd (0.173 / sqrt(60) = 0.022), of N(0.05, 0.01) within 4 sd.
  EXPECT_NEAR(sum_u / spec.samples, 1.0, 0.09);
  EXPECT_NEAR(sum_n / spec.samples, 0.05, 4 * 0.01 / std::sqrt(60.0));
  // Another seed: other draws.
  SweepSpec other = spec;
  other.seed = 43;
  std::vector<double> a, b;
  sim::sweep_sample_scenario(spec, 0, &a);
  sim::sweep_sample_scenario(other, 0, &b);
  EXPECT_NE(a[0], b[0]);
}

TEST(Sweep, RelativeListsScaleEveryElementAndAbsentBlocksAreCreated) {
  // A camera whose noise is a list, an empty world: {} block, no planner block.
  std::string yaml = kShort;
  yaml.replace(yaml.find("sensor:"), yaml.find("simulator:") - yaml.find("sensor:"),
               "sensor: {kind: camera, noise_sigma: [0.001, 0.002, 0.004], seed: 5}\nworld: {}\n");
  SweepSpec spec = short_spec({"sensor.noise_sigma=scale:0.5:2", "world.rebound.left.restitution=scale:0.9:1.1",
                               "planner.ball.drag_coefficient=uniform:0.4:0.5"}, 3);
  spec.scenario_yaml = yaml;
  ASSERT_NO_THROW(spec.validate());
  for (int k = 0; k < 3; ++k) {
    std::vector<double> v, d;
    const sim::Scenario s = sim::sweep_sample_scenario(spec, k, &v, &d);
    ASSERT_TRUE(s.camera_sensor);
    EXPECT_EQ(s.camera.camera.noise_sigma.x(), 0.001 * d[0]);
    EXPECT_EQ(s.camera.camera.noise_sigma.y(), 0.002 * d[0]);
    EXPECT_EQ(s.camera.camera.noise_sigma.z(), 0.004 * d[0]);
    EXPECT_EQ(v[0], 0.001 * d[0]);  // a list's value column: its first element
    EXPECT_EQ(s.world.rebound[1].restitution, 0.8 * d[1]);  // the left paddle only
    EXPECT_EQ(s.world.rebound[0].restitution, 0.8);
    EXPECT_EQ(s.planner.ball.drag_coefficient, d[2]);
    EXPECT_EQ(s.world.ball.drag_coefficient, d[2]);  // the world copies the planner's ball
  }
  // Relative noise of a camera that does not set it: the camera's default (1 mm) times the factor.
  yaml.replace(yaml.find("noise_sigma: [0.001, 0.002, 0.004], "), std::strlen("noise_sigma: [0.001, 0.002, 0.004], "), "");
  spec.scenario_yaml = yaml;
  std::vector<double> v, d;
  const sim::Scenario s = sim::sweep_sample_scenario(spec, 0, &v, &d);
  EXPECT_EQ(s.camera.camera.noise_sigma.z(), 1e-3 * d[0]);
  EXPECT_EQ(v[0], 1e-3 * d[0]);
}

TEST(Sweep, GridsAreAFullFactorialFirstParameterFastest) {
  const SweepSpec spec =
      short_spec({"world.paddle_delay=grid:0,0.001", "world.ball.drag_scale=uniform:0.9:1.1", "world.floor_height=grid:-0.6,-0.7,-0.8"}, 12);
  const std::vector<double> delay = {0.0, 0.001}, floor = {-0.6, -0.7, -0.8};
  for (int k = 0; k < spec.samples; ++k) {
    std::vector<double> v;
    const sim::Scenario s = sim::sweep_sample_scenario(spec, k, &v);
    EXPECT_EQ(v[0], delay[static_cast<std::size_t>(k % 2)]) << k;
    EXPECT_EQ(v[2], floor[static_cast<std::size_t>((k / 2) % 3)]) << k;
    EXPECT_EQ(s.world.paddle_delay, v[0]);
    EXPECT_EQ(s.world.floor_height, v[2]);
  }
}

// ---- runs ------------------------------------------------------------------------------
TEST(Sweep, RowsAreTheSameWithOneAndTwoThreads) {
  const SweepSpec spec = short_spec({"world.rebound.restitution=scale:0.9:1.1", "world.ball.drag_scale=uniform:0.8:1.2",
                                     "sensor.position_sigma=uniform:0.0002:0.002"});
  const std::vector<SweepRow> one = sim::run_sweep(spec, 1);
  int calls = 0;
  const std::vector<SweepRow> two = sim::run_sweep(spec, 2, [&](const SweepRow&, int done) { calls = std::max(calls, done); });
  EXPECT_EQ(calls, 10);
  ASSERT_EQ(one.size(), 10u);
  ASSERT_EQ(two.size(), 10u);
  for (std::size_t k = 0; k < one.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(one[k].sample, static_cast<int>(k));
    expect_same_row(one[k], two[k]);
    EXPECT_EQ(one[k].scheduled_impacts, 12);
    EXPECT_NE(one[k].status, "setup_error") << one[k].message;
  }
  // A sample run alone (out of order) gives its row.
  expect_same_row(sim::run_sweep_sample(spec, 7), one[7]);
  // The noise differs between samples: the rows' errors are not all the same.
  std::set<double> p95;
  for (const SweepRow& r : one) p95.insert(r.p95_error_mm);
  EXPECT_GT(p95.size(), 5u);
  // The sweep wrote no files: the scenario's output folder is dropped.
  EXPECT_FALSE(std::ifstream("should_not_be_written/sweep_short_impacts.csv").good());

  // The survival curve of these rows: starts at 1, non-increasing, the fraction of rows with
  // impacts >= n.
  const sim::SweepSummary sum = sim::summarize_sweep(spec, one);
  ASSERT_EQ(sum.survival.size(), 13u);
  EXPECT_EQ(sum.survival[0], 1.0);
  for (int n = 0; n <= 12; ++n) {
    const auto at_least = std::count_if(one.begin(), one.end(), [&](const SweepRow& r) { return r.impacts >= n; });
    EXPECT_EQ(sum.survival[static_cast<std::size_t>(n)], static_cast<double>(at_least) / 10.0) << n;
    if (n > 0) {
      EXPECT_LE(sum.survival[static_cast<std::size_t>(n)], sum.survival[static_cast<std::size_t>(n - 1)]);
    }
  }
  EXPECT_EQ(sum.survive, 12);
  EXPECT_EQ(sum.survived, std::count_if(one.begin(), one.end(), [](const SweepRow& r) { return r.impacts >= 12; }));
  ASSERT_EQ(sum.parameters.size(), 3u);
  int binned = 0;
  for (const sim::SweepBin& b : sum.parameters[1].bins) binned += b.count;
  EXPECT_EQ(binned, 10);

  // The CSV: a header of sweep_columns, one row per sample, as many fields as columns.
  std::ostringstream csv;
  sim::write_sweep_csv(csv, spec, one);
  std::istringstream in(csv.str());
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 11u);
  const std::vector<std::string> cols = sim::sweep_columns(spec);
  std::string header;
  for (std::size_t c = 0; c < cols.size(); ++c) header += (c ? "," : "") + cols[c];
  EXPECT_EQ(lines[0], header);
  EXPECT_EQ(cols[2], "world.rebound.restitution");
  EXPECT_EQ(cols[3], "world.rebound.restitution_draw");
  for (std::size_t k = 1; k < lines.size(); ++k) {
    std::size_t fields = 1;
    bool quoted = false;
    for (const char ch : lines[k]) {
      if (ch == '"') quoted = !quoted;
      else if (ch == ',' && !quoted) ++fields;
    }
    EXPECT_EQ(fields, cols.size()) << lines[k];
    EXPECT_EQ(lines[k].substr(0, lines[k].find(',')), std::to_string(k - 1));
    EXPECT_EQ(sim::sweep_fields(one[k - 1]).size(), cols.size());
  }
}

TEST(Sweep, ASampleWhoseSetupThrowsGivesASetupErrorRow) {
  // Wide normal restitution: the mean passes validation, some draws fall outside [0, 1].
  SweepSpec spec = short_spec({"world.rebound.restitution=normal:0.8:3"}, 8);
  spec.impacts = 2;  // cheap: the good samples stop after 2 impacts
  const std::vector<SweepRow> rows = sim::run_sweep(spec, 2);
  int errors = 0;
  for (const SweepRow& r : rows) {
    const bool in_range = r.values[0] >= 0.0 && r.values[0] <= 1.0;
    if (!in_range) {
      ++errors;
      EXPECT_EQ(r.status, "setup_error");
      EXPECT_NE(r.message.find("restitution"), std::string::npos) << r.message;
      EXPECT_EQ(r.impacts, 0);
    } else {
      EXPECT_NE(r.status, "setup_error") << r.message;
      EXPECT_EQ(r.scheduled_impacts, 2);
    }
  }
  EXPECT_GT(errors, 0);
  // A spec run_sweep would refuse, given to run_sweep_sample: a row, not a crash.
  SweepSpec empty_grid = spec;
  empty_grid.vary[0].kind = SweepParameter::kGrid;
  empty_grid.vary[0].values.clear();
  const SweepRow bad = sim::run_sweep_sample(empty_grid, 0);
  EXPECT_EQ(bad.status, "setup_error");
  EXPECT_NE(bad.message.find("values: empty"), std::string::npos) << bad.message;
  EXPECT_EQ(sim::run_sweep_sample(spec, -1).status, "setup_error");
  const sim::SweepSummary sum = sim::summarize_sweep(spec, rows);
  EXPECT_EQ(sum.setup_errors, errors);
  EXPECT_LE(sum.survived, 8 - errors);
}

// ---- summary on rows with known outcomes -----------------------------------------------
TEST(Sweep, SurvivalCurveAndEnvelopeOfKnownRows) {
  SweepSpec spec;
  spec.vary = {sim::parse_sweep_parameter("a.x=uniform:0:1")};
  // values 0.1 .. 1.0; impacts: all 10 survive but for 0.3 (4 impacts) and 0.8 (0 impacts).
  std::vector<SweepRow> rows(10);
  for (int k = 0; k < 10; ++k) {
    rows[static_cast<std::size_t>(k)].sample = k;
    rows[static_cast<std::size_t>(k)].values = {(k + 1) / 10.0};
    rows[static_cast<std::size_t>(k)].draws = {(k + 1) / 10.0};
    rows[static_cast<std::size_t>(k)].status = "ok";
    rows[static_cast<std::size_t>(k)].scheduled_impacts = 10;
    rows[static_cast<std::size_t>(k)].impacts = 10;
    rows[static_cast<std::size_t>(k)].p95_error_mm = 1.0 + k;
  }
  rows[2].impacts = 4;
  rows[2].status = "dropped";
  rows[7].impacts = 0;
  rows[7].status = "dropped";
  const std::vector<double> s = sim::survival_curve(rows, 10);
  ASSERT_EQ(s.size(), 11u);
  for (int n = 0; n <= 10; ++n) EXPECT_DOUBLE_EQ(s[static_cast<std::size_t>(n)], n == 0 ? 1.0 : n <= 4 ? 0.9 : 0.8) << n;
  const sim::SweepSummary sum = sim::summarize_sweep(spec, rows, 5);
  EXPECT_EQ(sum.survived, 8);
  EXPECT_EQ(sum.survive, 10);
  // p95 median over the rows with an impact (9 of them: 1..10 without 8).
  EXPECT_DOUBLE_EQ(sum.p95_median_mm, 5.0);
  const sim::SweepParameterSummary& p = sum.parameters.at(0);
  // The longest run of survivors: 0.4 .. 0.7 (4 samples; 0.9 .. 1.0 has 2, 0.1 .. 0.2 has 2).
  ASSERT_TRUE(p.envelope_found);
  EXPECT_FALSE(p.envelope_is_full);
  EXPECT_DOUBLE_EQ(p.envelope_lo, 0.4);
  EXPECT_DOUBLE_EQ(p.envelope_hi, 0.7);
  EXPECT_EQ(p.envelope_samples, 4);
  // 5 bins of width 0.18 over [0.1, 1.0]: counts 2, 2, 2, 2, 2; survival 1, 0.5, 1, 0.5, 1.
  ASSERT_EQ(p.bins.size(), 5u);
  const double survival[5] = {1.0, 0.5, 1.0, 0.5, 1.0};
  for (std::size_t b = 0; b < 5; ++b) {
    EXPECT_EQ(p.bins[b].count, 2) << b;
    EXPECT_DOUBLE_EQ(p.bins[b].survival, survival[b]) << b;
  }
  EXPECT_NE(sim::envelope_text(sum).find("[0.4, 0.7]"), std::string::npos) << sim::envelope_text(sum);
  // Everyone survives: the envelope is the whole range.
  rows[2].impacts = rows[7].impacts = 10;
  rows[2].status = rows[7].status = "ok";
  const sim::SweepSummary all = sim::summarize_sweep(spec, rows);
  EXPECT_TRUE(all.parameters[0].envelope_is_full);
  EXPECT_DOUBLE_EQ(all.parameters[0].envelope_lo, 0.1);
  EXPECT_DOUBLE_EQ(all.parameters[0].envelope_hi, 1.0);
  // survive = 5: the row of 4 impacts fails, the others survive.
  rows[2].impacts = 4;
  spec.survive = 5;
  EXPECT_EQ(sim::summarize_sweep(spec, rows).survived, 9);
}

}  // namespace

// ---- limits and reading (docs/sweep.md, "Limits") --------------------------------------
TEST(Sweep, CountsAreCapped) {
  SweepSpec s = short_spec({}, 10000000);  // 10^7 rows: 2.8 GB before the cap
  EXPECT_NE(error_of([&] { s.validate(); }).find("SweepSpec.samples = 10000000: expected a count in [1, 100000]"),
            std::string::npos)
      << error_of([&] { s.validate(); });
  s = short_spec({}, 2);
  s.impacts = 2000000;
  EXPECT_NE(error_of([&] { s.validate(); }).find("SweepSpec.impacts = 2000000"), std::string::npos);
  s = short_spec({}, 2);
  s.impacts = 12;
  EXPECT_NE(error_of([&] { sim::run_sweep(s, 4096); })
                .find("run_sweep threads = 4096: expected <= 0 (all cores) or a count in [1, 256]"),
            std::string::npos)
      << error_of([&] { sim::run_sweep(s, 4096); });
  EXPECT_EQ(sim::run_sweep(s, 256).size(), 2u);  // more threads than samples: one per sample
  // The scenario's own counts: schedule.repeat (a list of intervals per copy) is capped.
  s.scenario_yaml = "ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\n"
                    "schedule: {intervals: [0.3, 0.5], repeat: 20000000}\npaddles: kinematic\n";
  EXPECT_NE(error_of([&] { s.validate(); }).find("schedule.repeat = 20000000: expected an integer in [1, 1000000]"),
            std::string::npos)
      << error_of([&] { s.validate(); });
}

TEST(Sweep, TheScenarioIsReadOnce) {
  const std::string path = std::string(JUGGLER_BINARY_DIR) + "/test_sweep_read_once.yaml";
  std::ofstream(path, std::ios::binary) << kShort;  // the planner's restitution: 0.8 (the default)
  SweepSpec spec;
  spec.scenario_path = path;
  spec.vary = {sim::parse_sweep_parameter("world.rebound.restitution=scale_grid:1")};
  spec.samples = 4;
  spec.impacts = 2;
  // The file changes after the first sample: the later samples still run the scenario read
  // at the start (the sweep read it once; it re-read it per sample before).
  const std::vector<SweepRow> rows = sim::run_sweep(spec, 1, [&](const SweepRow&, int done) {
    if (done == 1) std::ofstream(path, std::ios::binary) << std::string(kShort) << "planner: {rebound: {restitution: 0.5}}\n";
  });
  ASSERT_EQ(rows.size(), 4u);
  for (const SweepRow& r : rows) {
    EXPECT_EQ(r.values.at(0), 0.8) << r.sample;
    EXPECT_NE(r.status, "setup_error") << r.sample << " " << r.message;
  }
  EXPECT_EQ(sim::run_sweep(spec, 1).at(0).values.at(0), 0.5);  // a new sweep reads the edited file
}

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define JUGGLER_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define JUGGLER_TEST_SANITIZED 1
#endif
#endif

TEST(Sweep, AThreadThatCannotStartIsAnErrorNotAnAbort) {
#ifdef JUGGLER_TEST_SANITIZED
  GTEST_SKIP() << "a sanitizer reserves more address space than the limit this test sets";
#else
  // In a child process whose address space has room for about 300 MB more, 256 threads
  // (8 MB of stack each) cannot all start: run_sweep throws after joining the started
  // ones (it aborted with "terminate called without an active exception" before).
  rlimit stack{};
  getrlimit(RLIMIT_STACK, &stack);
  if (stack.rlim_cur != RLIM_INFINITY && stack.rlim_cur < (2u << 20))
    GTEST_SKIP() << "thread stacks under 2 MB (ulimit -s): 256 of them fit in the limit this test sets";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    long pages = 0;
    if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
      if (std::fscanf(f, "%ld", &pages) != 1) pages = 0;
      std::fclose(f);
    }
    rlimit lim{};
    getrlimit(RLIMIT_AS, &lim);
    lim.rlim_cur = static_cast<rlim_t>(pages) * static_cast<rlim_t>(sysconf(_SC_PAGESIZE)) + (300u << 20);
    if (setrlimit(RLIMIT_AS, &lim) != 0) _exit(6);
    SweepSpec spec = short_spec({}, 300);
    spec.impacts = 2;
    try {
      sim::run_sweep(spec, 256);
      _exit(3);  // every thread started: the limit did not bite
    } catch (const std::runtime_error& e) {
      _exit(std::strstr(e.what(), "run_sweep: cannot start thread") ? 0 : 4);
    } catch (...) {
      _exit(5);
    }
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the sweep died of signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << "3: every thread started; 4: another message; 5: another exception";
#endif
}
