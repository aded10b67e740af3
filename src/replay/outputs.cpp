// A run that writes its scenario's outputs (see include/juggler/replay/outputs.h).
#include "juggler/replay/outputs.h"

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "juggler/sim/recorder.h"
#include "juggler/replay/replay.h"
#include "juggler/config/scenario.h"
#include "juggler/sim/simulator.h"
#include "juggler/viz/output_dir.h"
#include "juggler/viz/spawn.h"
#include "juggler/viz/text.h"

namespace juggler::sim {

namespace {

/// The replay beside the CSV files, in the staging folder `dir`; a note says where.
void write_run_replay(const Scenario& s, const MemoryRecorder& memory, const std::string& dir,
                      const std::string& final_dir, const RunOutputOptions& options, RunOutputs& out) {
  const std::string viewer = options.viewer_dir.empty() ? default_viewer_dir() : options.viewer_dir;
  ReplayFiles files;
  std::string error;
  if (write_replay(make_replay_data(s, memory), dir, viewer, &error, {}, &files)) {
    out.replay_html = final_dir + "/" + kReplayHtml;
    out.notes.push_back("replay: " + out.replay_html + " (" + std::to_string(files.frames) + " of " +
                        std::to_string(files.source_frames) + " frames)");
  } else if (options.require_replay) {
    throw std::runtime_error("replay not written: " + error);
  } else {
    out.notes.push_back("replay not written: " + error);
  }
}

}  // namespace

RunOutputs run_with_outputs(const Scenario& s, const RunOutputOptions& options) {
  RunOutputs out;
  const std::string target = options.output_dir.empty() ? s.output_dir : options.output_dir;
  // The folder first: a busy or outside folder is refused before any work.
  std::unique_ptr<viz::OutputDir> owned;
  if (!target.empty()) {
    viz::OutputOptions oo;
    oo.allow_outside = options.allow_outside_output;
    owned = std::make_unique<viz::OutputDir>(target, oo);  // locked; written fresh, swapped in at commit()
  }
  Simulator simulator = make_simulator(s);
  out.joint_names = simulator.paddles().joint_names();
  if (!owned) {
    out.result = simulator.run(s.initial, nullptr, s.name);
    return out;
  }
  viz::OutputDir& folder = *owned;
  const std::string dir = folder.staging(), final_dir = folder.target();
  CsvRecorder csv(dir, s.name);
  MemoryRecorder memory;
  TeeRecorder both({&csv, &memory});
  out.result = simulator.run(s.initial, &both, s.name);
  const SimResult& r = out.result;
  const bool robot = s.mode == PaddleMode::kRobot;
  std::string why;
  if (options.figures && !write_figures(dir, s.name, robot, &why))
    out.notes.push_back("figures not drawn: " + why);
  else if (options.figures)
    out.notes.push_back("figures: " + final_dir + "/" + s.name + "_{paths,errors" + (robot ? ",joints" : "") + "}.png");
  const OutputFiles f = output_files(final_dir, s.name);
  out.notes.push_back("csv: " + f.ball + " " + f.paddles + " " + f.impacts + (robot ? " " + f.joints : ""));
  if (options.replay) write_run_replay(s, memory, dir, final_dir, options, out);
  // The summary is renamed last (CsvRecorder::end): without it the files are not all
  // there (a write error), and the previous outputs stay in place.
  if (!std::filesystem::exists(output_files(dir, s.name).summary))
    throw std::runtime_error("the CSV files of " + s.name + " were not all written (" + r.message + "); " + final_dir +
                             " keeps its previous outputs");
  folder.commit();
  out.dir = final_dir;
  return out;
}

bool write_figures(const std::string& dir, const std::string& name, bool joints, std::string* why) {
  // gnuplot runs in `dir`: the script names files relative to it, and every string goes
  // through viz::gnuplot_quote (a name cannot end a string and become a command).
  const auto q = [](const std::string& x) { return "'" + viz::gnuplot_quote(x) + "'"; };
  const std::string ball = q(name + "_ball.csv"), paddles = q(name + "_paddles.csv"), impacts = q(name + "_impacts.csv"),
                    joints_csv = q(name + "_joints.csv");
  std::size_t joint_columns = 0;
  if (joints) {  // the header's fields (RFC 4180: a joint name may hold a comma)
    std::ifstream j(output_files(dir, name).joints, std::ios::binary);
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
  return run_gnuplot_script(dir, name + "_figures.gp", gp.str(), why);
}

bool run_gnuplot_script(const std::string& dir, const std::string& script_name, const std::string& script, std::string* why) {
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
}  // namespace juggler::sim
