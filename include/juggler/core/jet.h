#pragma once
// Forward-mode automatic differentiation: the dual number juggler::Jet<T, N>.
//
//   Jet<double, 3> x(2.0, 0);            // value 2, derivative seed e0 (d/dx0)
//   Jet<double, 3> y = sin(x) * x + 1.0;  // y.a = sin(2)*2 + 1, y.v = (cos(2)*2 + sin(2)) e0
//
// A Jet carries a value `a` and the gradient `v` (a fixed-size Eigen vector of N
// partial derivatives) with respect to N independent variables. Arithmetic with Jets and
// with plain scalars, comparisons (on the value only), and the usual math functions are
// defined; nothing allocates (N must be a compile-time size).
//
// Writing code generic over double and Jet: call the math functions unqualified after a
// using-declaration, so that argument-dependent lookup picks the Jet overloads:
//
//   template <typename S> S f(const S& x) { using std::exp; return exp(-x) * x; }
//
// std::sqrt(jet) does not compile (nothing may be added to namespace std); sqrt(jet) does.
// Eigen matrices of Jets work (NumTraits and ScalarBinaryOpTraits are specialised below):
// sums, products (including a double matrix times a Jet vector), cross products, norms,
// quaternions. Derivatives follow the textbook rules; where the function is not
// differentiable (sqrt/norm at 0, abs at 0, acos/asin at +-1) the derivative is the
// one-sided or infinite value that the formula gives, as for any forward-mode AD.
#include <cmath>
#include <limits>
#include <ostream>

#include <Eigen/Core>

namespace juggler {

template <typename T, int N>
struct Jet {
  static_assert(N > 0, "juggler::Jet: N must be a positive compile-time size");
  using Scalar = T;
  using Vector = Eigen::Matrix<T, N, 1>;
  static constexpr int kSize = N;

  T a;       ///< value
  Vector v;  ///< derivative with respect to the N variables

  /// Zero value and zero derivative.
  Jet() : a(T(0)), v(Vector::Zero()) {}
  /// A constant: value `value`, zero derivative. Implicit, so that constants mix freely.
  Jet(const T& value) : a(value), v(Vector::Zero()) {}  // NOLINT(runtime/explicit)
  /// The k-th independent variable: value `value`, derivative e_k.
  Jet(const T& value, int k) : a(value), v(Vector::Zero()) { v[k] = T(1); }
  /// Value and derivative given.
  template <typename Derived>
  Jet(const T& value, const Eigen::DenseBase<Derived>& derivative) : a(value), v(derivative) {}

  // ---- compound assignment --------------------------------------------------------------
  Jet& operator+=(const Jet& y) { a += y.a; v += y.v; return *this; }
  Jet& operator-=(const Jet& y) { a -= y.a; v -= y.v; return *this; }
  Jet& operator*=(const Jet& y) { v = y.a * v + a * y.v; a *= y.a; return *this; }
  Jet& operator/=(const Jet& y) {
    const T inv = T(1) / y.a;
    a *= inv;
    v = (v - a * y.v) * inv;
    return *this;
  }
  Jet& operator+=(const T& s) { a += s; return *this; }
  Jet& operator-=(const T& s) { a -= s; return *this; }
  Jet& operator*=(const T& s) { a *= s; v *= s; return *this; }
  Jet& operator/=(const T& s) { const T inv = T(1) / s; a *= inv; v *= inv; return *this; }

  // ---- arithmetic (hidden friends: found by ADL, scalars convert as for double) ----------
  friend Jet operator+(const Jet& x) { return x; }
  friend Jet operator-(const Jet& x) { return Jet(-x.a, -x.v); }

  friend Jet operator+(const Jet& x, const Jet& y) { return Jet(x.a + y.a, x.v + y.v); }
  friend Jet operator+(const Jet& x, const T& s) { return Jet(x.a + s, x.v); }
  friend Jet operator+(const T& s, const Jet& x) { return Jet(s + x.a, x.v); }

  friend Jet operator-(const Jet& x, const Jet& y) { return Jet(x.a - y.a, x.v - y.v); }
  friend Jet operator-(const Jet& x, const T& s) { return Jet(x.a - s, x.v); }
  friend Jet operator-(const T& s, const Jet& x) { return Jet(s - x.a, -x.v); }

  friend Jet operator*(const Jet& x, const Jet& y) { return Jet(x.a * y.a, y.a * x.v + x.a * y.v); }
  friend Jet operator*(const Jet& x, const T& s) { return Jet(x.a * s, x.v * s); }
  friend Jet operator*(const T& s, const Jet& x) { return Jet(s * x.a, s * x.v); }

  friend Jet operator/(const Jet& x, const Jet& y) {
    const T inv = T(1) / y.a;
    const T q = x.a * inv;
    return Jet(q, (x.v - q * y.v) * inv);
  }
  friend Jet operator/(const Jet& x, const T& s) {
    const T inv = T(1) / s;
    return Jet(x.a * inv, x.v * inv);
  }
  friend Jet operator/(const T& s, const Jet& y) {
    const T inv = T(1) / y.a;
    const T q = s * inv;
    return Jet(q, (-q * inv) * y.v);
  }

  // ---- comparisons: on the value only ----------------------------------------------------
  friend bool operator<(const Jet& x, const Jet& y) { return x.a < y.a; }
  friend bool operator<=(const Jet& x, const Jet& y) { return x.a <= y.a; }
  friend bool operator>(const Jet& x, const Jet& y) { return x.a > y.a; }
  friend bool operator>=(const Jet& x, const Jet& y) { return x.a >= y.a; }
  friend bool operator==(const Jet& x, const Jet& y) { return x.a == y.a; }
  friend bool operator!=(const Jet& x, const Jet& y) { return x.a != y.a; }
  friend bool operator<(const Jet& x, const T& s) { return x.a < s; }
  friend bool operator<=(const Jet& x, const T& s) { return x.a <= s; }
  friend bool operator>(const Jet& x, const T& s) { return x.a > s; }
  friend bool operator>=(const Jet& x, const T& s) { return x.a >= s; }
  friend bool operator==(const Jet& x, const T& s) { return x.a == s; }
  friend bool operator!=(const Jet& x, const T& s) { return x.a != s; }
  friend bool operator<(const T& s, const Jet& x) { return s < x.a; }
  friend bool operator<=(const T& s, const Jet& x) { return s <= x.a; }
  friend bool operator>(const T& s, const Jet& x) { return s > x.a; }
  friend bool operator>=(const T& s, const Jet& x) { return s >= x.a; }
  friend bool operator==(const T& s, const Jet& x) { return s == x.a; }
  friend bool operator!=(const T& s, const Jet& x) { return s != x.a; }

  friend std::ostream& operator<<(std::ostream& os, const Jet& x) {
    return os << "[" << x.a << " ; " << x.v.transpose() << "]";
  }
};

// ---- value extraction, usable on double and Jet alike ------------------------------------
/// The value part of a scalar: x itself for a plain number, x.a for a Jet.
template <typename T>
inline const T& value_of(const T& x) { return x; }
template <typename T, int N>
inline const T& value_of(const Jet<T, N>& x) { return x.a; }

// ---- math functions ---------------------------------------------------------------------
// Chain rule: f(x).v = f'(x.a) * x.v.

template <typename T, int N>
inline Jet<T, N> abs(const Jet<T, N>& x) { return x.a < T(0) ? -x : x; }
template <typename T, int N>
inline Jet<T, N> fabs(const Jet<T, N>& x) { return abs(x); }

template <typename T, int N>
inline Jet<T, N> sqrt(const Jet<T, N>& x) {
  using std::sqrt;
  const T s = sqrt(x.a);
  return Jet<T, N>(s, x.v * (T(0.5) / s));
}

template <typename T, int N>
inline Jet<T, N> cbrt(const Jet<T, N>& x) {
  using std::cbrt;
  const T c = cbrt(x.a);
  return Jet<T, N>(c, x.v * (T(1) / (T(3) * c * c)));
}

template <typename T, int N>
inline Jet<T, N> exp(const Jet<T, N>& x) {
  using std::exp;
  const T e = exp(x.a);
  return Jet<T, N>(e, e * x.v);
}

template <typename T, int N>
inline Jet<T, N> expm1(const Jet<T, N>& x) {
  using std::exp;
  using std::expm1;
  return Jet<T, N>(expm1(x.a), exp(x.a) * x.v);
}

template <typename T, int N>
inline Jet<T, N> log(const Jet<T, N>& x) {
  using std::log;
  return Jet<T, N>(log(x.a), x.v * (T(1) / x.a));
}

template <typename T, int N>
inline Jet<T, N> log10(const Jet<T, N>& x) {
  using std::log;
  using std::log10;
  return Jet<T, N>(log10(x.a), x.v * (T(1) / (x.a * log(T(10)))));
}

template <typename T, int N>
inline Jet<T, N> log1p(const Jet<T, N>& x) {
  using std::log1p;
  return Jet<T, N>(log1p(x.a), x.v * (T(1) / (T(1) + x.a)));
}

template <typename T, int N>
inline Jet<T, N> sin(const Jet<T, N>& x) {
  using std::cos;
  using std::sin;
  return Jet<T, N>(sin(x.a), cos(x.a) * x.v);
}

template <typename T, int N>
inline Jet<T, N> cos(const Jet<T, N>& x) {
  using std::cos;
  using std::sin;
  return Jet<T, N>(cos(x.a), -sin(x.a) * x.v);
}

template <typename T, int N>
inline Jet<T, N> tan(const Jet<T, N>& x) {
  using std::tan;
  const T t = tan(x.a);
  return Jet<T, N>(t, (T(1) + t * t) * x.v);
}

template <typename T, int N>
inline Jet<T, N> asin(const Jet<T, N>& x) {
  using std::asin;
  using std::sqrt;
  return Jet<T, N>(asin(x.a), x.v * (T(1) / sqrt(T(1) - x.a * x.a)));
}

template <typename T, int N>
inline Jet<T, N> acos(const Jet<T, N>& x) {
  using std::acos;
  using std::sqrt;
  return Jet<T, N>(acos(x.a), x.v * (T(-1) / sqrt(T(1) - x.a * x.a)));
}

template <typename T, int N>
inline Jet<T, N> atan(const Jet<T, N>& x) {
  using std::atan;
  return Jet<T, N>(atan(x.a), x.v * (T(1) / (T(1) + x.a * x.a)));
}

/// atan2(y, x): d = (x dy - y dx) / (x^2 + y^2).
template <typename T, int N>
inline Jet<T, N> atan2(const Jet<T, N>& y, const Jet<T, N>& x) {
  using std::atan2;
  const T inv = T(1) / (x.a * x.a + y.a * y.a);
  return Jet<T, N>(atan2(y.a, x.a), (x.a * inv) * y.v - (y.a * inv) * x.v);
}
template <typename T, int N>
inline Jet<T, N> atan2(const Jet<T, N>& y, const T& x) {
  using std::atan2;
  const T inv = T(1) / (x * x + y.a * y.a);
  return Jet<T, N>(atan2(y.a, x), (x * inv) * y.v);
}
template <typename T, int N>
inline Jet<T, N> atan2(const T& y, const Jet<T, N>& x) {
  using std::atan2;
  const T inv = T(1) / (x.a * x.a + y * y);
  return Jet<T, N>(atan2(y, x.a), (-y * inv) * x.v);
}

template <typename T, int N>
inline Jet<T, N> sinh(const Jet<T, N>& x) {
  using std::cosh;
  using std::sinh;
  return Jet<T, N>(sinh(x.a), cosh(x.a) * x.v);
}

template <typename T, int N>
inline Jet<T, N> cosh(const Jet<T, N>& x) {
  using std::cosh;
  using std::sinh;
  return Jet<T, N>(cosh(x.a), sinh(x.a) * x.v);
}

template <typename T, int N>
inline Jet<T, N> tanh(const Jet<T, N>& x) {
  using std::tanh;
  const T t = tanh(x.a);
  return Jet<T, N>(t, (T(1) - t * t) * x.v);
}

/// hypot(x, y) = sqrt(x^2 + y^2) without overflow; d = (x dx + y dy) / hypot.
template <typename T, int N>
inline Jet<T, N> hypot(const Jet<T, N>& x, const Jet<T, N>& y) {
  using std::hypot;
  const T h = hypot(x.a, y.a);
  const T inv = T(1) / h;
  return Jet<T, N>(h, (x.a * inv) * x.v + (y.a * inv) * y.v);
}
template <typename T, int N>
inline Jet<T, N> hypot(const Jet<T, N>& x, const T& y) { return hypot(x, Jet<T, N>(y)); }
template <typename T, int N>
inline Jet<T, N> hypot(const T& x, const Jet<T, N>& y) { return hypot(Jet<T, N>(x), y); }

/// x^p for a constant exponent p. pow(x, 0) = 1 with zero derivative, even at x = 0.
template <typename T, int N>
inline Jet<T, N> pow(const Jet<T, N>& x, const T& p) {
  using std::pow;
  if (p == T(0)) return Jet<T, N>(T(1));
  const T pm1 = pow(x.a, p - T(1));
  return Jet<T, N>(pm1 * x.a, (p * pm1) * x.v);
}
/// x^p for an integer exponent (avoids the int -> T deduction clash of pow(jet, 2)).
template <typename T, int N>
inline Jet<T, N> pow(const Jet<T, N>& x, int p) { return pow(x, T(p)); }

/// s^y for a constant base s. At s = 0 and y > 0 the value and derivative are 0.
template <typename T, int N>
inline Jet<T, N> pow(const T& s, const Jet<T, N>& y) {
  using std::log;
  using std::pow;
  if (s == T(0) && y.a > T(0)) return Jet<T, N>(T(0));
  const T p = pow(s, y.a);
  return Jet<T, N>(p, (p * log(s)) * y.v);
}

/// x^y, both varying: d = y x^(y-1) dx + log(x) x^y dy. At x = 0 the log term is taken
/// as 0 (its limit for y > 0), and the first term follows the constant-exponent rule.
template <typename T, int N>
inline Jet<T, N> pow(const Jet<T, N>& x, const Jet<T, N>& y) {
  using std::log;
  using std::pow;
  if (x.a == T(0)) {
    Jet<T, N> r = pow(x, y.a);
    return r;
  }
  const T pm1 = pow(x.a, y.a - T(1));
  const T p = pm1 * x.a;
  return Jet<T, N>(p, (y.a * pm1) * x.v + (p * log(x.a)) * y.v);
}

/// Square, a convenience that is exact for Jets and doubles alike.
template <typename T, int N>
inline Jet<T, N> square(const Jet<T, N>& x) { return Jet<T, N>(x.a * x.a, (T(2) * x.a) * x.v); }

template <typename T, int N>
inline Jet<T, N> fmax(const Jet<T, N>& x, const Jet<T, N>& y) { return x.a < y.a ? y : x; }
template <typename T, int N>
inline Jet<T, N> fmin(const Jet<T, N>& x, const Jet<T, N>& y) { return y.a < x.a ? y : x; }

// ---- classification: true when the value and every derivative qualify -------------------
template <typename T, int N>
inline bool isfinite(const Jet<T, N>& x) {
  using std::isfinite;
  if (!isfinite(x.a)) return false;
  for (int i = 0; i < N; ++i)
    if (!isfinite(x.v[i])) return false;
  return true;
}
/// True when the value or any derivative is NaN.
template <typename T, int N>
inline bool isnan(const Jet<T, N>& x) {
  using std::isnan;
  if (isnan(x.a)) return true;
  for (int i = 0; i < N; ++i)
    if (isnan(x.v[i])) return true;
  return false;
}
/// True when the value or any derivative is infinite.
template <typename T, int N>
inline bool isinf(const Jet<T, N>& x) {
  using std::isinf;
  if (isinf(x.a)) return true;
  for (int i = 0; i < N; ++i)
    if (isinf(x.v[i])) return true;
  return false;
}

}  // namespace juggler

// ---- Eigen integration ------------------------------------------------------------------
namespace Eigen {

template <typename T, int N>
struct NumTraits<juggler::Jet<T, N>> {
  using Real = juggler::Jet<T, N>;
  using NonInteger = juggler::Jet<T, N>;
  using Nested = juggler::Jet<T, N>;
  using Literal = juggler::Jet<T, N>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    ReadCost = 1,
    AddCost = 1,
    MulCost = 3,
    HasFloatingPoint = 1,
    RequireInitialization = 1
  };
  template <bool Vectorized>
  struct Div {
    enum { AVX = false, Cost = 3 };
  };
  static inline Real epsilon() { return Real(std::numeric_limits<T>::epsilon()); }
  static inline Real dummy_precision() { return Real(NumTraits<T>::dummy_precision()); }
  static inline Real highest() { return Real((std::numeric_limits<T>::max)()); }
  static inline Real lowest() { return Real(-(std::numeric_limits<T>::max)()); }
  static inline Real infinity() { return Real(std::numeric_limits<T>::infinity()); }
  static inline Real quiet_NaN() { return Real(std::numeric_limits<T>::quiet_NaN()); }
  static inline int digits10() { return NumTraits<T>::digits10(); }
  static inline int digits() { return NumTraits<T>::digits(); }
};

// Mixed Jet / scalar expressions (a double matrix times a Jet vector, Jet matrix * 2.0).
template <typename BinaryOp, typename T, int N>
struct ScalarBinaryOpTraits<juggler::Jet<T, N>, T, BinaryOp> {
  using ReturnType = juggler::Jet<T, N>;
};
template <typename BinaryOp, typename T, int N>
struct ScalarBinaryOpTraits<T, juggler::Jet<T, N>, BinaryOp> {
  using ReturnType = juggler::Jet<T, N>;
};

}  // namespace Eigen
