// What the example programs share (see support.h).
#include "support.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <juggler/sim/replay.h>

namespace juggler::examples {

bool Args::parse(int argc, char** argv, const char* extra_usage) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--kinematic") kinematic = true;
    else if (a == "--linear") linear = true;
    else if (a == "--no-figures") figures = false;
    else if (a == "--noise") noise = true;
    else if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
      out_given = true;
    } else if (a == "--urdf" && i + 1 < argc) urdf = argv[++i];
    else if (a.rfind("--", 0) != 0 && positional.empty()) positional = a;
    else {
      std::fprintf(stderr, "usage: %s %s[--kinematic] [--linear] [--noise] [--out DIR] [--urdf FILE] [--no-figures]\n",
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
  const sim::OutputFiles f = sim::output_files(dir, name);
  const std::filesystem::path d(dir);
  const std::string paths_png = (d / (name + "_paths.png")).string(), errors_png = (d / (name + "_errors.png")).string(),
                    joints_png = (d / (name + "_joints.png")).string(), script = (d / (name + "_figures.gp")).string();
  int joint_columns = 0;
  if (joints) {
    std::ifstream j(f.joints);
    std::string header;
    std::getline(j, header);
    for (const char ch : header) joint_columns += ch == ',';
  }
  std::ostringstream gp;
  gp << "set datafile separator ','\n"
     << "set terminal pngcairo size 1100,850 font 'Sans,11'\n"
     << "set output '" << paths_png << "'\n"
     << "set title '" << name << ": ball and paddle paths' noenhanced\n"
     << "set xlabel 'x (m)'\nset ylabel 'y (m)'\nset zlabel 'z (m)'\nset grid\nset key outside bottom center horizontal\n"
     << "set view 62, 20\nset xyplane at -0.15\nset view equal xy\nset yrange [-0.4:0.4]\n"
     << "splot '" << f.ball << "' every ::1 using 2:3:4 with lines lw 1.5 lc rgb '#d62728' title 'ball', "
     << "'" << f.paddles << "' every ::1 using 2:3:4 with lines lw 1.5 lc rgb '#1f77b4' title 'right paddle', "
     << "'" << f.paddles << "' every ::1 using 8:9:10 with lines lw 1.5 lc rgb '#2ca02c' title 'left paddle', "
     << "'" << f.impacts << "' every ::1 using 9:10:11 with points pt 7 ps 1.2 lc rgb 'black' title 'impacts', "
     << "'" << f.impacts << "' every ::1 using 12:13:14 with points pt 6 ps 1.6 lc rgb '#ff7f0e' title 'expected'\n"
     << "unset output\nreset\n"
     << "set datafile separator ','\n"
     << "set terminal pngcairo size 900,500 font 'Sans,11'\n"
     << "set output '" << errors_png << "'\n"
     << "set title '" << name << ": error at each impact |p_{ball}(t_j) - p_{expected,j}|'\n"
     << "set xlabel 'impact j'\nset ylabel 'error (mm)'\nset grid\nset xtics 1\nset style fill solid 0.6\n"
     << "set boxwidth 0.6\nset yrange [0:*]\n"
     << "plot '" << f.impacts << "' every ::1 using 1:($18*1000) with boxes lc rgb '#1f77b4' title 'error', "
     << "20 with lines dt 2 lc rgb 'red' title 'paper: about 2 cm mean (20 mm)'\n"
     << "unset output\nreset\n";
  if (joints && joint_columns > 0) {
    gp << "set datafile separator ','\n"
       << "set terminal pngcairo size 1100,700 font 'Sans,10'\n"
       << "set output '" << joints_png << "'\n"
       << "set title '" << name << ": joint trajectories' noenhanced\nset xlabel 't (s)'\nset ylabel 'q (rad, m)'\nset grid\n"
       << "set key outside right top font ',8'\n"
       << "plot for [i=2:" << (1 + joint_columns) << "] '" << f.joints
       << "' using 1:i with lines title columnheader(i) noenhanced\n"
       << "unset output\n";
  }
  return run_gnuplot(script, gp.str(), why);
}

bool run_gnuplot(const std::string& script_path, const std::string& script, std::string* why) {
  {
    std::ofstream s(script_path);
    if (!s) {
      if (why) *why = "cannot write " + script_path;
      return false;
    }
    s << script;
  }
  const std::string cmd = "gnuplot '" + script_path + "' > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    if (why) *why = "gnuplot failed (exit " + std::to_string(rc) + "); install Debian gnuplot-nox";
    return false;
  }
  return true;
}

sim::SimResult run_and_report(const sim::Scenario& s, std::FILE* out, const ReportOptions& options) {
  sim::Simulator simulator = sim::make_simulator(s);
  if (s.output_dir.empty()) {
    const sim::SimResult r = simulator.run(s.initial, nullptr, s.name);
    print_impacts(out, s.name, r);
    return r;
  }
  sim::CsvRecorder csv(s.output_dir, s.name);
  sim::MemoryRecorder memory;
  sim::TeeRecorder both({&csv, &memory});
  const sim::SimResult r = simulator.run(s.initial, &both, s.name);
  print_impacts(out, s.name, r);
  const bool robot = s.mode == sim::PaddleMode::kRobot;
  std::string why;
  if (options.figures && !write_figures(s.output_dir, s.name, robot, &why))
    std::fprintf(out, "  figures not drawn: %s\n", why.c_str());
  else if (options.figures)
    std::fprintf(out, "  figures: %s/%s_{paths,errors%s}.png\n", s.output_dir.c_str(), s.name.c_str(),
                 robot ? ",joints" : "");
  const sim::OutputFiles& f = csv.files();
  std::fprintf(out, "  csv: %s %s %s%s%s\n", f.ball.c_str(), f.paddles.c_str(), f.impacts.c_str(), robot ? " " : "",
               robot ? f.joints.c_str() : "");
  if (options.replay) {
    const std::string viewer = options.viewer_dir.empty() ? sim::default_viewer_dir() : options.viewer_dir;
    sim::ReplayFiles files;
    std::string error;
    if (sim::write_replay(sim::make_replay_data(s, memory), s.output_dir, viewer, &error, {}, &files))
      std::fprintf(out, "  replay: %s (%zu of %zu frames)\n", files.html.c_str(), files.frames, files.source_frames);
    else if (options.require_replay)
      throw std::runtime_error("replay not written: " + error);
    else
      std::fprintf(out, "  replay not written: %s\n", error.c_str());
  }
  return r;
}

}  // namespace juggler::examples
