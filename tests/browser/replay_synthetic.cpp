// A synthetic long run for the replay's load test (docs/replay.md, "Load test"):
//   replay_synthetic --out DIR [--viewer DIR] [--minutes M] [--urdf FILE]
// The shipped robot swings its arms (sinusoids about its hand-set rest guess) for M
// minutes (default 20) at the simulator's trace rate (200 rows/s: 1 kHz ticks, log_every
// 5); the paddles are its hands (forward kinematics), the ball flies gravity parabolas
// between them, hit every 0.5 s by alternate paddles. write_replay thins the frames with
// its default rule; the link export is skipped (the page does not read it). With another
// robot (--urdf) its joints swing about their neutral configuration and the paddles stay
// fixed in front of it (a check of the page's fallback shapes on a public URDF).
#include <juggler/robot/robot_model.h>
#include <juggler/robot/semi_humanoid.h>
#include <juggler/robot/urdf_loader.h>
#include <juggler/replay/replay.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#ifndef JUGGLER_SOURCE_DIR
#define JUGGLER_SOURCE_DIR "."
#endif

int main(int argc, char** argv) {
  using namespace juggler;
  std::string out, viewer = sim::default_viewer_dir();
  std::string urdf = std::string(JUGGLER_SOURCE_DIR) + "/" + robot::semi_humanoid::kUrdfRelativePath;
  double minutes = 20.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--viewer" && i + 1 < argc) viewer = argv[++i];
    else if (a == "--urdf" && i + 1 < argc) urdf = argv[++i];
    else if (a == "--minutes" && i + 1 < argc) minutes = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s --out DIR [--viewer DIR] [--minutes M] [--urdf FILE]\n", argv[0]);
      return 2;
    }
  }
  if (out.empty() || !(minutes > 0 && minutes <= 600)) {
    std::fprintf(stderr, "replay_synthetic: need --out DIR and --minutes in (0, 600]\n");
    return 2;
  }
  try {
    std::ifstream f(urdf);
    std::stringstream text;
    text << f.rdbuf();
    const robot::RobotDescription description = robot::load_urdf_string(text.str());
    const robot::RobotModel model(description);
    robot::KinematicsData kin(model);
    // The shipped robot's hands carry the paddles; another robot (a fallback-shape check
    // on a public URDF) gets paddles fixed in front of it.
    const int frame[2] = {model.frame_index(robot::semi_humanoid::kRightPaddle),
                          model.frame_index(robot::semi_humanoid::kLeftPaddle)};
    const bool hands = frame[0] >= 0 && frame[1] >= 0;
    const Eigen::VectorXd q0 = hands ? robot::semi_humanoid::initial_guess(model) : model.neutral_configuration();

    sim::ReplayData d;
    const long seconds = std::lround(60.0 * minutes);
    d.name = (hands ? std::string("synthetic-") : description.name + "-synthetic-") +
             (seconds % 60 == 0 ? std::to_string(seconds / 60) + "min" : std::to_string(seconds) + "s");
    d.urdf_xml = text.str();
    d.urdf_dir = std::filesystem::path(urdf).parent_path().string();
    for (const auto& j : model.joints()) d.joint_names.push_back(j.name);
    const double dt = 0.005, period = 0.5, r = d.ball_radius;
    const long n = static_cast<long>(std::llround(minutes * 60.0 / dt)) + 1;
    d.t.reserve(static_cast<std::size_t>(n));
    auto pose = [&](double t, Eigen::VectorXd& q, std::array<Vec3, 2>& p, std::array<Vec3, 2>& nrm) {
      q = q0;
      for (int j = 0; j < model.nq(); ++j) {
        const std::string& name = model.joints()[static_cast<std::size_t>(j)].name;
        if (!hands || name.find("shoulder") != std::string::npos || name.find("elbow") != std::string::npos)
          q[j] += 0.12 * std::sin(2.0 * kPi * t / period + 0.7 * j);
      }
      model.apply_mimic(q);
      robot::forward_kinematics(model, kin, q);
      if (!hands) {
        p = {Vec3(0.6, -0.35, 0.1), Vec3(0.6, 0.35, 0.1)};
        nrm = {Vec3::UnitZ(), Vec3::UnitZ()};
        return;
      }
      for (int k = 0; k < 2; ++k) {
        const auto& T = kin.world_T_frame[static_cast<std::size_t>(frame[k])];
        p[static_cast<std::size_t>(k)] = T.translation();
        nrm[static_cast<std::size_t>(k)] = T.linear().col(2);
      }
    };
    // Impacts at 0.3 + 0.5 (j - 1) s, alternate paddles, the ball resting on the disk.
    const double t_first = 0.3;
    auto impact_point = [&](int j) {
      Eigen::VectorXd q;
      std::array<Vec3, 2> p, nrm;
      const double t = t_first + period * (j - 1);
      pose(t, q, p, nrm);
      const int k = (j - 1) % 2;
      return Vec3(p[static_cast<std::size_t>(k)] + r * nrm[static_cast<std::size_t>(k)]);
    };
    const int impacts = static_cast<int>((minutes * 60.0 - t_first) / period) + 1;
    std::vector<Vec3> points(static_cast<std::size_t>(impacts) + 2);
    for (int j = 1; j <= impacts + 1; ++j) points[static_cast<std::size_t>(j)] = impact_point(j);
    for (int j = 1; j <= impacts; ++j) {
      const double e = 1e-4 * (1.5 + std::sin(0.37 * j));
      d.impacts.push_back({j, t_first + period * (j - 1), (j - 1) % 2, points[static_cast<std::size_t>(j)],
                           points[static_cast<std::size_t>(j)] + Vec3(e, 0, 0), points[static_cast<std::size_t>(j) + 1], e});
    }
    // The ball: a gravity parabola through consecutive impact points (before the first,
    // one that ends there).
    auto ball_at = [&](double t) {
      const int j = t < t_first ? 0 : static_cast<int>((t - t_first) / period) + 1;  // last impact before t
      const double ta = t_first + period * (j - 1);
      const Vec3 a = j >= 1 ? points[static_cast<std::size_t>(j)] : points[1] + Vec3(-0.3, 0.05, -0.05);
      const Vec3 b = j >= 1 ? points[static_cast<std::size_t>(std::min(j + 1, impacts + 1))] : points[1];
      const double T = j >= 1 ? period : t_first, s = t - (j >= 1 ? ta : 0.0);
      Vec3 p = a + (b - a) * (s / T);
      p.z() += 0.5 * kGravity * s * (T - s);
      return p;
    };
    Eigen::VectorXd q;
    std::array<Vec3, 2> p, nrm;
    for (long i = 0; i < n; ++i) {
      const double t = dt * static_cast<double>(i);
      pose(t, q, p, nrm);
      d.t.push_back(t);
      d.q.push_back(q);
      d.paddle_p.push_back(p);
      d.paddle_n.push_back(nrm);
      d.ball.push_back(ball_at(t));
    }
    sim::ReplayOptions options;
    options.links_json = false;
    std::string error;
    sim::ReplayFiles files;
    if (!sim::write_replay(d, out, viewer, &error, options, &files)) {
      std::fprintf(stderr, "replay_synthetic: %s\n", error.c_str());
      return 1;
    }
    std::printf("replay_synthetic: %s: %zu of %zu frames (%.1f/s), %zu impacts, %.1f MB of data\n",
                files.html.c_str(), files.frames, files.source_frames,
                static_cast<double>(files.frames - 1) / (d.t.back() - d.t.front()), d.impacts.size(),
                static_cast<double>(std::filesystem::file_size(files.data_script)) / 1e6);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "replay_synthetic: %s\n", e.what());
    return 2;
  }
}
