// The scenario's schema: the tables of the options structs, the readers that check each
// value against its row, the document's limits, and the key reference (see
// src/config/scenario_schema.h and docs/scenario_keys.md).
#include "scenario_schema.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace juggler::sim::schema {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPiValue = 3.14159265358979323846;

Range closed(double lo, double hi) { return {lo, hi, false, false}; }
Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }
Range closed_open(double lo, double hi) { return {lo, hi, false, true}; }
Range open(double lo, double hi) { return {lo, hi, true, true}; }

// Common ranges (docs/scenario_keys.md states each).
const Range kWorld = closed(-100.0, 100.0);      // m: positions in the world
const Range kAngle = closed(-7.0, 7.0);          // rad: rpy (|angle| <= 7 refuses degrees)
const Range kFlight = open_closed(0.05, 5.0);    // s: a flight interval
const Range kProbability = closed(0.0, 1.0);
const Range kFraction = open_closed(0.0, 1.0);

/// At most 64 characters of a scalar, control characters escaped (docs/bad_input.md).
std::string quote(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    if (out.size() >= 64) return out + "...";
    const unsigned char u = static_cast<unsigned char>(ch);
    if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out;
}

bool has_control(const std::string& s) {
  for (const char ch : s) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (u < 0x20 || u == 0x7f) return true;
  }
  return false;
}

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

// ---- a struct's table ----------------------------------------------------------------
template <class T>
struct Field {
  const char* key;
  Type type;
  Range range;
  const char* unit;
  const char* doc;
  std::function<void(T&, const Ctx&, const YAML::Node&, const std::string&, const Key&)> set;
  std::function<bool(const T&, std::vector<double>&)> get;
  std::vector<std::pair<std::string, int>> choices;
};

template <class T>
Field<T> num(const char* key, double T::*m, Range r, const char* unit, const char* doc) {
  return {key, Type::kNumber, r, unit, doc,
          [m](T& o, const Ctx& c, const YAML::Node& n, const std::string& p, const Key& k) { o.*m = get_number(c, n, p, k); },
          [m](const T& o, std::vector<double>& out) { return out = {o.*m}, true; },
          {}};
}
template <class T>
Field<T> integer(const char* key, int T::*m, Range r, const char* unit, const char* doc) {
  return {key, Type::kInteger, r, unit, doc,
          [m](T& o, const Ctx& c, const YAML::Node& n, const std::string& p, const Key& k) { o.*m = get_int(c, n, p, k); },
          [m](const T& o, std::vector<double>& out) { return out = {static_cast<double>(o.*m)}, true; },
          {}};
}
template <class T>
Field<T> flag(const char* key, bool T::*m, const char* doc) {
  return {key, Type::kBool, {}, "", doc,
          [m](T& o, const Ctx& c, const YAML::Node& n, const std::string& p, const Key&) { o.*m = get_bool(c, n, p); },
          nullptr,
          {}};
}
template <class T>
Field<T> vec(const char* key, Vec3 T::*m, Range r, const char* unit, const char* doc) {
  return {key, Type::kVec3, r, unit, doc,
          [m](T& o, const Ctx& c, const YAML::Node& n, const std::string& p, const Key& k) { o.*m = get_vec3(c, n, p, k); },
          [m](const T& o, std::vector<double>& out) {
            const Vec3& v = o.*m;
            return out = {v.x(), v.y(), v.z()}, true;
          },
          {}};
}
template <class T>
Field<T> text(const char* key, std::string T::*m, const char* doc) {
  return {key, Type::kText, {}, "", doc,
          [m](T& o, const Ctx& c, const YAML::Node& n, const std::string& p, const Key&) { o.*m = get_string(c, n, p); },
          nullptr,
          {}};
}
template <class T, class E>
Field<T> choice(const char* key, E T::*m, std::initializer_list<std::pair<const char*, E>> names, const char* doc) {
  std::vector<std::pair<std::string, int>> ch;
  for (const auto& p : names) ch.emplace_back(p.first, static_cast<int>(p.second));
  return {key, Type::kEnum, {}, "", doc,
          [m](T& o, const Ctx& c, const YAML::Node& n, const std::string& p, const Key& k) {
            o.*m = static_cast<E>(get_choice(c, n, p, k));
          },
          nullptr,
          ch};
}

template <class T>
using At = T& (*)(Scenario&);

struct Builder {
  std::vector<Key> rows;
  std::string section, variant;

  Builder& at(const std::string& s, const std::string& v = "") {
    section = s;
    variant = v;
    return *this;
  }
  /// A row of the current section: what the reference documents of a key.
  Key row(const char* key, Type type, Range r, const char* unit, const char* doc,
          std::vector<std::pair<std::string, int>> choices) const {
    Key k;
    k.section = section;
    k.variant = variant;
    k.key = key;
    k.type = type;
    k.range = r;
    k.unit = unit;
    k.doc = doc;
    k.choices = std::move(choices);
    return k;
  }
  /// The table of a struct, bound to where the scenario holds it (read: where its
  /// effective value is read, when that differs).
  template <class T>
  Builder& bind(const std::vector<Field<T>>& table, At<T> where, At<T> read = nullptr) {
    if (!read) read = where;
    for (const Field<T>& f : table) {
      Key k = row(f.key, f.type, f.range, f.unit, f.doc, f.choices);
      const auto set = f.set;
      k.set = [set, where](const Ctx& c, const YAML::Node& n, const std::string& p, const Key& row, Scenario& s) {
        set(where(s), c, n, p, row);
      };
      if (f.get) {
        const auto get = f.get;
        k.get = [get, read](const Scenario& s, std::vector<double>& out) {
          return get(read(const_cast<Scenario&>(s)), out);  // (read only)
        };
      }
      rows.push_back(std::move(k));
    }
    return *this;
  }
  /// A key parsed by hand in scenario.cpp (a section, a list, a value of several forms).
  Builder& other(const char* key, Type type, const char* doc, Range r = {}, const char* unit = "",
                 std::function<bool(const Scenario&, std::vector<double>&)> get = nullptr,
                 std::vector<std::pair<std::string, int>> choices = {}) {
    Key k = row(key, type, r, unit, doc, std::move(choices));
    k.get = std::move(get);
    rows.push_back(std::move(k));
    return *this;
  }
};

// ---- the tables ------------------------------------------------------------------------
const std::vector<Field<ball::BallParams>>& ball_table() {
  using B = ball::BallParams;
  static const std::vector<Field<B>> t = {
      num("mass", &B::mass, open_closed(0, 10), "kg", "the ball's mass"),
      num("radius", &B::radius, open_closed(0, 1), "m", "the ball's radius"),
      num("air_density", &B::air_density, closed(0, 100), "kg/m^3", "the air's density (0: vacuum)"),
      num("drag_coefficient", &B::drag_coefficient, closed(0, 10), "", "C_D of the drag -k_d |v| v"),
      num("magnus_coefficient", &B::magnus_coefficient, closed(0, 10), "", "C_M of the Magnus force k_l (w x v)"),
      num("inertia_ratio", &B::inertia_ratio, open_closed(0, 2.0 / 3.0 + 1e-15), "",
          "I / (m r^2): 2/3 thin shell, 2/5 solid sphere"),
  };
  return t;
}

const std::vector<Field<ReboundSpec>>& rebound_table() {
  static const std::vector<Field<ReboundSpec>> t = [] {
    std::vector<Field<ReboundSpec>> f = {
        num("k_p", &ReboundSpec::k_p, closed(0, 1), "kg", "the elastic racket's tangential impulse gain"),
        num("restitution", &ReboundSpec::restitution, closed(0, 1), "", "the normal restitution e"),
    };
    // A rubber given as matrices has no (k_p, e) to scale.
    f[0].get = [](const ReboundSpec& r, std::vector<double>& out) { return !r.matrices && (out = {r.k_p}, true); };
    f[1].get = [](const ReboundSpec& r, std::vector<double>& out) { return !r.matrices && (out = {r.restitution}, true); };
    return f;
  }();
  return t;
}

const std::vector<Field<ball::BallState>>& ball_state_table() {
  using S = ball::BallState;
  static const std::vector<Field<S>> t = {
      vec("position", &S::p, kWorld, "m", "the initial ball position (required)"),
      vec("velocity", &S::v, closed(-100, 100), "m/s", "the initial ball velocity (required)"),
      vec("spin", &S::w, closed(-1e4, 1e4), "rad/s", "the initial spin"),
  };
  return t;
}

Scenario& self(Scenario& s) { return s; }
ball::BallState& initial(Scenario& s) { return s.initial; }
juggling::Schedule& schedule(Scenario& s) { return s.loop.schedule; }
juggling::JugglerConfig& loop(Scenario& s) { return s.loop; }
ball::BallParams& planner_ball(Scenario& s) { return s.planner.ball; }
ball::BallParams& world_ball(Scenario& s) { return s.world.ball; }
ReboundSpec& planner_rebound(Scenario& s) { return s.planner.rebound; }
ReboundSpec& world_rebound_right(Scenario& s) { return s.world.rebound[0]; }
ReboundSpec& world_rebound_left(Scenario& s) { return s.world.rebound[1]; }
batting::ImpactOptions& impact(Scenario& s) { return s.planner.impact; }
WorldSpec& world(Scenario& s) { return s.world; }
juggling::TimingOptions& timing_options(Scenario& s) { return s.timing.options; }
juggling::IntervalChoiceOptions& choice(Scenario& s) { return s.timing.options.choice; }
robot::FeasibilityOptions& preview(Scenario& s) { return s.timing.preview; }
robot::LimitOverrides& limits(Scenario& s) { return s.timing.limits; }
robot::JugglingRobotDescription& robot_description(Scenario& s) { return s.robot; }
RobotPaddleOptions& robot_paddles(Scenario& s) { return s.robot_paddles; }
robot::ClikOptions& clik(Scenario& s) { return s.robot.clik; }
robot::RestSolveTolerance& rest_tolerance(Scenario& s) { return s.robot.rest_tolerance; }
StateSensorOptions& state_sensor(Scenario& s) { return s.sensor; }
CameraOptions& camera(Scenario& s) { return s.camera.camera; }
CameraSensorOptions& camera_sensor(Scenario& s) { return s.camera; }
estimation::EstimatorOptions& estimator(Scenario& s) { return s.camera.estimator; }
estimation::IdentificationOptions& identification(Scenario& s) { return s.camera.identification; }
SimOptions& sim_options(Scenario& s) { return s.options; }
Envelope& envelope(Scenario& s) { return s.options.envelope; }

std::vector<Key> build() {
  Builder b;
  using T = Type;
  const Range none{};

  b.at("");
  b.bind(std::vector<Field<Scenario>>{text("name", &Scenario::name,
                                           "the RESULT line's and the output files' name (letters, digits, _ - .)")},
         &self);
  b.other("ball", T::kSection, "the initial ball state (required)")
      .other("schedule", T::kSection, "the impact intervals and targets (or a pattern)")
      .other("pattern", T::kSection, "a juggling pattern instead of a schedule (docs/timing.md)")
      .other("timing", T::kSection, "the interval choice and the feasibility check (docs/timing.md)")
      .other("limits", T::kSection, "the limits the choice and the check respect (default: the URDF's)")
      .other("rest", T::kSection, "the paddles' rest poses (world frame)")
      .other("planner", T::kSection, "the planner's model")
      .other("world", T::kSection, "the world's truth (default: the planner's numbers)")
      .bind(std::vector<Field<Scenario>>{choice("paddles", &Scenario::mode,
                                                {{"robot", PaddleMode::kRobot}, {"kinematic", PaddleMode::kKinematic}},
                                                "the paddles: a robot's, or kinematic (no robot)")},
            &self)
      .other("robot", T::kSection, "the robot (paddles: robot)")
      .other("sensor", T::kSection, "the sensor: the post-impact state (kind: state) or a camera (kind: camera)")
      .other("simulator", T::kSection, "the simulator's options")
      .other("envelope", T::kSection, "the run's envelope: what counts as leaving it")
      .bind(std::vector<Field<Scenario>>{text("output", &Scenario::output_dir,
                                              "the output folder, relative to the working directory (\"\": none)")},
            &self);

  b.at("ball").bind(ball_state_table(), &initial);

  b.at("schedule")
      .other("intervals", T::kNumbers, "the first flight, then the flight after impact j (required)", kFlight, "s")
      .other("repeat", T::kInteger, "repeat the last interval up to this many impacts", closed(1, 1e6), "impacts")
      .bind(std::vector<Field<juggling::Schedule>>{
                choice("rule", &juggling::Schedule::rule,
                       {{"previous_impact", juggling::TargetRule::kPreviousImpact},
                        {"explicit", juggling::TargetRule::kExplicit}},
                       "the targets: the previous impact's position, or the list `targets`"),
                vec("first_target", &juggling::Schedule::first_target, kWorld, "m", "the target of impact 1"),
            },
            &schedule)
      .other("targets", T::kList, "explicit: the target of each impact, [[x, y, z], ...]", kWorld, "m")
      .bind(std::vector<Field<juggling::Schedule>>{choice(
                "timing", &juggling::Schedule::timing,
                {{"consistent", juggling::TimingMode::kConsistent}, {"paper", juggling::TimingMode::kPaper}},
                "the timing convention (docs/model.md section 7, case 3)")},
            &schedule);

  b.at("pattern")
      .other("name", T::kText, "the pattern's name (messages)")
      .other("first_interval", T::kNumber, "the initial state to impact 1", kFlight, "s")
      .other("first_target", T::kVec3, "the target of a first throw without one", kWorld, "m")
      .other("impacts", T::kOther, "an impact count, or until_stopped (needs simulator.max_impacts); 0: one pass",
             closed(0, 1e7), "impacts")
      .other("cycle", T::kInteger, "the last `cycle` throws repeat (0: all)", closed(0, 1e6), "throws")
      .other("throws", T::kList, "impact j does throws[j-1] (required without siteswap)")
      .other("siteswap", T::kText,
             "the pattern in siteswap notation instead of throws, e.g. \"1\" (docs/patterns.md)")
      .other("beat", T::kNumber, "siteswap: the time of one beat (a throw n flies n beats)", open_closed(0, 5), "s")
      .other("start_hand", T::kEnum, "siteswap: the paddle of the first beat (default right)", none, "", nullptr,
             {{"right", juggling::kRight}, {"left", juggling::kLeft}})
      .other("targets", T::kList, "siteswap: the target of each beat's throw, [[x, y, z], ...] (one per beat)", kWorld,
             "m")
      .other("placements", T::kSection,
             "siteswap: where throws landing on each paddle are aimed (without targets; default: the previous impact)");
  b.at("pattern.placements")
      .other("right", T::kVec3, "the target of throws landing on the right paddle", kWorld, "m")
      .other("left", T::kVec3, "the target of throws landing on the left paddle", kWorld, "m");
  b.at("pattern.throws[]")
      .other("hand", T::kEnum, "the paddle", none, "", nullptr,
             {{"right", juggling::kRight}, {"left", juggling::kLeft}, {"any", juggling::kAnyPaddle}})
      .other("target", T::kVec3, "where the throw sends the ball", kWorld, "m")
      .other("apex", T::kNumber, "the apex height (world z of the ball centre; above world.floor_height)", kWorld, "m")
      .other("interval", T::kOther, "the flight after the impact: a number (fixed), [min, max], free or {min, max, desired}",
             kFlight, "s");
  b.at("pattern.throws[].interval")
      .other("min", T::kNumber, "the shortest interval the timing may choose", kFlight, "s")
      .other("max", T::kNumber, "the longest", kFlight, "s")
      .other("desired", T::kNumber, "the desired interval (a tempo)", kFlight, "s");

  using IC = juggling::IntervalChoiceOptions;
  using TO = juggling::TimingOptions;
  b.at("timing")
      .bind(std::vector<Field<TO>>{choice("mode", &TO::mode,
                                          {{"fixed", juggling::IntervalMode::kFixed},
                                           {"chosen", juggling::IntervalMode::kChosen}},
                                          "fixed: the schedule's intervals (checked); chosen: the loop chooses them")},
            &timing_options)
      .bind(std::vector<Field<IC>>{choice("cost", &IC::cost,
                                          {{"paddle_acceleration", juggling::IntervalCost::kPaddleAcceleration},
                                           {"joint_speed", juggling::IntervalCost::kJointSpeed},
                                           {"position_margin", juggling::IntervalCost::kPositionMargin},
                                           {"tempo", juggling::IntervalCost::kTempo},
                                           {"weighted", juggling::IntervalCost::kWeighted}},
                                          "what the interval choice minimises")},
            &choice)
      .other("weights", T::kSection, "the weighted cost's weights")
      .other("range", T::kPair, "[dt_min, dt_max]: free intervals (and a plain schedule's when chosen)", kFlight, "s",
             [](const Scenario& s, std::vector<double>& out) {
               out = {s.timing.options.dt_min, s.timing.options.dt_max};
               return true;
             })
      .bind(std::vector<Field<IC>>{
                num("tempo_scale", &IC::tempo_scale, open_closed(0, 100), "s", "the tempo cost's scale"),
                num("acceleration_scale", &IC::acceleration_scale, open_closed(0, 1e6), "m/s^2",
                    "the acceleration cost's scale"),
                num("speed_fraction", &IC::speed_fraction, open_closed(0, 10), "",
                    "the fraction of the joint velocity limits a plan may use"),
                num("acceleration_fraction", &IC::acceleration_fraction, open_closed(0, 10), "",
                    "the fraction of the acceleration limits a plan may use"),
                num("position_margin", &IC::min_position_margin, closed_open(0, 0.5), "",
                    "the least margin to the joint limits, a fraction of the range"),
                integer("max_evaluations", &IC::max_evaluations, closed(1, 200), "", "inner evaluations per choice"),
                integer("scan", &IC::scan, closed(1, 200), "", "scan points before the refinement (<= max_evaluations)"),
                num("tolerance", &IC::tolerance, closed(1e-6, 0.1), "s", "the chosen interval's tolerance"),
            },
            &choice)
      .bind(std::vector<Field<TO>>{
                flag("lookahead", &TO::lookahead, "choose with the next impact in view"),
                integer("paddle_samples", &TO::paddle_samples, closed(1, 64), "", "samples of a paddle motion checked"),
            },
            &timing_options)
      .other("check", T::kBool, "preview plans against the robot's limits (true: a robot is required)")
      .bind(std::vector<Field<TO>>{choice("on_infeasible", &TO::on_infeasible,
                                          {{"report", juggling::InfeasiblePlan::kReport},
                                           {"refuse", juggling::InfeasiblePlan::kRefuse}},
                                          "an infeasible plan: report it, or end the run before execution")},
            &timing_options)
      .other("preview", T::kSection, "the feasibility preview's options");
  b.at("timing.weights")
      .bind(std::vector<Field<IC>>{
                num("acceleration", &IC::weight_acceleration, closed(0, 1e6), "", "the paddle acceleration's weight"),
                num("joint_speed", &IC::weight_speed, closed(0, 1e6), "", "the joint speed's weight"),
                num("position_margin", &IC::weight_margin, closed(0, 1e6), "", "the position margin's weight"),
                num("tempo", &IC::weight_tempo, closed(0, 1e6), "", "the tempo's weight"),
            },
            &choice);
  using FO = robot::FeasibilityOptions;
  b.at("timing.preview")
      .bind(std::vector<Field<FO>>{
                integer("samples", &FO::samples, closed(1, 64), "", "samples per window"),
                integer("iterations", &FO::iterations, closed(1, 10), "", "corrections per sample (at most)"),
                integer("anchor_iterations", &FO::anchor_iterations, closed(1, 1000), "", "iterations at the anchor"),
                num("reach_tolerance", &FO::reach_tolerance, open_closed(0, 10), "m + rad", "a reached pose's tolerance"),
                num("damping", &FO::damping, closed(0, 100), "", "the damped least squares' damping"),
                num("accuracy", &FO::accuracy, open_closed(0, 1), "", "the figures' tolerance (speed ratio, fraction of range)"),
                integer("max_refinements", &FO::max_refinements, closed(0, 10), "", "halvings of a step"),
                num("converge_tolerance", &FO::converge_tolerance, open_closed(0, 10), "m + rad", "a corrected sample's pose error"),
            },
            &preview);

  using LO = robot::LimitOverrides;
  b.at("limits")
      .bind(std::vector<Field<LO>>{num("velocity_fraction", &LO::velocity_fraction, open_closed(0, 10), "",
                                       "a factor of every URDF velocity limit")},
            &limits)
      .other("velocity", T::kSection, "per joint: {joint: limit}", none, "rad/s")
      .other("position", T::kSection, "per joint: {joint: [lower, upper]}", none, "rad")
      .other("acceleration", T::kOther, "every joint (a number, 0: none), or per joint {joint: limit}",
             closed(0, 1e6), "rad/s^2")
      .bind(std::vector<Field<IC>>{
                num("paddle_speed", &IC::max_paddle_speed, open_closed(0, kInf), "m/s", "the paddle's speed limit"),
                num("paddle_acceleration", &IC::max_paddle_acceleration, open_closed(0, kInf), "m/s^2",
                    "the paddle's acceleration limit"),
            },
            &choice);
  b.at("limits.velocity").other("<joint>", T::kNumber, "the joint's velocity limit", open_closed(0, 1e3), "rad/s or m/s");
  b.at("limits.position").other("<joint>", T::kPair, "the joint's [lower, upper] (lower < upper)", closed(-1e3, 1e3), "rad or m");
  b.at("limits.acceleration")
      .other("<joint>", T::kNumber, "the joint's acceleration limit", open_closed(0, 1e6), "rad/s^2 or m/s^2");

  b.at("rest")
      .other("right", T::kSection, "the right paddle's rest pose")
      .other("left", T::kSection, "the left paddle's rest pose");
  for (const char* side : {"rest.right", "rest.left"})
    b.at(side)
        .other("position", T::kVec3, "the rest position (within 3 m of the initial ball: docs/bad_input.md)", kWorld, "m")
        .other("rpy", T::kVec3, "the rest orientation, R = Rz Ry Rx", kAngle, "rad");

  b.at("planner")
      .other("ball", T::kSection, "the ball the planner believes")
      .other("rebound", T::kSection, "the rubber the planner believes: {k_p, restitution} or {Avv, Avw, Awv, Aww}")
      .other("impact", T::kSection, "the impact solver's options")
      .bind(std::vector<Field<juggling::JugglerConfig>>{num("commit_time", &juggling::JugglerConfig::commit_time,
                                                            closed(0, 1), "s", "the plan is committed this long before the impact")},
            &loop);
  b.at("planner.ball").bind(ball_table(), &planner_ball);
  const auto matrices = [&b]() {
    for (const char* m : {"Avv", "Avw", "Awv", "Aww"})
      b.other(m, T::kMat3, "a reset-map block (all four, instead of k_p and restitution)", closed(-100, 100));
  };
  b.at("planner.rebound").bind(rebound_table(), &planner_rebound);
  matrices();
  using IO = batting::ImpactOptions;
  b.at("planner.impact")
      .bind(std::vector<Field<IO>>{
                choice("prediction", &IO::prediction,
                       {{"least_squares", batting::PredictionMethod::kLeastSquares},
                        {"forward", batting::PredictionMethod::kForward}},
                       "the impact prediction"),
                choice("orientation", &IO::orientation,
                       {{"spin_target", batting::OrientationRule::kSpinTarget},
                        {"normal_velocity", batting::OrientationRule::kNormalVelocity},
                        {"minimum_speed", batting::OrientationRule::kMinimumSpeed}},
                       "the paddle orientation rule"),
                choice("placement", &IO::placement,
                       {{"surface", batting::PaddlePlacement::kSurfaceContact},
                        {"ball_centre", batting::PaddlePlacement::kBallCentre}},
                       "where the paddle meets the ball"),
                choice("initial_guess", &IO::initial_guess,
                       {{"linear_drag", batting::InitialGuess::kLinearDrag},
                        {"drag_free", batting::InitialGuess::kDragFree}},
                       "the solver's initial guess"),
            },
            &impact);

  b.at("world")
      .other("ball", T::kSection, "the true ball (keys as planner.ball, or drag_scale / lift_scale)")
      .other("rebound", T::kSection, "the true rubber: as planner.rebound, or right: {...}, left: {...}")
      .other("paddle_radius", T::kOther, "the paddles' radius, or [right, left]", closed(1e-3, 1), "m",
             [](const Scenario& s, std::vector<double>& out) {
               if (s.world.paddle_radius[0] == s.world.paddle_radius[1]) out = {s.world.paddle_radius[0]};
               else out = {s.world.paddle_radius[0], s.world.paddle_radius[1]};
               return true;
             })
      .other("paddle_offset", T::kSection, "the paddles' offsets from their planned poses: {right: pose, left: pose}")
      .bind(std::vector<Field<WorldSpec>>{
                num("paddle_delay", &WorldSpec::paddle_delay, closed(0, 0.2), "s", "the paddles' delay"),
                num("floor_height", &WorldSpec::floor_height, kWorld, "m", "the floor (below the initial ball)"),
            },
            &world);
  // The world copies the planner's ball before its own keys: an absent key's effective
  // value is the planner's (docs/sweep.md).
  b.at("world.ball")
      .bind(ball_table(), &world_ball, &planner_ball)
      .other("drag_scale", T::kNumber, "multiplies the drag coefficient", closed(0, 100), "",
             [](const Scenario&, std::vector<double>& out) { return out = {1.0}, true; })
      .other("lift_scale", T::kNumber, "multiplies the Magnus coefficient", closed(0, 100), "",
             [](const Scenario&, std::vector<double>& out) { return out = {1.0}, true; });
  b.at("world.rebound").bind(rebound_table(), &world_rebound_right);
  matrices();
  b.other("right", T::kSection, "the right paddle's rubber (keys as planner.rebound)")
      .other("left", T::kSection, "the left paddle's rubber");
  b.at("world.rebound.right").bind(rebound_table(), &world_rebound_right);
  matrices();
  b.at("world.rebound.left").bind(rebound_table(), &world_rebound_left);
  matrices();
  b.at("world.paddle_offset")
      .other("right", T::kSection, "the right paddle's offset {position, rpy}")
      .other("left", T::kSection, "the left paddle's offset");
  for (const char* side : {"world.paddle_offset.right", "world.paddle_offset.left"})
    b.at(side)
        .other("position", T::kVec3, "the offset's translation", closed(-1, 1), "m")
        .other("rpy", T::kVec3, "the offset's rotation", kAngle, "rad");

  using RD = robot::JugglingRobotDescription;
  b.at("robot")
      .other("urdf", T::kText, "the robot file, relative to the scenario file (or parts)")
      .other("parts", T::kList, "several URDF parts: [{urdf, prefix, position, rpy}, ...]")
      .other("position", T::kVec3, "the URDF root in the world (with urdf)", kWorld, "m")
      .other("rpy", T::kVec3, "the URDF root's orientation (with urdf)", kAngle, "rad")
      .other("strict_urdf", T::kBool,
             "false: accept the quirks of some public URDFs, placeholder inertias that break the "
             "triangle inequality and zero limits read as none (default true; docs/bad_input.md)")
      .other("paddles", T::kSection, "the paddle frames {right, left} (required)")
      .other("gaze", T::kSection, "the gaze frame and axis")
      .other("locked_joints", T::kList, "joints held at their initial guess")
      .other("initial_guess", T::kSection, "{joint: value}: the rest pose solve's initial guess", none, "rad")
      .bind(std::vector<Field<RD>>{num("paddle_radius", &RD::paddle_radius, closed(1e-3, 1), "m", "the paddles' radius")},
            &robot_description)
      .other("clik", T::kSection, "the CLIK's options")
      .other("rest_tolerance", T::kSection, "what the rest solve must reach to be accepted, per paddle")
      .bind(std::vector<Field<RobotPaddleOptions>>{
                choice("interpolation", &RobotPaddleOptions::interpolation,
                       {{"cubic", JointInterpolation::kCubic}, {"linear", JointInterpolation::kLinear}},
                       "joint motion between ticks"),
                num("reference_lead", &RobotPaddleOptions::reference_lead, closed(0, 1), "dt",
                    "how far ahead the reference is sampled, a fraction of dt"),
                flag("gaze_on_ball", &RobotPaddleOptions::gaze, "the gaze frame follows the ball"),
            },
            &robot_paddles)
      .bind(std::vector<Field<RD>>{vec("gaze_rest_offset", &RD::gaze_rest_offset, closed(-10, 10), "m",
                                       "the gaze's rest target from the paddles' midpoint")},
            &robot_description);
  b.at("robot.parts[]")
      .other("urdf", T::kText, "the part's URDF, relative to the scenario file (required)")
      .other("prefix", T::kText, "a prefix of the part's link and joint names")
      .other("position", T::kVec3, "the part's root in the world", kWorld, "m")
      .other("rpy", T::kVec3, "the part's root orientation", kAngle, "rad")
      .other("strict_urdf", T::kBool, "as robot.strict_urdf, for this part");
  b.at("robot.paddles")
      .other("right", T::kSection, "the right paddle's frame (required)")
      .other("left", T::kSection, "the left paddle's frame (required)");
  for (const char* side : {"robot.paddles.right", "robot.paddles.left"})
    b.at(side)
        .other("frame", T::kText, "the paddle's frame name (required)")
        .other("link", T::kText, "attach a new frame to this link")
        .other("position", T::kVec3, "the new frame in the link", closed(-10, 10), "m")
        .other("rpy", T::kVec3, "its orientation", kAngle, "rad");
  b.at("robot.gaze")
      .other("frame", T::kText, "the gaze frame's name (required)")
      .other("axis", T::kVec3, "the gaze axis in that frame (non-zero)", closed(-10, 10), "");
  b.at("robot.initial_guess").other("<joint>", T::kNumber, "the joint's initial guess", closed(-1e3, 1e3), "rad or m");
  using RT = robot::RestSolveTolerance;
  b.at("robot.rest_tolerance")
      .bind(std::vector<Field<RT>>{
                num("position", &RT::position, open_closed(0, 1e-2), "m",
                    "the position error a paddle's rest pose may keep (the solve aims at 1e-10)"),
                num("orientation", &RT::orientation, open_closed(0, 1e-2), "rad",
                    "the orientation error a paddle's rest pose may keep"),
            },
            &rest_tolerance);
  using CO = robot::ClikOptions;
  b.at("robot.clik")
      .bind(std::vector<Field<CO>>{
                num("gain_position", &CO::gain_position, open_closed(0, 1e4), "1/s", "the position gain (< 2/dt)"),
                num("gain_orientation", &CO::gain_orientation, open_closed(0, 1e4), "1/s", "the orientation gain (< 4/dt)"),
                num("velocity_limit_fraction", &CO::velocity_limit_fraction, kFraction, "",
                    "the fraction of the URDF velocity limits the CLIK uses"),
                num("null_space_gain", &CO::null_space_gain, closed(0, 1e4), "1/s", "the null-space gain"),
                num("damping", &CO::damping, closed(0, 10), "", "the damped least squares' lambda"),
                num("singular_threshold", &CO::singular_threshold, open_closed(0, 1), "", "the singular value threshold"),
                flag("respect_velocity_limits", &CO::respect_velocity_limits, "saturate at the velocity limits"),
                num("limit_buffer", &CO::limit_buffer, closed_open(0, 0.5), "", "a fraction of the joint range kept free"),
                num("gaze_gain", &CO::gaze_gain, closed(0, 1e4), "1/s", "the gaze task's gain"),
                flag("respect_position_limits", &CO::respect_position_limits, "saturate at the position limits"),
                integer("max_saturations", &CO::max_saturations, closed(0, 32), "", "saturations per step"),
            },
            &clik);

  using SS = StateSensorOptions;
  b.at("sensor", "kind: state")
      .other("kind", T::kEnum, "state (this form) or camera", none, "", nullptr, {{"state", 0}, {"camera", 1}})
      .bind(std::vector<Field<SS>>{
                num("position_sigma", &SS::position_sigma, closed(0, 0.1), "m", "the position noise's sd"),
                num("velocity_sigma", &SS::velocity_sigma, closed(0, 1), "m/s", "the velocity noise's sd"),
                num("latency", &SS::latency, closed(0, 0.2), "s", "the measurement's delay"),
            },
            &state_sensor)
      .other("seed", T::kInteger, "the noise seed", closed(0, 1.8446744073709552e19));
  using CA = CameraOptions;
  using CS = CameraSensorOptions;
  b.at("sensor", "kind: camera")
      .other("kind", T::kEnum, "camera (this form; docs/perception.md)", none, "", nullptr, {{"state", 0}, {"camera", 1}})
      .bind(std::vector<Field<CA>>{
                num("frame_rate", &CA::frame_rate, closed(1, 1e4), "Hz", "the camera's frame rate"),
                num("latency", &CA::latency, closed(0, 1), "s", "a frame's delay"),
                num("clock_offset", &CA::clock_offset, closed(-1e6, 1e6), "s",
                    "the camera clock's offset: it stamps (t - offset) / (1 + drift)"),
                num("clock_drift", &CA::clock_drift, closed(-0.01, 0.01), "", "the camera clock's drift (1e-4: 100 ppm)"),
            },
            &camera)
      .other("noise_sigma", T::kOther, "the noise's sd, or [x, y, depth] in the camera frame", closed(0, 0.1), "m",
             [](const Scenario& s, std::vector<double>& out) {
               const Vec3& v = s.camera.camera.noise_sigma;
               if (v.x() == v.y() && v.y() == v.z()) out = {v.x()};
               else out = {v.x(), v.y(), v.z()};
               return true;
             })
      .bind(std::vector<Field<CA>>{
                num("drop_probability", &CA::drop_probability, closed_open(0, 1), "", "a frame's drop probability"),
                num("burst_probability", &CA::burst_probability, closed_open(0, 1), "", "a burst's start probability"),
                num("mean_burst_length", &CA::mean_burst_length, closed(1, 1e6), "frames", "a burst's mean length"),
                num("outlier_probability", &CA::outlier_probability, kProbability, "", "a frame's outlier probability"),
                num("outlier_radius", &CA::outlier_radius, closed(0, 10), "m", "an outlier's distance"),
                num("occlusion_distance", &CA::occlusion_distance, closed(0, 1), "m",
                    "the ball is occluded this close to a paddle"),
                flag("occlude_line_of_sight", &CA::occlude_line_of_sight, "a paddle on the line of sight occludes"),
                choice("field_of_view", &CA::field_of_view,
                       {{"none", FieldOfView::kNone}, {"rectangular", FieldOfView::kRectangular}, {"cone", FieldOfView::kCone}},
                       "the field of view's shape"),
            },
            &camera)
      .other("fov", T::kOther, "rectangular: [horizontal, vertical] full angles; cone: the full angle",
             open(0, kPiValue), "rad")
      .other("pose", T::kSection, "the camera in the world {position, rpy} (z: the optical axis)")
      .other("seed", T::kInteger, "the noise seed", closed(0, 1.8446744073709552e19))
      .bind(std::vector<Field<CS>>{
                flag("replan", &CS::replan, "replan from the estimate"),
                num("replan_period", &CS::replan_period, closed(0, 1), "s", "between replans (0: every fitted frame)"),
                num("plan_delay", &CS::plan_delay, closed(0, 1), "s", "the first plan this long after the impact"),
                num("spin_prior_sigma", &CS::spin_prior_sigma, open_closed(0, 1000), "rad/s",
                    "the spin prior's sd of a flight the planner gave a spin"),
                num("impact_window", &CS::impact_window, open_closed(0, 1), "s", "frames this close to an impact are held"),
                choice("clock", &CS::clock,
                       {{"shared", runtime::CameraClockOptions::Mode::kShared},
                        {"configured", runtime::CameraClockOptions::Mode::kConfigured},
                        {"estimated", runtime::CameraClockOptions::Mode::kEstimated}},
                       "how the pipeline reads the camera's timestamps (docs/runtime.md)"),
            },
            &camera_sensor)
      .other("estimator", T::kSection, "the ball-state estimator's options")
      .other("identification", T::kOther, "true, false or the online identification's options (docs/identification.md)");
  b.at("sensor.pose")
      .other("position", T::kVec3, "the camera's position", kWorld, "m")
      .other("rpy", T::kVec3, "the camera's orientation", kAngle, "rad");
  using EO = estimation::EstimatorOptions;
  b.at("sensor.estimator")
      .bind(std::vector<Field<EO>>{
                integer("max_frames", &EO::max_frames, closed(3, 128), "frames", "the fit's window"),
                integer("min_frames", &EO::min_frames, closed(3, 128), "frames", "frames before a fit (<= max_frames)"),
                num("max_step", &EO::max_step, open_closed(0, 0.05), "s", "the flight integration's step"),
                choice("loss", &EO::loss,
                       {{"huber", estimation::RobustLossKind::kHuber},
                        {"cauchy", estimation::RobustLossKind::kCauchy},
                        {"none", estimation::RobustLossKind::kTrivial}},
                       "the robust loss"),
                num("loss_scale", &EO::loss_scale, closed(0.5, 100), "sd", "the loss's scale"),
                num("gate", &EO::gate, closed(3, 1e6), "", "the outlier gate's chi-square threshold"),
                integer("break_frames", &EO::break_frames, closed(2, 8), "frames", "outliers in a row that end a flight"),
                num("break_probability", &EO::break_probability, closed(1e-9, 0.5), "", "the break test's probability"),
                choice("covariance_scaling", &EO::covariance_scaling,
                       {{"fit", estimation::CovarianceScaling::kFit},
                        {"model", estimation::CovarianceScaling::kModel},
                        {"fit_at_least_model", estimation::CovarianceScaling::kFitAtLeastModel}},
                       "the covariance's scale"),
                num("scale_prior_dof", &EO::scale_prior_dof, closed(0, 1e6), "", "the scale prior's weight"),
                integer("max_iterations", &EO::max_iterations, closed(1, 1000), "", "Gauss-Newton iterations per fit"),
                num("update_tolerance", &EO::update_tolerance, open_closed(0, 1), "sd", "a fit's convergence test"),
            },
            &estimator)
      .other("spin_prior_sigma", T::kNumber, "the spin prior's sd of a flight whose plan gave no spin",
             open_closed(0, 1000), "rad/s");
  using ID = estimation::IdentificationOptions;
  b.at("sensor.identification")
      .bind(std::vector<Field<ID>>{
                flag("enabled", &ID::enabled, "identify (default true when the section is given)"),
                flag("update_model", &ID::update_model, "the planner's model follows the estimates"),
                integer("window_flights", &ID::window_flights, closed(1, 64), "flights", "the drag's window"),
                integer("window_impacts", &ID::window_impacts, closed(1, 64), "impacts", "the rubber's window"),
                integer("min_flights", &ID::min_flights, closed(1, 64), "flights", "flights before an estimate"),
                integer("min_impacts", &ID::min_impacts, closed(1, 64), "impacts", "impacts before an estimate"),
                num("max_relative_sd", &ID::max_relative_sd, kFraction, "", "an estimate is identified below this sd"),
                num("max_change", &ID::max_change, kFraction, "", "the largest relative change of an update"),
            },
            &identification);
  for (const char* k : {"drag_bounds", "lift_bounds", "restitution_bounds", "tangential_bounds"})
    b.other(k, T::kPair, "[lo, hi] factors of the nominal value (restitution: values in (0, 1])", open_closed(0, 100));
  b.bind(std::vector<Field<ID>>{
             integer("min_flight_frames", &ID::min_flight_frames, closed(8, 256), "frames", "frames of a usable flight"),
             num("impact_margin", &ID::impact_margin, closed(0, 0.2), "s", "frames this close to an impact are left out"),
             num("loss_scale", &ID::loss_scale, closed(0.5, 100), "sd", "the fit's loss scale"),
             num("max_step", &ID::max_step, open_closed(0, 0.05), "s", "the fit's integration step"),
         },
         &identification);

  using SO = SimOptions;
  b.at("simulator")
      .bind(std::vector<Field<SO>>{
                num("dt", &SO::dt, closed(1e-4, 1e-2), "s", "the tick"),
                num("miss_window", &SO::miss_window, open_closed(0, 1), "s", "a planned impact missed by this long is a miss"),
                num("time_margin", &SO::time_margin, open_closed(0, 1e4), "s", "the run lasts this long after the schedule"),
                integer("log_every", &SO::log_every, closed(0, 1e6), "ticks", "trace every this many ticks (0: none)"),
                integer("keep_impacts", &SO::keep_impacts, closed(0, 1e7), "impacts", "impacts kept in the result (0: all)"),
                integer("max_impacts", &SO::max_impacts, closed(0, 2147483647.0), "impacts",
                        "stop after this many impacts (0: the schedule's)"),
                num("actuation_delay", &SO::actuation_delay, closed(0, 0.1), "s",
                    "the executive sends its references this far ahead (docs/runtime.md)"),
                num("planning_latency", &SO::planning_latency, closed(0, 0.5), "s",
                    "plans are made for, and published at, this much later (docs/runtime.md)"),
            },
            &sim_options);
  b.at("envelope")
      .bind(std::vector<Field<Envelope>>{
                num("tracking_error", &Envelope::tracking_error, open_closed(0, 100), "m", "the paddle's tracking bound"),
                num("timing_error", &Envelope::timing_error, open_closed(0, 100), "s", "the impact timing's bound"),
                num("target_error", &Envelope::target_error, open_closed(0, 100), "m", "the landing target's bound"),
            },
            &envelope);
  return std::move(b.rows);
}

/// The parser's events, counted: a pre-scan that builds no node.
class Counter : public YAML::EventHandler {
 public:
  explicit Counter(const std::string& origin) : origin_(origin) {}
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override { count(); }
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override { count(); }
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override { count(); }
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    count();
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override { count(); }
  void OnMapEnd() override {}

 private:
  void count() {
    if (++nodes_ > kMaxNodes)
      throw std::runtime_error(origin_ + ": more than " + std::to_string(kMaxNodes) +
                               " YAML nodes, not a scenario (docs/bad_input.md)");
  }
  std::string origin_;
  long nodes_ = 0;
};

void walk(const Ctx& c, const YAML::Node& n, const std::string& where, long& nodes) {
  if (++nodes > kMaxNodes)
    c.fail(where.empty() ? "(top level)" : where,
           "more than " + std::to_string(kMaxNodes) + " YAML nodes with aliases expanded (docs/bad_input.md)");
  if (n.IsSequence()) {
    std::size_t i = 0;
    for (const YAML::Node& e : n) walk(c, e, where + "[" + std::to_string(i++) + "]", nodes);
  } else if (n.IsMap()) {
    std::set<std::string> seen;
    for (const auto& kv : n) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : std::string("(a non-scalar key)");
      const std::string at = where.empty() ? quote(k) : where + "." + quote(k);
      if (!seen.insert(k).second) c.fail(at, "duplicate key (each key once per mapping)");
      walk(c, kv.first, at, nodes);
      walk(c, kv.second, at, nodes);
    }
  }
}

std::string type_text(const Key& k) {
  switch (k.type) {
    case Type::kNumber: return "number";
    case Type::kInteger: return "integer";
    case Type::kBool: return "true/false";
    case Type::kText: return "text";
    case Type::kEnum: {
      std::string s;
      for (const auto& p : k.choices) s += (s.empty() ? "" : ", ") + p.first;
      return "one of: " + s;
    }
    case Type::kVec3: return "[x, y, z]";
    case Type::kPair: return "[lo, hi]";
    case Type::kMat3: return "3x3 rows";
    case Type::kNumbers: return "list of numbers";
    case Type::kSection: return "mapping";
    case Type::kList: return "list";
    case Type::kOther: return "see description";
  }
  return "?";
}

}  // namespace

// ---- Ctx, Range, Key -------------------------------------------------------------------
void Ctx::fail(const std::string& key, const std::string& what) const {
  throw std::runtime_error(origin + ": " + key + ": " + what);
}

void Ctx::fail_value(const std::string& key, const std::string& what) const {
  throw std::invalid_argument(origin + ": " + key + ": " + what);
}

std::string Ctx::path(const std::string& p) const {
  std::filesystem::path q(p);
  if (q.is_relative()) q = std::filesystem::path(base_dir) / q;
  return q.lexically_normal().string();
}

bool Range::contains(double v) const {
  if (std::isnan(v) || (std::isinf(v) && !(v == hi && !hi_open))) return false;
  return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
}

std::string Range::text() const {
  const auto end = [](double v) {
    if (std::isinf(v)) return std::string(v > 0 ? "inf" : "-inf");
    if (std::abs(v - 2.0 / 3.0) < 1e-12) return std::string("2/3");  // the inertia ratio's end (2/3 + 1e-15)
    if (v >= 1.8e19) return std::string("2^64 - 1");                 // a seed's
    return number_text(v);
  };
  return std::string(lo_open ? "(" : "[") + end(lo) + ", " + end(hi) + (hi_open ? ")" : "]");
}

bool Key::active(const Scenario& s) const {
  if (variant == "kind: camera") return s.camera_sensor;
  if (variant == "kind: state") return !s.camera_sensor;
  return true;
}

std::string Key::path() const { return section.empty() ? key : section + "." + key; }

const std::vector<Key>& keys() {
  static const std::vector<Key> k = build();
  return k;
}

const Key& row(const std::string& section, const std::string& key, const std::string& variant) {
  for (const Key& k : keys())
    if (k.section == section && k.key == key && (variant.empty() || k.variant == variant)) return k;
  throw std::logic_error("scenario schema: no row " + section + "." + key);
}

// ---- readers ---------------------------------------------------------------------------
std::string key_text(const Ctx& c, const YAML::Node& k, const std::string& where) {
  if (!k.IsScalar()) c.fail(where.empty() ? "(top level)" : where, "a key is not a plain name");
  const std::string s = k.Scalar();
  if (has_control(s))
    c.fail((where.empty() ? "" : where + ".") + quote(s), "a key with control characters");
  return s;
}

void check_keys(const Ctx& c, const YAML::Node& n, const std::string& where, const std::string& section,
                const std::string& variant) {
  if (!n.IsMap()) c.fail(where.empty() ? "(top level)" : where, "expected a mapping (key: value)");
  std::vector<const Key*> rows;  // the section's
  for (const Key& r : keys())
    if (r.section == section && (variant.empty() || r.variant == variant)) rows.push_back(&r);
  for (const auto& kv : n) {
    const std::string k = key_text(c, kv.first, where);
    bool ok = false;
    for (const Key* r : rows) ok = ok || r->key == k || r->key == "<joint>";
    if (!ok) {
      std::string list;
      for (const Key* r : rows) list += (list.empty() ? "" : ", ") + r->key;
      c.fail(where.empty() ? quote(k) : where + "." + quote(k), "unknown key (expected one of: " + list + ")");
    }
  }
}

void apply(const Ctx& c, const YAML::Node& n, const std::string& where, const std::string& section, Scenario& s,
           const std::string& variant) {
  check_keys(c, n, where, section, variant);
  for (const Key& r : keys()) {
    if (r.section != section || !r.set || (!variant.empty() && r.variant != variant)) continue;
    if (const YAML::Node v = n[r.key]) r.set(c, v, where.empty() ? r.key : where + "." + r.key, r, s);
  }
}

double get_number(const Ctx& c, const YAML::Node& n, const std::string& path, const Key& row) {
  if (!n.IsScalar()) c.fail(path, "expected a number");
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    c.fail(path, "expected a number, got '" + quote(n.Scalar()) + "'");
  }
  if (!row.range.contains(v))
    c.fail_value(path + " = " + quote(n.Scalar()),
           "expected a number in " + row.range.text() + (row.unit.empty() ? "" : " " + row.unit));
  return v;
}

int get_int(const Ctx& c, const YAML::Node& n, const std::string& path, const Key& row) {
  const std::string expected = "expected an integer in " + row.range.text() + (row.unit.empty() ? "" : " " + row.unit);
  if (!n.IsScalar()) c.fail(path, expected);
  int v = 0;
  try {
    v = n.as<int>();
  } catch (const YAML::Exception&) {
    c.fail(path, expected + ", got '" + quote(n.Scalar()) + "'");
  }
  if (!row.range.contains(v)) c.fail_value(path + " = " + quote(n.Scalar()), expected);
  return v;
}

bool get_bool(const Ctx& c, const YAML::Node& n, const std::string& path) {
  if (!n.IsScalar()) c.fail(path, "expected true or false");
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    c.fail(path, "expected true or false, got '" + quote(n.Scalar()) + "'");
  }
}

std::string get_string(const Ctx& c, const YAML::Node& n, const std::string& path) {
  if (!n.IsScalar()) c.fail(path, "expected a string");
  const std::string s = n.Scalar();
  if (has_control(s)) c.fail(path, "'" + quote(s) + "': control characters (a newline, a tab, ...) are not allowed");
  return s;
}

Vec3 get_vec3(const Ctx& c, const YAML::Node& n, const std::string& path, const Key& row) {
  if (!n.IsSequence() || n.size() != 3) c.fail(path, "expected a list of 3 numbers [x, y, z]");
  Vec3 v;
  for (std::size_t i = 0; i < 3; ++i) v[static_cast<int>(i)] = get_number(c, n[i], path, row);
  return v;
}

Mat3 get_mat3(const Ctx& c, const YAML::Node& n, const std::string& path, const Key& row) {
  if (!n.IsSequence() || n.size() != 3) c.fail(path, "expected 3 rows of 3 numbers [[..], [..], [..]]");
  Mat3 m;
  for (std::size_t i = 0; i < 3; ++i) m.row(static_cast<int>(i)) = get_vec3(c, n[i], path, row).transpose();
  return m;
}

int get_choice(const Ctx& c, const YAML::Node& n, const std::string& path, const Key& row) {
  const std::string v = get_string(c, n, path);
  std::string list;
  for (const auto& p : row.choices) {
    if (v == p.first) return p.second;
    list += (list.empty() ? "" : ", ") + p.first;
  }
  c.fail(path, "'" + quote(v) + "': expected one of " + list);
}

Mat3 rpy_rotation(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

void Ctx::warn(const std::string& key, const std::string& what) const {
  if (warnings) warnings->push_back(origin + ": " + key + ": " + what);
}

Mat3 rpy_rotation(const Ctx& c, const Vec3& rpy, const std::string& key) {
  constexpr double kTwoPi = 6.283185307179586;
  bool beyond = false, whole = true, large = false, any = false;
  for (int i = 0; i < 3; ++i) {
    const double a = std::abs(rpy[i]);
    beyond = beyond || a > kTwoPi;
    if (a == 0.0) continue;
    any = true;
    whole = whole && a == std::round(a);
    large = large || a >= 2.0;
  }
  if (beyond || (any && whole && large)) {
    std::ostringstream os;
    os << "[" << rpy.x() << ", " << rpy.y() << ", " << rpy.z() << "] looks like degrees; rpy is in radians (90 degrees is 1.5707963267948966)";
    c.warn(key, os.str());
  }
  return rpy_rotation(rpy);
}

Eigen::Isometry3d get_pose(const Ctx& c, const YAML::Node& n, const std::string& path, const std::string& section) {
  if (!n.IsMap()) c.fail(path, "expected a mapping with position and rpy");
  check_keys(c, n, path, section);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (n["position"]) T.translation() = get_vec3(c, n["position"], path + ".position", row(section, "position"));
  if (n["rpy"]) T.linear() = rpy_rotation(c, get_vec3(c, n["rpy"], path + ".rpy", row(section, "rpy")), path + ".rpy");
  return T;
}

// ---- the document ----------------------------------------------------------------------
YAML::Node load_document(const std::string& text, const std::string& origin) {
  if (text.size() > kMaxBytes)
    throw std::runtime_error(origin + ": " + std::to_string(text.size()) + " bytes: larger than " +
                             std::to_string(kMaxBytes) + " bytes (1 MiB), not a scenario (docs/bad_input.md)");
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    Counter counter(origin);
    int documents = 0;
    while (parser.HandleNextDocument(counter))
      if (++documents > 1)
        throw std::runtime_error(origin + ": a second YAML document ('---'): a scenario is one document");
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(origin + ": not valid YAML: " + e.what());
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(origin + ": not valid YAML: " + e.what());
  }
  check_tree(Ctx{origin, "."}, root);
  return root;
}

void check_tree(const Ctx& c, const YAML::Node& root) {
  long nodes = 0;
  walk(c, root, "", nodes);
}

}  // namespace juggler::sim::schema

namespace juggler::sim {

std::string scenario_key_reference() {
  using schema::Key;
  std::ostringstream o;
  o << "# Scenario keys\n\n"
       "<!-- Generated from the schema tables of src/config/scenario_schema.cpp by sim::scenario_key_reference();\n"
       "     do not edit. Regenerate: JUGGLER_WRITE_KEYS=1 build/tests/test_scenario --gtest_filter='ScenarioKeys.*' -->\n\n"
       "Every key a scenario file (YAML, include/juggler/config/scenario.h) accepts, by section. A key\n"
       "not listed is refused, naming it; so is a value outside its range (each number of a list\n"
       "or vector is checked), a duplicate key, a second YAML document, a text with control\n"
       "characters, a file over 1 MiB or over 100,000 YAML nodes (docs/bad_input.md). Every key\n"
       "is optional unless its description says required. Paths are relative to the scenario\n"
       "file; rotations are rpy in rad, R = Rz Ry Rx. `<joint>` stands for a joint's name.\n";
  std::string section = "\x01", variant;
  for (const Key& k : schema::keys()) {
    if (k.section != section || k.variant != variant) {
      section = k.section;
      variant = k.variant;
      o << "\n## `" << (section.empty() ? "(top level)" : section) << "`" << (variant.empty() ? "" : " (" + variant + ")")
        << "\n\n| key | type | range | unit | description |\n|---|---|---|---|---|\n";
    }
    const bool numeric = k.type == schema::Type::kNumber || k.type == schema::Type::kInteger ||
                         k.type == schema::Type::kVec3 || k.type == schema::Type::kPair ||
                         k.type == schema::Type::kMat3 || k.type == schema::Type::kNumbers ||
                         (k.type == schema::Type::kOther && (k.range.lo != 0.0 || k.range.hi != 0.0)) ||
                         (k.type == schema::Type::kList && (k.range.lo != 0.0 || k.range.hi != 0.0));
    o << "| `" << k.key << "` | " << schema::type_text(k) << " | " << (numeric ? k.range.text() : "") << " | " << k.unit
      << " | " << k.doc << " |\n";
  }
  return o.str();
}

}  // namespace juggler::sim
