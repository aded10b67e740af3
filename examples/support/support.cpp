// What the example programs share (see support.h).
#include "support.h"

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <juggler/replay/outputs.h>
#include <juggler/replay/replay.h>
#include <juggler/viz/output_dir.h>
#include <juggler/viz/spawn.h>
#include <juggler/viz/text.h>

namespace juggler::examples {

bool help_requested(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") return true;
  }
  return false;
}

int print_help(const char* text) {
  std::fputs(text, stdout);
  return 0;
}

bool Args::parse(int argc, char** argv, const char* extra_usage) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--kinematic") kinematic = true;
    else if (a == "--linear") linear = true;
    else if (a == "--no-figures") figures = false;
    else if (a == "--noise") noise = true;
    else if (a == "--allow-outside-output") allow_outside_output = true;
    else if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
      out_given = true;
    } else if (a == "--urdf" && i + 1 < argc) urdf = argv[++i];
    else if (a.rfind("--", 0) != 0 && positional.empty()) positional = a;
    else {
      std::fprintf(stderr, "usage: %s %s[--kinematic] [--linear] [--noise] [--out DIR] [--urdf FILE] [--no-figures] [--allow-outside-output] (--help)\n",
                   argv[0], extra_usage);
      return false;
    }
  }
  return true;
}

void Args::apply(sim::Scenario& s, bool use_default_out) const {
  if (kinematic) s.mode = sim::PaddleMode::kKinematic;
  if (linear) s.robot_paddles.interpolation = sim::JointInterpolation::kLinear;
  if (noise) {
    s.sensor.position_sigma = 1e-3;
    s.sensor.velocity_sigma = 0.02;
  }
  if (!urdf.empty() && !s.robot.parts.empty()) s.robot.parts[0].urdf_path = urdf;
  if (out_given || use_default_out) s.output_dir = out + "/" + s.name;
}

ReportOptions Args::report() const {
  ReportOptions o;
  o.figures = figures;
  // --out is the folder the user named on the command line: it may be anywhere. A
  // scenario's own `output:` (a file's word, not the user's) stays inside the working
  // folder unless --allow-outside-output (docs/bad_input.md, "Outputs").
  o.allow_outside_output = allow_outside_output || out_given;
  return o;
}

void print_impacts(std::FILE* out, const std::string& name, const sim::SimResult& r) {
  std::fprintf(out, "%s: %s\n", name.c_str(), r.message.c_str());
  std::fprintf(out, "  %2s %-5s %9s %9s %27s %9s %9s %9s %10s %10s\n", "j", "hand", "t_plan", "t_hit",
               "ball at impact (m)", "err_mm", "v_pad", "v_plan", "early_s", "early_mm");
  for (const auto& i : r.impacts)
    std::fprintf(out, "  %2d %-5s %9.4f %9.4f (%8.4f %8.4f %8.4f) %9.4f %9.4f %9.4f %10.4f %10.2f\n", i.index,
                 juggling::paddle_name(i.paddle), i.planned_time, i.time, i.point.x(), i.point.y(), i.point.z(),
                 1e3 * i.error, i.paddle_speed, i.planned_paddle_speed, i.early_by_time, 1e3 * i.early_by_distance);
  std::fprintf(out, "  mean error %.4f mm, max %.4f mm, %d impacts, drops %d, paddles %s", 1e3 * r.mean_error,
               1e3 * r.max_error, r.impact_count, r.drops, sim::to_string(r.mode));
  if (r.mode == sim::PaddleMode::kRobot)
    std::fprintf(out, ", max CLIK error %.4f mm, velocity-limited steps %ld", 1e3 * r.max_tracking_error,
                 r.counts.limited_steps);
  std::fprintf(out, ", wall %.2f s\n", r.wall_time);
}

bool write_figures(const std::string& dir, const std::string& name, bool joints, std::string* why) {
  return sim::write_figures(dir, name, joints, why);
}

bool run_gnuplot(const std::string& dir, const std::string& script_name, const std::string& script, std::string* why) {
  return sim::run_gnuplot_script(dir, script_name, script, why);
}

sim::SimResult run_and_report(const sim::Scenario& s, std::FILE* out, const ReportOptions& options,
                              std::vector<std::string>* joint_names) {
  sim::RunOutputOptions o;
  o.figures = options.figures;
  o.replay = options.replay;
  o.viewer_dir = options.viewer_dir;
  o.require_replay = options.require_replay;
  o.allow_outside_output = options.allow_outside_output;
  sim::RunOutputs r = sim::run_with_outputs(s, o);
  print_impacts(out, s.name, r.result);
  for (const std::string& note : r.notes) std::fprintf(out, "  %s\n", note.c_str());
  if (joint_names) *joint_names = std::move(r.joint_names);
  return std::move(r.result);
}

}  // namespace juggler::examples
