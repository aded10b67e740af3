#pragma once
// SimdKernels: the column kernels of detail/column_kernels.h (see there for the interface)
// with Eigen's SIMD packets (scalar where Eigen does not vectorise). Up to G columns per
// pass over a shared vector v: v is loaded once per group, and each column has its own
// accumulator. Uses Eigen::internal (packet_traits, ploadu, padd, pmul, predux ...), which
// is not public API: built unless JUGGLER_NLS_PLAIN_KERNELS is set.
#include <Eigen/Core>

namespace juggler::nls::detail {

struct SimdKernels {
  using Packet = typename Eigen::internal::packet_traits<double>::type;
  static constexpr int kPacket = Eigen::internal::packet_traits<double>::size;

  // out[g] = v . y[g] over len entries.
  template <int G>
  static void dot(const double* v, const double* const* y, int len, double* out) {
    using namespace Eigen::internal;
    Packet acc[G];
    for (int g = 0; g < G; ++g) acc[g] = pset1<Packet>(0.0);
    int i = 0;
    for (; i + kPacket <= len; i += kPacket) {
      const Packet vv = ploadu<Packet>(v + i);
      for (int g = 0; g < G; ++g) acc[g] = padd(acc[g], pmul(vv, ploadu<Packet>(y[g] + i)));
    }
    for (int g = 0; g < G; ++g) out[g] = predux(acc[g]);
    for (; i < len; ++i)
      for (int g = 0; g < G; ++g) out[g] += v[i] * y[g][i];
  }
  // y[g] <- (I - tau u u^T) y[g], u = (1, ess[0..len-1)), for G columns of length len.
  // Returns the squared norm of y[0][2..len) after the reflection (the tail that the
  // next Householder step of the QR needs), accumulated in the same pass.
  template <int G>
  static double reflect(const double* ess, double tau, double* const* y, int len) {
    using namespace Eigen::internal;
    double w[G];
    const double* yc[G];
    for (int g = 0; g < G; ++g) yc[g] = y[g] + 1;
    dot<G>(ess, yc, len - 1, w);
    for (int g = 0; g < G; ++g) {
      w[g] = tau * (w[g] + y[g][0]);
      y[g][0] -= w[g];
    }
    if (len < 2) return 0.0;
    // y[g][1 + i] -= w[g] ess[i], i < len - 1; entry i = 0 first (it is not in the tail).
    for (int g = 0; g < G; ++g) y[g][1] -= w[g] * ess[0];
    Packet wp[G];
    for (int g = 0; g < G; ++g) wp[g] = pset1<Packet>(w[g]);
    Packet sq = pset1<Packet>(0.0);
    const int n1 = len - 1;
    int i = 1;
    for (; i + kPacket <= n1; i += kPacket) {
      const Packet vv = ploadu<Packet>(ess + i);
      for (int g = 0; g < G; ++g) {
        double* p = y[g] + 1 + i;
        const Packet u = psub(ploadu<Packet>(p), pmul(wp[g], vv));
        pstoreu(p, u);
        if (g == 0) sq = padd(sq, pmul(u, u));
      }
    }
    double tail = predux(sq);
    for (; i < n1; ++i) {
      for (int g = 0; g < G; ++g) y[g][1 + i] -= w[g] * ess[i];
      tail += y[0][1 + i] * y[0][1 + i];
    }
    return tail;
  }
  // Two consecutive reflectors in one pass: y[g] <- H2 H1 y[g], H1 = I - tau1 u1 u1^T with
  // u1 = (1, e1[0..len-1)) from y's row 0, H2 = I - tau2 u2 u2^T with u2 = (1, e2[0..len-2))
  // from row 1, and e12 = u2 . u1 (rows 1..). Since H1 y = y - w1 u1 with w1 = tau1 u1.y,
  // u2 . (H1 y) = u2 . y - w1 e12: both dots come from one pass over y, and the update
  // y - w1 u1 - w2 u2 from a second one (half the passes of two single reflections).
  // Returns the squared norm of y[0][3..len) after both (the next step's tail). len >= 3.
  template <int G>
  static double reflect2(const double* e1, double tau1, const double* e2, double tau2, double e12,
                               double* const* y, int len) {
    using namespace Eigen::internal;
    // Rows 2 .. len-1 pair e1[1 + i] and e2[i] with y[2 + i], i < len - 2.
    const int nr = len - 2;
    Packet a1[G], a2[G];
    for (int g = 0; g < G; ++g) a1[g] = a2[g] = pset1<Packet>(0.0);
    int i = 0;
    for (; i + kPacket <= nr; i += kPacket) {
      const Packet v1 = ploadu<Packet>(e1 + 1 + i), v2 = ploadu<Packet>(e2 + i);
      for (int g = 0; g < G; ++g) {
        const Packet yy = ploadu<Packet>(y[g] + 2 + i);
        a1[g] = padd(a1[g], pmul(v1, yy));
        a2[g] = padd(a2[g], pmul(v2, yy));
      }
    }
    double w1[G], w2[G];
    for (int g = 0; g < G; ++g) {
      w1[g] = predux(a1[g]);
      w2[g] = predux(a2[g]);
    }
    for (; i < nr; ++i)
      for (int g = 0; g < G; ++g) {
        w1[g] += e1[1 + i] * y[g][2 + i];
        w2[g] += e2[i] * y[g][2 + i];
      }
    for (int g = 0; g < G; ++g) {
      w1[g] = tau1 * (y[g][0] + e1[0] * y[g][1] + w1[g]);
      w2[g] = tau2 * (y[g][1] + w2[g] - w1[g] * e12);
      y[g][0] -= w1[g];
      y[g][1] -= w1[g] * e1[0] + w2[g];
      y[g][2] -= w1[g] * e1[1] + w2[g] * e2[0];  // row 2 first: it is not in the tail
    }
    Packet p1[G], p2[G];
    for (int g = 0; g < G; ++g) {
      p1[g] = pset1<Packet>(w1[g]);
      p2[g] = pset1<Packet>(w2[g]);
    }
    Packet sq = pset1<Packet>(0.0);
    i = 1;
    for (; i + kPacket <= nr; i += kPacket) {
      const Packet v1 = ploadu<Packet>(e1 + 1 + i), v2 = ploadu<Packet>(e2 + i);
      for (int g = 0; g < G; ++g) {
        double* p = y[g] + 2 + i;
        const Packet u = psub(ploadu<Packet>(p), padd(pmul(p1[g], v1), pmul(p2[g], v2)));
        pstoreu(p, u);
        if (g == 0) sq = padd(sq, pmul(u, u));
      }
    }
    double tail = predux(sq);
    for (; i < nr; ++i) {
      for (int g = 0; g < G; ++g) y[g][2 + i] -= w1[g] * e1[1 + i] + w2[g] * e2[i];
      tail += y[0][2 + i] * y[0][2 + i];
    }
    return tail;
  }
};

}  // namespace juggler::nls::detail
