// The smallest singular value CLIK's adaptive damping uses (include/juggler/robot/clik.h,
// kSigmaMinTolerance): the block inverse iteration's estimate against an independent
// peer, Eigen's JacobiSVD of the weighted Jacobian itself (one-sided Jacobi on Jw, not on
// Jw Jw^T: accurate to eps * sigma_max in sigma), on random configurations of the
// shipped semi-humanoid (12 rows, two arms) and on a 6R arm swept into its elbow
// singularity (sigma_min proportional to the elbow angle, down to 1e-7), cold and warm;
// the bound holds and the estimate, not the fallback, gave it; no heap allocation.
#define EIGEN_RUNTIME_NO_MALLOC
#include "alloc_counter.h"
#include "juggler/robot/clik.h"
#include "juggler/robot/semi_humanoid.h"

#include <gtest/gtest.h>
#include <kdl/tree.hpp>

#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <random>

using namespace juggler;
using namespace juggler::robot;

namespace {

// The weighted primary Jacobian of a Clik at q, from the kinematics API (the peer's input).
MatX weighted_jacobian(const Clik& clik, const VecX& q) {
  const RobotModel& m = clik.model();
  KinematicsData d(m);
  forward_kinematics(m, d, q);
  MatX J = MatX::Zero(6 * clik.num_end_effectors(), m.nq());
  for (int e = 0; e < clik.num_end_effectors(); ++e) {
    const int f = clik.end_effector_frame(e);
    auto block = J.middleRows(6 * e, 6);
    frame_jacobian(m, d, m.chain_to(f), d.world_T_frame[static_cast<std::size_t>(f)].translation(), block);
  }
  fold_mimic_columns(m, J);
  return J * clik.weights().cwiseSqrt().asDiagonal();
}

// One step at q with targets at the current poses: the reported sigma_min against the peer.
struct Check {
  double estimate = 0, exact = 0, trace = 0;
  int fallbacks = 0, iterations = 0;
};
Check check_at(Clik& clik, const VecX& q) {
  KinematicsData d(clik.model());
  forward_kinematics(clik.model(), d, q);
  std::array<PoseTarget, kClikMaxEndEffectors> targets{};
  for (int e = 0; e < clik.num_end_effectors(); ++e) {
    const Iso3& T = d.world_T_frame[static_cast<std::size_t>(clik.end_effector_frame(e))];
    targets[static_cast<std::size_t>(e)].world_p = T.translation();
    targets[static_cast<std::size_t>(e)].world_q = Quat(T.linear());
  }
  VecX q_next = q;
  const ClikResult r = clik.step(q, targets.data(), GazeTarget{}, q_next);
  EXPECT_GE(static_cast<int>(r.status), 0) << to_string(r.status);
  const MatX Jw = weighted_jacobian(clik, q);
  const Eigen::JacobiSVD<MatX> svd(Jw);
  Check c;
  c.estimate = r.min_singular_value;
  c.exact = svd.singularValues()[svd.singularValues().size() - 1];
  c.trace = Jw.squaredNorm();   // trace(Jw Jw^T)
  c.fallbacks = r.sigma_fallbacks;
  c.iterations = r.sigma_iterations;
  return c;
}

// The bound of clik.h: s <= est <= s / sqrt(1 - tol), or est^2 below the floor when s^2 is
// (numerically singular), up to rounding of the Gram matrix, 64 eps trace(Jw Jw^T) in s^2.
// Returns the relative error (est - s) / s where it is defined (s^2 well above rounding).
double expect_within_bound(const Check& c, const char* what, double x) {
  const double rounding = 64.0 * 2.2e-16 * c.trace;
  const double s2 = c.exact * c.exact, e2 = c.estimate * c.estimate;
  const double floor = kSigmaMinFloor * c.trace;
  EXPECT_GE(e2, s2 - rounding) << what << " " << x << ": estimate " << c.estimate << " below exact " << c.exact;
  if (e2 > floor + rounding)
    EXPECT_LE(e2, s2 / (1.0 - kSigmaMinTolerance) + rounding)
        << what << " " << x << ": estimate " << c.estimate << " exact " << c.exact;
  else
    EXPECT_LE(s2, floor + rounding) << what << " " << x << ": floor taken with s = " << c.exact;
  return s2 > 1e4 * rounding ? (c.estimate - c.exact) / c.exact : 0.0;
}

// A 6R arm: base yaw, shoulder pitch, 0.4 m, elbow pitch, 0.4 m, a Z-Y-Z wrist, 0.1 m to
// the tool. Stretched (elbow 0) it loses the radial direction: sigma_min ~ 0.2 |q_elbow|.
std::shared_ptr<const RobotModel> six_r_arm() {
  KDL::Tree tree("base");
  const char* names[6] = {"l1", "l2", "l3", "l4", "l5", "l6"};
  const KDL::Joint::JointType types[6] = {KDL::Joint::RotZ, KDL::Joint::RotY, KDL::Joint::RotY,
                                          KDL::Joint::RotZ, KDL::Joint::RotY, KDL::Joint::RotZ};
  const double lengths[6] = {0.1, 0.4, 0.4, 0.0, 0.0, 0.1};
  std::string parent = "base";
  for (int i = 0; i < 6; ++i) {
    const KDL::Segment seg(names[i], KDL::Joint(std::string("j") + std::to_string(i + 1), types[i]),
                           KDL::Frame(KDL::Vector(0.0, 0.0, lengths[i])));
    tree.addSegment(seg, parent);
    parent = names[i];
  }
  return std::make_shared<const RobotModel>(tree);
}

ClikOptions plain_options() {
  ClikOptions o;
  o.limit_buffer = 0.0;   // one weighted solve per step: the reported value is pass 1's
  return o;
}

}  // namespace

TEST(ClikSigmaMin, RandomConfigurationsOfTheSemiHumanoidWithinTheBound) {
  const auto model = semi_humanoid::load_model(std::string(JUGGLER_SOURCE_DIR) + "/" + semi_humanoid::kUrdfRelativePath);
  ClikOptions o = semi_humanoid::clik_options();
  o.limit_buffer = 0.0;
  Clik clik(model, semi_humanoid::clik_frames(false), o);
  std::mt19937 rng(7);
  double worst = 0.0;
  int fallbacks = 0, iterations = 0;
  const int trials = 400;
  VecX q = model->neutral_configuration();
  for (int k = 0; k < trials; ++k) {
    // Every 20th a jump (a cold-like start), else a small move (the warm start of a run).
    const double spread = k % 20 == 0 ? 0.6 : 0.01;
    for (int i = 0; i < q.size(); ++i) q[i] += std::normal_distribution<double>(0.0, spread)(rng);
    model->apply_mimic(q);
    const Check c = check_at(clik, q);
    worst = std::max(worst, std::abs(expect_within_bound(c, "trial", k)));
    fallbacks += c.fallbacks;
    iterations += c.iterations;
  }
  std::printf("semi-humanoid: worst relative error %.3g (bound %.3g), %d fallbacks, %.2f iterations per step\n", worst,
              1.0 / std::sqrt(1.0 - kSigmaMinTolerance) - 1.0, fallbacks, static_cast<double>(iterations) / trials);
  EXPECT_LE(worst, 1.0 / std::sqrt(1.0 - kSigmaMinTolerance) - 1.0 + 1e-12);
  EXPECT_LE(fallbacks, trials / 20);   // the estimate, not the eigensolver, gave the figures
}

TEST(ClikSigmaMin, SixRArmSweptIntoItsElbowSingularity) {
  const auto model = six_r_arm();
  ASSERT_EQ(model->nq(), 6);
  ClikFrames frames;
  frames.end_effectors = {"l6"};
  for (const bool warm : {false, true}) {
    Clik clik(model, frames, plain_options());
    double worst = 0.0, smallest = 1.0;
    int fallbacks = 0;
    int cases = 0;
    for (double elbow = 0.5; elbow > 1e-7; elbow *= warm ? 0.9 : 0.3) {
      VecX q(6);
      q << 0.3, 0.4, elbow, -0.5, 0.7, 0.2;
      if (!warm) {   // a fresh Clik: the cold start
        Clik cold(model, frames, plain_options());
        const Check c = check_at(cold, q);
        worst = std::max(worst, std::abs(expect_within_bound(c, "cold elbow", elbow)));
        fallbacks += c.fallbacks;
        smallest = std::min(smallest, c.exact);
      } else {
        const Check c = check_at(clik, q);
        worst = std::max(worst, std::abs(expect_within_bound(c, "warm elbow", elbow)));
        fallbacks += c.fallbacks;
        smallest = std::min(smallest, c.exact);
      }
      ++cases;
    }
    std::printf("6R elbow sweep (%s): %d cases, smallest sigma %.3g, worst relative error %.3g, %d fallbacks\n",
                warm ? "warm" : "cold", cases, smallest, worst, fallbacks);
    EXPECT_LT(smallest, 1e-6);   // the sweep reached the singularity
    EXPECT_LE(worst, 1.0 / std::sqrt(1.0 - kSigmaMinTolerance) - 1.0 + 1e-12);
    if (warm) {
      EXPECT_LE(fallbacks, cases / 10);
    }
  }
}

TEST(ClikSigmaMin, EstimateAndExactOptionAgreeOnTheDampingAwayFromTheThreshold) {
  // Far from the threshold eps the damping is the floor in both (bit-identical steps);
  // below it lambda^2 = lambda_max^2 (1 - (s/eps)^2) differs by at most 2 lambda_max^2 x
  // the relative error of s.
  const auto model = six_r_arm();
  ClikFrames frames;
  frames.end_effectors = {"l6"};
  ClikOptions exact = plain_options();
  exact.exact_sigma_min = true;
  Clik a(model, frames, plain_options()), b(model, frames, exact);
  for (const double elbow : {0.5, 0.2, 0.05, 0.01, 1e-3, 1e-5}) {
    VecX q(6);
    q << 0.3, 0.4, elbow, -0.5, 0.7, 0.2;
    const Check ca = check_at(a, q), cb = check_at(b, q);
    EXPECT_EQ(cb.fallbacks, 0);
    EXPECT_EQ(cb.iterations, 0);   // the exact option runs no iteration
    const double lmax2 = plain_options().damping * plain_options().damping;
    const double eps = plain_options().singular_threshold;
    auto lambda2 = [&](double s) { return s < eps ? lmax2 * (1.0 - (s / eps) * (s / eps)) : 0.0; };
    EXPECT_NEAR(lambda2(ca.estimate), lambda2(cb.estimate), 2.0 * lmax2 * 5.1e-5 + 1e-15) << elbow;
  }
}

TEST(ClikSigmaMin, NoHeapAllocationInTheEstimate) {
  const auto model = six_r_arm();
  ClikFrames frames;
  frames.end_effectors = {"l6"};
  Clik clik(model, frames, plain_options());
  VecX q(6);
  q << 0.3, 0.4, 0.5, -0.5, 0.7, 0.2;
  check_at(clik, q);   // warm-up (the check itself allocates; the step below must not)
  std::array<PoseTarget, 1> targets{};
  targets[0].world_p = Vec3(0.1, 0.2, 0.8);
  VecX q_next = q;
  unsigned long count = 0;
  int iterations = 0;
  {
    juggler::test::AllocationCounter counter;
    Eigen::internal::set_is_malloc_allowed(false);
    for (double elbow = 0.5; elbow > 1e-6; elbow *= 0.5) {   // near singular: the refactorisation too
      q[2] = elbow;
      iterations += clik.step(q, targets, GazeTarget{}, q_next).sigma_iterations;
    }
    Eigen::internal::set_is_malloc_allowed(true);
    count = counter.count();
  }
  EXPECT_EQ(count, 0u);
  EXPECT_GT(iterations, 0);
}
