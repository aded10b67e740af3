#pragma once
// Closed-loop inverse kinematics for a tree robot with several end effectors (docs/model.md
// section 6; Siciliano et al. 2010, section 3.7):
//
//   qdot = W^1/2 Jw# (v_d + K e) + (lower-priority gaze task) + (null-space joint-limit term)
//
// - primary task: the end effectors stacked (6 rows each: linear velocity of the frame
//   origin, angular velocity; world frame). Position error p_d - p; orientation error the
//   vector part of Q_d * Q^-1 with its scalar part made >= 0.
// - Jw = J W^1/2, W = diag(joint weights); a weight of 0 locks a joint (the base by
//   default on the semi-humanoid). Jw# = Jw^T (Jw Jw^T + lambda^2 I)^-1, damped least
//   squares with fixed or adaptive damping (lambda^2 = lambda_max^2 (1 - (s/eps)^2) when
//   the smallest singular value s of Jw drops below eps). s comes from a warm-started
//   block inverse iteration on the Cholesky factorisation the solve needs anyway,
//   certified to a relative error <= 5.1e-5 (kSigmaMinTolerance; the full eigensolver
//   when it is not certified, or always with ClikOptions::exact_sigma_min).
// - optional gaze task (2 rows, lower priority, projected into the primary null space):
//   the optical axis of a camera frame points at a target point.
// - joint limits: a null-space gradient pushes joints towards mid-range, and a joint that
//   moves towards a limit inside the buffer zone has its weight scaled down smoothly to 0
//   at the limit (weighted least norm, Chan & Dubey 1995).
// - hard joint bounds (docs/timing.md, "CLIK within the limits"): each step's joint
//   velocity stays within the velocity limits and within the position limits folded into
//   velocity bounds ((lower - q)/dt <= qdot <= (upper - q)/dt), so q never leaves its
//   range. The lower-priority motion (gaze, null space) is cut first; if the primary
//   motion alone breaks a bound, the most overdriven joint is saturated at its bound and
//   the other joints take over its share of the task (saturation in the null space,
//   Flacco, De Luca, Khatib 2012), up to max_saturations joints (ClikResult::saturated_joints: the task
//   is met). If that cannot meet the task within the bounds, the primary motion is scaled
//   uniformly (direction kept; kVelocityLimited: the task is slowed).
// - first-order integration q_next = q + dt qdot (1 kHz, K = 500 1/s by default).
//
// The model is immutable and shared (std::shared_ptr, no dangling reference); a Clik
// object owns its preallocated workspace: step() does no heap allocation, no string
// lookup and never throws. One Clik per thread. A step at the q of the last step (bit for
// bit: the cubic interpolation's node step, then the next tick's step) keeps that step's
// kinematics, Jacobians and nominal factorisation: the same figures, without recomputing.
// The worst case of a step: one forward kinematics, 2 + max_saturations weighted solves,
// each one or two Cholesky factorisations of rows x rows (rows = 6 end effectors),
// kSigmaMinIterations block inverse iterations, two certificate factorisations and, when
// not certified, the eigensolver.
//
// Velocity of the motion: qdot is the constant joint velocity over [t, t + dt]. With the
// targets sampled at t it runs ahead of v_d(t) by about dt * a / 2 (a = task
// acceleration), i.e. it matches v_d(t + dt/2); the velocity of the joint motion at a
// sample instant is the mean of the two adjacent steps' qdot (central difference).
#include "juggler/core/status.h"
#include "juggler/core/types.h"
#include "juggler/robot/robot_model.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <array>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace juggler::robot {

enum class ClikStatus : int {
  kOk = 0,
  kVelocityLimited = 1,    ///< the primary task was slowed to respect joint velocity limits
  kJointLimitSlowed = 2,   ///< a joint moving towards a near limit was slowed (weighting)
  kNearSingular = 3,       ///< smallest singular value below the threshold, damping active
  kSecondaryLimited = 4,   ///< gaze / null-space motion cut by velocity limits (primary intact)
  kInvalidInput = -1,      ///< NaN/inf or wrong size in q or a target: q_next = q
  kNumericalFailure = -2,  ///< factorisation failed or a non-finite result: q_next = q
};
// Joints run at a bound while the others meet the task (saturation in the null space) is
// the designed behaviour, not a degradation: kOk (or another status that applies), with
// ClikResult::saturated_joints > 0.
JUGGLER_STATUS_NAMES(ClikStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kVelocityLimited, "velocity limited: qdot scaled down to respect joint velocity limits"),
    JUGGLER_STATUS_ROW(kJointLimitSlowed, "joint limit: a joint moving towards a near limit was slowed"),
    JUGGLER_STATUS_ROW(kNearSingular, "near singular: smallest singular value below threshold, damping active"),
    JUGGLER_STATUS_ROW(kSecondaryLimited, "secondary limited: gaze/null-space motion cut by joint velocity limits"),
    JUGGLER_STATUS_ROW(kInvalidInput, "invalid input: NaN/inf or wrong size in q or a target"),
    JUGGLER_STATUS_ROW(kNumericalFailure, "numerical failure: factorisation failed or non-finite result"));

inline constexpr int kClikMaxEndEffectors = 4;
/// The smallest singular value s of the weighted Jacobian Jw, without exact_sigma_min:
/// the estimate s_est satisfies s <= s_est <= s / sqrt(1 - kSigmaMinTolerance) (relative
/// error <= 5.1e-5), or s_est^2 is below kSigmaMinFloor * trace(Jw Jw^T) (numerically
/// singular: s is as well), up to rounding of order 1e-16 trace(Jw Jw^T). At most
/// kSigmaMinIterations inverse iterations and two Cholesky factorisations of the
/// rows x rows matrix per solve; when they do not certify the bound, the full eigensolver
/// (the fallback, ClikResult::sigma_fallbacks).
inline constexpr double kSigmaMinTolerance = 1e-4;
inline constexpr double kSigmaMinFloor = 1e-13;
inline constexpr int kSigmaMinIterations = 8;

struct ClikOptions {
  double dt = 1e-3;                ///< integration step (s), in (0, 0.1]
  double gain_position = 500.0;    ///< K for the position rows (1/s), in (0, 2/dt)
  /// K for the orientation rows (1/s), in (0, 4/dt). The error is the quaternion vector
  /// part (sin(angle/2) axis), so the orientation converges at gain_orientation / 2.
  double gain_orientation = 500.0;
  enum class Damping : int { kFixed = 0, kAdaptive = 1 };
  Damping damping_mode = Damping::kAdaptive;
  double damping = 0.05;           ///< lambda (fixed) or lambda_max (adaptive), >= 0
  double singular_threshold = 0.05;  ///< eps of the adaptive damping and of kNearSingular, > 0
  /// Compute the weighted Jacobian's smallest singular value each step (an eigenvalue
  /// decomposition; ClikResult::min_singular_value, kNearSingular). false: not computed
  /// (reported as inf), only with Damping::kFixed (the feasibility preview's velocity solve).
  bool singular_values = true;
  /// Joint weights: 1 for every joint, then 0 for locked_joints, then overrides. >= 0.
  std::vector<std::string> locked_joints;
  std::vector<std::pair<std::string, double>> joint_weights;
  double null_space_gain = 2.0;    ///< k0 of the mid-range gradient (1/s), >= 0 (0: off)
  double limit_buffer = 0.05;      ///< slow-down zone near each limit, fraction of range, in [0, 0.5)
  bool respect_velocity_limits = true;
  /// Hard position limits: a step never takes a joint past its URDF limit (see the header).
  bool respect_position_limits = true;
  /// Joints saturated at their bound, one by one, before the task is scaled, in [0, 32]
  /// (each costs one more weighted solve: the worst case of a step).
  int max_saturations = 4;
  double velocity_limit_fraction = 1.0;  ///< fraction of the URDF velocity limit used, in (0, 1]
  double gaze_gain = 40.0;         ///< gaze task gain (1/s), >= 0
  double gaze_damping = 0.05;      ///< damping of the gaze task, >= 0
  /// The smallest singular value of the weighted Jacobian (adaptive damping, kNearSingular):
  /// false, warm-started inverse iteration on the damped factorisation each solve needs
  /// anyway, certified to kSigmaMinTolerance (src/robot/clik.cpp); true, a full symmetric
  /// eigensolver on every solve (the reference, several times slower).
  bool exact_sigma_min = false;
  /// Throws std::invalid_argument naming the field and its expected range.
  void validate() const;
};

/// The frames CLIK controls, resolved to indices when the Clik is built.
struct ClikFrames {
  std::vector<std::string> end_effectors;   ///< 1..kClikMaxEndEffectors frames (paddles)
  std::string gaze_frame;                   ///< camera frame ("" for no gaze task)
  Vec3 gaze_axis = Vec3::UnitZ();           ///< optical axis in the gaze frame
};

/// Desired pose and twist of one end effector (world frame; w is the angular velocity).
struct PoseTarget {
  Vec3 world_p = Vec3::Zero();
  Quat world_q = Quat::Identity();
  Vec3 world_v = Vec3::Zero();
  Vec3 world_w = Vec3::Zero();
};

/// Point the gaze frame's optical axis at world_p (moving at world_v), if active.
struct GazeTarget {
  bool active = false;
  Vec3 world_p = Vec3::Zero();
  Vec3 world_v = Vec3::Zero();
};

/// The most steps one Clik::solve takes: 1.25 times the default 20,000, about 1 s for the
/// 21-joint robot with two end effectors (docs/bad_input.md).
inline constexpr int kMaxClikSolveSteps = 25000;

struct ClikResult {
  ClikStatus status = ClikStatus::kOk;
  int iterations = 1;                  ///< CLIK steps taken (1 for step())
  /// Errors at the input q, per end effector: |p_d - p| (m) and rotation angle (rad).
  std::array<double, kClikMaxEndEffectors> position_error{};
  std::array<double, kClikMaxEndEffectors> orientation_error{};
  double max_position_error = 0.0;     ///< m
  double max_orientation_error = 0.0;  ///< rad
  double gaze_error = 0.0;             ///< angle between optical axis and target (rad)
  double min_singular_value = 0.0;     ///< of the weighted primary Jacobian
  double damping = 0.0;                ///< lambda used
  int sigma_iterations = 0;            ///< inverse iterations for min_singular_value, summed over the step's solves
  int sigma_fallbacks = 0;             ///< solves where the estimate was not certified and the eigensolver ran
  /// < 1 when the limits kept the primary task from being met: the uniform scale applied
  /// (kVelocityLimited).
  double velocity_scale = 1.0;
  int saturated_joints = 0;            ///< joints run at their bound with the task met by the others (> 0: saturated; not a degradation)
  double secondary_scale = 1.0;        ///< < 1 when they cut the gaze / null-space motion
  int slowed_joints = 0;               ///< joints slowed near a limit
  double time_us = 0.0;                ///< wall time of the call
};

class Clik {
 public:
  /// Resolves frames, joints and weights; throws std::invalid_argument on a bad name or option.
  Clik(std::shared_ptr<const RobotModel> model, const ClikFrames& frames, const ClikOptions& options = {});

  /// One CLIK step from q: q_next = q + dt qdot. `targets` holds num_end_effectors()
  /// entries. No allocation, no throw. On failure (< 0) q_next = q and qdot = 0.
  ClikResult step(const Eigen::Ref<const VecX>& q, const PoseTarget* targets, const GazeTarget& gaze,
                  Eigen::Ref<VecX> q_next);
  template <std::size_t N>
  ClikResult step(const Eigen::Ref<const VecX>& q, const std::array<PoseTarget, N>& targets, const GazeTarget& gaze,
                  Eigen::Ref<VecX> q_next) {
    if (static_cast<int>(N) != num_end_effectors()) return invalid_count(q, q_next);
    // (N checked at run time: one Clik type serves any number of end effectors)
    return step(q, targets.data(), gaze, q_next);
  }

  /// Converge to fixed poses (zero target velocity) from q: repeated steps until every
  /// position error < position_tol and orientation error < orientation_tol, or max_steps.
  /// Setup-time helper (the rest configuration); result.iterations = steps taken.
  /// max_steps outside [1, kMaxClikSolveSteps] or a tolerance that is NaN or negative:
  /// kInvalidInput, no step taken, q unchanged (docs/bad_input.md).
  ClikResult solve(VecX& q, const PoseTarget* targets, const GazeTarget& gaze, int max_steps = 20000,
                   double position_tol = 1e-10, double orientation_tol = 1e-10);

  const RobotModel& model() const { return *model_; }
  std::shared_ptr<const RobotModel> model_ptr() const { return model_; }
  const ClikOptions& options() const { return options_; }
  int num_end_effectors() const { return static_cast<int>(ee_frames_.size()); }
  int end_effector_frame(int i) const { return ee_frames_[static_cast<std::size_t>(i)]; }
  int gaze_frame() const { return gaze_frame_; }
  /// Joint weights after options (0 = locked).
  const VecX& weights() const { return weights_; }
  /// Joint velocity of the last step (constant over [t, t + dt]).
  const VecX& qdot() const { return qdot_; }
  /// Kinematics at the q of the last step (frame poses, before integration).
  const KinematicsData& kinematics() const { return kin_; }

 private:
  ClikResult invalid_count(const Eigen::Ref<const VecX>& q, Eigen::Ref<VecX> q_next);
  // The steps of step(), in order (src/robot/clik.cpp). Each returns false on a numerical
  // failure where it can fail.
  bool valid_input(const Eigen::Ref<const VecX>& q, const PoseTarget* targets, const GazeTarget& gaze,
                   const Eigen::Ref<VecX>& q_next) const;
  void primary_task(const Eigen::Ref<const VecX>& q, const PoseTarget* targets, ClikResult& result);  // FK, errors, J
  void gaze_task(const GazeTarget& gaze, ClikResult& result);                                       // Jg, rg
  bool weighted_passes(const Eigen::Ref<const VecX>& q, bool gaze_active, ClikResult& result);       // nominal, near limits
  void joint_bounds(const Eigen::Ref<const VecX>& q);                                               // lo_, hi_
  bool respect_bounds(ClikResult& result);  // secondary cut, saturation, uniform scale
  bool integrate(const Eigen::Ref<const VecX>& q, Eigen::Ref<VecX> q_next) const;
  // One weighted solve with column scales s_ (fills u_ -> qdot_). Returns false on failure.
  // nominal: the nominal weights (pass 1), whose factorisation may be kept for the next step.
  bool solve_weighted(bool gaze_active, double& min_sv, double& lambda, bool nominal = false);
  bool factorise_damped(double& min_sv, double& lambda);  // Jw_, A_, llt_: the damping
  // The smallest eigenvalue of A_ from llt_ = chol(A_ + delta I); false: not certified.
  bool smallest_eigenvalue(double delta, double& mu);
  void primary_and_null_space();                          // y_, u_, u0_
  bool project_gaze();                                    // the gaze task in the primary null space
  bool split_priorities();                                // qdot1_, qdot2_, qdot_
  bool within_bounds(const VecX& v) const;
  double cut_secondary();                                 // alpha
  bool saturate_in_null_space(int& saturated);
  bool saturation_meets_task(int saturated);
  double scale_primary();                                 // the uniform scale

  std::shared_ptr<const RobotModel> model_;
  ClikOptions options_;
  std::vector<int> ee_frames_;
  std::vector<std::vector<int>> ee_chains_;
  int gaze_frame_ = -1;
  std::vector<int> gaze_chain_;
  Vec3 gaze_axis_ = Vec3::UnitZ();
  VecX weights_, vmax_, mid_, inv_range_, lower_, upper_;
  VecX lo_, hi_, qsat_, qfree_, r0_;  // this step's joint velocity bounds; saturated joints
  std::vector<int> limited_joints_;   // joints with finite limits and weight > 0

  // Workspace (sized at construction).
  KinematicsData kin_;
  MatX J_, Jw_, Jg6_, Jg_, Jgw_, M_, B_;
  MatX A_, Ad_, C_;                    // Jw Jw^T; + lambda^2 I; - the certificate's shift
  VecX r_, y_, u_, u0_, tmp_m_, qdot_, qdot1_, qdot2_, s_, f_, kin_q_;
  Eigen::Matrix<double, 2, 1> rg_, tmp2_;
  Eigen::Matrix2d G_;
  Eigen::LLT<MatX> llt_;
  Eigen::LLT<MatX> llt_cert_;
  Eigen::SelfAdjointEigenSolver<MatX> eig_;
  MatX X_;                             // block inverse iteration: two vectors per solve of a step
  Eigen::Matrix<double, Eigen::Dynamic, 2> Z_, AZ_;
  int solve_index_ = 0;                // this step's solves so far
  // What is kept from the last step for a step at the same q (bit for bit): kin_, J_ and
  // Jg6_; the nominal solve's Jw_, A_, llt_ while no other solve has overwritten them.
  bool kin_valid_ = false, gaze_jacobian_valid_ = false, nominal_valid_ = false;
  double nominal_min_sv_ = 0.0, nominal_lambda_ = 0.0;
  int sigma_iterations_ = 0, sigma_fallbacks_ = 0;  // this step's counts
};

}  // namespace juggler::robot

