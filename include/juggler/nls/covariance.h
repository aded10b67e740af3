#pragma once
// Parameter covariance at a least-squares solution (docs/nls.md, "Covariance"), from the
// triangular factor R of the Jacobian (J = Q R, so J^T J = R^T R: the normal equations
// are never formed, and cond(J), not its square, governs the accuracy):
//
//   cov = s2 (J^T J)^-1,   s2 = 2 cost / (m - n)  (or 1, unscaled),
//
// with R's columns equilibrated, Rs = R E^-1, E = diag|R_j| (which makes the rank test
// independent of the units of the parameters):
//  - fast path: W = Rs^-1 by back substitution and (J^T J)^-1 = E^-1 W W^T E^-1, when
//    1 / (|Rs|_F |W|_F), a lower bound of sigma_min / sigma_max, exceeds rank_tolerance:
//    full rank proven without an SVD (every well-posed problem; ~n^3/3 flops);
//  - otherwise the SVD Rs = U S V^T: the rank counts the singular values above
//    rank_tolerance times the largest; full rank gives E^-1 V S^-2 V^T E^-1. A
//    rank-deficient J gives kRankDeficient and a NaN matrix, or on request the
//    pseudo-inverse E^-1 V_r S_r^-2 V_r^T E^-1 over the rank retained (a generalised
//    inverse of J^T J that, unlike the Moore-Penrose one, does not depend on the
//    parameters' units) with kPseudoInverse.
// No allocation for fixed or bounded sizes.
#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/SVD>

#include "juggler/nls/lm_options.h"

namespace juggler::nls {

/// Standard deviations sqrt(cov_ii) (NaN where cov_ii is negative or not finite).
template <typename Derived>
Eigen::Matrix<double, Derived::RowsAtCompileTime, 1, 0, Derived::MaxRowsAtCompileTime, 1> standard_deviations(
    const Eigen::MatrixBase<Derived>& cov) {
  Eigen::Matrix<double, Derived::RowsAtCompileTime, 1, 0, Derived::MaxRowsAtCompileTime, 1> sd(cov.rows());
  for (Eigen::Index i = 0; i < cov.rows(); ++i) {
    const double v = cov(i, i);
    sd[i] = std::isfinite(v) && v >= 0 ? std::sqrt(v) : std::numeric_limits<double>::quiet_NaN();
  }
  return sd;
}

/// Correlation matrix cov_ij / sqrt(cov_ii cov_jj) (NaN in the rows and columns of
/// parameters whose variance is zero, negative or not finite).
template <typename Derived>
typename Derived::PlainObject correlation(const Eigen::MatrixBase<Derived>& cov) {
  typename Derived::PlainObject c(cov.rows(), cov.cols());
  const auto sd = standard_deviations(cov);
  for (Eigen::Index j = 0; j < cov.cols(); ++j)
    for (Eigen::Index i = 0; i < cov.rows(); ++i) {
      const double d = sd[i] * sd[j];
      c(i, j) = d > 0 ? (i == j ? 1.0 : cov(i, j) / d) : std::numeric_limits<double>::quiet_NaN();
    }
  return c;
}

namespace detail {

/// The covariance from the n x n upper-triangular factor R of the Jacobian at the
/// solution, for m residuals and the cost 1/2 |r|^2 (or the robust cost) there. cov must
/// be n x n. Never throws.
template <typename Square>
CovarianceResult covariance_from_r(const Square& R, int n, int m, double cost, const CovarianceOptions& options,
                                   Square& cov) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  CovarianceResult res;
  cov.setConstant(kNaN);
  if (!(options.rank_tolerance > 0 && options.rank_tolerance < 1)) {
    res.status = CovarianceStatus::kInvalidOptions;
    return res;
  }
  if (m > n) res.residual_variance = 2.0 * cost / (m - n);
  if (options.scale_by_residual_variance && m <= n) {
    res.status = CovarianceStatus::kTooFewResiduals;
    return res;
  }
  if (options.scale_by_residual_variance && !std::isfinite(res.residual_variance)) {
    res.status = CovarianceStatus::kNonFinite;
    return res;
  }
  // Column equilibration E; a zero column (a parameter without influence, or held at a
  // bound) stays zero and costs a rank.
  Square Rs = R;
  using Vector = Eigen::Matrix<double, Square::RowsAtCompileTime, 1, 0, Square::MaxRowsAtCompileTime, 1>;
  Vector e(n);
  for (int j = 0; j < n; ++j) {
    e[j] = Rs.col(j).norm();
    if (!std::isfinite(e[j])) {
      res.status = CovarianceStatus::kNonFinite;
      return res;
    }
    if (e[j] > 0) Rs.col(j) /= e[j];
  }
  const double s2 = options.scale_by_residual_variance ? res.residual_variance : 1.0;
  // Fast path: the triangular inverse, when its condition bound proves full rank.
  {
    Square W(n, n);
    W.setZero();
    bool ok = true;
    for (int j = 0; j < n && ok; ++j) {
      if (!(Rs(j, j) != 0.0)) {
        ok = false;
        break;
      }
      W(j, j) = 1.0 / Rs(j, j);
      for (int i = j - 1; i >= 0; --i) {
        double sum = 0;
        for (int k = i + 1; k <= j; ++k) sum += Rs(i, k) * W(k, j);
        W(i, j) = -sum / Rs(i, i);
      }
    }
    const double bound = ok ? 1.0 / (Rs.norm() * W.norm()) : 0.0;  // Rs is upper triangular
    if (ok && std::isfinite(bound) && bound > options.rank_tolerance) {
      res.rank = n;
      res.reciprocal_condition = bound;
      for (int j = 0; j < n; ++j)
        for (int i = 0; i <= j; ++i) {
          double sum = 0;
          for (int k = j; k < n; ++k) sum += W(i, k) * W(j, k);  // (W W^T)_ij, W upper triangular
          cov(i, j) = cov(j, i) = s2 * sum / (e[i] * e[j]);
        }
      if (!cov.allFinite()) {
        cov.setConstant(kNaN);
        res.status = CovarianceStatus::kNonFinite;
        return res;
      }
      res.status = CovarianceStatus::kOk;
      return res;
    }
  }
  const Eigen::JacobiSVD<Square, Eigen::NoQRPreconditioner> svd(Rs, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  const double smax = n > 0 ? sv[0] : 0.0;
  res.reciprocal_condition = smax > 0 ? sv[n - 1] / smax : 0.0;
  int rank = 0;
  while (rank < n && sv[rank] > options.rank_tolerance * smax) ++rank;
  res.rank = rank;
  if (rank < n && !options.allow_pseudo_inverse) {
    res.status = CovarianceStatus::kRankDeficient;
    return res;
  }
  const auto& V = svd.matrixV();
  for (int j = 0; j < n; ++j)
    for (int i = 0; i <= j; ++i) {
      double sum = 0;
      for (int k = 0; k < rank; ++k) sum += V(i, k) * V(j, k) / (sv[k] * sv[k]);
      const double ei = e[i] > 0 ? e[i] : 1.0, ej = e[j] > 0 ? e[j] : 1.0;
      cov(i, j) = cov(j, i) = s2 * sum / (ei * ej);
    }
  if (!cov.allFinite()) {
    cov.setConstant(kNaN);
    res.status = CovarianceStatus::kNonFinite;
    return res;
  }
  res.status = rank < n ? CovarianceStatus::kPseudoInverse : CovarianceStatus::kOk;
  return res;
}

}  // namespace detail
}  // namespace juggler::nls
