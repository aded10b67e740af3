// YAML scenario loader (see include/juggler/config/scenario.h; the keys: docs/scenario_keys.md,
// generated from the schema tables of src/config/scenario_schema.cpp, which drive this parser).
#include "juggler/config/scenario.h"

#include <juggler/core/file_io.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "juggler/juggling/siteswap.h"
#include "scenario_schema.h"

namespace juggler::sim {
namespace {

using schema::Ctx;
using schema::get_bool;
using schema::get_choice;
using schema::get_int;
using schema::get_mat3;
using schema::get_number;
using schema::get_pose;
using schema::get_string;
using schema::get_vec3;
using schema::key_text;
using schema::row;

std::string at(const std::string& where, const std::string& key) { return where.empty() ? key : where + "." + key; }

/// A value of section.key read by its row (numbers checked against the row's range).
double number(const Ctx& c, const YAML::Node& n, const std::string& where, const std::string& section,
              const std::string& key) {
  return get_number(c, n, at(where, key), row(section, key));
}
Vec3 vec3(const Ctx& c, const YAML::Node& n, const std::string& where, const std::string& section,
          const std::string& key) {
  return get_vec3(c, n, at(where, key), row(section, key));
}
/// [lo, hi] of section.key, each end in the row's range.
std::pair<double, double> range_pair(const Ctx& c, const YAML::Node& n, const std::string& path, const schema::Key& r,
                               const char* expected) {
  if (!n.IsSequence() || n.size() != 2) c.fail(path, expected);
  return {get_number(c, n[0], path, r), get_number(c, n[1], path, r)};
}

void parse_ball(const Ctx& c, const YAML::Node& n, const std::string& key, Scenario& s, bool world) {
  schema::apply(c, n, key, key, s);
  if (world) {
    ball::BallParams& b = s.world.ball;
    if (n["drag_scale"]) b.drag_coefficient *= number(c, n["drag_scale"], key, key, "drag_scale");
    if (n["lift_scale"]) b.magnus_coefficient *= number(c, n["lift_scale"], key, key, "lift_scale");
  }
}

void parse_rebound(const Ctx& c, const YAML::Node& n, const std::string& key, Scenario& s, ReboundSpec& r) {
  schema::apply(c, n, key, key, s);
  const bool any = n["Avv"] || n["Avw"] || n["Awv"] || n["Aww"];
  if (any) {
    if (!(n["Avv"] && n["Avw"] && n["Awv"] && n["Aww"])) c.fail(key, "matrices need all four of Avv, Avw, Awv, Aww");
    if (n["k_p"] || n["restitution"]) c.fail(key, "give either k_p/restitution or the four matrices, not both");
    r.matrices = true;
    r.Avv = get_mat3(c, n["Avv"], key + ".Avv", row(key, "Avv"));
    r.Avw = get_mat3(c, n["Avw"], key + ".Avw", row(key, "Avw"));
    r.Awv = get_mat3(c, n["Awv"], key + ".Awv", row(key, "Awv"));
    r.Aww = get_mat3(c, n["Aww"], key + ".Aww", row(key, "Aww"));
  }
}

/// A pose {position, rpy} of a section whose rows are position and rpy, given as the
/// position/rpy keys of a bigger mapping (robot, robot.parts[i], robot.paddles.<side>).
Eigen::Isometry3d pose_of(const Ctx& c, const YAML::Node& n, const std::string& where, const std::string& section) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (n["position"]) T.translation() = vec3(c, n["position"], where, section, "position");
  if (n["rpy"]) T.linear() = schema::rpy_rotation(c, vec3(c, n["rpy"], where, section, "rpy"), where + ".rpy");
  return T;
}

void parse_robot(const Ctx& c, const YAML::Node& n, Scenario& s) {
  schema::apply(c, n, "robot", "robot", s);
  robot::JugglingRobotDescription& d = s.robot;
  d.parts.clear();
  if (n["urdf"] && n["parts"]) c.fail("robot", "give either urdf or parts, not both");
  if (n["urdf"]) {
    robot::RobotPart part;
    part.urdf_path = c.path(get_string(c, n["urdf"], "robot.urdf"));
    part.world_T_root = pose_of(c, n, "robot", "robot");
    if (n["strict_urdf"]) part.strict_urdf = get_bool(c, n["strict_urdf"], "robot.strict_urdf");
    d.parts.push_back(part);
  } else if (n["parts"]) {
    if (n["position"] || n["rpy"] || n["strict_urdf"])
      c.fail("robot", "with parts, each part has its own position, rpy and strict_urdf");
    if (!n["parts"].IsSequence() || n["parts"].size() == 0) c.fail("robot.parts", "expected a list of {urdf, prefix, position, rpy}");
    for (std::size_t i = 0; i < n["parts"].size(); ++i) {
      const YAML::Node p = n["parts"][i];
      const std::string key = "robot.parts[" + std::to_string(i) + "]";
      schema::check_keys(c, p, key, "robot.parts[]");
      if (!p["urdf"]) c.fail(key, "missing urdf");
      robot::RobotPart part;
      part.urdf_path = c.path(get_string(c, p["urdf"], key + ".urdf"));
      if (p["prefix"]) part.prefix = get_string(c, p["prefix"], key + ".prefix");
      if (p["strict_urdf"]) part.strict_urdf = get_bool(c, p["strict_urdf"], key + ".strict_urdf");
      part.world_T_root = pose_of(c, p, key, "robot.parts[]");
      d.parts.push_back(part);
    }
  } else {
    c.fail("robot", "missing urdf (or parts): the robot file, relative to the scenario file");
  }
  if (!n["paddles"]) c.fail("robot.paddles", "missing: the two paddle frames (right, left)");
  schema::check_keys(c, n["paddles"], "robot.paddles", "robot.paddles");
  const char* names[2] = {"right", "left"};
  for (int k = 0; k < 2; ++k) {
    const YAML::Node p = n["paddles"][names[k]];
    const std::string key = std::string("robot.paddles.") + names[k];
    if (!p) c.fail(key, "missing");
    schema::check_keys(c, p, key, key);
    if (!p["frame"]) c.fail(key, "missing frame (the paddle's frame name)");
    robot::PaddleMount& m = d.paddles[static_cast<std::size_t>(k)];
    m.frame = get_string(c, p["frame"], key + ".frame");
    if (p["link"]) {
      m.link = get_string(c, p["link"], key + ".link");
      m.link_T_paddle = pose_of(c, p, key, key);
    } else if (p["position"] || p["rpy"]) {
      c.fail(key, "position/rpy attach a new frame to a link: give the link too");
    }
  }
  if (const YAML::Node g = n["gaze"]) {
    schema::check_keys(c, g, "robot.gaze", "robot.gaze");
    if (!g["frame"]) c.fail("robot.gaze", "missing frame");
    d.gaze_frame = get_string(c, g["frame"], "robot.gaze.frame");
    if (g["axis"]) d.gaze_axis = vec3(c, g["axis"], "robot.gaze", "robot.gaze", "axis");
  }
  if (const YAML::Node l = n["locked_joints"]) {
    if (!l.IsSequence()) c.fail("robot.locked_joints", "expected a list of joint names");
    for (std::size_t i = 0; i < l.size(); ++i) d.locked_joints.push_back(get_string(c, l[i], "robot.locked_joints"));
  }
  if (const YAML::Node g = n["initial_guess"]) {
    if (!g.IsMap()) c.fail("robot.initial_guess", "expected a mapping joint: value");
    for (const auto& kv : g) {
      const std::string j = key_text(c, kv.first, "robot.initial_guess");
      d.initial_guess.emplace_back(j, number(c, kv.second, "robot.initial_guess", "robot.initial_guess", "<joint>"));
    }
  }
  if (const YAML::Node k = n["clik"]) schema::apply(c, k, "robot.clik", "robot.clik", s);
  if (const YAML::Node k = n["rest_tolerance"]) schema::apply(c, k, "robot.rest_tolerance", "robot.rest_tolerance", s);
}

// ---- patterns, timing and limits (docs/timing.md) -------------------------------------
/// interval: 0.5 (fixed) | [min, max] | free | {min, max, desired} | {desired} (free with a tempo)
void parse_throw_interval(const Ctx& c, const YAML::Node& n, const std::string& key, juggling::Throw& t) {
  const double inf = std::numeric_limits<double>::infinity();
  const schema::Key& r = row("pattern.throws[]", "interval");
  const char* expected = "expected an interval, [min, max], free or {min, max, desired}";
  if (n.IsScalar() && n.Scalar() == "free") {
    t.interval_min = 0.0;
    t.interval_max = inf;
  } else if (n.IsScalar()) {
    t.interval = get_number(c, n, key, r);
  } else if (n.IsSequence()) {
    std::tie(t.interval_min, t.interval_max) = range_pair(c, n, key, r, expected);
  } else if (n.IsMap()) {
    const std::string section = "pattern.throws[].interval";
    schema::check_keys(c, n, key, section);
    if (n["min"].IsDefined() != n["max"].IsDefined()) c.fail(key, "give both min and max (or neither: free)");
    t.interval_min = n["min"] ? number(c, n["min"], key, section, "min") : 0.0;
    t.interval_max = n["max"] ? number(c, n["max"], key, section, "max") : inf;
    if (n["desired"]) t.interval = number(c, n["desired"], key, section, "desired");
  } else {
    c.fail(key, expected);
  }
}

/// pattern: {siteswap: "1", beat: 0.5, start_hand, targets | placements, first_interval,
/// first_target, impacts, name}: compiled into the explicit throw list (docs/patterns.md).
void parse_siteswap_pattern(const Ctx& c, const YAML::Node& n, juggling::Pattern& p) {
  const std::string P = "pattern";
  if (n["throws"]) c.fail("pattern.throws", "give either siteswap or throws, not both");
  if (n["cycle"]) c.fail("pattern.cycle", "a siteswap repeats whole (no cycle)");
  if (!n["beat"]) c.fail("pattern.beat", "missing: a siteswap needs the time of one beat (s)");
  juggling::SiteswapOptions o;
  o.name = p.name;
  o.first_interval = p.first_interval;
  o.first_target = p.first_target;
  o.impacts = p.impacts;
  o.beat = number(c, n["beat"], P, P, "beat");
  if (n["start_hand"]) o.start_hand = get_choice(c, n["start_hand"], "pattern.start_hand", row(P, "start_hand"));
  if (const YAML::Node t = n["targets"]) {
    if (!t.IsSequence()) c.fail("pattern.targets", "expected a list of [x, y, z], one per beat");
    for (std::size_t i = 0; i < t.size(); ++i)
      o.targets.push_back(get_vec3(c, t[i], "pattern.targets[" + std::to_string(i) + "]", row(P, "targets")));
  }
  if (const YAML::Node pl = n["placements"]) {
    if (n["targets"]) c.fail("pattern.placements", "give either targets or placements, not both");
    for (int h = 0; h < 2; ++h) {
      const char* name = juggling::paddle_name(h);
      if (!pl[name]) continue;
      o.has_placement[static_cast<std::size_t>(h)] = true;
      o.placements[static_cast<std::size_t>(h)] = vec3(c, pl[name], "pattern.placements", "pattern.placements", name);
    }
  }
  const std::string text = get_string(c, n["siteswap"], "pattern.siteswap");
  juggling::Siteswap s;
  std::string message;
  if (juggling::parse_siteswap(text, s, &message) != juggling::SiteswapStatus::kOk) c.fail("pattern.siteswap", message);
  try {
    p = juggling::compile_siteswap(s, o);
  } catch (const std::invalid_argument& e) {
    c.fail_value("pattern", e.what());
  }
}

void parse_pattern(const Ctx& c, const YAML::Node& n, juggling::Pattern& p) {
  const std::string P = "pattern";
  schema::check_keys(c, n, P, P);
  if (n["name"]) p.name = get_string(c, n["name"], "pattern.name");
  if (n["first_interval"]) p.first_interval = number(c, n["first_interval"], P, P, "first_interval");
  if (n["first_target"]) p.first_target = vec3(c, n["first_target"], P, P, "first_target");
  if (const YAML::Node i = n["impacts"]) {
    if (i.IsScalar() && i.Scalar() == "until_stopped") p.impacts = juggling::kUntilStopped;
    else p.impacts = get_int(c, i, "pattern.impacts", row(P, "impacts"));
  }
  if (n["cycle"]) p.cycle = get_int(c, n["cycle"], "pattern.cycle", row(P, "cycle"));
  if (const YAML::Node pl = n["placements"]) schema::check_keys(c, pl, "pattern.placements", "pattern.placements");
  if (n["siteswap"]) return parse_siteswap_pattern(c, n, p);
  for (const char* k : {"beat", "start_hand", "targets", "placements"})
    if (n[k]) c.fail(std::string("pattern.") + k, "needs pattern.siteswap (docs/patterns.md)");
  const YAML::Node th = n["throws"];
  if (!th || !th.IsSequence() || th.size() == 0) c.fail("pattern.throws", "expected a list of throws {hand, target, apex, interval}");
  const std::string T = "pattern.throws[]";
  for (std::size_t i = 0; i < th.size(); ++i) {
    const std::string key = "pattern.throws[" + std::to_string(i) + "]";
    const YAML::Node t = th[i];
    schema::check_keys(c, t, key, T);
    juggling::Throw w;
    if (t["hand"]) w.hand = get_choice(c, t["hand"], key + ".hand", row(T, "hand"));
    if (t["target"]) {
      w.has_target = true;
      w.target = vec3(c, t["target"], key, T, "target");
    }
    if (t["apex"]) w.apex = number(c, t["apex"], key, T, "apex");
    if (t["interval"]) parse_throw_interval(c, t["interval"], key + ".interval", w);
    else if (t["apex"]) w.interval_min = 0.0, w.interval_max = std::numeric_limits<double>::infinity();  // free
    else c.fail(key, "missing interval (a fixed interval, [min, max], free or {min, max, desired}) or apex");
    p.throws.push_back(w);
  }
}

void parse_timing(const Ctx& c, const YAML::Node& n, Scenario& s) {
  TimingSpec& t = s.timing;
  schema::apply(c, n, "timing", "timing", s);
  if (const YAML::Node w = n["weights"]) schema::apply(c, w, "timing.weights", "timing.weights", s);
  if (const YAML::Node r = n["range"])
    std::tie(t.options.dt_min, t.options.dt_max) =
        range_pair(c, r, "timing.range", row("timing", "range"), "expected [dt_min, dt_max] in seconds");
  if (n["check"]) {
    t.check = get_bool(c, n["check"], "timing.check");
    t.check_required = t.check;
  }
  if (const YAML::Node p = n["preview"]) schema::apply(c, p, "timing.preview", "timing.preview", s);
}

void parse_limits(const Ctx& c, const YAML::Node& n, Scenario& s) {
  schema::apply(c, n, "limits", "limits", s);
  robot::LimitOverrides& l = s.timing.limits;
  auto per_joint = [&](const YAML::Node& m, const std::string& key, std::vector<std::pair<std::string, double>>& out) {
    if (!m.IsMap()) c.fail(key, "expected a mapping joint: value");
    for (const auto& kv : m) {
      const std::string j = key_text(c, kv.first, key);
      out.emplace_back(j, get_number(c, kv.second, key + "." + j, row(key, "<joint>")));
    }
  };
  if (n["velocity"]) per_joint(n["velocity"], "limits.velocity", l.velocity);
  if (const YAML::Node p = n["position"]) {
    if (!p.IsMap()) c.fail("limits.position", "expected a mapping joint: [lower, upper]");
    for (const auto& kv : p) {
      const std::string j = key_text(c, kv.first, "limits.position");
      l.position.emplace_back(j, range_pair(c, kv.second, "limits.position." + j, row("limits.position", "<joint>"),
                                      "expected [lower, upper]"));
    }
  }
  if (const YAML::Node a = n["acceleration"]) {
    if (a.IsMap()) per_joint(a, "limits.acceleration", l.joint_acceleration);
    else l.acceleration = number(c, a, "limits", "limits", "acceleration");
  }
}

// ---- perception (docs/perception.md): sensor: {kind: camera, ...} ---------------
std::uint64_t get_seed(const Ctx& c, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar() || n.Scalar().rfind('-', 0) == 0) c.fail(key, "expected a non-negative integer");
  try {
    return n.as<std::uint64_t>();
  } catch (const YAML::Exception&) {
    c.fail(key, "expected a non-negative integer, got '" + n.Scalar().substr(0, 64) + "'");
  }
}

// `sensor.identification` (docs/identification.md): the online identification's options.
void parse_identification(const Ctx& c, const YAML::Node& n, Scenario& s) {
  const std::string at = "sensor.identification";
  estimation::IdentificationOptions& o = s.camera.identification;
  if (n.IsScalar()) {  // identification: true / false
    o.enabled = get_bool(c, n, at);
    return;
  }
  o.enabled = true;
  schema::apply(c, n, at, at, s);
  for (const auto& [k, v] : {std::pair<const char*, std::array<double, 2>*>{"drag_bounds", &o.drag_bounds},
                             {"lift_bounds", &o.lift_bounds},
                             {"restitution_bounds", &o.restitution_bounds},
                             {"tangential_bounds", &o.tangential_bounds}})
    if (const YAML::Node b = n[k]) {
      const auto lh = range_pair(c, b, at + "." + k, row(at, k), "expected [lo, hi]");
      *v = {lh.first, lh.second};
    }
}

void parse_camera_sensor(const Ctx& c, const YAML::Node& n, Scenario& s) {
  const std::string S = "sensor", V = "kind: camera";
  schema::apply(c, n, S, S, s, V);
  CameraSensorOptions& o = s.camera;
  CameraOptions& cam = o.camera;
  if (const YAML::Node ns = n["noise_sigma"]) {
    const schema::Key& r = row(S, "noise_sigma", V);
    if (ns.IsSequence()) cam.noise_sigma = get_vec3(c, ns, "sensor.noise_sigma", r);
    else cam.noise_sigma = Vec3::Constant(get_number(c, ns, "sensor.noise_sigma", r));
  }
  if (const YAML::Node f = n["fov"]) {
    const schema::Key& r = row(S, "fov", V);
    if (cam.field_of_view == FieldOfView::kRectangular) {
      std::tie(cam.fov_horizontal, cam.fov_vertical) =
          range_pair(c, f, "sensor.fov", r, "expected [horizontal, vertical] full angles (rad)");
    } else if (cam.field_of_view == FieldOfView::kCone) {
      cam.fov_cone = get_number(c, f, "sensor.fov", r);
    } else {
      c.fail("sensor.fov", "needs field_of_view: rectangular ([h, v]) or cone (an angle)");
    }
  }
  if (n["pose"]) cam.world_T_camera = get_pose(c, n["pose"], "sensor.pose", "sensor.pose");
  if (n["seed"]) cam.seed = get_seed(c, n["seed"], "sensor.seed");
  if (n["identification"]) parse_identification(c, n["identification"], s);
  if (const YAML::Node e = n["estimator"]) {
    const std::string E = "sensor.estimator";
    schema::apply(c, e, E, E, s);
    if (e["spin_prior_sigma"]) {
      const double sd = number(c, e["spin_prior_sigma"], E, E, "spin_prior_sigma");
      o.estimator.default_spin_prior.covariance = Mat3::Identity() * (sd * sd);
    }
  }
}
// -------------------------------------------------------------------------------------------

Scenario parse(const Ctx& c, const YAML::Node& root) {
  Scenario s;
  schema::apply(c, root, "", "", s);  // name, paddles, output; the sections below

  const YAML::Node b = root["ball"];
  if (!b) c.fail("ball", "missing (expected position and velocity)");
  schema::check_keys(c, b, "ball", "ball");
  if (!b["position"] || !b["velocity"]) c.fail("ball", "expected position and velocity");
  schema::apply(c, b, "ball", "ball", s);

  if (root["schedule"] && root["pattern"]) c.fail("pattern", "give either a schedule or a pattern, not both");
  if (const YAML::Node pn = root["pattern"]) {
    auto pattern = std::make_shared<juggling::Pattern>();
    parse_pattern(c, pn, *pattern);
    s.loop.schedule.pattern = pattern;
    s.timing.enabled = true;
  }
  if (const YAML::Node tn = root["timing"]) {
    parse_timing(c, tn, s);
    s.timing.enabled = true;
  }
  if (const YAML::Node ln = root["limits"]) {
    parse_limits(c, ln, s);
    s.timing.enabled = true;
  }
  const YAML::Node sch = root["schedule"];
  if (!sch && !root["pattern"]) c.fail("schedule", "missing (expected intervals, or a pattern)");
  if (sch) {
    const std::string SC = "schedule";
    schema::apply(c, sch, SC, SC, s);  // rule, first_target, timing
    juggling::Schedule& S = s.loop.schedule;
    if (!sch["intervals"] || !sch["intervals"].IsSequence() || sch["intervals"].size() == 0)
      c.fail("schedule.intervals", "expected a list of intervals in seconds");
    S.intervals.clear();
    std::size_t i = 0;
    for (const auto& x : sch["intervals"])
      S.intervals.push_back(
          get_number(c, x, "schedule.intervals[" + std::to_string(i++) + "]", row(SC, "intervals")));
    if (sch["repeat"]) {
      const int n = get_int(c, sch["repeat"], "schedule.repeat", row(SC, "repeat"));
      while (static_cast<int>(S.intervals.size()) < n) S.intervals.push_back(S.intervals.back());
    }
    if (sch["targets"]) {
      if (!sch["targets"].IsSequence()) c.fail("schedule.targets", "expected a list of [x, y, z]");
      for (const auto& x : sch["targets"]) S.targets.push_back(vec3(c, x, SC, SC, "targets"));
    }
  }  // schedule

  if (const YAML::Node rest = root["rest"]) {
    schema::check_keys(c, rest, "rest", "rest");
    const char* names[2] = {"right", "left"};
    for (int k = 0; k < 2; ++k) {
      const YAML::Node p = rest[names[k]];
      if (!p) continue;
      const std::string key = std::string("rest.") + names[k];
      const Eigen::Isometry3d T = get_pose(c, p, key, key);
      auto& st = s.loop.rest[static_cast<std::size_t>(k)];
      if (p["position"]) st.position = T.translation();
      if (p["rpy"]) st.rotation = T.linear();
    }
  }

  if (const YAML::Node pl = root["planner"]) {
    schema::apply(c, pl, "planner", "planner", s);  // commit_time
    if (pl["ball"]) parse_ball(c, pl["ball"], "planner.ball", s, false);
    if (pl["rebound"]) parse_rebound(c, pl["rebound"], "planner.rebound", s, s.planner.rebound);
    if (const YAML::Node im = pl["impact"]) schema::apply(c, im, "planner.impact", "planner.impact", s);
  }

  if (root["robot"]) parse_robot(c, root["robot"], s);
  else if (s.mode == PaddleMode::kRobot)
    c.fail("robot", "paddles: robot needs a robot (urdf, paddles; paths relative to the scenario file)");

  // The world: the planner's numbers unless said otherwise.
  WorldSpec& w = s.world;
  w.ball = s.planner.ball;
  w.rebound = {s.planner.rebound, s.planner.rebound};
  const double r_nominal = s.mode == PaddleMode::kRobot ? s.robot.paddle_radius : 0.15;
  w.paddle_radius = {r_nominal, r_nominal};
  if (const YAML::Node wn = root["world"]) {
    schema::apply(c, wn, "world", "world", s);  // paddle_delay, floor_height
    if (wn["ball"]) parse_ball(c, wn["ball"], "world.ball", s, true);
    if (const YAML::Node r = wn["rebound"]) {
      if (r.IsMap() && (r["right"] || r["left"])) {
        for (const auto& kv : r) {
          const std::string k = key_text(c, kv.first, "world.rebound");
          if (k != "right" && k != "left")
            c.fail("world.rebound." + k, "unknown key with right/left (expected one of: right, left)");
        }
        if (r["right"]) parse_rebound(c, r["right"], "world.rebound.right", s, w.rebound[0]);
        if (r["left"]) parse_rebound(c, r["left"], "world.rebound.left", s, w.rebound[1]);
      } else {
        parse_rebound(c, r, "world.rebound", s, w.rebound[0]);
        w.rebound[1] = w.rebound[0];
      }
    }
    if (const YAML::Node pr = wn["paddle_radius"]) {
      const schema::Key& rr = row("world", "paddle_radius");
      if (pr.IsSequence()) {
        const auto rl = range_pair(c, pr, "world.paddle_radius", rr, "expected a radius or [right, left]");
        w.paddle_radius = {rl.first, rl.second};
      } else {
        const double r = get_number(c, pr, "world.paddle_radius", rr);
        w.paddle_radius = {r, r};
      }
    }
    if (const YAML::Node po = wn["paddle_offset"]) {
      schema::check_keys(c, po, "world.paddle_offset", "world.paddle_offset");
      if (po["right"]) w.paddle_offset[0] = get_pose(c, po["right"], "world.paddle_offset.right", "world.paddle_offset.right");
      if (po["left"]) w.paddle_offset[1] = get_pose(c, po["left"], "world.paddle_offset.left", "world.paddle_offset.left");
    }
  }

  // perception: a camera sensor
  // (A default-constructed YAML::Node is a defined null node: test for the key itself.)
  if (root["sensor"] && root["sensor"].IsMap() && root["sensor"]["kind"])
    s.camera_sensor = get_choice(c, root["sensor"]["kind"], "sensor.kind", row("sensor", "kind")) == 1;
  if (s.camera_sensor) parse_camera_sensor(c, root["sensor"], s);
  else if (const YAML::Node sen = root["sensor"]) {
    schema::apply(c, sen, "sensor", "sensor", s, "kind: state");
    if (sen["seed"]) s.sensor.seed = get_seed(c, sen["seed"], "sensor.seed");
  }
  if (const YAML::Node sim = root["simulator"]) schema::apply(c, sim, "simulator", "simulator", s);
  if (const YAML::Node e = root["envelope"]) schema::apply(c, e, "envelope", "envelope", s);

  // Validation names the bad field; prefix it with the file.
  try {
    s.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(c.origin + ": " + e.what());
  }
  return s;
}

}  // namespace

namespace detail {
Scenario parse_scenario_tree(const YAML::Node& root, const std::string& base_dir, const std::string& origin) {
  std::vector<std::string> warnings;
  Ctx c{origin, base_dir};
  c.warnings = &warnings;
  try {
    schema::check_tree(c, root);
    Scenario s = parse(c, root);
    s.warnings = std::move(warnings);
    return s;
  } catch (const YAML::Exception& e) {  // a conversion the helpers above did not anticipate
    throw std::runtime_error(origin + ": " + e.what());
  }
}
}  // namespace detail

Scenario parse_scenario(const std::string& yaml_text, const std::string& base_dir, const std::string& origin) {
  return detail::parse_scenario_tree(schema::load_document(yaml_text, origin), base_dir, origin);
}

Scenario load_scenario(const std::string& path) {
  // A regular file (not a folder, FIFO or device), its size checked before reading.
  const std::string text = read_input_file(path, kMaxScenarioFileBytes, "scenario file");
  if (text.find('\0') != std::string::npos) throw std::runtime_error(path + ": binary data, not a YAML scenario");
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  return parse_scenario(text, base.empty() ? "." : base.string(), path);
}

}  // namespace juggler::sim
