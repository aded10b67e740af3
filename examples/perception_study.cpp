// Perception study (docs/perception.md): the case studies with the loop fed by a camera
// and the ball-state estimator instead of the exact state, with the robot in the loop.
//
//   perception_study [--kinematic] [--out DIR] [--allow-outside-output] [--no-figures] [--impacts N] [--flight J]
//
// Runs case 1 (100 impacts: examples/scenarios/case1_camera.yaml) with re-planning during
// the flight and without (one plan, 100 ms after each impact, from the estimate then; the
// same camera seed), then cases 2 and 3 (consistent timing) on the same camera. Prints per
// run the simulator's result line, the estimate's errors, the impact detection, the
// acceleration jumps, how far the impact points wander (case 1: each throw aims at the
// previous impact point), and one line per run (per-impact CSVs: DIR/<scenario>/):
//
//   RESULT perception case=1 replan=1 impacts=100 mean_error_mm=.. max_error_mm=.. drops=0
//          replans_per_flight=.. accel_jump=.. (m/s^2) ...
//
// Figures (gnuplot, DIR/perception/): the predicted impact point converging during flight
// J of case 1 (default 50), and the error per impact with and without re-planning.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <juggler/sim/camera_sensor.h>
#include <juggler/config/scenario.h>
#include <juggler/viz/output_dir.h>
#include <juggler/viz/text.h>

#include "support/support.h"

namespace {
using namespace juggler;

viz::OutputOptions g_output;  // --allow-outside-output (docs/bad_input.md, "Outputs")

/// One plan of the logged impact: when it was made, what it predicted.
struct PlanSample {
  double t_now = 0.0;
  double t_state = 0.0;
  int kind = 0;           // 0: first plan (after the impact), 1: re-plan, 2: start
  bool committed = false; // the loop refused (within the commit time): the plan in force
  Vec3 p_imp = Vec3::Zero();
  double sd_at_impact = 0.0;  // estimator: position sd predicted at the planned impact time (m)
};

/// The loop, seen from outside: forwards everything, logs the plans of one impact.
class LoggingLoop final : public juggling::Loop {
 public:
  LoggingLoop(std::unique_ptr<juggling::Loop> inner, int impact) : inner_(std::move(inner)), impact_(impact) {}
  const sim::CameraSensor* camera = nullptr;
  std::vector<PlanSample> samples;

  const juggling::JugglerConfig& config() const override { return inner_->config(); }
  juggling::JugglerStatus start(double t_state, const ball::BallState& x) override {
    samples.clear();
    const auto s = inner_->start(t_state, x);
    log(2, t_state, t_state, {s});
    return s;
  }
  juggling::LoopOutcome on_impact_state(int j, double t_impact, double t_state, const ball::BallState& x,
                                        double t_now) override {
    const auto s = inner_->on_impact_state(j, t_impact, t_state, x, t_now);
    log(0, t_now, t_state, s);
    return s;
  }
  juggling::LoopOutcome replan(double t_state, const ball::BallState& x, double t_now) override {
    const auto s = inner_->replan(t_state, x, t_now);
    log(1, t_now, t_state, s);
    return s;
  }
  planning::PlanStatus reference(int k, double t, planning::MotionSample& out) const override {
    return inner_->reference(k, t, out);
  }
  const juggling::ImpactRecord* record(int j) const override { return inner_->record(j); }
  int planned_impacts() const override { return inner_->planned_impacts(); }
  double latest_impact_time(int j) const override { return inner_->latest_impact_time(j); }

 private:
  void log(int kind, double t_now, double t_state, juggling::LoopOutcome s) {
    if (inner_->planned_impacts() != impact_ || !juggling::usable(s.status)) return;
    const juggling::ImpactRecord* r = inner_->record(impact_);
    if (!r) return;
    PlanSample p;
    p.t_now = t_now;
    p.t_state = t_state;
    p.kind = kind;
    p.committed = s.action == juggling::LoopAction::kCommitted;
    p.p_imp = r->plan.p_imp;
    if (camera) {
      ball::BallState x;
      estimation::Mat9 P;
      if (estimation::usable(camera->estimator().state_at(r->planned_time, x, &P)))
        p.sd_at_impact = std::sqrt(P.topLeftCorner<3, 3>().trace());
    }
    if (p.committed) return;  // nothing changed
    samples.push_back(p);
  }
  std::unique_ptr<juggling::Loop> inner_;
  int impact_;
};

struct Run {
  std::string label;
  sim::SimResult r;
  sim::CameraSensorStats stats;
  std::vector<PlanSample> plans;  // of the logged impact
};

Run run(const sim::Scenario& s, const std::string& label, int log_impact) {
  s.validate();
  std::shared_ptr<const robot::JugglingRobot> robot;
  if (s.mode == sim::PaddleMode::kRobot) robot = sim::make_robot(s);
  auto loop = std::make_unique<LoggingLoop>(sim::make_loop(s, robot), log_impact);
  LoggingLoop* logger = loop.get();
  std::unique_ptr<sim::BallSensor> sensor = sim::make_sensor(s);
  const auto* camera = dynamic_cast<const sim::CameraSensor*>(sensor.get());
  logger->camera = camera;
  sim::Simulator simulator(sim::make_world(s), std::move(loop), sim::make_paddles(s, robot), std::move(sensor),
                           s.options);
  Run out;
  out.label = label;
  if (s.output_dir.empty()) {
    out.r = simulator.run(s.initial, nullptr, s.name);
  } else {  // the run's own folder, swapped in whole (docs/bad_input.md, "Outputs")
    viz::OutputDir folder(s.output_dir, g_output);
    sim::CsvRecorder csv(folder.staging(), s.name);
    out.r = simulator.run(s.initial, &csv, s.name);
    folder.commit();
  }
  if (camera) out.stats = camera->stats();
  out.plans = logger->samples;
  return out;
}

double mean_of(const std::vector<double>& v) {
  double s = 0.0;
  int n = 0;
  for (const double x : v)
    if (std::isfinite(x)) {
      s += x;
      ++n;
    }
  return n ? s / n : std::nan("");
}
double max_of(const std::vector<double>& v) {
  double m = 0.0;
  for (const double x : v)
    if (std::isfinite(x)) m = std::max(m, x);
  return m;
}

/// How far the impact points wander per paddle: the largest distance of an impact point
/// from that paddle's first impact point (m).
double drift(const sim::SimResult& r) {
  double d = 0.0;
  for (int k = 0; k < 2; ++k) {
    const sim::ImpactOutcome* first = nullptr;
    for (const auto& o : r.impacts) {
      if (o.paddle != k) continue;
      if (!first) first = &o;
      d = std::max(d, (o.point - first->point).norm());
    }
  }
  return d;
}

void print_run(const Run& run, const char* case_name, bool replan) {
  const sim::SimResult& r = run.r;
  std::vector<double> pe, ve, nees, fpe;
  double replans = 0.0;
  for (const auto& o : r.impacts) {
    if (o.index == 1) continue;  // planned from the initial state
    pe.push_back(o.estimate_position_error);
    ve.push_back(o.estimate_velocity_error);
    nees.push_back(o.estimate_nees);
    fpe.push_back(o.first_estimate_position_error);
  }
  for (const auto& o : r.impacts) replans += o.replans;
  const double per_flight = r.impacts.empty() ? 0.0 : replans / static_cast<double>(r.impacts.size());
  const sim::CameraSensorStats& st = run.stats;
  std::printf("%s\n", sim::result_line(run.label, r).c_str());
  std::printf("  estimate at the last plan: position error mean %.3f mm max %.3f mm, velocity error mean %.2f mm/s "
              "max %.2f mm/s, NEES(p, v) mean %.2f (d = 6); at the first plan: position error mean %.3f mm\n",
              1e3 * mean_of(pe), 1e3 * max_of(pe), 1e3 * mean_of(ve), 1e3 * max_of(ve), mean_of(nees),
              1e3 * mean_of(fpe));
  std::printf("  impacts detected %d of %d, false breaks %d, impact time error mean %.3f ms max %.3f ms, first "
              "report at most %.1f ms after the impact; frames fed %ld (refused %ld)\n",
              st.detected_impacts, st.true_impacts, st.false_breaks,
              st.matched_impacts ? 1e3 * st.sum_impact_time_error / st.matched_impacts : 0.0,
              1e3 * st.max_impact_time_error, 1e3 * st.max_detection_delay, st.frames_fed, st.frames_rejected);
  std::printf("  acceleration jump: at re-plans %.3f m/s^2 (angular %.3f rad/s^2), at the first plan of a flight "
              "%.3f m/s^2; impact points drift %.1f mm from each paddle's first\n",
              r.max_accel_jump, r.max_angular_accel_jump, r.max_plan_accel_jump, 1e3 * drift(r));
  std::printf("RESULT perception case=%s replan=%d impacts=%d mean_error_mm=%.3f max_error_mm=%.3f drops=%d "
              "replans_per_flight=%.2f accel_jump=%.3f status=%s plan_accel_jump=%.3f angular_jump=%.3f "
              "estimate_error_mm=%.3f false_breaks=%d impact_time_error_ms=%.3f drift_mm=%.1f\n",
              case_name, replan ? 1 : 0, r.impact_count, 1e3 * r.mean_error, 1e3 * r.max_error, r.drops, per_flight,
              r.max_accel_jump, sim::to_string(r.status), r.max_plan_accel_jump, r.max_angular_accel_jump,
              1e3 * mean_of(pe), st.false_breaks, 1e3 * st.max_impact_time_error, 1e3 * drift(r));
}

/// The figures: the convergence of the predicted impact point during one flight, and the
/// error per impact with and without re-planning.
bool figures(const std::string& dir, const Run& with, const Run& without, int impact, std::string& why) {
  const sim::ImpactOutcome* actual = nullptr;
  for (const auto& o : with.r.impacts)
    if (o.index == impact) actual = &o;
  if (!actual) {
    why = "impact " + std::to_string(impact) + " did not happen";
    return false;
  }
  viz::OutputDir folder(dir, g_output);  // locked, written fresh, swapped in whole
  const auto num = [](double x) { return viz::number_text(x); };
  {
    std::string f = "t_to_impact_ms,error_mm,dx_mm,dy_mm,dz_mm,sd_mm,kind\n";
    for (const auto& p : with.plans) {
      const Vec3 d = p.p_imp - actual->point;
      f += num(1e3 * (p.t_now - actual->time)) + "," + num(1e3 * d.norm()) + "," + num(1e3 * d.x()) + "," +
           num(1e3 * d.y()) + "," + num(1e3 * d.z()) + "," + num(1e3 * p.sd_at_impact) + "," + std::to_string(p.kind) + "\n";
    }
    folder.write_file("convergence.csv", f);
  }
  {
    std::string f = "index,error_replan_mm,error_once_mm\n";
    for (std::size_t i = 0; i < with.r.impacts.size(); ++i) {
      const double b = i < without.r.impacts.size() ? 1e3 * without.r.impacts[i].error : std::nan("");
      f += std::to_string(with.r.impacts[i].index) + "," + num(1e3 * with.r.impacts[i].error) + "," + num(b) + "\n";
    }
    folder.write_file("errors.csv", f);
  }
  // gnuplot runs in the folder: file names relative to it, every string quoted.
  std::ostringstream gp;
  gp << "set datafile separator ','\n"
     << "set terminal pngcairo size 1000,560 font 'Sans,11'\n"
     << "set output 'convergence.png'\n"
     << "set title '" << viz::gnuplot_quote("case 1 on the camera, impact " + std::to_string(impact) +
                                            ": predicted impact point during the flight (re-planning every 20 ms)")
     << "'\n"
     << "set xlabel 'time of the plan relative to the impact (ms)'\nset ylabel 'mm'\nset grid\nset logscale y\n"
     << "set key top right\nset xrange [*:0]\n"
     << "set arrow from -50, graph 0 to -50, graph 1 nohead dt 3 lc rgb 'gray40'\n"
     << "set label 'commit (50 ms)' at -48, graph 0.05 tc rgb 'gray40'\n"
     << "plot 'convergence.csv' every ::1 using 1:2 with linespoints pt 7 ps 0.8 lc rgb '#1f77b4' "
     << "title '|predicted - actual impact point|', "
     << "'' every ::1 using 1:6 with lines dt 2 lw 1.5 lc rgb '#d62728' title 'estimator: position sd at the planned time', "
     << "'' every ::1 using 1:(abs($5)) with points pt 6 ps 0.7 lc rgb '#2ca02c' title '|z error|'\n"
     << "unset output\nreset\n"
     << "set datafile separator ','\n"
     << "set terminal pngcairo size 1000,460 font 'Sans,11'\n"
     << "set output 'errors.png'\n"
     << "set title 'case 1 on the camera: error at each impact |p_{ball}(t_j) - p_{expected,j}|'\n"
     << "set xlabel 'impact j'\nset ylabel 'error (mm)'\nset grid\nset yrange [0:*]\nset key top left\n"
     << "plot 'errors.csv' every ::1 using 1:3 with linespoints pt 6 ps 0.6 lc rgb '#ff7f0e' "
     << "title 'one plan, 100 ms after the impact', "
     << "'' every ::1 using 1:2 with linespoints pt 7 ps 0.6 lc rgb '#1f77b4' title 're-planning during the flight'\n"
     << "unset output\n";
  const bool drawn = examples::run_gnuplot(folder.staging(), "figures.gp", gp.str(), &why);
  folder.commit();  // the CSV files stand even when gnuplot is missing
  return drawn;
}

}  // namespace

namespace {
const char* const kHelp =
    "usage: perception_study [options]\n"
    "The case studies with the loop fed by a camera and the ball-state estimator, robot in the\n"
    "loop (docs/perception.md): case 1 for 100 impacts with and without re-planning, cases 2\n"
    "and 3 (consistent timing); a RESULT perception line per run.\n"
    "\n"
    "  --kinematic              paddles follow the plan exactly (no robot)\n"
    "  --impacts N              case 1's impacts (default the scenario's 100)\n"
    "  --flight J               the flight whose estimate convergence is drawn (default 50)\n"
    "  --out DIR                output folder (default juggler_output; may be anywhere)\n"
    "  --allow-outside-output   let a scenario's own output: leave the working folder\n"
    "  --no-figures             no gnuplot figures\n"
    "  -h, --help               this text\n"
    "\n"
    "outputs: DIR/<scenario>/ per run (the CSV files of run_scenario) and, with gnuplot, the\n"
    "figures perception_errors.png and perception_convergence.png in DIR.\n";
}  // namespace

int main(int argc, char** argv) {
  if (juggler::examples::help_requested(argc, argv)) return juggler::examples::print_help(kHelp);
  std::string out = "juggler_output";
  bool draw = true, kinematic = false;
  int impacts = 0, flight = 50;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--no-figures") draw = false;
    else if (a == "--kinematic") kinematic = true;
    else if (a == "--allow-outside-output") g_output.allow_outside = true;
    else if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
      g_output.allow_outside = true;  // the folder the user named (docs/bad_input.md, "Outputs")
    }
    else if (a == "--impacts" && i + 1 < argc) impacts = std::atoi(argv[++i]);
    else if (a == "--flight" && i + 1 < argc) flight = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--kinematic] [--out DIR] [--allow-outside-output] [--no-figures] [--impacts N] [--flight J]\n",
                   argv[0]);
      return 2;
    }
  }
  try {
    auto load = [&](const char* file) {
      sim::Scenario s = sim::load_scenario(sim::data_file(file));
      if (kinematic) s.mode = sim::PaddleMode::kKinematic;
      s.output_dir = out + "/" + s.name;
      return s;
    };
    sim::Scenario c1 = load("scenarios/case1_camera.yaml");
    if (impacts > 0) c1.options.max_impacts = impacts;
    flight = std::clamp(flight, 2, c1.options.max_impacts > 0 ? c1.options.max_impacts : c1.loop.schedule.impacts());
    const Run a = run(c1, "case1_camera", flight);
    print_run(a, "1", true);
    sim::Scenario c1_once = c1;
    c1_once.camera.replan = false;
    c1_once.name = "case1_camera_once";
    c1_once.output_dir = out + "/" + c1_once.name;
    const Run b = run(c1_once, "case1_camera_once", flight);
    print_run(b, "1", false);
    const Run c = run(load("scenarios/case2_camera.yaml"), "case2_camera", 2);
    print_run(c, "2", true);
    const Run d = run(load("scenarios/case3_consistent_camera.yaml"), "case3-consistent_camera", 2);
    print_run(d, "3-consistent", true);
    if (draw) {
      std::string why;
      const std::string dir = out + "/perception";
      if (figures(dir, a, b, flight, why))
        std::printf("figures: %s/{convergence,errors}.png (impact %d of case 1)\n", dir.c_str(), flight);
      else
        std::printf("figures not drawn: %s\n", why.c_str());
    }
    return a.r.completed() && b.r.completed() && c.r.completed() && d.r.completed() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "perception_study: %s\n", e.what());
    return 2;
  }
}
