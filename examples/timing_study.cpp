// The interval chosen online, within the robot's limits, and juggling patterns (
// docs/timing.md), robot in the loop:
//
//   1. case 3's tempo as a preference on the case-study robot: the desired intervals
//      0.6 s down to 0.3 s enter the cost; the loop keeps the tempo (beside the paper's
//      and the consistent case-3 lines);
//   2. the same on Baxter (public URDF, real limits): where the limits bind the loop
//      departs from the tempo, and says by how much; case 3's fixed intervals are reported
//      infeasible before execution (and refused, with on_infeasible: refuse);
//   3. Baxter's alternating pattern, 100 impacts, intervals free in [0.3, 0.8] s beside the
//      paper's fixed 0.5 s: peak joint speed relative to its limit and margin to the
//      position limits of the joint motion CLIK really ran, and their ratios;
//   4. every shipped pattern (examples/scenarios/patterns/), 100 impacts on the
//      case-study robot.
//
//   timing_study [--verbose] [--only case3|baxter|patterns]
//
// RESULT lines: `RESULT timing case=3-auto ...`, `RESULT timing robot=baxter impacts=100
// ...`, `RESULT timing compare=baxter ...` (whole run) and `compare=baxter-settled` (after
// the start-up, t >= 1.5 s: the first flight from rest is fixed by first_interval, the
// same in both runs), `RESULT timing pattern=<name> ...`.
// Baxter's URDF is the repository's own (examples/robot/baxter.urdf, the scenarios' relative
// path); a missing file fails the study, it is never skipped.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <juggler/robot/juggling_robot.h>
#include <juggler/config/scenario.h>

#include "support/support.h"

namespace {
using namespace juggler;

/// The robot's joint motion as CLIK really ran it: peak |qdot_i| / qdot_max_i (URDF
/// limits) and the smallest distance to a position limit over the range, per 1 ms tick
/// (the set points are the CLIK steps: their difference is the step's joint velocity).
class JointWatch final : public sim::PaddleSource {
 public:
  JointWatch(std::unique_ptr<sim::PaddleSource> inner, std::shared_ptr<const robot::JugglingRobot> robot)
      : inner_(std::move(inner)), robot_(std::move(robot)) {
    const auto& m = *robot_->model();
    weights_ = robot_->make_clik()->weights();
    vmax_ = m.velocity_limits();
    lo_ = m.lower_limits();
    hi_ = m.upper_limits();
  }
  void reset(const runtime::Executive& exec, double t0, double delay) override {
    inner_->reset(exec, t0, delay);
    inner_->joints(t0, q_prev_);
    speed_ratio = settled_speed_ratio = 0.0;
    margin = settled_margin = 1.0;
  }
  void apply(const runtime::JointCommand& command, double t0, double dt) override {
    inner_->apply(command, t0, dt);
    inner_->joints(t0 + dt, q_);
    for (int i = 0; i < q_.size(); ++i) {
      if (weights_[i] <= 0.0) continue;
      const double v = std::abs(q_[i] - q_prev_[i]) / dt / vmax_[i];
      if (v > speed_ratio) {
        speed_ratio = v;
        speed_joint = i;
      }
      if (t0 >= settle && v > settled_speed_ratio) {
        settled_speed_ratio = v;
        settled_speed_joint = i;
      }
      const double range = hi_[i] - lo_[i];
      if (std::isfinite(range) && range > 0.0) {
        const double m = std::min(q_[i] - lo_[i], hi_[i] - q_[i]) / range;
        if (m < margin) {
          margin = m;
          margin_joint = i;
        }
        if (t0 >= settle && m < settled_margin) settled_margin = m;
      }
    }
    q_prev_ = q_;
  }
  bool measure(double t, runtime::JointState& out) const override { return inner_->measure(t, out); }
  std::shared_ptr<const robot::JugglingRobot> robot_ptr() const override { return inner_->robot_ptr(); }
  void configure(runtime::ExecutiveOptions& o) const override { inner_->configure(o); }
  void pose(int k, double t, Vec3& p, Mat3& R) const override { inner_->pose(k, t, p, R); }
  void twist(int k, double t, Vec3& v, Vec3& w) const override { inner_->twist(k, t, v, w); }
  bool joints(double t, Eigen::VectorXd& q) const override { return inner_->joints(t, q); }
  std::vector<std::string> joint_names() const override { return inner_->joint_names(); }
  const char* name() const override { return inner_->name(); }
  const std::string& joint(int i) const { return robot_->model()->joints()[static_cast<std::size_t>(i)].name; }

  double speed_ratio = 0.0, margin = 1.0;
  int speed_joint = 0, margin_joint = 0;
  /// The same after `settle` (s): past the start-up, the first flight from rest to impact 1
  /// (fixed by the pattern's first_interval, the same in every run) and the first throw.
  double settle = 1.5, settled_speed_ratio = 0.0, settled_margin = 1.0;
  int settled_speed_joint = 0;

 private:
  std::unique_ptr<sim::PaddleSource> inner_;
  std::shared_ptr<const robot::JugglingRobot> robot_;
  Eigen::VectorXd weights_, vmax_, lo_, hi_, q_, q_prev_;
};

struct Run {
  sim::SimResult r;
  double watch_speed = 0.0, watch_margin = 1.0, settled_speed = 0.0, settled_margin = 1.0;
  std::string speed_joint, margin_joint, settled_speed_joint;
  double choose_mean_us = 0.0, choose_max_us = 0.0;
  double tempo_mean_ms = 0.0, tempo_max_ms = 0.0;  // |chosen - desired| over chosen intervals
  int tempo_worst = 0, departures = 0, infeasible_first = 0, early_hits = 0;
};

Run run(const sim::Scenario& s, bool verbose) {
  Run out;
  std::shared_ptr<const robot::JugglingRobot> robot;
  if (s.mode == sim::PaddleMode::kRobot || !s.robot.parts.empty()) robot = sim::make_robot(s);
  std::unique_ptr<sim::PaddleSource> paddles = sim::make_paddles(s, robot);
  JointWatch* watch = nullptr;
  if (s.mode == sim::PaddleMode::kRobot) {
    auto w = std::make_unique<JointWatch>(std::move(paddles), robot);
    watch = w.get();
    paddles = std::move(w);
  }
  s.validate();
  sim::Simulator simulator(sim::make_world(s), sim::make_loop(s, robot), std::move(paddles), sim::make_sensor(s),
                           s.options);
  out.r = simulator.run(s.initial, nullptr, s.name);
  if (watch) {
    out.watch_speed = watch->speed_ratio;
    out.watch_margin = watch->margin;
    out.speed_joint = watch->joint(watch->speed_joint);
    out.margin_joint = watch->joint(watch->margin_joint);
    out.settled_speed = watch->settled_speed_ratio;
    out.settled_margin = watch->settled_margin;
    out.settled_speed_joint = watch->joint(watch->settled_speed_joint);
  }
  int chosen = 0;
  for (const sim::ImpactOutcome& o : out.r.impacts) {
    const juggling::IntervalDecision& d = o.timing;
    if (o.early_by_time > 1e-3) ++out.early_hits;
    if (d.status == juggling::IntervalStatus::kInfeasible && out.infeasible_first == 0) out.infeasible_first = o.index;
    if (d.evaluations > 0) {
      ++chosen;
      out.choose_mean_us += d.time_us;
      out.choose_max_us = std::max(out.choose_max_us, d.time_us);
    }
    if (d.chosen && std::isfinite(d.desired)) {
      const double dev = 1e3 * std::abs(d.interval - d.desired);
      out.tempo_mean_ms += dev;
      if (dev > 1.0) ++out.departures;
      if (dev > out.tempo_max_ms) {
        out.tempo_max_ms = dev;
        out.tempo_worst = o.index;
      }
    }
    if (verbose)
      std::printf("  %3d %-5s t %8.4f dt %.4f desired %7.4f [%.3f, %.3f] %-10s speed %.3f margin %.3f "
                  "paddle %.2f m/s %.1f m/s^2 evals %2d %7.1f us err %.4f mm (%s, %s)\n",
                  o.index, juggling::paddle_name(o.paddle), o.time, d.interval, d.desired, d.lo, d.hi,
                  d.status == juggling::IntervalStatus::kOk ? "ok" : "INFEASIBLE", d.joint_speed_ratio,
                  d.position_margin, d.paddle_speed, d.paddle_acceleration, d.evaluations, d.time_us, 1e3 * o.error,
                  robot && d.speed_joint >= 0 ? robot->model()->joints()[static_cast<std::size_t>(d.speed_joint)].name.c_str() : "-",
                  robot && d.margin_joint >= 0 ? robot->model()->joints()[static_cast<std::size_t>(d.margin_joint)].name.c_str() : "-");
  }
  if (chosen > 0) out.choose_mean_us /= chosen;
  int n_tempo = 0;
  for (const sim::ImpactOutcome& o : out.r.impacts) n_tempo += o.timing.chosen && std::isfinite(o.timing.desired);
  if (n_tempo > 0) out.tempo_mean_ms /= n_tempo;
  return out;
}

sim::Scenario scenario(const std::string& relative) { return sim::load_scenario(sim::data_file(relative)); }

bool have_urdf(const sim::Scenario& s) {
  return !s.robot.parts.empty() && std::filesystem::exists(s.robot.parts[0].urdf_path);
}

void summary(const char* what, const Run& x) {
  std::printf("%s: %s\n  %s\n", what, sim::result_line(what, x.r).c_str(), x.r.message.c_str());
}

}  // namespace

namespace {
const char* const kHelp =
    "usage: timing_study [--verbose] [--only case3|baxter|patterns]\n"
    "The interval chosen online within the robot's limits, and the shipped patterns\n"
    "(docs/timing.md), robot in the loop.\n"
    "\n"
    "  --only PART              run one part: case3, baxter or patterns (default all)\n"
    "  --verbose                one line per impact\n"
    "  -h, --help               this text\n"
    "\n"
    "outputs: stdout only: RESULT timing lines (no files).\n";
}  // namespace

int main(int argc, char** argv) {
  if (juggler::examples::help_requested(argc, argv)) return juggler::examples::print_help(kHelp);
  bool verbose = false;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--verbose") verbose = true;
    else if (a == "--only" && i + 1 < argc) only = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s [--verbose] [--only case3|baxter|patterns]\n", argv[0]);
      return 2;
    }
  }
  bool ok = true;
  try {
    // 1. Case 3's tempo as a preference, case-study robot, robot in the loop.
    if (only.empty() || only == "case3") {
      std::printf("== case 3 on the case-study robot: the tempo 0.6 s down to 0.3 s\n");
      for (const char* f : {"scenarios/case3_paper.yaml", "scenarios/case3_consistent.yaml"}) {
        sim::Scenario s = scenario(f);
        s.output_dir.clear();
        const Run x = run(s, false);
        std::printf("%s\n", sim::result_line(s.name, x.r).c_str());
      }
      sim::Scenario s = scenario("scenarios/case3_auto.yaml");
      s.output_dir.clear();
      const Run x = run(s, verbose);
      std::printf("%s\n", sim::result_line(s.name, x.r).c_str());
      std::printf("RESULT timing case=3-auto impacts=%d mean_error_mm=%.4f max_error_mm=%.4f drops=%d early_hits=%d "
                  "tempo_dev_max_ms=%.3f limited_steps=%ld infeasible_plans=%d status=%s choose_us=%.1f\n",
                  x.r.impact_count, 1e3 * x.r.mean_error, 1e3 * x.r.max_error, x.r.drops, x.early_hits, x.tempo_max_ms,
                  x.r.counts.limited_steps, x.r.counts.infeasible_plans, sim::to_string(x.r.status), x.choose_mean_us);
      ok = ok && x.r.completed();
    }

    // 2. and 3. Baxter.
    if (only.empty() || only == "baxter") {
      sim::Scenario fixed3 = scenario("scenarios/baxter_case3_fixed.yaml");
      if (!have_urdf(fixed3)) {
        std::fprintf(stderr, "timing_study: %s missing: the Baxter parts cannot run\n", fixed3.robot.parts[0].urdf_path.c_str());
        ok = false;
      } else {
        std::printf("\n== Baxter, case 3's intervals fixed: checked before execution\n");
        fixed3.output_dir.clear();
        const Run f = run(fixed3, verbose);
        summary("baxter-case3-fixed", f);
        fixed3.timing.options.on_infeasible = juggling::InfeasiblePlan::kRefuse;
        const Run refused = run(fixed3, false);
        summary("baxter-case3-fixed-refuse", refused);
        std::printf("RESULT timing case=3-fixed robot=baxter infeasible_plans=%d first_infeasible=%d limited_steps=%ld "
                    "refused_status=%s refused_after_impacts=%d\n",
                    f.r.counts.infeasible_plans, f.infeasible_first, f.r.counts.limited_steps,
                    sim::to_string(refused.r.status), refused.r.impact_count);

        std::printf("\n== Baxter, case 3's tempo as a preference\n");
        sim::Scenario auto3 = scenario("scenarios/baxter_case3_auto.yaml");
        auto3.output_dir.clear();
        const Run a = run(auto3, verbose);
        summary("baxter-case3-auto", a);
        std::printf("RESULT timing case=3-auto robot=baxter impacts=%d mean_error_mm=%.4f max_error_mm=%.4f drops=%d "
                    "limited_steps=%ld infeasible_plans=%d departures=%d tempo_dev_mean_ms=%.1f tempo_dev_max_ms=%.1f "
                    "worst_impact=%d choose_us=%.1f\n",
                    a.r.impact_count, 1e3 * a.r.mean_error, 1e3 * a.r.max_error, a.r.drops, a.r.counts.limited_steps,
                    a.r.counts.infeasible_plans, a.departures, a.tempo_mean_ms, a.tempo_max_ms, a.tempo_worst,
                    a.choose_mean_us);

        std::printf("\n== Baxter, the alternating pattern, 100 impacts: free in [0.3, 0.8] s vs the paper's 0.5 s\n");
        sim::Scenario free = scenario("scenarios/baxter_alternating_free.yaml");
        sim::Scenario fixed = scenario("scenarios/baxter_alternating_fixed.yaml");
        free.output_dir.clear();
        fixed.output_dir.clear();
        const Run rf = run(free, verbose), rx = run(fixed, false);
        summary("baxter-free", rf);
        summary("baxter-fixed", rx);
        std::printf("RESULT timing robot=baxter impacts=%d mean_error_mm=%.4f max_error_mm=%.4f drops=%d "
                    "limited_steps=%ld status=%s choose_us=%.1f choose_max_us=%.1f\n",
                    rf.r.impact_count, 1e3 * rf.r.mean_error, 1e3 * rf.r.max_error, rf.r.drops,
                    rf.r.counts.limited_steps, sim::to_string(rf.r.status), rf.choose_mean_us, rf.choose_max_us);
        std::printf("  peak joint speed / limit: free %.3f (%s), fixed 0.5 s %.3f (%s); margin to the position "
                    "limits (fraction of the range): free %.3f (%s), fixed %.3f (%s)\n",
                    rf.watch_speed, rf.speed_joint.c_str(), rx.watch_speed, rx.speed_joint.c_str(), rf.watch_margin,
                    rf.margin_joint.c_str(), rx.watch_margin, rx.margin_joint.c_str());
        std::printf("RESULT timing compare=baxter speed_free=%.3f speed_fixed=%.3f speed_ratio=%.3f margin_free=%.3f "
                    "margin_fixed=%.3f margin_ratio=%.3f fixed_limited_steps=%ld fixed_mean_error_mm=%.4f\n",
                    rf.watch_speed, rx.watch_speed, rf.watch_speed / rx.watch_speed, rf.watch_margin, rx.watch_margin,
                    rf.watch_margin / rx.watch_margin, rx.r.counts.limited_steps, 1e3 * rx.r.mean_error);
        std::printf("  after the start-up (t >= 1.5 s: the first flight from rest, fixed by first_interval, is the "
                    "same in both runs): peak joint speed / limit free %.3f (%s), fixed %.3f (%s); margin free "
                    "%.3f, fixed %.3f\n",
                    rf.settled_speed, rf.settled_speed_joint.c_str(), rx.settled_speed,
                    rx.settled_speed_joint.c_str(), rf.settled_margin, rx.settled_margin);
        std::printf("RESULT timing compare=baxter-settled speed_free=%.3f speed_fixed=%.3f speed_ratio=%.3f "
                    "margin_free=%.3f margin_fixed=%.3f margin_ratio=%.3f\n",
                    rf.settled_speed, rx.settled_speed, rf.settled_speed / rx.settled_speed, rf.settled_margin,
                    rx.settled_margin, rf.settled_margin / rx.settled_margin);
        ok = ok && rf.r.completed() && rf.r.drops == 0;
      }
    }

    // 4. Every shipped pattern, 100 impacts on the case-study robot.
    if (only.empty() || only == "patterns") {
      std::printf("\n== the shipped patterns, 100 impacts each on the case-study robot\n");
      for (const char* f : {"alternating", "case2_mixed", "one_hand_bounce", "shower"}) {
        sim::Scenario s = scenario(std::string("scenarios/patterns/") + f + ".yaml");
        s.output_dir.clear();
        const Run x = run(s, verbose);
        summary(s.name.c_str(), x);
        std::printf("RESULT timing pattern=%s impacts=%d mean_error_mm=%.4f max_error_mm=%.4f drops=%d "
                    "limited_steps=%ld infeasible_plans=%d tempo_dev_max_ms=%.1f speed_ratio=%.3f margin=%.3f "
                    "choose_us=%.1f\n",
                    f, x.r.impact_count, 1e3 * x.r.mean_error, 1e3 * x.r.max_error, x.r.drops,
                    x.r.counts.limited_steps, x.r.counts.infeasible_plans, x.tempo_max_ms, x.watch_speed,
                    x.watch_margin, x.choose_mean_us);
        ok = ok && x.r.completed() && x.r.drops == 0;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "timing_study: %s\n", e.what());
    return 2;
  }
  return ok ? 0 : 1;
}
