// The replay data of a simulated run (see include/juggler/config/scenario.h).
#include <filesystem>

#include "juggler/core/file_io.h"
#include "juggler/robot/urdf_loader.h"
#include "juggler/replay/replay.h"
#include "juggler/config/scenario.h"

namespace juggler::sim {

ReplayData make_replay_data(const Scenario& s, const MemoryRecorder& rec) {
  ReplayData d;
  d.name = s.name;
  d.ball_radius = s.world.ball.radius;
  d.paddle_radius = std::max(s.world.paddle_radius[0], s.world.paddle_radius[1]);
  bool robot = s.mode == PaddleMode::kRobot && s.robot.parts.size() == 1 && !rec.info().joint_names.empty();
  if (robot) {
    const robot::RobotPart& part = s.robot.parts[0];
    if (part.urdf_path.empty()) {
      d.urdf_xml = part.urdf_xml;
    } else {
      // The run loaded this file already; read again through the one bounded reader
      // (regular files only, size first: docs/bad_input.md). Unreadable now: no robot drawn.
      try {
        d.urdf_xml = read_input_file(part.urdf_path, robot::UrdfLoadOptions().max_bytes, "URDF file");
        d.urdf_dir = std::filesystem::path(part.urdf_path).parent_path().string();
      } catch (const std::exception&) {
        d.urdf_xml.clear();
        robot = false;
      }
    }
  }
  if (robot) {
    const robot::RobotPart& part = s.robot.parts[0];
    d.world_T_root = part.world_T_root;
    for (const std::string& n : rec.info().joint_names)  // the URDF's own names
      d.joint_names.push_back(n.rfind(part.prefix, 0) == 0 ? n.substr(part.prefix.size()) : n);
  }
  for (const TraceRow& r : rec.rows()) {
    if (!d.t.empty() && !(r.t > d.t.back())) continue;  // a row recorded twice at one time
    d.t.push_back(r.t);
    d.ball.push_back(r.ball_p);
    d.paddle_p.push_back(r.paddle_p);
    d.paddle_n.push_back(r.paddle_n);
    if (robot) d.q.push_back(r.q);
  }
  for (const ImpactOutcome& m : rec.impacts())
    d.impacts.push_back({m.index, m.time, m.paddle, m.point, m.planned_point, m.target, m.error});
  return d;
}

}  // namespace juggler::sim
