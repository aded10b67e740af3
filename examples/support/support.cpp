// What the example programs share (see support.h).
#include "support.h"

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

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
  // gnuplot runs in `dir`: the script names files relative to it, and every string goes
  // through viz::gnuplot_quote (a name cannot end a string and become a command).
  const auto q = [](const std::string& x) { return "'" + viz::gnuplot_quote(x) + "'"; };
  const std::string ball = q(name + "_ball.csv"), paddles = q(name + "_paddles.csv"), impacts = q(name + "_impacts.csv"),
                    joints_csv = q(name + "_joints.csv");
  std::size_t joint_columns = 0;
  if (joints) {  // the header's fields (RFC 4180: a joint name may hold a comma)
    std::ifstream j(sim::output_files(dir, name).joints, std::ios::binary);
    std::string head(1 << 20, '\0');
    j.read(&head[0], static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(j.gcount()));
    try {
      std::size_t pos = 0;
      const std::vector<std::string> header = viz::parse_csv_record(head, pos);
      joint_columns = header.size() > 1 ? header.size() - 1 : 0;
    } catch (const std::invalid_argument&) {
      joint_columns = 0;
    }
  }
  std::ostringstream gp;
  gp << "set datafile separator ','\n"
     << "set terminal pngcairo size 1100,850 font 'Sans,11'\n"
     << "set output " << q(name + "_paths.png") << "\n"
     << "set title " << q(name + ": ball and paddle paths") << " noenhanced\n"
     << "set xlabel 'x (m)'\nset ylabel 'y (m)'\nset zlabel 'z (m)'\nset grid\nset key outside bottom center horizontal\n"
     << "set view 62, 20\nset xyplane at -0.15\nset view equal xy\nset yrange [-0.4:0.4]\n"
     << "splot " << ball << " every ::1 using 2:3:4 with lines lw 1.5 lc rgb '#d62728' title 'ball', "
     << paddles << " every ::1 using 2:3:4 with lines lw 1.5 lc rgb '#1f77b4' title 'right paddle', "
     << paddles << " every ::1 using 8:9:10 with lines lw 1.5 lc rgb '#2ca02c' title 'left paddle', "
     << impacts << " every ::1 using 9:10:11 with points pt 7 ps 1.2 lc rgb 'black' title 'impacts', "
     << impacts << " every ::1 using 12:13:14 with points pt 6 ps 1.6 lc rgb '#ff7f0e' title 'expected'\n"
     << "unset output\nreset\n"
     << "set datafile separator ','\n"
     << "set terminal pngcairo size 900,500 font 'Sans,11'\n"
     << "set output " << q(name + "_errors.png") << "\n"
     << "set title " << q(name + ": error at each impact |p_{ball}(t_j) - p_{expected,j}|") << "\n"
     << "set xlabel 'impact j'\nset ylabel 'error (mm)'\nset grid\nset xtics 1\nset style fill solid 0.6\n"
     << "set boxwidth 0.6\nset yrange [0:*]\n"
     << "plot " << impacts << " every ::1 using 1:($18*1000) with boxes lc rgb '#1f77b4' title 'error', "
     << "20 with lines dt 2 lc rgb 'red' title 'paper: about 2 cm mean (20 mm)'\n"
     << "unset output\nreset\n";
  if (joints && joint_columns > 0) {
    gp << "set datafile separator ','\n"
       << "set terminal pngcairo size 1100,700 font 'Sans,10'\n"
       << "set output " << q(name + "_joints.png") << "\n"
       << "set title " << q(name + ": joint trajectories") << " noenhanced\nset xlabel 't (s)'\nset ylabel 'q (rad, m)'\nset grid\n"
       << "set key outside right top font ',8'\n"
       << "plot for [i=2:" << (1 + joint_columns) << "] " << joints_csv
       << " using 1:i with lines title columnheader(i) noenhanced\n"
       << "unset output\n";
  }
  return run_gnuplot(dir, name + "_figures.gp", gp.str(), why);
}

bool run_gnuplot(const std::string& dir, const std::string& script_name, const std::string& script, std::string* why) {
  std::string error;
  if (!viz::write_file_atomic((std::filesystem::path(dir) / script_name).string(), script, &error)) {
    if (why) *why = error;
    return false;
  }
  error = viz::run_gnuplot(dir, script_name);
  if (!error.empty()) {
    if (why) *why = error;
    return false;
  }
  return true;
}

sim::SimResult run_and_report(const sim::Scenario& s, std::FILE* out, const ReportOptions& options) {
  // The folder first: a busy or outside folder is refused before any work.
  std::unique_ptr<viz::OutputDir> owned;
  if (!s.output_dir.empty()) {
    viz::OutputOptions oo;
    oo.allow_outside = options.allow_outside_output;
    owned = std::make_unique<viz::OutputDir>(s.output_dir, oo);  // locked; written fresh, swapped in at commit()
  }
  sim::Simulator simulator = sim::make_simulator(s);
  if (!owned) {
    const sim::SimResult r = simulator.run(s.initial, nullptr, s.name);
    print_impacts(out, s.name, r);
    return r;
  }
  viz::OutputDir& folder = *owned;
  const std::string dir = folder.staging(), final_dir = folder.target();
  sim::CsvRecorder csv(dir, s.name);
  sim::MemoryRecorder memory;
  sim::TeeRecorder both({&csv, &memory});
  const sim::SimResult r = simulator.run(s.initial, &both, s.name);
  print_impacts(out, s.name, r);
  const bool robot = s.mode == sim::PaddleMode::kRobot;
  std::string why, report;
  const auto line = [&](const std::string& text) { report += "  " + text + "\n"; };
  if (options.figures && !write_figures(dir, s.name, robot, &why))
    line("figures not drawn: " + why);
  else if (options.figures)
    line("figures: " + final_dir + "/" + s.name + "_{paths,errors" + (robot ? ",joints" : "") + "}.png");
  const sim::OutputFiles f = sim::output_files(final_dir, s.name);
  line("csv: " + f.ball + " " + f.paddles + " " + f.impacts + (robot ? " " + f.joints : ""));
  if (options.replay) {
    const std::string viewer = options.viewer_dir.empty() ? sim::default_viewer_dir() : options.viewer_dir;
    sim::ReplayFiles files;
    std::string error;
    if (sim::write_replay(sim::make_replay_data(s, memory), dir, viewer, &error, {}, &files))
      line("replay: " + final_dir + "/" + sim::kReplayHtml + " (" + std::to_string(files.frames) + " of " +
           std::to_string(files.source_frames) + " frames)");
    else if (options.require_replay)
      throw std::runtime_error("replay not written: " + error);
    else
      line("replay not written: " + error);
  }
  // The summary is renamed last (sim::CsvRecorder::end): without it the files are not
  // all there (a write error), and the previous outputs stay in place.
  if (!std::filesystem::exists(sim::output_files(dir, s.name).summary))
    throw std::runtime_error("the CSV files of " + s.name + " were not all written (" + r.message + "); " + final_dir +
                             " keeps its previous outputs");
  folder.commit();
  std::fputs(report.c_str(), out);
  return r;
}

}  // namespace juggler::examples
