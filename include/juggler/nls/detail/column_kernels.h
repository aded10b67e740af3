#pragma once
// The column kernels of the Levenberg-Marquardt QR: the only code of juggler::nls that
// touches long vectors (the Jacobian's columns, the residual). An interface of our own,
// with two implementations:
//   PlainKernels  plain Eigen expressions (Map, dot, squaredNorm): public API only;
//   SimdKernels   (detail/simd_kernels.h) Eigen's SIMD packets, several columns per pass
//                 over a shared vector. Eigen::internal is not public API: the CMake option
//                 JUGGLER_NLS_PLAIN_KERNELS (macro JUGGLER_NLS_PLAIN_KERNELS=1) builds
//                 without it, should an Eigen release change it.
// DefaultKernels is SimdKernels unless JUGGLER_NLS_PLAIN_KERNELS is set. The two agree to
// rounding (tests/test_nls_plain.cpp); bench_nist times both.
//
// A kernel set K provides, for G = 1 .. 8 columns y[0..G) given by pointers:
//   template <int G> static void dot(const double* v, const double* const* y, int len, double* out);
//       out[g] = v . y[g] over len entries;
//   template <int G> static double reflect(const double* ess, double tau, double* const* y, int len);
//       y[g] <- (I - tau u u^T) y[g], u = (1, ess[0..len-1)); returns |y[0][2..len)|^2 after;
//   template <int G> static double reflect2(const double* e1, double tau1, const double* e2,
//                                           double tau2, double e12, double* const* y, int len);
//       y[g] <- H2 H1 y[g], H1 from (e1, tau1) on rows 0.., H2 = I - tau2 u2 u2^T with
//       u2 = (1, e2[0..len-2)) on rows 1.., e12 = u2 . u1 over rows 1..; returns
//       |y[0][3..len)|^2 after; len >= 3.
// ColumnOps<K> dispatches any number of columns over those groups.
#include <algorithm>

#include <Eigen/Core>

#ifndef JUGGLER_NLS_PLAIN_KERNELS
#define JUGGLER_NLS_PLAIN_KERNELS 0
#endif

namespace juggler::nls::detail {

struct PlainKernels {
  using CMap = Eigen::Map<const Eigen::VectorXd>;
  using VMap = Eigen::Map<Eigen::VectorXd>;

  template <int G>
  static void dot(const double* v, const double* const* y, int len, double* out) {
    if (len <= 0) {
      for (int g = 0; g < G; ++g) out[g] = 0.0;
      return;
    }
    const CMap vv(v, len);
    for (int g = 0; g < G; ++g) out[g] = vv.dot(CMap(y[g], len));
  }

  template <int G>
  static double reflect(const double* ess, double tau, double* const* y, int len) {
    const int tail = len - 1;
    for (int g = 0; g < G; ++g) {
      double w = y[g][0];
      if (tail > 0) w += CMap(ess, tail).dot(CMap(y[g] + 1, tail));
      w *= tau;
      y[g][0] -= w;
      if (tail > 0) VMap(y[g] + 1, tail) -= w * CMap(ess, tail);
    }
    return len > 2 ? CMap(y[0] + 2, len - 2).squaredNorm() : 0.0;
  }

  template <int G>
  static double reflect2(const double* e1, double tau1, const double* e2, double tau2, double /*e12*/,
                         double* const* y, int len) {
    reflect<G>(e1, tau1, y, len);
    double* y1[G];
    for (int g = 0; g < G; ++g) y1[g] = y[g] + 1;
    return reflect<G>(e2, tau2, y1, len - 1);
  }
};

/// Any number of columns through a kernel set K, in groups.
template <typename K>
struct ColumnOps {
  static constexpr int kGroup = 8;   // columns per one-reflector or dot pass
  static constexpr int kGroup2 = 4;  // columns per two-reflector pass (2 accumulators each)

  static double dot(const double* a, const double* b, int k) {
    if (k <= 0) return 0.0;
    return Eigen::Map<const Eigen::VectorXd>(a, k).dot(Eigen::Map<const Eigen::VectorXd>(b, k));
  }

  /// Applies one reflector to `count` columns y[c], kGroup at a time; returns the tail
  /// squared norm of y[0] (see K::reflect).
  static double reflect_columns(const double* ess, double tau, double* const* y, int count, int len) {
    double tail = 0;
    for (int c = 0; c < count; c += kGroup) {
      double t = 0;
      switch (std::min(kGroup, count - c)) {
        case 8: t = K::template reflect<8>(ess, tau, y + c, len); break;
        case 7: t = K::template reflect<7>(ess, tau, y + c, len); break;
        case 6: t = K::template reflect<6>(ess, tau, y + c, len); break;
        case 5: t = K::template reflect<5>(ess, tau, y + c, len); break;
        case 4: t = K::template reflect<4>(ess, tau, y + c, len); break;
        case 3: t = K::template reflect<3>(ess, tau, y + c, len); break;
        case 2: t = K::template reflect<2>(ess, tau, y + c, len); break;
        case 1: t = K::template reflect<1>(ess, tau, y + c, len); break;
        default: break;
      }
      if (c == 0) tail = t;
    }
    return tail;
  }

  /// Two reflectors on `count` columns, kGroup2 at a time (see K::reflect2).
  static double reflect2_columns(const double* e1, double tau1, const double* e2, double tau2, double e12,
                                 double* const* y, int count, int len) {
    double tail = 0;
    for (int c = 0; c < count; c += kGroup2) {
      double t = 0;
      switch (std::min(kGroup2, count - c)) {
        case 4: t = K::template reflect2<4>(e1, tau1, e2, tau2, e12, y + c, len); break;
        case 3: t = K::template reflect2<3>(e1, tau1, e2, tau2, e12, y + c, len); break;
        case 2: t = K::template reflect2<2>(e1, tau1, e2, tau2, e12, y + c, len); break;
        case 1: t = K::template reflect2<1>(e1, tau1, e2, tau2, e12, y + c, len); break;
        default: break;
      }
      if (c == 0) tail = t;
    }
    return tail;
  }

  /// out[c] = v . (y + c * ld) over len entries, for `count` columns.
  static void dot_columns(const double* v, const double* y, Eigen::Index ld, int count, int len, double* out) {
    const double* cols[kGroup];
    for (int c = 0; c < count; c += kGroup) {
      const int g = std::min(kGroup, count - c);
      for (int t = 0; t < g; ++t) cols[t] = y + (c + t) * ld;
      switch (g) {
        case 8: K::template dot<8>(v, cols, len, out + c); break;
        case 7: K::template dot<7>(v, cols, len, out + c); break;
        case 6: K::template dot<6>(v, cols, len, out + c); break;
        case 5: K::template dot<5>(v, cols, len, out + c); break;
        case 4: K::template dot<4>(v, cols, len, out + c); break;
        case 3: K::template dot<3>(v, cols, len, out + c); break;
        case 2: K::template dot<2>(v, cols, len, out + c); break;
        case 1: K::template dot<1>(v, cols, len, out + c); break;
        default: break;
      }
    }
  }
};

}  // namespace juggler::nls::detail

#if !JUGGLER_NLS_PLAIN_KERNELS
#include "juggler/nls/detail/simd_kernels.h"
namespace juggler::nls::detail {
using DefaultKernels = SimdKernels;
}  // namespace juggler::nls::detail
#else
namespace juggler::nls::detail {
using DefaultKernels = PlainKernels;
}  // namespace juggler::nls::detail
#endif
