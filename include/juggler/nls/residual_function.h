#pragma once
// The residual-function concept of juggler::nls, its compile-time sizes, and the three
// ways of getting its Jacobian (analytic, forward-mode automatic differentiation,
// central differences).
//
// A residual functor F describes r(x): R^n -> R^m.
//
//   struct MyResidual {
//     // Sizes: compile-time numbers, or Eigen::Dynamic.
//     static constexpr int NUM_PARAMETERS = 3;              // n
//     static constexpr int NUM_RESIDUALS = Eigen::Dynamic;  // m
//     // Optional compile-time maxima for a Dynamic size ("bounded dynamic"): storage is
//     // then inline and no solve allocates. Default: unbounded (heap, sized on first use).
//     static constexpr int MAX_RESIDUALS = 64;
//     // Required for each Dynamic size:
//     int NumResiduals() const;
//     int NumParameters() const;
//
//     // Residuals, templated on the scalar so that automatic differentiation works
//     // (T = double and T = juggler::Jet<double, n>). Return false when r(x) cannot
//     // be computed (outside the model's domain, a failed integration ...): the solver
//     // honours it at every evaluation.
//     template <typename T> bool operator()(const T* x, T* residuals) const;
//
//     // Optional analytic Jacobian (column-major m x n, d r_i / d x_j at [i + j*m]).
//     // When present it is preferred by JacobianMode::kAutomatic. A functor may provide
//     // only this three-argument form; residual-only calls then pass jacobian = nullptr.
//     bool operator()(const double* x, double* residuals, double* jacobian) const;
//   };
//
// Either NUM_* may be declared as an enum instead of a static constexpr int.
// Autodiff needs a compile-time n (or a compile-time MAX_PARAMETERS): the Jet has that
// many derivative slots.
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#include <Eigen/Core>

#include "juggler/core/jet.h"
#include "juggler/nls/lm_options.h"  // JacobianMode

namespace juggler::nls {

namespace detail {

template <typename F, typename = void>
struct max_parameters_of { static constexpr int value = Eigen::Dynamic; };
template <typename F>
struct max_parameters_of<F, std::void_t<decltype(F::MAX_PARAMETERS)>> {
  static constexpr int value = static_cast<int>(F::MAX_PARAMETERS);
};
template <typename F, typename = void>
struct max_residuals_of { static constexpr int value = Eigen::Dynamic; };
template <typename F>
struct max_residuals_of<F, std::void_t<decltype(F::MAX_RESIDUALS)>> {
  static constexpr int value = static_cast<int>(F::MAX_RESIDUALS);
};

template <typename F, typename T, typename = void>
struct has_residual : std::false_type {};
template <typename F, typename T>
struct has_residual<F, T,
                    std::void_t<decltype(bool(std::declval<const F&>()(
                        std::declval<const T*>(), std::declval<T*>())))>> : std::true_type {};

template <typename F, typename = void>
struct has_analytic : std::false_type {};
template <typename F>
struct has_analytic<F, std::void_t<decltype(bool(std::declval<const F&>()(
                           std::declval<const double*>(), std::declval<double*>(),
                           std::declval<double*>())))>> : std::true_type {};

}  // namespace detail

/// Compile-time facts about a residual functor.
template <typename F>
struct ResidualTraits {
  static constexpr int kParameters = static_cast<int>(F::NUM_PARAMETERS);
  static constexpr int kResiduals = static_cast<int>(F::NUM_RESIDUALS);
  static constexpr int kMaxParameters =
      kParameters != Eigen::Dynamic ? kParameters : detail::max_parameters_of<F>::value;
  static constexpr int kMaxResiduals =
      kResiduals != Eigen::Dynamic ? kResiduals : detail::max_residuals_of<F>::value;
  /// Storage never touches the heap when every size is fixed or bounded.
  static constexpr bool kBoundedStorage =
      kMaxParameters != Eigen::Dynamic && kMaxResiduals != Eigen::Dynamic;

  /// The Jet used for autodiff: one derivative slot per (maximum) parameter.
  static constexpr int kJetSize = kMaxParameters;
  static constexpr bool kHasJetSize = kJetSize != Eigen::Dynamic && kJetSize > 0;
  using JetT = Jet<double, (kHasJetSize ? kJetSize : 1)>;

  static constexpr bool kHasResidual = detail::has_residual<F, double>::value;
  static constexpr bool kHasAnalytic = detail::has_analytic<F>::value;
  static constexpr bool kHasAutoDiff = kHasJetSize && detail::has_residual<F, JetT>::value;

  static_assert(kHasResidual || kHasAnalytic,
                "juggler::nls: a residual functor needs bool operator()(const T* x, T* r) const "
                "(templated) or bool operator()(const double* x, double* r, double* J) const");

  static int num_parameters(const F& f) {
    if constexpr (kParameters == Eigen::Dynamic) return f.NumParameters();
    else { (void)f; return kParameters; }
  }
  static int num_residuals(const F& f) {
    if constexpr (kResiduals == Eigen::Dynamic) return f.NumResiduals();
    else { (void)f; return kResiduals; }
  }

  /// The mode kAutomatic resolves to for this functor.
  static constexpr JacobianMode resolve(JacobianMode m) {
    if (m != JacobianMode::kAutomatic) return m;
    if (kHasAnalytic) return JacobianMode::kAnalytic;
    if (kHasAutoDiff) return JacobianMode::kAutoDiff;
    return JacobianMode::kCentralDifference;
  }
  static constexpr bool supports(JacobianMode m) {
    switch (resolve(m)) {
      case JacobianMode::kAnalytic: return kHasAnalytic;
      case JacobianMode::kAutoDiff: return kHasAutoDiff;
      case JacobianMode::kCentralDifference: return true;
      default: return false;
    }
  }
};

/// Evaluates residuals and Jacobians of a functor F. Owns the Jet buffers that autodiff
/// needs (inline storage for fixed and bounded sizes; resized once otherwise).
template <typename F>
class JacobianEvaluator {
 public:
  using Traits = ResidualTraits<F>;
  using JetT = typename Traits::JetT;
  using JetParameters = Eigen::Matrix<JetT, Traits::kParameters, 1, 0, Traits::kMaxParameters, 1>;
  using JetResiduals = Eigen::Matrix<JetT, Traits::kResiduals, 1, 0, Traits::kMaxResiduals, 1>;
  using ParameterVector = Eigen::Matrix<double, Traits::kParameters, 1, 0, Traits::kMaxParameters, 1>;

  /// Relative step of central differences: h_j = step * max(|x_j|, 1); cbrt(eps) is
  /// the optimum for a smooth function evaluated to full precision.
  double central_step = 6.0554544523933395e-06;

  /// Sizes the buffers (allocates only for unbounded dynamic sizes, and only on change).
  void resize(int n, int m) {
    if constexpr (Traits::kHasAutoDiff) {
      if (jet_x_.size() != n) jet_x_.resize(n);
      if (jet_r_.size() != m) jet_r_.resize(m);
    }
    if (x_shift_.size() != n) x_shift_.resize(n);
    if (r_back_.size() != m) r_back_.resize(m);
  }

  /// r(x) only.
  bool residuals(const F& f, const double* x, double* r) const {
    if constexpr (Traits::kHasResidual) return f(x, r);
    else return f(x, r, static_cast<double*>(nullptr));
  }

  /// r(x) and J(x) (column-major m x n, leading dimension m) in the given mode, which must
  /// be supported (see ResidualTraits::supports). The residuals are those of the
  /// Jacobian's own evaluation, so both describe the same x. With residuals_given, r
  /// already holds r(x) (from an earlier evaluation at the same x): central differences
  /// then skip their evaluation at x (the other modes compute r with J at no extra cost).
  bool jacobian(const F& f, JacobianMode mode, const double* x, int n, int m, double* r, double* J,
                bool residuals_given = false) {
    switch (Traits::resolve(mode)) {
      case JacobianMode::kAnalytic:
        if constexpr (Traits::kHasAnalytic) return f(x, r, J);
        return false;
      case JacobianMode::kAutoDiff:
        if constexpr (Traits::kHasAutoDiff) {
          for (int j = 0; j < n; ++j) jet_x_[j] = JetT(x[j], j);
          if (!f(jet_x_.data(), jet_r_.data())) return false;
          for (int i = 0; i < m; ++i) {
            r[i] = jet_r_[i].a;
            for (int j = 0; j < n; ++j) J[i + j * m] = jet_r_[i].v[j];
          }
          return true;
        }
        return false;
      case JacobianMode::kCentralDifference: {
        if (!residuals_given && !residuals(f, x, r)) return false;
        for (int j = 0; j < n; ++j) x_shift_[j] = x[j];
        for (int j = 0; j < n; ++j) {
          using std::abs;
          const double h = central_step * (abs(x[j]) > 1.0 ? abs(x[j]) : 1.0);
          double* col = J + j * m;
          x_shift_[j] = x[j] + h;
          const double hp = x_shift_[j] - x[j];  // the steps actually representable
          if (!residuals(f, x_shift_.data(), col)) return false;
          x_shift_[j] = x[j] - h;
          const double hm = x[j] - x_shift_[j];
          if (!residuals(f, x_shift_.data(), r_back_.data())) return false;
          const double inv = 1.0 / (hp + hm);
          for (int i = 0; i < m; ++i) col[i] = (col[i] - r_back_[i]) * inv;
          x_shift_[j] = x[j];
        }
        return true;
      }
      default:
        return false;
    }
  }

 private:
  JetParameters jet_x_;
  JetResiduals jet_r_;
  ParameterVector x_shift_;
  Eigen::Matrix<double, Traits::kResiduals, 1, 0, Traits::kMaxResiduals, 1> r_back_;
};

}  // namespace juggler::nls
