// Multi-end-effector CLIK (see include/juggler/robot/clik.h).
#include "juggler/robot/clik.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace juggler::robot {

namespace {
void require(bool ok, const std::string& field, const std::string& range, double value) {
  if (!ok)
    throw std::invalid_argument("ClikOptions::" + field + " = " + std::to_string(value) + ": expected " + range);
}
bool finite3(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }
// The cold start of the inverse iteration: fixed vectors with no symmetry (not
// orthogonal to the eigenvectors a symmetric robot's mirrored arms give), orthonormal.
bool orthonormalise(Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, 2>> X) {
  for (int pass = 0; pass < 2; ++pass) {   // Gram-Schmidt, twice (Giraud et al. 2005)
    const double n0 = X.col(0).norm();
    if (!(n0 > 0.0) || !std::isfinite(n0)) return false;
    X.col(0) /= n0;
    X.col(1) -= X.col(0).dot(X.col(1)) * X.col(0);
    const double n1 = X.col(1).norm();
    if (!(n1 > 1e-300) || !std::isfinite(n1)) return false;
    X.col(1) /= n1;
  }
  return true;
}
void reset_warm_start(Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, 2>> X) {
  for (int i = 0; i < X.rows(); ++i) {
    X(i, 0) = 1.0 + 0.37 * i;
    X(i, 1) = std::cos(1.3 * i + 0.4);
  }
  orthonormalise(X);
}
}  // namespace

void ClikOptions::validate() const {
  require(std::isfinite(dt) && dt > 0.0 && dt <= 0.1, "dt", "a step in (0, 0.1] s", dt);
  require(std::isfinite(gain_position) && gain_position > 0.0 && gain_position * dt < 2.0, "gain_position",
          "K in (0, 2/dt) 1/s (stable first-order integration)", gain_position);
  require(std::isfinite(gain_orientation) && gain_orientation > 0.0 && gain_orientation * dt < 4.0,
          "gain_orientation", "K in (0, 4/dt) 1/s", gain_orientation);
  require(damping_mode == Damping::kFixed || damping_mode == Damping::kAdaptive, "damping_mode", "kFixed or kAdaptive",
          static_cast<double>(damping_mode));
  require(std::isfinite(damping) && damping >= 0.0, "damping", "lambda >= 0", damping);
  require(singular_values || damping_mode == Damping::kFixed, "singular_values",
          "true with the adaptive damping (it needs the smallest singular value)", singular_values ? 1.0 : 0.0);
  require(std::isfinite(singular_threshold) && singular_threshold > 0.0, "singular_threshold", "eps > 0",
          singular_threshold);
  for (const auto& w : joint_weights)
    require(std::isfinite(w.second) && w.second >= 0.0, "joint_weights['" + w.first + "']", "a weight >= 0", w.second);
  require(std::isfinite(null_space_gain) && null_space_gain >= 0.0, "null_space_gain", "k0 >= 0 1/s", null_space_gain);
  require(std::isfinite(limit_buffer) && limit_buffer >= 0.0 && limit_buffer < 0.5, "limit_buffer",
          "a fraction of the joint range in [0, 0.5)", limit_buffer);
  require(std::isfinite(velocity_limit_fraction) && velocity_limit_fraction > 0.0 && velocity_limit_fraction <= 1.0,
          "velocity_limit_fraction", "a fraction in (0, 1]", velocity_limit_fraction);
  require(std::isfinite(gaze_gain) && gaze_gain >= 0.0, "gaze_gain", ">= 0 1/s", gaze_gain);
  require(std::isfinite(gaze_damping) && gaze_damping >= 0.0, "gaze_damping", ">= 0", gaze_damping);
  require(max_saturations >= 0 && max_saturations <= 32, "max_saturations", "an integer in [0, 32]",
          static_cast<double>(max_saturations));
}

Clik::Clik(std::shared_ptr<const RobotModel> model, const ClikFrames& frames, const ClikOptions& options)
    : model_(std::move(model)), options_(options), kin_(model_ ? *model_ : throw std::invalid_argument("Clik: null model")) {
  options_.validate();
  const RobotModel& m = *model_;
  const int n = m.nq();
  if (frames.end_effectors.empty() || static_cast<int>(frames.end_effectors.size()) > kClikMaxEndEffectors)
    throw std::invalid_argument("ClikFrames::end_effectors: expected 1.." + std::to_string(kClikMaxEndEffectors) +
                                " frames, got " + std::to_string(frames.end_effectors.size()));
  for (const auto& name : frames.end_effectors) {
    const int f = m.require_frame(name);
    ee_frames_.push_back(f);
    ee_chains_.push_back(m.chain_to(f));
  }
  if (!frames.gaze_frame.empty()) {
    gaze_frame_ = m.require_frame(frames.gaze_frame);
    gaze_chain_ = m.chain_to(gaze_frame_);
    if (!finite3(frames.gaze_axis) || frames.gaze_axis.norm() < 1e-9)
      throw std::invalid_argument("ClikFrames::gaze_axis: expected a finite non-zero vector");
    gaze_axis_ = frames.gaze_axis.normalized();
  }

  weights_ = VecX::Ones(n);
  for (const auto& name : options_.locked_joints) weights_[m.require_joint(name)] = 0.0;
  for (const auto& w : options_.joint_weights) weights_[m.require_joint(w.first)] = w.second;
  for (int i = 0; i < n; ++i)
    if (m.joints()[static_cast<std::size_t>(i)].is_mimic()) weights_[i] = 0.0;   // follows its master
  lower_ = m.lower_limits();
  upper_ = m.upper_limits();
  vmax_ = m.velocity_limits() * options_.velocity_limit_fraction;
  mid_ = VecX::Zero(n);
  inv_range_ = VecX::Zero(n);
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(lower_[i]) && std::isfinite(upper_[i]) && upper_[i] > lower_[i] && weights_[i] > 0.0) {
      mid_[i] = 0.5 * (lower_[i] + upper_[i]);
      inv_range_[i] = 1.0 / (upper_[i] - lower_[i]);
      limited_joints_.push_back(i);
    }
  }

  const int rows = 6 * num_end_effectors();
  J_ = MatX::Zero(rows, n);
  Jw_ = MatX::Zero(rows, n);
  Jg6_ = MatX::Zero(6, n);
  Jg_ = MatX::Zero(2, n);
  Jgw_ = MatX::Zero(2, n);
  M_ = MatX::Zero(2, n);
  B_ = MatX::Zero(rows, 2);
  A_ = MatX::Zero(rows, rows);
  Ad_ = MatX::Zero(rows, rows);
  C_ = MatX::Zero(rows, rows);
  X_ = MatX::Zero(rows, 2 * (2 + options_.max_saturations));   // pass 1, pass 2, the saturation solves
  for (int j = 0; j < X_.cols(); j += 2) reset_warm_start(X_.middleCols<2>(j));
  Z_ = MatX::Zero(rows, 2);
  AZ_ = MatX::Zero(rows, 2);
  r_ = VecX::Zero(rows);
  y_ = VecX::Zero(rows);
  tmp_m_ = VecX::Zero(rows);
  u_ = VecX::Zero(n);
  lo_ = VecX::Zero(n);
  hi_ = VecX::Zero(n);
  qsat_ = VecX::Zero(n);
  qfree_ = VecX::Zero(n);
  r0_ = VecX::Zero(rows);
  u0_ = VecX::Zero(n);
  kin_q_ = VecX::Zero(n);
  qdot_ = VecX::Zero(n);
  qdot1_ = VecX::Zero(n);
  qdot2_ = VecX::Zero(n);
  s_ = VecX::Zero(n);
  f_ = VecX::Ones(n);
  // Sized by a first decomposition, never by move-assigning Eigen::LLT<MatX>(rows) or
  // SelfAdjointEigenSolver<MatX>(rows): those constructors leave m_info uninitialised in
  // Eigen 3.4 and the assignment copies it (UBSan: "load of value 32767, which is not a
  // valid value for type 'ComputationInfo'"). compute() sizes and sets every member.
  llt_.compute(MatX::Identity(rows, rows));
  llt_cert_.compute(MatX::Identity(rows, rows));
  eig_.compute(MatX::Identity(rows, rows), Eigen::EigenvaluesOnly);
}

ClikResult Clik::invalid_count(const Eigen::Ref<const VecX>& q, Eigen::Ref<VecX> q_next) {
  ClikResult result;
  result.status = ClikStatus::kInvalidInput;
  if (q_next.size() == q.size()) q_next = q;
  qdot_.setZero();
  return result;
}

// The weighted damped least-squares solve (docs/model.md section 6) in four steps:
// factorise (damping), the primary and null-space terms, the gaze projection, the split
// into qdot1 (primary) and qdot2 (lower priority).
bool Clik::solve_weighted(bool gaze_active, double& min_sv, double& lambda, bool nominal) {
  // The nominal weights at the q of the last step whose last solve was the nominal one
  // (the cubic interpolation's node step, then the next tick's step): Jw_, A_ and llt_
  // hold that factorisation still, bit for bit what factorise_damped would recompute.
  if (nominal && nominal_valid_) {
    min_sv = nominal_min_sv_;
    lambda = nominal_lambda_;
  } else {
    nominal_valid_ = false;
    if (!factorise_damped(min_sv, lambda)) return false;
    nominal_valid_ = nominal;
    nominal_min_sv_ = min_sv;
    nominal_lambda_ = lambda;
  }
  primary_and_null_space();
  if (gaze_active && !project_gaze()) return false;
  return split_priorities();
}

bool Clik::factorise_damped(double& min_sv, double& lambda) {
  Jw_.noalias() = J_ * s_.asDiagonal();
  A_.noalias() = Jw_ * Jw_.transpose();
  const bool adaptive = options_.damping_mode == ClikOptions::Damping::kAdaptive;
  // lambda^2 = max(lambda^2, 1e-12): the floor keeps the factorisation defined for locked rows.
  auto damping_of = [&](double sv) {
    double lambda2 = options_.damping * options_.damping;
    if (adaptive) {
      const double ratio = sv / options_.singular_threshold;
      lambda2 = ratio < 1.0 ? lambda2 * (1.0 - ratio * ratio) : 0.0;
    }
    return std::max(lambda2, 1e-12);
  };
  auto factorise = [&](double lambda2) {
    Ad_ = A_;
    Ad_.diagonal().array() += lambda2;
    llt_.compute(Ad_);
    return llt_.info() == Eigen::Success;
  };
  if (!options_.singular_values) {  // not computed (the feasibility preview's steps): the floor's damping
    min_sv = std::numeric_limits<double>::infinity();
    const double lambda2 = damping_of(min_sv);
    lambda = std::sqrt(lambda2);
    return factorise(lambda2);
  }
  // The estimate works on the factorisation the solve needs: with fixed damping the final
  // one; adaptive, the one of the floor (the final one unless near singular, s < eps).
  const double delta = adaptive ? 1e-12 : damping_of(0.0);
  double mu = 0.0;
  const bool estimated = !options_.exact_sigma_min && factorise(delta) && smallest_eigenvalue(delta, mu);
  if (!estimated) {
    if (!options_.exact_sigma_min) ++sigma_fallbacks_;
    eig_.compute(A_, Eigen::EigenvaluesOnly);
    if (eig_.info() != Eigen::Success) return false;
    mu = eig_.eigenvalues()[0];
  }
  min_sv = std::sqrt(std::max(0.0, mu));
  const double lambda2 = damping_of(min_sv);
  lambda = std::sqrt(lambda2);
  if (estimated && lambda2 == delta) return true;  // llt_ holds chol(A_ + lambda^2 I) already
  return factorise(lambda2);
}

// Block inverse iteration (two vectors, so that two close smallest eigenvalues, e.g. a
// robot's two arms in mirrored poses, do not slow it) on A_ + delta I = L L^T (llt_),
// warm-started from this solve's vectors of the last step: Z = (A_ + delta I)^-1 X,
// orthonormalised; Rayleigh-Ritz on span(Z): X = Z V with V the eigenvectors of the 2 x 2
// Z^T (A_ + delta I) Z. Its smallest eigenvalue rho bounds the smallest eigenvalue of
// A_ + delta I from above (Courant-Fischer): mu = rho - delta >= mu_min(A_), converging
// as (mu_1 / mu_3)^2 per iteration. The bound from below is a certificate: the Cholesky
// factorisation of A_ - (1 - tol) mu I succeeds only if every eigenvalue of A_ exceeds
// (1 - tol) mu (Sylvester's inertia). Iterations stop when rho changes by less than
// tol / 4 relative; at most kSigmaMinIterations, two certificates (at the first stop
// and, if it failed, after up to three more iterations). mu below kSigmaMinFloor
// trace(A_) is accepted as is (numerically singular; the eigensolver's own error there is
// of the same order). No allocation: every vector and matrix is preallocated.
bool Clik::smallest_eigenvalue(double delta, double& mu) {
  const double tol = kSigmaMinTolerance;
  const Eigen::Index slot = std::min<Eigen::Index>(solve_index_++, X_.cols() / 2 - 1);
  auto X = X_.middleCols<2>(2 * slot);
  if (!X.allFinite() || !(std::abs(X.col(0).squaredNorm() - 1.0) < 0.5)) reset_warm_start(X);
  const double floor = kSigmaMinFloor * A_.trace();
  double rho_prev = std::numeric_limits<double>::infinity();
  int certificates = 0;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> ritz;
  for (int k = 1; k <= kSigmaMinIterations; ++k) {
    Z_ = X;
    llt_.solveInPlace(Z_);
    ++sigma_iterations_;
    if (!orthonormalise(Z_)) break;
    AZ_.noalias() = Ad_ * Z_;                    // Ad_ = A_ + delta I (factorise_damped)
    Eigen::Matrix2d H;
    H.noalias() = Z_.transpose() * AZ_;
    H(0, 1) = H(1, 0) = 0.5 * (H(0, 1) + H(1, 0));
    ritz.computeDirect(H);
    X.noalias() = Z_ * ritz.eigenvectors();      // the smallest Ritz vector first
    const double rho = ritz.eigenvalues()[0];
    if (!std::isfinite(rho)) break;
    mu = rho - delta;
    const bool settled = rho_prev - rho <= 0.25 * tol * rho;
    rho_prev = rho;
    if (!settled && k < kSigmaMinIterations) continue;
    if (mu <= floor) return true;
    C_ = A_;
    C_.diagonal().array() -= (1.0 - tol) * mu;
    llt_cert_.compute(C_);
    if (llt_cert_.info() == Eigen::Success) return true;
    if (++certificates == 2) break;
    k = std::max(k, kSigmaMinIterations - 3);  // a few more iterations, then the last certificate
  }
  // Not certified (slow convergence, or X without a component along the smallest
  // eigenvector): the next step goes on from the first vector, the second one mixed
  // with the cold start (a component along every eigenvector, in general).
  if (X.allFinite()) {
    Z_ = X;
    reset_warm_start(X);
    X.col(1) += Z_.col(1);
    X.col(0) = Z_.col(0);
    if (!orthonormalise(X)) reset_warm_start(X);
  } else {
    reset_warm_start(X);
  }
  return false;
}

void Clik::primary_and_null_space() {
  y_ = r_;
  llt_.solveInPlace(y_);
  u_.noalias() = Jw_.transpose() * y_;

  // Null-space joint-limit gradient (weighted coordinates): towards mid-range.
  u0_.setZero();
  if (options_.null_space_gain > 0.0) {
    for (const int i : limited_joints_) {
      if (s_[i] <= 0.0) continue;
      // gradient of -k0/2 sum ((q - mid) / range)^2, scaled by range to be in rad/s
      u0_[i] = -options_.null_space_gain * s_[i] * (kin_q_[i] - mid_[i]) * inv_range_[i];
    }
    tmp_m_.noalias() = Jw_ * u0_;
    llt_.solveInPlace(tmp_m_);
    u0_.noalias() -= Jw_.transpose() * tmp_m_;
  }
}

bool Clik::project_gaze() {
  Jgw_.noalias() = Jg_ * s_.asDiagonal();
  B_.noalias() = Jw_ * Jgw_.transpose();
  llt_.solveInPlace(B_);
  M_ = Jgw_;
  M_.noalias() -= B_.transpose() * Jw_;            // Jg N1 (weighted)
  G_.noalias() = M_ * M_.transpose();
  G_.diagonal().array() += options_.gaze_damping * options_.gaze_damping + 1e-12;
  const Eigen::LLT<Eigen::Matrix2d> g_llt(G_);
  if (g_llt.info() != Eigen::Success) return false;
  tmp2_.noalias() = Jgw_ * u_;
  tmp2_ = g_llt.solve(rg_ - tmp2_);
  u_.noalias() += M_.transpose() * tmp2_;
  if (options_.null_space_gain > 0.0) {
    tmp2_.noalias() = M_ * u0_;
    tmp2_ = g_llt.solve(tmp2_);
    u0_.noalias() -= M_.transpose() * tmp2_;
  }
  return true;
}

bool Clik::split_priorities() {
  const RobotModel& m = *model_;
  // qdot = qdot1 (primary) + qdot2 (gaze and null-space terms), kept apart so that the
  // velocity limits can cut the lower-priority part first.
  u0_ += u_;
  u0_.noalias() -= Jw_.transpose() * y_;
  qdot1_.noalias() = Jw_.transpose() * y_;
  qdot1_.array() *= s_.array();
  qdot2_ = s_.cwiseProduct(u0_);
  for (int i = 0; i < m.nq(); ++i) {
    const JointInfo& j = m.joints()[static_cast<std::size_t>(i)];
    if (j.mimic_of >= 0) {
      qdot1_[i] = j.mimic_multiplier * qdot1_[j.mimic_of];
      qdot2_[i] = j.mimic_multiplier * qdot2_[j.mimic_of];
    }
  }
  qdot_ = qdot1_ + qdot2_;
  return qdot_.allFinite();
}

bool Clik::valid_input(const Eigen::Ref<const VecX>& q, const PoseTarget* targets, const GazeTarget& gaze,
                       const Eigen::Ref<VecX>& q_next) const {
  const int n = model_->nq();
  if (q.size() != n || q_next.size() != n || targets == nullptr || !q.allFinite()) return false;
  for (int e = 0; e < num_end_effectors(); ++e) {
    const PoseTarget& t = targets[e];
    const double qn = t.world_q.norm();
    if (!finite3(t.world_p) || !finite3(t.world_v) || !finite3(t.world_w) || !t.world_q.coeffs().allFinite() ||
        !(qn > 0.5 && qn < 2.0))
      return false;
  }
  return !(gaze.active && gaze_frame_ >= 0) || (finite3(gaze.world_p) && finite3(gaze.world_v));
}

void Clik::primary_task(const Eigen::Ref<const VecX>& q, const PoseTarget* targets, ClikResult& result) {
  const RobotModel& m = *model_;
  // The kinematics and Jacobians depend on q only: at the q of the last step (bit for bit;
  // the cubic interpolation's node step and the next tick's step) they are kept.
  const bool same_q =
      kin_valid_ && std::memcmp(q.data(), kin_q_.data(), static_cast<std::size_t>(q.size()) * sizeof(double)) == 0;
  if (!same_q) {
    kin_q_ = q;
    forward_kinematics(m, kin_, q);
    kin_valid_ = true;
    gaze_jacobian_valid_ = false;
    nominal_valid_ = false;
    J_.setZero();
  }

  // Primary task: stacked pose errors and Jacobians.
  for (int e = 0; e < num_end_effectors(); ++e) {
    const PoseTarget& t = targets[e];
    const Iso3& T = kin_.world_T_frame[static_cast<std::size_t>(ee_frames_[static_cast<std::size_t>(e)])];
    const Vec3 p = T.translation();
    const Vec3 ep = t.world_p - p;
    const Quat Q(T.linear());
    Quat Qerr = t.world_q.normalized() * Q.conjugate();
    if (Qerr.w() < 0.0) Qerr.coeffs() = -Qerr.coeffs();
    const Vec3 eo = Qerr.vec();
    result.position_error[static_cast<std::size_t>(e)] = ep.norm();
    result.orientation_error[static_cast<std::size_t>(e)] = 2.0 * std::atan2(eo.norm(), Qerr.w());
    result.max_position_error = std::max(result.max_position_error, ep.norm());
    result.max_orientation_error = std::max(result.max_orientation_error, result.orientation_error[static_cast<std::size_t>(e)]);
    r_.segment<3>(6 * e) = t.world_v + options_.gain_position * ep;
    r_.segment<3>(6 * e + 3) = t.world_w + options_.gain_orientation * eo;
    if (same_q) continue;
    auto block = J_.middleRows(6 * e, 6);
    frame_jacobian(m, kin_, ee_chains_[static_cast<std::size_t>(e)], p, block);
  }
  if (!same_q) fold_mimic_columns(m, J_);
}

void Clik::gaze_task(const GazeTarget& gaze, ClikResult& result) {
  const RobotModel& m = *model_;
  // Secondary task: gaze (2 rows, the angular velocity across the optical axis).
  const Iso3& T = kin_.world_T_frame[static_cast<std::size_t>(gaze_frame_)];
  const Vec3 a = T.linear() * gaze_axis_;
  const Vec3 d = gaze.world_p - T.translation();
  const double dist = d.norm();
  if (dist > 1e-6) {
    const Vec3 dn = d / dist;
    const Vec3 err = a.cross(dn);
    result.gaze_error = std::atan2(err.norm(), a.dot(dn));
    const Vec3 w_des = dn.cross(gaze.world_v) / dist + options_.gaze_gain * err;
    // Basis across the optical axis.
    const Vec3 b1 = a.unitOrthogonal();
    const Vec3 b2 = a.cross(b1);
    if (!gaze_jacobian_valid_) {   // kept with the kinematics (primary_task)
      Jg6_.setZero();
      frame_jacobian(m, kin_, gaze_chain_, T.translation(), Jg6_);
      fold_mimic_columns(m, Jg6_);
      gaze_jacobian_valid_ = true;
    }
    Jg_.row(0).noalias() = b1.transpose() * Jg6_.bottomRows<3>();
    Jg_.row(1).noalias() = b2.transpose() * Jg6_.bottomRows<3>();
    rg_ << b1.dot(w_des), b2.dot(w_des);
  } else {
    Jg_.setZero();
    rg_.setZero();
  }
}

bool Clik::weighted_passes(const Eigen::Ref<const VecX>& q, bool gaze_active, ClikResult& result) {
  // Pass 1 with the nominal weights.
  f_.setOnes();
  s_ = weights_.cwiseSqrt();
  double min_sv = 0.0, lambda = 0.0;
  if (!solve_weighted(gaze_active, min_sv, lambda, true)) return false;

  // Pass 2 if a joint moves towards a limit inside the buffer zone: weight it down.
  if (options_.limit_buffer > 0.0) {
    int slowed = 0;
    for (const int i : limited_joints_) {
      const double buffer = options_.limit_buffer * (upper_[i] - lower_[i]);
      const double dist = qdot_[i] < 0.0 ? q[i] - lower_[i] : qdot_[i] > 0.0 ? upper_[i] - q[i] : buffer;
      if (dist < buffer) {
        const double x = std::max(0.0, dist / buffer);
        f_[i] = x * x;
        ++slowed;
      }
    }
    if (slowed > 0) {
      s_ = (weights_.array() * f_.array()).sqrt().matrix();
      if (!solve_weighted(gaze_active, min_sv, lambda)) return false;
      result.slowed_joints = slowed;
    }
  }
  result.min_singular_value = min_sv;
  result.damping = lambda;
  result.sigma_iterations = sigma_iterations_;   // the saturation solves (respect_bounds) add theirs
  result.sigma_fallbacks = sigma_fallbacks_;
  return true;
}

void Clik::joint_bounds(const Eigen::Ref<const VecX>& q) {
  // Joint bounds of this step (docs/timing.md, "CLIK within the limits"): the velocity
  // limits, and the position limits folded in, so that q + dt qdot stays in its range (a
  // joint already outside may only move back).
  const double inf = std::numeric_limits<double>::infinity();
  const double dt = options_.dt;
  for (int i = 0; i < model_->nq(); ++i) {
    double lo = -inf, hi = inf;
    if (options_.respect_velocity_limits) {
      lo = -vmax_[i];
      hi = vmax_[i];
    }
    if (options_.respect_position_limits && weights_[i] > 0.0) {
      if (std::isfinite(lower_[i])) lo = std::max(lo, std::min(0.0, (lower_[i] - q[i]) / dt));
      if (std::isfinite(upper_[i])) hi = std::min(hi, std::max(0.0, (upper_[i] - q[i]) / dt));
    }
    lo_[i] = lo;
    hi_[i] = hi;
  }
}

bool Clik::within_bounds(const VecX& v) const {
  for (int i = 0; i < v.size(); ++i)
    if (v[i] < lo_[i] || v[i] > hi_[i]) return false;
  return true;
}

double Clik::cut_secondary() {
  double alpha = 1.0;
  for (int i = 0; i < model_->nq(); ++i) {
    const double v = qdot1_[i] + qdot2_[i];
    if (v >= lo_[i] && v <= hi_[i]) continue;
    const double bound = v > hi_[i] ? hi_[i] - qdot1_[i] : lo_[i] - qdot1_[i];
    alpha = std::min(alpha, std::max(0.0, bound / qdot2_[i]));
  }
  if (alpha < 1.0) qdot_ = qdot1_ + alpha * qdot2_;
  return alpha;
}

bool Clik::saturate_in_null_space(int& saturated) {
  const RobotModel& m = *model_;
  const int n = m.nq();
  qfree_ = qdot1_;  // the unsaturated primary motion (the fallback scales it)
  r0_ = r_;
  qsat_.setZero();
  while (saturated < options_.max_saturations) {
    int worst = -1;
    double worst_ratio = 1.0;
    for (int i = 0; i < n; ++i) {
      if (s_[i] <= 0.0) continue;  // locked, weighted to 0 at a limit, or saturated already
      const double v = qdot1_[i];
      const double bound = v > hi_[i] ? hi_[i] : v < lo_[i] ? lo_[i] : v;
      if (bound == v) continue;
      const double ratio = std::abs(v) / std::max(std::abs(bound), 1e-300);
      if (ratio > worst_ratio) {
        worst_ratio = ratio;
        worst = i;
      }
    }
    if (worst < 0) break;
    qsat_[worst] = std::clamp(qdot1_[worst], lo_[worst], hi_[worst]);
    s_[worst] = 0.0;
    ++saturated;
    r_ = r0_;
    r_.noalias() -= J_ * qsat_;  // the saturated joints' share of the task
    double sv = 0.0, lam = 0.0;
    if (!solve_weighted(false, sv, lam)) return false;
    for (int i = 0; i < n; ++i)
      if (s_[i] <= 0.0 && qsat_[i] != 0.0) qdot1_[i] = qsat_[i];
    for (int i = 0; i < n; ++i) {
      const JointInfo& j = m.joints()[static_cast<std::size_t>(i)];
      if (j.mimic_of >= 0) qdot1_[i] = j.mimic_multiplier * qdot1_[j.mimic_of];
    }
  }
  r_ = r0_;
  return true;
}

bool Clik::saturation_meets_task(int saturated) {
  // Accepted when within the bounds and the task is met as well as without saturation.
  if (saturated == 0 || !within_bounds(qdot1_)) return false;
  tmp_m_.noalias() = J_ * qdot1_;
  tmp_m_ -= r0_;
  const double res_sat = tmp_m_.norm();
  tmp_m_.noalias() = J_ * qfree_;
  tmp_m_ -= r0_;
  return res_sat <= tmp_m_.norm() + 1e-9 * (1.0 + r0_.norm());
}

double Clik::scale_primary() {
  double scale = 1.0;
  qdot1_ = qfree_;
  for (int i = 0; i < model_->nq(); ++i) {
    const double v = qfree_[i];
    if (v > hi_[i]) scale = std::min(scale, hi_[i] / v);
    else if (v < lo_[i]) scale = std::min(scale, lo_[i] / v);
  }
  scale = std::max(0.0, scale);
  qdot_ = scale * qfree_;
  return scale;
}

bool Clik::respect_bounds(ClikResult& result) {
  // By priority (docs/timing.md, "CLIK within the limits"): first shrink the
  // lower-priority part qdot2 (gaze, null space) by alpha in [0, 1]; if the primary part
  // alone breaks a bound, drop qdot2 and saturate the most overdriven joint at its bound,
  // the others taking over its share of the task (one more weighted solve per joint, up to
  // max_saturations); if that cannot meet the task within the bounds, scale qdot1
  // uniformly (its direction, hence the task direction, is kept).
  double scale = 1.0, alpha = 1.0;
  int saturated = 0;
  if (within_bounds(qdot1_)) {
    alpha = cut_secondary();
  } else {
    alpha = 0.0;
    if (!saturate_in_null_space(saturated)) return false;
    if (saturation_meets_task(saturated)) {
      qdot_ = qdot1_;
    } else {
      saturated = 0;
      scale = scale_primary();
    }
  }
  result.velocity_scale = scale;
  result.secondary_scale = alpha;
  result.saturated_joints = saturated;
  result.sigma_iterations = sigma_iterations_;
  result.sigma_fallbacks = sigma_fallbacks_;
  return true;
}

bool Clik::integrate(const Eigen::Ref<const VecX>& q, Eigen::Ref<VecX> q_next) const {
  q_next = q + options_.dt * qdot_;
  model_->apply_mimic(q_next);
  if (options_.respect_position_limits)  // rounding of q + dt (limit - q) / dt
    for (const int i : limited_joints_)
      if (q[i] >= lower_[i] && q[i] <= upper_[i]) q_next[i] = std::clamp(q_next[i], lower_[i], upper_[i]);
  return q_next.allFinite();
}

ClikResult Clik::step(const Eigen::Ref<const VecX>& q, const PoseTarget* targets, const GazeTarget& gaze,
                      Eigen::Ref<VecX> q_next) {
  const auto t0 = std::chrono::steady_clock::now();
  ClikResult result;
  auto finish = [&](ClikStatus status) {
    result.status = status;
    if (static_cast<int>(status) < 0) {
      if (q_next.size() == q.size()) q_next = q;
      qdot_.setZero();
    }
    result.time_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    return result;
  };
  if (!valid_input(q, targets, gaze, q_next)) return finish(ClikStatus::kInvalidInput);
  sigma_iterations_ = 0;
  sigma_fallbacks_ = 0;
  solve_index_ = 0;
  const bool gaze_active = gaze.active && gaze_frame_ >= 0;
  primary_task(q, targets, result);
  if (gaze_active) gaze_task(gaze, result);
  if (!weighted_passes(q, gaze_active, result)) return finish(ClikStatus::kNumericalFailure);
  joint_bounds(q);
  if (!respect_bounds(result)) return finish(ClikStatus::kNumericalFailure);
  if (!integrate(q, q_next)) return finish(ClikStatus::kNumericalFailure);

  ClikStatus status = ClikStatus::kOk;
  if (result.secondary_scale < 1.0) status = ClikStatus::kSecondaryLimited;
  if (result.min_singular_value < options_.singular_threshold) status = ClikStatus::kNearSingular;
  if (result.slowed_joints > 0) status = ClikStatus::kJointLimitSlowed;
  if (result.velocity_scale < 1.0) status = ClikStatus::kVelocityLimited;
  return finish(status);
}

ClikResult Clik::solve(VecX& q, const PoseTarget* targets, const GazeTarget& gaze, int max_steps, double position_tol,
                       double orientation_tol) {
  ClikResult result;
  // The caps of docs/bad_input.md: a bounded number of steps, tolerances that compare.
  if (max_steps < 1 || max_steps > kMaxClikSolveSteps || !(position_tol >= 0.0) || !(orientation_tol >= 0.0)) {
    result.status = ClikStatus::kInvalidInput;
    result.iterations = 0;
    return result;
  }
  VecX q_next = q;
  int k = 0;
  for (; k < max_steps; ++k) {
    result = step(q, targets, gaze, q_next);
    if (static_cast<int>(result.status) < 0) break;
    if (result.max_position_error < position_tol && result.max_orientation_error < orientation_tol) break;
    q = q_next;
  }
  result.iterations = std::min(k + 1, max_steps);  // k = max_steps when no step converged
  return result;
}

}  // namespace juggler::robot
