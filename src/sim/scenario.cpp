// YAML scenario loader (see include/juggler/sim/scenario.h).
#include "juggler/sim/scenario.h"

#include <juggler/core/file_io.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>

namespace juggler::sim {
namespace {

struct Ctx {
  std::string origin;
  std::string base_dir;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::runtime_error(origin + ": " + key + ": " + what);
  }
  std::string path(const std::string& p) const {
    std::filesystem::path q(p);
    if (q.is_relative()) q = std::filesystem::path(base_dir) / q;
    return q.lexically_normal().string();
  }
};

std::string key_text(const Ctx& c, const YAML::Node& k, const std::string& where) {
  try {
    return k.as<std::string>();
  } catch (const YAML::Exception&) {
    c.fail(where.empty() ? "(top level)" : where, "a key is not a plain name");
  }
}

void check_keys(const Ctx& c, const YAML::Node& n, const std::string& where, std::initializer_list<const char*> allowed) {
  if (!n.IsMap()) c.fail(where.empty() ? "(top level)" : where, "expected a mapping (key: value)");
  for (const auto& kv : n) {
    const std::string k = key_text(c, kv.first, where);
    bool ok = false;
    for (const char* a : allowed) ok = ok || k == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      c.fail(where.empty() ? k : where + "." + k, "unknown key (expected one of: " + list + ")");
    }
  }
}

double get_double(const Ctx& c, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) c.fail(key, "expected a number");
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    c.fail(key, "expected a number, got '" + n.Scalar() + "'");
  }
}

int get_int(const Ctx& c, const YAML::Node& n, const std::string& key, const char* expected) {
  if (!n.IsScalar()) c.fail(key, expected);
  try {
    return n.as<int>();
  } catch (const YAML::Exception&) {
    c.fail(key, std::string(expected) + ", got '" + n.Scalar() + "'");
  }
}

Vec3 get_vec3(const Ctx& c, const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence() || n.size() != 3) c.fail(key, "expected a list of 3 numbers [x, y, z]");
  Vec3 v;
  for (std::size_t i = 0; i < 3; ++i) v[static_cast<int>(i)] = get_double(c, n[i], key);
  return v;
}

Mat3 get_mat3(const Ctx& c, const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence() || n.size() != 3) c.fail(key, "expected 3 rows of 3 numbers [[..], [..], [..]]");
  Mat3 m;
  for (std::size_t i = 0; i < 3; ++i) m.row(static_cast<int>(i)) = get_vec3(c, n[i], key).transpose();
  return m;
}

std::string get_string(const Ctx& c, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) c.fail(key, "expected a string");
  try {
    return n.as<std::string>();
  } catch (const YAML::Exception&) {
    c.fail(key, "expected a string");
  }
}

bool get_bool(const Ctx& c, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) c.fail(key, "expected true or false");
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    c.fail(key, "expected true or false, got '" + n.Scalar() + "'");
  }
}

Mat3 rpy_rotation(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

/// {position: [..], rpy: [..]} (both optional) as a rigid transform.
Eigen::Isometry3d get_pose(const Ctx& c, const YAML::Node& n, const std::string& key,
                           std::initializer_list<const char*> extra = {}) {
  std::vector<const char*> allowed{"position", "rpy"};
  allowed.insert(allowed.end(), extra.begin(), extra.end());
  if (!n.IsMap()) c.fail(key, "expected a mapping with position and rpy");
  for (const auto& kv : n) {
    const std::string k = key_text(c, kv.first, key);
    bool ok = false;
    for (const char* a : allowed) ok = ok || k == a;
    if (!ok) c.fail(key + "." + k, "unknown key");
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (n["position"]) T.translation() = get_vec3(c, n["position"], key + ".position");
  if (n["rpy"]) T.linear() = rpy_rotation(get_vec3(c, n["rpy"], key + ".rpy"));
  return T;
}

void parse_ball(const Ctx& c, const YAML::Node& n, const std::string& key, ball::BallParams& b, bool scales) {
  if (scales)
    check_keys(c, n, key, {"mass", "radius", "air_density", "drag_coefficient", "magnus_coefficient", "inertia_ratio",
                           "drag_scale", "lift_scale"});
  else
    check_keys(c, n, key, {"mass", "radius", "air_density", "drag_coefficient", "magnus_coefficient", "inertia_ratio"});
  auto opt = [&](const char* k, double& v) {
    if (n[k]) v = get_double(c, n[k], key + "." + k);
  };
  opt("mass", b.mass);
  opt("radius", b.radius);
  opt("air_density", b.air_density);
  opt("drag_coefficient", b.drag_coefficient);
  opt("magnus_coefficient", b.magnus_coefficient);
  opt("inertia_ratio", b.inertia_ratio);
  if (scales) {
    if (n["drag_scale"]) b.drag_coefficient *= get_double(c, n["drag_scale"], key + ".drag_scale");
    if (n["lift_scale"]) b.magnus_coefficient *= get_double(c, n["lift_scale"], key + ".lift_scale");
  }
}

void parse_rebound(const Ctx& c, const YAML::Node& n, const std::string& key, ReboundSpec& r) {
  check_keys(c, n, key, {"k_p", "restitution", "Avv", "Avw", "Awv", "Aww"});
  if (n["k_p"]) r.k_p = get_double(c, n["k_p"], key + ".k_p");
  if (n["restitution"]) r.restitution = get_double(c, n["restitution"], key + ".restitution");
  const bool any = n["Avv"] || n["Avw"] || n["Awv"] || n["Aww"];
  if (any) {
    if (!(n["Avv"] && n["Avw"] && n["Awv"] && n["Aww"])) c.fail(key, "matrices need all four of Avv, Avw, Awv, Aww");
    if (n["k_p"] || n["restitution"]) c.fail(key, "give either k_p/restitution or the four matrices, not both");
    r.matrices = true;
    r.Avv = get_mat3(c, n["Avv"], key + ".Avv");
    r.Avw = get_mat3(c, n["Avw"], key + ".Avw");
    r.Awv = get_mat3(c, n["Awv"], key + ".Awv");
    r.Aww = get_mat3(c, n["Aww"], key + ".Aww");
  }
}

template <typename E>
E get_enum(const Ctx& c, const YAML::Node& n, const std::string& key, std::initializer_list<std::pair<const char*, E>> values) {
  const std::string v = get_string(c, n, key);
  std::string list;
  for (const auto& p : values) {
    if (v == p.first) return p.second;
    list += std::string(list.empty() ? "" : ", ") + p.first;
  }
  c.fail(key, "'" + v + "': expected one of " + list);
}

void parse_robot(const Ctx& c, const YAML::Node& n, Scenario& s) {
  check_keys(c, n, "robot", {"urdf", "parts", "position", "rpy", "paddles", "gaze", "locked_joints", "initial_guess",
                             "paddle_radius", "clik", "interpolation", "reference_lead", "gaze_on_ball",
                             "gaze_rest_offset"});
  robot::JugglingRobotDescription& d = s.robot;
  d.parts.clear();
  if (n["urdf"] && n["parts"]) c.fail("robot", "give either urdf or parts, not both");
  if (n["urdf"]) {
    robot::RobotPart part;
    part.urdf_path = c.path(get_string(c, n["urdf"], "robot.urdf"));
    YAML::Node pose(YAML::NodeType::Map);
    if (n["position"]) pose["position"] = n["position"];
    if (n["rpy"]) pose["rpy"] = n["rpy"];
    part.world_T_root = get_pose(c, pose, "robot");
    d.parts.push_back(part);
  } else if (n["parts"]) {
    if (n["position"] || n["rpy"]) c.fail("robot", "with parts, each part has its own position and rpy");
    if (!n["parts"].IsSequence() || n["parts"].size() == 0) c.fail("robot.parts", "expected a list of {urdf, prefix, position, rpy}");
    for (std::size_t i = 0; i < n["parts"].size(); ++i) {
      const YAML::Node p = n["parts"][i];
      const std::string key = "robot.parts[" + std::to_string(i) + "]";
      check_keys(c, p, key, {"urdf", "prefix", "position", "rpy"});
      if (!p["urdf"]) c.fail(key, "missing urdf");
      robot::RobotPart part;
      part.urdf_path = c.path(get_string(c, p["urdf"], key + ".urdf"));
      if (p["prefix"]) part.prefix = get_string(c, p["prefix"], key + ".prefix");
      YAML::Node pose(YAML::NodeType::Map);
      if (p["position"]) pose["position"] = p["position"];
      if (p["rpy"]) pose["rpy"] = p["rpy"];
      part.world_T_root = get_pose(c, pose, key);
      d.parts.push_back(part);
    }
  } else {
    c.fail("robot", "missing urdf (or parts): the robot file, relative to the scenario file");
  }
  if (!n["paddles"]) c.fail("robot.paddles", "missing: the two paddle frames (right, left)");
  check_keys(c, n["paddles"], "robot.paddles", {"right", "left"});
  const char* names[2] = {"right", "left"};
  for (int k = 0; k < 2; ++k) {
    const YAML::Node p = n["paddles"][names[k]];
    const std::string key = std::string("robot.paddles.") + names[k];
    if (!p) c.fail(key, "missing");
    check_keys(c, p, key, {"frame", "link", "position", "rpy"});
    if (!p["frame"]) c.fail(key, "missing frame (the paddle's frame name)");
    robot::PaddleMount& m = d.paddles[static_cast<std::size_t>(k)];
    m.frame = get_string(c, p["frame"], key + ".frame");
    if (p["link"]) {
      m.link = get_string(c, p["link"], key + ".link");
      YAML::Node pose(YAML::NodeType::Map);
      if (p["position"]) pose["position"] = p["position"];
      if (p["rpy"]) pose["rpy"] = p["rpy"];
      m.link_T_paddle = get_pose(c, pose, key);
    } else if (p["position"] || p["rpy"]) {
      c.fail(key, "position/rpy attach a new frame to a link: give the link too");
    }
  }
  if (const YAML::Node g = n["gaze"]) {
    check_keys(c, g, "robot.gaze", {"frame", "axis"});
    if (!g["frame"]) c.fail("robot.gaze", "missing frame");
    d.gaze_frame = get_string(c, g["frame"], "robot.gaze.frame");
    if (g["axis"]) d.gaze_axis = get_vec3(c, g["axis"], "robot.gaze.axis");
  }
  if (const YAML::Node l = n["locked_joints"]) {
    if (!l.IsSequence()) c.fail("robot.locked_joints", "expected a list of joint names");
    for (std::size_t i = 0; i < l.size(); ++i) d.locked_joints.push_back(get_string(c, l[i], "robot.locked_joints"));
  }
  if (const YAML::Node g = n["initial_guess"]) {
    if (!g.IsMap()) c.fail("robot.initial_guess", "expected a mapping joint: value");
    for (const auto& kv : g) {
      const std::string j = key_text(c, kv.first, "robot.initial_guess");
      d.initial_guess.emplace_back(j, get_double(c, kv.second, "robot.initial_guess." + j));
    }
  }
  if (n["paddle_radius"]) d.paddle_radius = get_double(c, n["paddle_radius"], "robot.paddle_radius");
  if (n["gaze_rest_offset"]) d.gaze_rest_offset = get_vec3(c, n["gaze_rest_offset"], "robot.gaze_rest_offset");
  if (const YAML::Node k = n["clik"]) {
    check_keys(c, k, "robot.clik", {"gain_position", "gain_orientation", "velocity_limit_fraction", "null_space_gain",
                                    "damping", "singular_threshold", "respect_velocity_limits", "limit_buffer",
                                    "gaze_gain", "respect_position_limits", "max_saturations"});
    robot::ClikOptions& o = d.clik;
    auto opt = [&](const char* key, double& v) {
      if (k[key]) v = get_double(c, k[key], std::string("robot.clik.") + key);
    };
    opt("gain_position", o.gain_position);
    opt("gain_orientation", o.gain_orientation);
    opt("velocity_limit_fraction", o.velocity_limit_fraction);
    opt("null_space_gain", o.null_space_gain);
    opt("damping", o.damping);
    opt("singular_threshold", o.singular_threshold);
    opt("limit_buffer", o.limit_buffer);
    opt("gaze_gain", o.gaze_gain);
    if (k["respect_velocity_limits"])
      o.respect_velocity_limits = get_bool(c, k["respect_velocity_limits"], "robot.clik.respect_velocity_limits");
    if (k["respect_position_limits"])
      o.respect_position_limits = get_bool(c, k["respect_position_limits"], "robot.clik.respect_position_limits");
    if (k["max_saturations"])
      o.max_saturations = get_int(c, k["max_saturations"], "robot.clik.max_saturations", "expected an integer in [0, 32]");
  }
  if (n["interpolation"])
    s.robot_paddles.interpolation = get_enum<JointInterpolation>(
        c, n["interpolation"], "robot.interpolation",
        {{"cubic", JointInterpolation::kCubic}, {"linear", JointInterpolation::kLinear}});
  if (n["reference_lead"]) s.robot_paddles.reference_lead = get_double(c, n["reference_lead"], "robot.reference_lead");
  if (n["gaze_on_ball"]) s.robot_paddles.gaze = get_bool(c, n["gaze_on_ball"], "robot.gaze_on_ball");
}

// ---- patterns, timing and limits (docs/timing.md) -------------------------------------
int get_hand(const Ctx& c, const YAML::Node& n, const std::string& key) {
  return get_enum<int>(c, n, key, {{"right", juggling::kRight}, {"left", juggling::kLeft}, {"any", juggling::kAnyPaddle}});
}

/// interval: 0.5 (fixed) | [min, max] | free | {min, max, desired} | {desired} (free with a tempo)
void parse_throw_interval(const Ctx& c, const YAML::Node& n, const std::string& key, juggling::Throw& t) {
  const double inf = std::numeric_limits<double>::infinity();
  if (n.IsScalar() && n.Scalar() == "free") {
    t.interval_min = 0.0;
    t.interval_max = inf;
  } else if (n.IsScalar()) {
    t.interval = get_double(c, n, key);
  } else if (n.IsSequence()) {
    if (n.size() != 2) c.fail(key, "expected an interval, [min, max], free or {min, max, desired}");
    t.interval_min = get_double(c, n[0], key);
    t.interval_max = get_double(c, n[1], key);
  } else if (n.IsMap()) {
    check_keys(c, n, key, {"min", "max", "desired"});
    if (n["min"].IsDefined() != n["max"].IsDefined()) c.fail(key, "give both min and max (or neither: free)");
    t.interval_min = n["min"] ? get_double(c, n["min"], key + ".min") : 0.0;
    t.interval_max = n["max"] ? get_double(c, n["max"], key + ".max") : inf;
    if (n["desired"]) t.interval = get_double(c, n["desired"], key + ".desired");
  } else {
    c.fail(key, "expected an interval, [min, max], free or {min, max, desired}");
  }
}

void parse_pattern(const Ctx& c, const YAML::Node& n, juggling::Pattern& p) {
  check_keys(c, n, "pattern", {"name", "first_interval", "first_target", "impacts", "cycle", "throws"});
  if (n["name"]) p.name = get_string(c, n["name"], "pattern.name");
  if (n["first_interval"]) p.first_interval = get_double(c, n["first_interval"], "pattern.first_interval");
  if (n["first_target"]) p.first_target = get_vec3(c, n["first_target"], "pattern.first_target");
  if (const YAML::Node i = n["impacts"]) {
    if (i.IsScalar() && i.Scalar() == "until_stopped") p.impacts = juggling::kUntilStopped;
    else p.impacts = get_int(c, i, "pattern.impacts", "expected an impact count >= 0 or until_stopped");
    if (p.impacts < 0) c.fail("pattern.impacts", "expected an impact count >= 0 or until_stopped");
  }
  if (n["cycle"]) p.cycle = get_int(c, n["cycle"], "pattern.cycle", "expected a count of throws");
  const YAML::Node th = n["throws"];
  if (!th || !th.IsSequence() || th.size() == 0) c.fail("pattern.throws", "expected a list of throws {hand, target, apex, interval}");
  for (std::size_t i = 0; i < th.size(); ++i) {
    const std::string key = "pattern.throws[" + std::to_string(i) + "]";
    const YAML::Node t = th[i];
    check_keys(c, t, key, {"hand", "target", "apex", "interval"});
    juggling::Throw w;
    if (t["hand"]) w.hand = get_hand(c, t["hand"], key + ".hand");
    if (t["target"]) {
      w.has_target = true;
      w.target = get_vec3(c, t["target"], key + ".target");
    }
    if (t["apex"]) w.apex = get_double(c, t["apex"], key + ".apex");
    if (t["interval"]) parse_throw_interval(c, t["interval"], key + ".interval", w);
    else if (t["apex"]) w.interval_min = 0.0, w.interval_max = std::numeric_limits<double>::infinity();  // free
    else c.fail(key, "missing interval (a fixed interval, [min, max], free or {min, max, desired}) or apex");
    p.throws.push_back(w);
  }
}

void parse_timing(const Ctx& c, const YAML::Node& n, TimingSpec& t) {
  check_keys(c, n, "timing", {"mode", "cost", "weights", "range", "tempo_scale", "acceleration_scale", "speed_fraction",
                              "acceleration_fraction", "position_margin", "max_evaluations", "scan", "tolerance",
                              "lookahead", "paddle_samples", "check", "on_infeasible", "preview"});
  juggling::TimingOptions& o = t.options;
  juggling::IntervalChoiceOptions& ch = o.choice;
  if (n["mode"])
    o.mode = get_enum<juggling::IntervalMode>(c, n["mode"], "timing.mode",
                                              {{"fixed", juggling::IntervalMode::kFixed},
                                               {"chosen", juggling::IntervalMode::kChosen}});
  if (n["cost"])
    ch.cost = get_enum<juggling::IntervalCost>(c, n["cost"], "timing.cost",
                                               {{"paddle_acceleration", juggling::IntervalCost::kPaddleAcceleration},
                                                {"joint_speed", juggling::IntervalCost::kJointSpeed},
                                                {"position_margin", juggling::IntervalCost::kPositionMargin},
                                                {"tempo", juggling::IntervalCost::kTempo},
                                                {"weighted", juggling::IntervalCost::kWeighted}});
  if (const YAML::Node w = n["weights"]) {
    check_keys(c, w, "timing.weights", {"acceleration", "joint_speed", "position_margin", "tempo"});
    if (w["acceleration"]) ch.weight_acceleration = get_double(c, w["acceleration"], "timing.weights.acceleration");
    if (w["joint_speed"]) ch.weight_speed = get_double(c, w["joint_speed"], "timing.weights.joint_speed");
    if (w["position_margin"]) ch.weight_margin = get_double(c, w["position_margin"], "timing.weights.position_margin");
    if (w["tempo"]) ch.weight_tempo = get_double(c, w["tempo"], "timing.weights.tempo");
  }
  if (const YAML::Node r = n["range"]) {
    if (!r.IsSequence() || r.size() != 2) c.fail("timing.range", "expected [dt_min, dt_max] in seconds");
    o.dt_min = get_double(c, r[0], "timing.range");
    o.dt_max = get_double(c, r[1], "timing.range");
  }
  auto opt = [&](const char* key, double& v) {
    if (n[key]) v = get_double(c, n[key], std::string("timing.") + key);
  };
  opt("tempo_scale", ch.tempo_scale);
  opt("acceleration_scale", ch.acceleration_scale);
  opt("speed_fraction", ch.speed_fraction);
  opt("acceleration_fraction", ch.acceleration_fraction);
  opt("position_margin", ch.min_position_margin);
  opt("tolerance", ch.tolerance);
  if (n["max_evaluations"])
    ch.max_evaluations = get_int(c, n["max_evaluations"], "timing.max_evaluations", "expected an integer in [1, 200]");
  if (n["scan"]) ch.scan = get_int(c, n["scan"], "timing.scan", "expected an integer >= 1");
  if (n["paddle_samples"])
    o.paddle_samples = get_int(c, n["paddle_samples"], "timing.paddle_samples", "expected an integer in [1, 64]");
  if (n["lookahead"]) o.lookahead = get_bool(c, n["lookahead"], "timing.lookahead");
  if (n["check"]) {
    t.check = get_bool(c, n["check"], "timing.check");
    t.check_required = t.check;
  }
  if (n["on_infeasible"])
    o.on_infeasible = get_enum<juggling::InfeasiblePlan>(
        c, n["on_infeasible"], "timing.on_infeasible",
        {{"report", juggling::InfeasiblePlan::kReport}, {"refuse", juggling::InfeasiblePlan::kRefuse}});
  if (const YAML::Node p = n["preview"]) {
    check_keys(c, p, "timing.preview", {"samples", "iterations", "anchor_iterations", "reach_tolerance", "damping"});
    robot::FeasibilityOptions& f = t.preview;
    if (p["samples"]) f.samples = get_int(c, p["samples"], "timing.preview.samples", "expected an integer in [1, 64]");
    if (p["iterations"])
      f.iterations = get_int(c, p["iterations"], "timing.preview.iterations", "expected an integer in [1, 10]");
    if (p["anchor_iterations"])
      f.anchor_iterations = get_int(c, p["anchor_iterations"], "timing.preview.anchor_iterations",
                                    "expected an integer in [1, 1000]");
    if (p["reach_tolerance"]) f.reach_tolerance = get_double(c, p["reach_tolerance"], "timing.preview.reach_tolerance");
    if (p["damping"]) f.damping = get_double(c, p["damping"], "timing.preview.damping");
  }
}

void parse_limits(const Ctx& c, const YAML::Node& n, TimingSpec& t) {
  check_keys(c, n, "limits", {"velocity_fraction", "velocity", "position", "acceleration", "paddle_speed",
                              "paddle_acceleration"});
  robot::LimitOverrides& l = t.limits;
  if (n["velocity_fraction"]) l.velocity_fraction = get_double(c, n["velocity_fraction"], "limits.velocity_fraction");
  auto per_joint = [&](const YAML::Node& m, const std::string& key, std::vector<std::pair<std::string, double>>& out) {
    if (!m.IsMap()) c.fail(key, "expected a mapping joint: value");
    for (const auto& kv : m) {
      const std::string j = key_text(c, kv.first, key);
      out.emplace_back(j, get_double(c, kv.second, key + "." + j));
    }
  };
  if (n["velocity"]) per_joint(n["velocity"], "limits.velocity", l.velocity);
  if (const YAML::Node p = n["position"]) {
    if (!p.IsMap()) c.fail("limits.position", "expected a mapping joint: [lower, upper]");
    for (const auto& kv : p) {
      const std::string j = key_text(c, kv.first, "limits.position");
      const std::string key = "limits.position." + j;
      if (!kv.second.IsSequence() || kv.second.size() != 2) c.fail(key, "expected [lower, upper]");
      l.position.emplace_back(j, std::make_pair(get_double(c, kv.second[0], key), get_double(c, kv.second[1], key)));
    }
  }
  if (const YAML::Node a = n["acceleration"]) {
    if (a.IsMap()) per_joint(a, "limits.acceleration", l.joint_acceleration);
    else l.acceleration = get_double(c, a, "limits.acceleration");
  }
  if (n["paddle_speed"]) t.options.choice.max_paddle_speed = get_double(c, n["paddle_speed"], "limits.paddle_speed");
  if (n["paddle_acceleration"])
    t.options.choice.max_paddle_acceleration = get_double(c, n["paddle_acceleration"], "limits.paddle_acceleration");
}

// ---- perception (issue 12, docs/perception.md): sensor: {kind: camera, ...} ---------------
std::uint64_t get_seed(const Ctx& c, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar() || n.Scalar().rfind('-', 0) == 0) c.fail(key, "expected a non-negative integer");
  try {
    return n.as<std::uint64_t>();
  } catch (const YAML::Exception&) {
    c.fail(key, "expected a non-negative integer, got '" + n.Scalar() + "'");
  }
}

// `sensor.identification` (docs/identification.md): the online identification's options.
void parse_identification(const Ctx& c, const YAML::Node& n, estimation::IdentificationOptions& o) {
  const std::string at = "sensor.identification";
  if (n.IsScalar()) {  // identification: true / false
    o.enabled = get_bool(c, n, at);
    return;
  }
  check_keys(c, n, at.c_str(),
             {"enabled", "update_model", "window_flights", "window_impacts", "min_flights", "min_impacts",
              "max_relative_sd", "max_change", "drag_bounds", "lift_bounds", "restitution_bounds",
              "tangential_bounds", "min_flight_frames", "impact_margin", "loss_scale", "max_step"});
  o.enabled = true;
  if (n["enabled"]) o.enabled = get_bool(c, n["enabled"], at + ".enabled");
  if (n["update_model"]) o.update_model = get_bool(c, n["update_model"], at + ".update_model");
  for (const auto& [k, v] : {std::pair<const char*, int*>{"window_flights", &o.window_flights},
                             {"window_impacts", &o.window_impacts},
                             {"min_flights", &o.min_flights},
                             {"min_impacts", &o.min_impacts},
                             {"min_flight_frames", &o.min_flight_frames}})
    if (n[k]) *v = get_int(c, n[k], at + "." + k, "expected an integer");
  for (const auto& [k, v] : {std::pair<const char*, double*>{"max_relative_sd", &o.max_relative_sd},
                             {"max_change", &o.max_change},
                             {"impact_margin", &o.impact_margin},
                             {"loss_scale", &o.loss_scale},
                             {"max_step", &o.max_step}})
    if (n[k]) *v = get_double(c, n[k], at + "." + k);
  for (const auto& [k, v] : {std::pair<const char*, std::array<double, 2>*>{"drag_bounds", &o.drag_bounds},
                             {"lift_bounds", &o.lift_bounds},
                             {"restitution_bounds", &o.restitution_bounds},
                             {"tangential_bounds", &o.tangential_bounds}})
    if (const YAML::Node b = n[k]) {
      if (!b.IsSequence() || b.size() != 2) c.fail(at + "." + k, "expected [lo, hi]");
      *v = {get_double(c, b[0], at + "." + k), get_double(c, b[1], at + "." + k)};
    }
}

void parse_camera_sensor(const Ctx& c, const YAML::Node& n, CameraSensorOptions& o) {
  check_keys(c, n, "sensor",
             {"kind", "frame_rate", "latency", "noise_sigma", "drop_probability", "burst_probability",
              "mean_burst_length", "outlier_probability", "outlier_radius", "occlusion_distance",
              "occlude_line_of_sight", "field_of_view", "fov", "pose", "seed", "replan", "replan_period",
              "plan_delay", "spin_prior_sigma", "impact_window", "estimator", "identification"});
  CameraOptions& cam = o.camera;
  auto num = [&](const char* k, double& v) {
    if (n[k]) v = get_double(c, n[k], std::string("sensor.") + k);
  };
  num("frame_rate", cam.frame_rate);
  num("latency", cam.latency);
  if (const YAML::Node ns = n["noise_sigma"]) {
    if (ns.IsSequence()) cam.noise_sigma = get_vec3(c, ns, "sensor.noise_sigma");
    else cam.noise_sigma = Vec3::Constant(get_double(c, ns, "sensor.noise_sigma"));
  }
  num("drop_probability", cam.drop_probability);
  num("burst_probability", cam.burst_probability);
  num("mean_burst_length", cam.mean_burst_length);
  num("outlier_probability", cam.outlier_probability);
  num("outlier_radius", cam.outlier_radius);
  num("occlusion_distance", cam.occlusion_distance);
  if (n["occlude_line_of_sight"])
    cam.occlude_line_of_sight = get_bool(c, n["occlude_line_of_sight"], "sensor.occlude_line_of_sight");
  if (n["field_of_view"])
    cam.field_of_view = get_enum<FieldOfView>(
        c, n["field_of_view"], "sensor.field_of_view",
        {{"none", FieldOfView::kNone}, {"rectangular", FieldOfView::kRectangular}, {"cone", FieldOfView::kCone}});
  if (const YAML::Node f = n["fov"]) {
    if (cam.field_of_view == FieldOfView::kRectangular) {
      if (!f.IsSequence() || f.size() != 2) c.fail("sensor.fov", "expected [horizontal, vertical] full angles (rad)");
      cam.fov_horizontal = get_double(c, f[0], "sensor.fov");
      cam.fov_vertical = get_double(c, f[1], "sensor.fov");
    } else if (cam.field_of_view == FieldOfView::kCone) {
      cam.fov_cone = get_double(c, f, "sensor.fov");
    } else {
      c.fail("sensor.fov", "needs field_of_view: rectangular ([h, v]) or cone (an angle)");
    }
  }
  if (n["pose"]) cam.world_T_camera = get_pose(c, n["pose"], "sensor.pose");
  if (n["seed"]) cam.seed = get_seed(c, n["seed"], "sensor.seed");
  if (n["replan"]) o.replan = get_bool(c, n["replan"], "sensor.replan");
  num("replan_period", o.replan_period);
  num("plan_delay", o.plan_delay);
  num("spin_prior_sigma", o.spin_prior_sigma);
  num("impact_window", o.impact_window);
  if (n["identification"]) parse_identification(c, n["identification"], o.identification);
  if (const YAML::Node e = n["estimator"]) {
    check_keys(c, e, "sensor.estimator",
               {"max_frames", "min_frames", "max_step", "loss", "loss_scale", "gate", "break_frames",
                "break_probability", "covariance_scaling", "scale_prior_dof", "max_iterations", "update_tolerance",
                "spin_prior_sigma"});
    estimation::EstimatorOptions& eo = o.estimator;
    auto enumber = [&](const char* k, double& v) {
      if (e[k]) v = get_double(c, e[k], std::string("sensor.estimator.") + k);
    };
    auto integer = [&](const char* k, int& v) {
      if (e[k]) v = get_int(c, e[k], std::string("sensor.estimator.") + k, "expected an integer");
    };
    integer("max_frames", eo.max_frames);
    integer("min_frames", eo.min_frames);
    enumber("max_step", eo.max_step);
    if (e["loss"])
      eo.loss = get_enum<estimation::RobustLossKind>(c, e["loss"], "sensor.estimator.loss",
                                                     {{"huber", estimation::RobustLossKind::kHuber},
                                                      {"cauchy", estimation::RobustLossKind::kCauchy},
                                                      {"none", estimation::RobustLossKind::kTrivial}});
    enumber("loss_scale", eo.loss_scale);
    enumber("gate", eo.gate);
    integer("break_frames", eo.break_frames);
    enumber("break_probability", eo.break_probability);
    if (e["covariance_scaling"])
      eo.covariance_scaling = get_enum<estimation::CovarianceScaling>(
          c, e["covariance_scaling"], "sensor.estimator.covariance_scaling",
          {{"fit", estimation::CovarianceScaling::kFit},
           {"model", estimation::CovarianceScaling::kModel},
           {"fit_at_least_model", estimation::CovarianceScaling::kFitAtLeastModel}});
    enumber("scale_prior_dof", eo.scale_prior_dof);
    integer("max_iterations", eo.max_iterations);
    enumber("update_tolerance", eo.update_tolerance);
    if (e["spin_prior_sigma"]) {
      const double sd = get_double(c, e["spin_prior_sigma"], "sensor.estimator.spin_prior_sigma");
      if (!(std::isfinite(sd) && sd > 0 && sd <= 1000))
        c.fail("sensor.estimator.spin_prior_sigma", "expected a standard deviation in (0, 1000] rad/s");
      eo.default_spin_prior.covariance = Mat3::Identity() * (sd * sd);
    }
  }
}
// -------------------------------------------------------------------------------------------

Scenario parse(const Ctx& c, const YAML::Node& root) {
  check_keys(c, root, "", {"name", "ball", "schedule", "pattern", "timing", "limits", "rest", "planner", "world",
                           "paddles", "robot", "sensor", "simulator", "envelope", "output"});
  Scenario s;
  if (root["name"]) s.name = get_string(c, root["name"], "name");

  const YAML::Node b = root["ball"];
  if (!b) c.fail("ball", "missing (expected position and velocity)");
  check_keys(c, b, "ball", {"position", "velocity", "spin"});
  if (!b["position"] || !b["velocity"]) c.fail("ball", "expected position and velocity");
  s.initial.p = get_vec3(c, b["position"], "ball.position");
  s.initial.v = get_vec3(c, b["velocity"], "ball.velocity");
  if (b["spin"]) s.initial.w = get_vec3(c, b["spin"], "ball.spin");

  if (root["schedule"] && root["pattern"]) c.fail("pattern", "give either a schedule or a pattern, not both");
  if (const YAML::Node pn = root["pattern"]) {
    auto pattern = std::make_shared<juggling::Pattern>();
    parse_pattern(c, pn, *pattern);
    s.loop.schedule.pattern = pattern;
    s.timing.enabled = true;
  }
  if (const YAML::Node tn = root["timing"]) {
    parse_timing(c, tn, s.timing);
    s.timing.enabled = true;
  }
  if (const YAML::Node ln = root["limits"]) {
    parse_limits(c, ln, s.timing);
    s.timing.enabled = true;
  }
  const YAML::Node sch = root["schedule"];
  if (!sch && !root["pattern"]) c.fail("schedule", "missing (expected intervals, or a pattern)");
  if (sch) {
    check_keys(c, sch, "schedule", {"intervals", "repeat", "rule", "first_target", "targets", "timing"});
    juggling::Schedule& S = s.loop.schedule;
    if (!sch["intervals"] || !sch["intervals"].IsSequence() || sch["intervals"].size() == 0)
      c.fail("schedule.intervals", "expected a list of intervals in seconds");
    S.intervals.clear();
    for (const auto& x : sch["intervals"]) S.intervals.push_back(get_double(c, x, "schedule.intervals"));
    if (sch["repeat"]) {
      const int n = get_int(c, sch["repeat"], "schedule.repeat", "expected an impact count >= 1");
      if (n < 1 || n > 10000000) c.fail("schedule.repeat", "expected an impact count in [1, 1e7]");
      while (static_cast<int>(S.intervals.size()) < n) S.intervals.push_back(S.intervals.back());
    }
    if (sch["rule"])
      S.rule = get_enum<juggling::TargetRule>(
          c, sch["rule"], "schedule.rule",
          {{"previous_impact", juggling::TargetRule::kPreviousImpact}, {"explicit", juggling::TargetRule::kExplicit}});
    if (sch["first_target"]) S.first_target = get_vec3(c, sch["first_target"], "schedule.first_target");
    if (sch["targets"]) {
      if (!sch["targets"].IsSequence()) c.fail("schedule.targets", "expected a list of [x, y, z]");
      for (const auto& x : sch["targets"]) S.targets.push_back(get_vec3(c, x, "schedule.targets"));
    }
    if (sch["timing"])
      S.timing = get_enum<juggling::TimingMode>(
          c, sch["timing"], "schedule.timing",
          {{"consistent", juggling::TimingMode::kConsistent}, {"paper", juggling::TimingMode::kPaper}});
  }  // schedule

  if (const YAML::Node rest = root["rest"]) {
    check_keys(c, rest, "rest", {"right", "left"});
    const char* names[2] = {"right", "left"};
    for (int k = 0; k < 2; ++k) {
      const YAML::Node p = rest[names[k]];
      if (!p) continue;
      const Eigen::Isometry3d T = get_pose(c, p, std::string("rest.") + names[k]);
      auto& st = s.loop.rest[static_cast<std::size_t>(k)];
      if (p["position"]) st.position = T.translation();
      if (p["rpy"]) st.rotation = T.linear();
    }
  }

  if (const YAML::Node pl = root["planner"]) {
    check_keys(c, pl, "planner", {"ball", "rebound", "impact", "commit_time"});
    if (pl["ball"]) parse_ball(c, pl["ball"], "planner.ball", s.planner.ball, false);
    if (pl["rebound"]) parse_rebound(c, pl["rebound"], "planner.rebound", s.planner.rebound);
    if (const YAML::Node im = pl["impact"]) {
      check_keys(c, im, "planner.impact", {"prediction", "orientation", "placement", "initial_guess"});
      batting::ImpactOptions& o = s.planner.impact;
      if (im["prediction"])
        o.prediction = get_enum<batting::PredictionMethod>(
            c, im["prediction"], "planner.impact.prediction",
            {{"least_squares", batting::PredictionMethod::kLeastSquares}, {"forward", batting::PredictionMethod::kForward}});
      if (im["orientation"])
        o.orientation = get_enum<batting::OrientationRule>(
            c, im["orientation"], "planner.impact.orientation",
            {{"spin_target", batting::OrientationRule::kSpinTarget},
             {"normal_velocity", batting::OrientationRule::kNormalVelocity},
             {"minimum_speed", batting::OrientationRule::kMinimumSpeed}});
      if (im["placement"])
        o.placement = get_enum<batting::PaddlePlacement>(
            c, im["placement"], "planner.impact.placement",
            {{"surface", batting::PaddlePlacement::kSurfaceContact}, {"ball_centre", batting::PaddlePlacement::kBallCentre}});
      if (im["initial_guess"])
        o.initial_guess = get_enum<batting::InitialGuess>(
            c, im["initial_guess"], "planner.impact.initial_guess",
            {{"linear_drag", batting::InitialGuess::kLinearDrag}, {"drag_free", batting::InitialGuess::kDragFree}});
    }
    if (pl["commit_time"]) s.loop.commit_time = get_double(c, pl["commit_time"], "planner.commit_time");
  }

  if (root["paddles"])
    s.mode = get_enum<PaddleMode>(c, root["paddles"], "paddles",
                                  {{"robot", PaddleMode::kRobot}, {"kinematic", PaddleMode::kKinematic}});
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
    check_keys(c, wn, "world", {"ball", "rebound", "paddle_radius", "paddle_offset", "paddle_delay", "floor_height"});
    if (wn["ball"]) parse_ball(c, wn["ball"], "world.ball", w.ball, true);
    if (const YAML::Node r = wn["rebound"]) {
      if (r.IsMap() && (r["right"] || r["left"])) {
        check_keys(c, r, "world.rebound", {"right", "left"});
        if (r["right"]) parse_rebound(c, r["right"], "world.rebound.right", w.rebound[0]);
        if (r["left"]) parse_rebound(c, r["left"], "world.rebound.left", w.rebound[1]);
      } else {
        parse_rebound(c, r, "world.rebound", w.rebound[0]);
        w.rebound[1] = w.rebound[0];
      }
    }
    if (const YAML::Node pr = wn["paddle_radius"]) {
      if (pr.IsSequence()) {
        if (pr.size() != 2) c.fail("world.paddle_radius", "expected a radius or [right, left]");
        w.paddle_radius = {get_double(c, pr[0], "world.paddle_radius"), get_double(c, pr[1], "world.paddle_radius")};
      } else {
        const double r = get_double(c, pr, "world.paddle_radius");
        w.paddle_radius = {r, r};
      }
    }
    if (const YAML::Node po = wn["paddle_offset"]) {
      check_keys(c, po, "world.paddle_offset", {"right", "left"});
      if (po["right"]) w.paddle_offset[0] = get_pose(c, po["right"], "world.paddle_offset.right");
      if (po["left"]) w.paddle_offset[1] = get_pose(c, po["left"], "world.paddle_offset.left");
    }
    if (wn["paddle_delay"]) w.paddle_delay = get_double(c, wn["paddle_delay"], "world.paddle_delay");
    if (wn["floor_height"]) w.floor_height = get_double(c, wn["floor_height"], "world.floor_height");
  }

  // perception (issue 12): a camera sensor
  // (A default-constructed YAML::Node is a defined null node: test for the key itself.)
  if (root["sensor"] && root["sensor"].IsMap() && root["sensor"]["kind"])
    s.camera_sensor = get_enum<bool>(c, root["sensor"]["kind"], "sensor.kind", {{"state", false}, {"camera", true}});
  if (s.camera_sensor) parse_camera_sensor(c, root["sensor"], s.camera);
  else if (const YAML::Node sen = root["sensor"]) {
    check_keys(c, sen, "sensor", {"kind", "position_sigma", "velocity_sigma", "latency", "seed"});
    if (sen["position_sigma"]) s.sensor.position_sigma = get_double(c, sen["position_sigma"], "sensor.position_sigma");
    if (sen["velocity_sigma"]) s.sensor.velocity_sigma = get_double(c, sen["velocity_sigma"], "sensor.velocity_sigma");
    if (sen["latency"]) s.sensor.latency = get_double(c, sen["latency"], "sensor.latency");
    if (sen["seed"]) {
      if (!sen["seed"].IsScalar() || sen["seed"].Scalar().rfind('-', 0) == 0)
        c.fail("sensor.seed", "expected a non-negative integer");
      try {
        s.sensor.seed = sen["seed"].as<std::uint64_t>();
      } catch (const YAML::Exception&) {
        c.fail("sensor.seed", "expected a non-negative integer, got '" + sen["seed"].Scalar() + "'");
      }
    }
  }
  if (const YAML::Node sim = root["simulator"]) {
    check_keys(c, sim, "simulator", {"dt", "miss_window", "time_margin", "log_every", "keep_impacts", "max_impacts"});
    if (sim["dt"]) s.options.dt = get_double(c, sim["dt"], "simulator.dt");
    if (sim["miss_window"]) s.options.miss_window = get_double(c, sim["miss_window"], "simulator.miss_window");
    if (sim["time_margin"]) s.options.time_margin = get_double(c, sim["time_margin"], "simulator.time_margin");
    if (sim["log_every"]) s.options.log_every = get_int(c, sim["log_every"], "simulator.log_every", "expected an integer >= 0");
    if (sim["keep_impacts"])
      s.options.keep_impacts = get_int(c, sim["keep_impacts"], "simulator.keep_impacts", "expected an integer >= 0");
    if (sim["max_impacts"])
      s.options.max_impacts = get_int(c, sim["max_impacts"], "simulator.max_impacts", "expected an integer >= 0");
  }
  if (const YAML::Node e = root["envelope"]) {
    check_keys(c, e, "envelope", {"tracking_error", "timing_error", "target_error"});
    if (e["tracking_error"]) s.options.envelope.tracking_error = get_double(c, e["tracking_error"], "envelope.tracking_error");
    if (e["timing_error"]) s.options.envelope.timing_error = get_double(c, e["timing_error"], "envelope.timing_error");
    if (e["target_error"]) s.options.envelope.target_error = get_double(c, e["target_error"], "envelope.target_error");
  }
  if (root["output"]) s.output_dir = get_string(c, root["output"], "output");

  // Validation names the bad field; prefix it with the file.
  try {
    s.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(c.origin + ": " + e.what());
  }
  return s;
}

}  // namespace

Scenario parse_scenario(const std::string& yaml_text, const std::string& base_dir, const std::string& origin) {
  const Ctx c{origin, base_dir};
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(origin + ": not valid YAML: " + e.what());
  }
  try {
    return parse(c, root);
  } catch (const YAML::Exception& e) {  // a conversion the helpers above did not anticipate
    throw std::runtime_error(origin + ": " + e.what());
  }
}

Scenario load_scenario(const std::string& path) {
  // A regular file (not a folder, FIFO or device), its size checked before reading.
  const std::string text = read_input_file(path, kMaxScenarioFileBytes, "scenario file");
  if (text.find('\0') != std::string::npos) throw std::runtime_error(path + ": binary data, not a YAML scenario");
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  return parse_scenario(text, base.empty() ? "." : base.string(), path);
}

}  // namespace juggler::sim
