#pragma once
// The entry points of the libFuzzer targets in fuzz/ (docs/bad_input.md), shared with the replay
// test tests/test_fuzz_replay.cpp, which runs every file of fuzz/corpus/<target>/ and
// fuzz/regressions/<target>/ through them in the ordinary test suite (no clang needed).
//
// Each entry feeds one input to a public API the way untrusted data reaches it and
// checks what the API promises for any input: an error is a std::runtime_error or
// std::invalid_argument with a message (anything else escapes and is a crash), a
// success satisfies the invariants below. It returns "" or a description of the broken
// invariant; the fuzz targets abort on a non-empty result, the replay test fails.
// When `outcome` is given it receives the verdict on the input, which the replay test
// compares with a regression file's expectation (<file>.expect):
//   urdf      "error: <message>" or "loaded: <n> joints"
//   scenario  "error: <message>" or "parsed: <name>"
//   impact    "status: <to_string(status)>"
//
//   urdf      robot::load_urdf_string(text)
//   scenario  sim::parse_scenario(text, base_dir, origin)
//   impact    batting::ImpactSolver::solve(measured, dt_in, dt_out, target, plan) with the
//             numbers decoded from the bytes (decode_impact below)
//
// Header-only (inline), so that the fuzz targets and the replay test need no extra source.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include <juggler/batting/impact_solver.h>
#include <juggler/robot/robot_model.h>
#include <juggler/robot/urdf_loader.h>
#include <juggler/config/scenario.h>

namespace juggler::fuzz {

/// The text of an error must say something.
inline std::string check_message(const std::exception& e, const char* prefix) {
  const std::string what = e.what();
  if (what.empty()) return "an exception without a message";
  if (prefix && what.rfind(prefix, 0) != 0) return "a message without the prefix '" + std::string(prefix) + "': " + what;
  return "";
}

// ---- urdf -----------------------------------------------------------------------------
/// Loaded: the joint table matches the KDL tree, the model flattens, and forward
/// kinematics at q = 0 and at q = 0.7 is finite (origins are bounded by kMaxUrdfLength,
/// axes at least KDL's 1e-6 long); total mass is finite and >= 0 (inertials are
/// validated); limits are finite and ordered, velocity and effort > 0.
inline std::string urdf_entry(const std::uint8_t* data, std::size_t size, std::string* outcome = nullptr) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  robot::RobotDescription d;
  try {
    d = robot::load_urdf_string(text);
  } catch (const std::runtime_error& e) {
    if (outcome) *outcome = std::string("error: ") + e.what();
    return check_message(e, "URDF: ");
  } catch (const std::invalid_argument& e) {
    if (outcome) *outcome = std::string("error: ") + e.what();
    return check_message(e, nullptr);
  }
  if (outcome) *outcome = "loaded: " + std::to_string(d.num_joints()) + " joints";
  if (static_cast<unsigned>(d.num_joints()) != d.tree.getNrOfJoints()) return "joint table and KDL tree disagree";
  const double mass = d.total_mass();
  if (!std::isfinite(mass) || mass < 0.0) return "total mass " + std::to_string(mass);
  // The limits (docs/bad_input.md): finite and ordered for a revolute or prismatic joint,
  // velocity and effort > 0 (+inf when absent).
  for (const auto& j : d.joints) {
    if (j.kind != robot::JointKind::kContinuous &&
        !(std::isfinite(j.lower) && std::isfinite(j.upper) && j.lower <= j.upper))
      return "joint '" + j.name + "' has limits " + std::to_string(j.lower) + ", " + std::to_string(j.upper);
    if (!(j.velocity > 0.0) || !(j.effort > 0.0)) return "joint '" + j.name + "' has a zero or NaN velocity or effort";
  }
  try {
    const robot::RobotModel m(d);
    robot::KinematicsData k(m);
    for (const double q : {0.0, 0.7}) {
      robot::forward_kinematics(m, k, robot::VecX::Constant(m.nq(), q));
      for (const auto& T : k.world_T_frame)
        if (!T.matrix().allFinite()) return "forward kinematics at q = " + std::to_string(q) + " is not finite";
    }
  } catch (const std::exception& e) {
    return std::string("a loaded description that RobotModel refuses: ") + e.what();
  }
  return "";
}

// ---- scenario -------------------------------------------------------------------------
/// Parsed: the scenario validates again, and its name is a plain file name.
inline std::string scenario_entry(const std::uint8_t* data, std::size_t size, std::string* outcome = nullptr) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  sim::Scenario s;
  try {
    s = sim::parse_scenario(text, ".", "<fuzz>");
  } catch (const std::runtime_error& e) {
    if (outcome) *outcome = std::string("error: ") + e.what();
    return check_message(e, nullptr);
  } catch (const std::invalid_argument& e) {
    if (outcome) *outcome = std::string("error: ") + e.what();
    return check_message(e, nullptr);
  }
  if (outcome) *outcome = "parsed: " + s.name;
  try {
    s.validate();
  } catch (const std::exception& e) {
    return std::string("a parsed scenario that does not validate: ") + e.what();
  }
  if (s.name.find('/') != std::string::npos || s.name.find('\\') != std::string::npos || s.name == ".." ||
      s.name == ".")
    return "scenario name '" + s.name + "' is not a plain file name";
  return "";
}

// ---- impact ---------------------------------------------------------------------------
/// The numbers of one solve, decoded from fuzz bytes.
struct ImpactInput {
  ball::BallState measured;
  double dt_in = 0.3, dt_out = 0.5;
  Vec3 target = Vec3::Zero();
  int rule = 0;  ///< 0 spin target, 1 normal velocity (the real-time rules)
  bool raw = false;
};

/// Byte 0: bit 0 = raw mode, bit 1 = orientation rule. Then 15 numbers (measured p, v, w;
/// dt_in, dt_out; target) of 8 bytes each (missing bytes are zero). Raw mode: the bytes
/// are the doubles themselves (NaN, infinities, subnormals, 1e308). Scaled mode (hostile
/// but finite): each 64-bit word u maps to a value in a range, u / 2^64 in [0, 1):
/// position +-2 m, velocity +-30 m/s, spin +-2e4 rad/s, intervals (0, 6] s, target within
/// 10^(4 x) m of the start (x in [0, 1): 1 m to 10 km).
inline ImpactInput decode_impact(const std::uint8_t* data, std::size_t size) {
  ImpactInput in;
  const std::uint8_t mode = size > 0 ? data[0] : 0;
  in.raw = (mode & 1u) != 0;
  in.rule = (mode >> 1) & 1u;
  double v[15];
  for (int k = 0; k < 15; ++k) {
    std::uint8_t bytes[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    for (int b = 0; b < 8; ++b) {
      const std::size_t at = 1 + 8 * static_cast<std::size_t>(k) + static_cast<std::size_t>(b);
      if (at < size) bytes[b] = data[at];
    }
    if (in.raw) {
      std::memcpy(&v[k], bytes, 8);
    } else {
      std::uint64_t u = 0;
      for (int b = 0; b < 8; ++b) u |= static_cast<std::uint64_t>(bytes[b]) << (8 * b);
      v[k] = static_cast<double>(u >> 11) * 0x1.0p-53;  // [0, 1)
    }
  }
  if (in.raw) {
    in.measured = ball::BallState(Vec3(v[0], v[1], v[2]), Vec3(v[3], v[4], v[5]), Vec3(v[6], v[7], v[8]));
    in.dt_in = v[9];
    in.dt_out = v[10];
    in.target = Vec3(v[11], v[12], v[13]);
    return in;
  }
  auto sym = [&](int k, double r) { return r * (2.0 * v[k] - 1.0); };
  in.measured = ball::BallState(Vec3(sym(0, 2), sym(1, 2), sym(2, 2)), Vec3(sym(3, 30), sym(4, 30), sym(5, 30)),
                                Vec3(sym(6, 2e4), sym(7, 2e4), sym(8, 2e4)));
  in.dt_in = 6.0 * (1.0 - v[9]);  // (0, 6]: beyond max_interval too
  in.dt_out = 6.0 * (1.0 - v[10]);
  Vec3 dir(sym(11, 1), sym(12, 1), sym(13, 1));
  if (dir.norm() < 1e-3) dir = Vec3::UnitX();
  in.target = in.measured.p + dir.normalized() * std::pow(10.0, 4.0 * v[14]);
  return in;
}

/// Every solve returns a status within its work bound; a usable plan is finite, within
/// the speed limits, and the reset map applied to it reproduces v+.
inline std::string impact_entry(const std::uint8_t* data, std::size_t size, std::string* outcome = nullptr) {
  static batting::ImpactSolver<> solvers[2] = {
      batting::make_default_impact_solver(),
      [] {
        batting::ImpactOptions o;
        o.orientation = batting::OrientationRule::kNormalVelocity;
        return batting::make_default_impact_solver(o);
      }()};
  const ImpactInput in = decode_impact(data, size);
  batting::ImpactSolver<>& s = solvers[in.rule];
  const batting::ImpactOptions& o = s.options();
  batting::ImpactPlan plan;
  const batting::ImpactStatus st = s.solve(in.measured, in.dt_in, in.dt_out, in.target, plan);
  if (outcome) *outcome = std::string("status: ") + batting::to_string(st);
  if (st != plan.status) return "returned status differs from plan.status";
  const int code = static_cast<int>(st);
  if (code < -13 || code > 1) return "status out of the enum: " + std::to_string(code);
  const int bound = o.max_solve_work + batting::detail::kOrientationIterationCost * o.orientation_lm.max_iterations;
  if (plan.flight_work > bound) return "work " + std::to_string(plan.flight_work) + " above the bound " + std::to_string(bound);
  if (plan.spin_iterations > o.max_spin_iterations) return "spin passes above the cap";
  if (!batting::usable(st)) return "";
  if (!plan.world_R_paddle.allFinite() || !plan.world_v_paddle.allFinite() || !plan.v_plus.allFinite() ||
      !plan.p_imp.allFinite() || !plan.world_p_paddle.allFinite())
    return "a usable plan with non-finite numbers";
  if (plan.v_plus.norm() > o.max_throw_speed * (1 + 1e-12)) return "a usable plan above max_throw_speed";
  if (plan.world_v_paddle.norm() > o.max_paddle_speed * (1 + 1e-12)) return "a usable plan above max_paddle_speed";
  const ball::PostImpact post = s.rebound().apply(plan.world_R_paddle, plan.world_v_paddle, plan.v_minus, plan.w_minus);
  if (!((post.v - plan.v_plus).norm() <= 1e-9 * std::max(1.0, plan.v_plus.norm())))
    return "the reset map does not reproduce v+ of a usable plan";
  return "";
}

/// By target name ("urdf", "scenario", "impact"); nullptr for an unknown name.
using Entry = std::string (*)(const std::uint8_t*, std::size_t, std::string*);
inline Entry entry(const std::string& target) {
  if (target == "urdf") return &urdf_entry;
  if (target == "scenario") return &scenario_entry;
  if (target == "impact") return &impact_entry;
  return nullptr;
}

}  // namespace juggler::fuzz
