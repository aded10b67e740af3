// A case study and its browser replay (docs/replay.md):
//   replay_case [1|2|3] [--paper] [--kinematic] [--out DIR] [--viewer DIR]
// Runs the case (robot in the loop unless --kinematic; --paper: case 3 in the paper's
// timing), writes its CSV files and DIR/<case>/replay.html with its data, and ends with
// the RESULT line of the case. The viewer folder defaults to sim::default_viewer_dir().
// (Fills sim::ReplayData from a SimResult's traces; the simulator's recorder will do it.)
#include <juggler/sim/replay.h>
#include <juggler/sim/run.h>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

juggler::sim::ReplayData replay_data(const juggler::sim::Scenario& s, const juggler::sim::SimResult& r) {
  using namespace juggler;
  sim::ReplayData d;
  d.name = s.name;
  d.ball_radius = s.config.ball.radius;
  d.paddle_radius = s.options.paddle_radius;
  if (s.options.mode == sim::PaddleMode::kRobot && !r.joints.empty()) {
    std::ifstream f(s.options.urdf_path);
    std::stringstream text;
    text << f.rdbuf();
    d.urdf_xml = text.str();
    d.urdf_dir = std::filesystem::path(s.options.urdf_path).parent_path().string();
    d.joint_names = r.joint_names;  // the URDF root is the world frame: world_T_root = I
  }
  const std::size_t n = std::min(r.ball.size(), r.paddles.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0 && !(r.ball[i].t > d.t.back())) continue;  // a row logged twice at one time
    d.t.push_back(r.ball[i].t);
    d.ball.push_back(r.ball[i].p);
    d.paddle_p.push_back(r.paddles[i].p);
    d.paddle_n.push_back(r.paddles[i].normal);
    if (!d.urdf_xml.empty()) d.q.push_back(r.joints[std::min(i, r.joints.size() - 1)].q);
  }
  for (const auto& m : r.impacts)
    d.impacts.push_back({m.index, m.time, m.paddle, m.point, m.planned_point, m.target, m.error});
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace juggler;
  int n = 1;
  bool paper = false, kinematic = false;
  std::string out = "juggler_output", viewer = sim::default_viewer_dir();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "1" || a == "2" || a == "3") n = std::stoi(a);
    else if (a == "--paper") paper = true;
    else if (a == "--kinematic") kinematic = true;
    else if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--viewer" && i + 1 < argc) viewer = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s [1|2|3] [--paper] [--kinematic] [--out DIR] [--viewer DIR]\n", argv[0]);
      return 2;
    }
  }
  try {
    sim::Scenario s = sim::case_study(n, paper ? juggling::TimingMode::kPaper : juggling::TimingMode::kConsistent);
    s.options.urdf_path = sim::shipped_urdf(JUGGLER_SOURCE_DIR);
    if (kinematic) s.options.mode = sim::PaddleMode::kKinematic;
    s.output_dir = out + "/" + s.name;
    const sim::SimResult r = sim::run_and_report(s, stdout, /*figures=*/false);
    std::string error;
    sim::ReplayFiles files;
    if (!sim::write_replay(replay_data(s, r), s.output_dir, viewer, &error, {}, &files)) {
      std::fprintf(stderr, "replay_case: replay not written: %s\n", error.c_str());
      return 1;
    }
    std::printf("  replay: %s (%zu of %zu frames, %zu meshes embedded, %zu missing)\n", files.html.c_str(),
                files.frames, files.source_frames, files.embedded_meshes, files.missing_meshes.size());
    std::printf("%s\n", sim::result_line(s.name, r).c_str());
    return r.completed() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "replay_case: %s\n", e.what());
    return 2;
  }
}
