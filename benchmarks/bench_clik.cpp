// One CLIK step for both paddles of the shipped semi-humanoid: juggler::robot::Clik
// against KDL's TreeIkSolverVel_wdls (same tree, same targets, same gains, same first-
// order integration, the base locked in both), in the same run. The trajectory is a
// case-study-like sequence of paddle segments (rest -> impact pose and velocity -> rest,
// 0.3-0.6 s each, peak 2.3 m/s). The same Clik with ClikOptions::exact_sigma_min (the full
// eigensolver for the damping's smallest singular value on every solve, the code before
// the estimate of include/juggler/robot/clik.h) is the second peer, and both run the
// simulator's tick too: under cubic interpolation a tick is a step and a node step at the
// step's result (src/sim/paddles.cpp), the next tick starting from that q. Ends with
//   RESULT clik step_us=<median> ratio_kdl=<ours/kdl> max_err_mm=<our tracking error> ...
//     exact_step_us=<median, exact_sigma_min> ratio_exact=<ours/exact> tick_us=<median>
//     exact_tick_us=<median, exact_sigma_min> old_tick_us=<exact_sigma_min, nothing kept>
//     ratio_tick_old=<ours/old>
#include "../tests/paddle_schedule.h"
#include "juggler/robot/clik.h"
#include "juggler/robot/semi_humanoid.h"

#include <benchmark/benchmark.h>
#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl/treeiksolvervel_wdls.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>

using namespace juggler;
using namespace juggler::robot;

namespace {

// The shared two-paddle schedule (tests/paddle_schedule.h), planned by the library's planner.
using Trajectory = test::PaddleSchedule;

// KDL's tree WDLS in the same CLIK loop: FK with TreeFkSolverPos_recursive, the same
// errors and gains, TreeIkSolverVel_wdls for qdot, q += dt qdot.
class KdlClik {
 public:
  KdlClik(const RobotDescription& d, const VecX& weights, const ClikOptions& o)
      : tree_(d.tree), fk_(tree_), ik_(tree_, {semi_humanoid::kRightPaddle, semi_humanoid::kLeftPaddle}), opt_(o),
        q_(static_cast<unsigned>(weights.size())), qdot_(static_cast<unsigned>(weights.size())) {
    ik_.setWeightJS(weights.asDiagonal().toDenseMatrix());
    ik_.setLambda(1e-3);   // 0 gives 0/0 on the locked (zero-weight) base columns
    twists_[semi_humanoid::kRightPaddle] = KDL::Twist::Zero();
    twists_[semi_humanoid::kLeftPaddle] = KDL::Twist::Zero();
  }
  // Returns the largest position error (m) at the input q.
  double step(const VecX& q, const std::array<PoseTarget, 2>& targets, VecX& q_next) {
    q_.data = q;
    double max_err = 0.0;
    const char* names[2] = {semi_humanoid::kRightPaddle, semi_humanoid::kLeftPaddle};
    for (int e = 0; e < 2; ++e) {
      KDL::Frame F;
      fk_.JntToCart(q_, F, names[e]);
      const PoseTarget& t = targets[static_cast<std::size_t>(e)];
      const Vec3 p(F.p.x(), F.p.y(), F.p.z());
      double x, y, z, w;
      F.M.GetQuaternion(x, y, z, w);
      Quat err = t.world_q * Quat(w, x, y, z).conjugate();
      if (err.w() < 0) err.coeffs() = -err.coeffs();
      const Vec3 v = t.world_v + opt_.gain_position * (t.world_p - p);
      const Vec3 om = t.world_w + opt_.gain_orientation * err.vec();
      KDL::Twist& tw = twists_[names[e]];
      tw.vel = KDL::Vector(v.x(), v.y(), v.z());
      tw.rot = KDL::Vector(om.x(), om.y(), om.z());
      max_err = std::max(max_err, (t.world_p - p).norm());
    }
    ik_.CartToJnt(q_, twists_, qdot_);
    q_next = q + opt_.dt * qdot_.data;
    return max_err;
  }

 private:
  KDL::Tree tree_;
  KDL::TreeFkSolverPos_recursive fk_;
  KDL::TreeIkSolverVel_wdls ik_;
  ClikOptions opt_;
  KDL::JntArray q_, qdot_;
  KDL::Twists twists_;
};

struct Setup {
  RobotDescription description;
  std::shared_ptr<const RobotModel> model;
  std::unique_ptr<Clik> clik, exact, exact_node;
  std::unique_ptr<KdlClik> kdl;
  VecX q_rest;
  Trajectory trajectory;
  std::vector<std::array<PoseTarget, 2>> samples;
  Setup() {
    const std::string path = std::string(JUGGLER_SOURCE_DIR) + "/" + semi_humanoid::kUrdfRelativePath;
    description = load_urdf_file(path);
    model = std::make_shared<const RobotModel>(description);
    clik = std::make_unique<Clik>(model, semi_humanoid::clik_frames(false), semi_humanoid::clik_options());
    ClikOptions exact_options = semi_humanoid::clik_options();
    exact_options.exact_sigma_min = true;
    exact = std::make_unique<Clik>(model, semi_humanoid::clik_frames(false), exact_options);
    exact_node = std::make_unique<Clik>(model, semi_humanoid::clik_frames(false), exact_options);
    q_rest = semi_humanoid::rest_configuration(*clik);
    kdl = std::make_unique<KdlClik>(description, clik->weights(), clik->options());
    const int steps = static_cast<int>(std::lround(trajectory.t_end / clik->options().dt));
    for (int k = 0; k < steps; ++k) samples.push_back(trajectory.sample(k * clik->options().dt));
  }
};
Setup& setup() {
  static Setup s;
  return s;
}

void BM_ClikStep_Juggler(benchmark::State& state) {
  Setup& s = setup();
  VecX q = s.q_rest, q_next = q;
  std::size_t k = 0;
  for (auto _ : state) {
    const ClikResult r = s.clik->step(q, s.samples[k], GazeTarget{}, q_next);
    benchmark::DoNotOptimize(r);
    q.swap(q_next);
    if (++k == s.samples.size()) { k = 0; q = s.q_rest; }
  }
}
BENCHMARK(BM_ClikStep_Juggler);

void BM_ClikStep_ExactSigmaMin(benchmark::State& state) {
  Setup& s = setup();
  VecX q = s.q_rest, q_next = q;
  std::size_t k = 0;
  for (auto _ : state) {
    const ClikResult r = s.exact->step(q, s.samples[k], GazeTarget{}, q_next);
    benchmark::DoNotOptimize(r);
    q.swap(q_next);
    if (++k == s.samples.size()) { k = 0; q = s.q_rest; }
  }
}
BENCHMARK(BM_ClikStep_ExactSigmaMin);

void BM_ClikStep_KdlTreeWdls(benchmark::State& state) {
  Setup& s = setup();
  VecX q = s.q_rest, q_next = q;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.kdl->step(q, s.samples[k], q_next));
    q.swap(q_next);
    if (++k == s.samples.size()) { k = 0; q = s.q_rest; }
  }
}
BENCHMARK(BM_ClikStep_KdlTreeWdls);

struct Run { double median_us, worst_us, max_err; };
// The simulator's tick under cubic interpolation: a step from q to q_next, then the node
// step at q_next (its joint velocity; its q discarded), the next tick from q_next. With
// the node steps on a second Clik, neither finds the last step's q: nothing is kept (the
// code before the kinematics were kept, with exact_sigma_min the code before this
// benchmark's peers).
Run run_ticks(Clik& clik, Clik& node) {
  Setup& s = setup();
  std::vector<double> times;
  double max_err = 0.0;
  VecX q = s.q_rest, q_next = q, q_node = q;
  for (std::size_t k = 0; k + 1 < s.samples.size(); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const double err = clik.step(q, s.samples[k], GazeTarget{}, q_next).max_position_error;
    node.step(q_next, s.samples[k + 1], GazeTarget{}, q_node);
    times.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    max_err = std::max(max_err, err);
    q.swap(q_next);
  }
  std::sort(times.begin(), times.end());
  return {times[times.size() / 2], times.back(), max_err};
}
void keep_best(Run& best, const Run& r) {
  best = {std::min(best.median_us, r.median_us), std::max(best.worst_us, r.worst_us), std::max(best.max_err, r.max_err)};
}
template <class StepFn>
Run run_trajectory(StepFn step_fn, int repetitions) {
  Setup& s = setup();
  std::vector<double> times;
  double max_err = 0.0;
  for (int rep = 0; rep < repetitions; ++rep) {
    VecX q = s.q_rest, q_next = q;
    for (const auto& targets : s.samples) {
      const auto t0 = std::chrono::steady_clock::now();
      const double err = step_fn(q, targets, q_next);
      times.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      max_err = std::max(max_err, err);
      q.swap(q_next);
    }
  }
  std::sort(times.begin(), times.end());
  return {times[times.size() / 2], times.back(), max_err};
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  Setup& s = setup();
  // Interleave them so that all see the same machine load; 5 passes of 2150 steps.
  Run ours{1e9, 0, 0}, kdl{1e9, 0, 0}, exact{1e9, 0, 0}, tick{1e9, 0, 0}, exact_tick{1e9, 0, 0}, old_tick{1e9, 0, 0};
  int fallbacks = 0, iterations = 0, solves = 0;
  for (int pass = 0; pass < 5; ++pass) {
    keep_best(ours, run_trajectory([&](const VecX& q, const std::array<PoseTarget, 2>& t, VecX& qn) {
      const ClikResult r = s.clik->step(q, t, GazeTarget{}, qn);
      fallbacks += r.sigma_fallbacks;
      iterations += r.sigma_iterations;
      ++solves;
      return r.max_position_error;
    }, 1));
    keep_best(kdl, run_trajectory([&](const VecX& q, const std::array<PoseTarget, 2>& t, VecX& qn) {
      return s.kdl->step(q, t, qn);
    }, 1));
    keep_best(exact, run_trajectory([&](const VecX& q, const std::array<PoseTarget, 2>& t, VecX& qn) {
      return s.exact->step(q, t, GazeTarget{}, qn).max_position_error;
    }, 1));
    keep_best(tick, run_ticks(*s.clik, *s.clik));
    keep_best(exact_tick, run_ticks(*s.exact, *s.exact));
    keep_best(old_tick, run_ticks(*s.exact, *s.exact_node));
  }
  std::printf("juggler Clik:          median %.2f us, worst %.2f us, max tracking error %.4f mm\n", ours.median_us,
              ours.worst_us, 1e3 * ours.max_err);
  std::printf("  exact_sigma_min:     median %.2f us, worst %.2f us, max tracking error %.4f mm\n", exact.median_us,
              exact.worst_us, 1e3 * exact.max_err);
  std::printf("  sigma_min estimate:  %.2f inverse iterations per step, %d eigensolver fallbacks in %d steps\n",
              static_cast<double>(iterations) / solves, fallbacks, solves);
  std::printf("  tick (step + node):  median %.2f us (exact_sigma_min %.2f us; exact, nothing kept %.2f us)\n",
              tick.median_us, exact_tick.median_us, old_tick.median_us);
  std::printf("KDL TreeIkSolverVel_wdls: median %.2f us, worst %.2f us, max tracking error %.4f mm\n", kdl.median_us,
              kdl.worst_us, 1e3 * kdl.max_err);
  std::printf("RESULT clik step_us=%.3f ratio_kdl=%.3f max_err_mm=%.4f kdl_step_us=%.3f kdl_max_err_mm=%.4f "
              "exact_step_us=%.3f ratio_exact=%.3f tick_us=%.3f exact_tick_us=%.3f old_tick_us=%.3f ratio_tick_old=%.3f\n",
              ours.median_us, ours.median_us / kdl.median_us, 1e3 * ours.max_err, kdl.median_us, 1e3 * kdl.max_err,
              exact.median_us, ours.median_us / exact.median_us, tick.median_us, exact_tick.median_us,
              old_tick.median_us, tick.median_us / old_tick.median_us);
  return 0;
}
