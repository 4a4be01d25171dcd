// Forward-mode hyper-dual numbers: exact first and second derivatives over any base scalar B
// (double, or Interval for guaranteed Hessian enclosures).
//
// Why this type exists: the SR-ESMF bounds the linearisation error of f over a box by the
// Hessians of f over that box. Nesting Eigen::AutoDiffScalar (or ceres::Jet) over a non-double
// base does not compile, so second derivatives over intervals need a type that is generic in its
// base from the start. A hyper-dual number (Fike and Alonso, AIAA 2011-886)
//     x = a + b e1 + c e2 + d e1e2,   e1^2 = e2^2 = 0,  e1 e2 = e2 e1 != 0,
// propagates, through any composition of smooth functions g,
//     g(x) = g(a) + g'(a) b e1 + g'(a) c e2 + (g'(a) d + g''(a) b c) e1e2 .
// Seeding x_i = x_i + e1 and x_j = x_j + e2 gives d^2 f / dx_i dx_j in the e1e2 part with no
// truncation or cancellation error (unlike finite differences), and d f / dx_i in the e1 part.
// Over intervals every part is computed with interval arithmetic, so each is an enclosure of the
// corresponding derivative for all points of the input box.
//
// Supported: + - * / with hyper-duals, base scalars and arithmetic constants; sin, cos, tan,
// exp, log, sqrt, atan, pow(x, int). Functions with no smooth derivative (abs, min, max,
// comparisons) are deliberately absent: the model must not branch on its scalar.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <type_traits>

namespace ocp::aircraft {

template <typename B>
class HyperDual {
 public:
  using Base = B;

  HyperDual() : v_(0.0), e1_(0.0), e2_(0.0), e12_(0.0) {}
  // Implicit on purpose: constants of the base type or plain numbers mix freely in expressions.
  HyperDual(const B& value) : v_(value), e1_(0.0), e2_(0.0), e12_(0.0) {}  // NOLINT
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> &&
                                                    !std::is_same_v<S, B>>>
  HyperDual(S value) : v_(B(static_cast<double>(value))), e1_(0.0), e2_(0.0), e12_(0.0) {}  // NOLINT
  HyperDual(const B& value, const B& e1, const B& e2, const B& e12)
      : v_(value), e1_(e1), e2_(e2), e12_(e12) {}

  /// A variable with unit seeds in the directions asked for.
  static HyperDual variable(const B& value, bool seed_e1, bool seed_e2) {
    return HyperDual(value, B(seed_e1 ? 1.0 : 0.0), B(seed_e2 ? 1.0 : 0.0), B(0.0));
  }

  const B& value() const { return v_; }
  const B& eps1() const { return e1_; }
  const B& eps2() const { return e2_; }
  const B& eps12() const { return e12_; }

  HyperDual& operator+=(const HyperDual& o) {
    v_ += o.v_;
    e1_ += o.e1_;
    e2_ += o.e2_;
    e12_ += o.e12_;
    return *this;
  }
  HyperDual& operator-=(const HyperDual& o) {
    v_ -= o.v_;
    e1_ -= o.e1_;
    e2_ -= o.e2_;
    e12_ -= o.e12_;
    return *this;
  }
  HyperDual& operator*=(const HyperDual& o) { return *this = *this * o; }
  HyperDual& operator/=(const HyperDual& o) { return *this = *this / o; }

  friend HyperDual operator-(const HyperDual& a) { return HyperDual(-a.v_, -a.e1_, -a.e2_, -a.e12_); }
  friend HyperDual operator+(const HyperDual& a) { return a; }

  friend HyperDual operator+(const HyperDual& a, const HyperDual& b) {
    return HyperDual(a.v_ + b.v_, a.e1_ + b.e1_, a.e2_ + b.e2_, a.e12_ + b.e12_);
  }
  friend HyperDual operator-(const HyperDual& a, const HyperDual& b) {
    return HyperDual(a.v_ - b.v_, a.e1_ - b.e1_, a.e2_ - b.e2_, a.e12_ - b.e12_);
  }
  friend HyperDual operator*(const HyperDual& a, const HyperDual& b) {
    // (a0 + a1 e1 + a2 e2 + a12 e1e2)(b0 + ...): the e1e2 part collects a1 b2 + a2 b1.
    return HyperDual(a.v_ * b.v_, a.v_ * b.e1_ + a.e1_ * b.v_, a.v_ * b.e2_ + a.e2_ * b.v_,
                     a.v_ * b.e12_ + a.e1_ * b.e2_ + a.e2_ * b.e1_ + a.e12_ * b.v_);
  }
  friend HyperDual operator/(const HyperDual& a, const HyperDual& b) { return a * reciprocal(b); }

  // Mixed with a constant c (base scalar or plain number): only the value part of c is non-zero,
  // so these are cheaper than promoting c and also tighter over intervals.
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend HyperDual operator+(const HyperDual& a, const S& c) {
    return HyperDual(a.v_ + c, a.e1_, a.e2_, a.e12_);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend HyperDual operator+(const S& c, const HyperDual& a) {
    return HyperDual(c + a.v_, a.e1_, a.e2_, a.e12_);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend HyperDual operator-(const HyperDual& a, const S& c) {
    return HyperDual(a.v_ - c, a.e1_, a.e2_, a.e12_);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend HyperDual operator-(const S& c, const HyperDual& a) {
    return HyperDual(c - a.v_, -a.e1_, -a.e2_, -a.e12_);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend HyperDual operator*(const HyperDual& a, const S& c) {
    return HyperDual(a.v_ * c, a.e1_ * c, a.e2_ * c, a.e12_ * c);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend HyperDual operator*(const S& c, const HyperDual& a) {
    return HyperDual(c * a.v_, c * a.e1_, c * a.e2_, c * a.e12_);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend HyperDual operator/(const HyperDual& a, const S& c) {
    return HyperDual(a.v_ / c, a.e1_ / c, a.e2_ / c, a.e12_ / c);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend HyperDual operator/(const S& c, const HyperDual& a) {
    return c * reciprocal(a);
  }

  /// g(x) from g(a), g'(a), g''(a): the one rule every elementary function below uses.
  static HyperDual chain(const HyperDual& x, const B& g0, const B& g1, const B& g2) {
    return HyperDual(g0, g1 * x.e1_, g1 * x.e2_, g1 * x.e12_ + g2 * (x.e1_ * x.e2_));
  }

  friend HyperDual reciprocal(const HyperDual& x) {
    const B r = 1.0 / x.v_;
    return chain(x, r, -(r * r), 2.0 * (r * r * r));
  }

 private:
  B v_;
  B e1_;
  B e2_;
  B e12_;
};

// Elementary functions. `using std::f` serves B = double; for other bases (Interval) the base
// function is found by argument-dependent lookup.
template <typename B>
HyperDual<B> sin(const HyperDual<B>& x) {
  using std::cos;
  using std::sin;
  const B s = sin(x.value());
  return HyperDual<B>::chain(x, s, cos(x.value()), -s);
}

template <typename B>
HyperDual<B> cos(const HyperDual<B>& x) {
  using std::cos;
  using std::sin;
  const B c = cos(x.value());
  return HyperDual<B>::chain(x, c, -sin(x.value()), -c);
}

template <typename B>
HyperDual<B> tan(const HyperDual<B>& x) {
  // Through sin and cos of the value: d tan = 1 + tan^2, d^2 tan = 2 tan (1 + tan^2).
  using std::cos;
  using std::sin;
  const B c = cos(x.value());
  const B t = sin(x.value()) / c;
  const B sec2 = 1.0 / (c * c);
  return HyperDual<B>::chain(x, t, sec2, 2.0 * t * sec2);
}

template <typename B>
HyperDual<B> exp(const HyperDual<B>& x) {
  using std::exp;
  const B e = exp(x.value());
  return HyperDual<B>::chain(x, e, e, e);
}

template <typename B>
HyperDual<B> log(const HyperDual<B>& x) {
  using std::log;
  const B r = 1.0 / x.value();
  return HyperDual<B>::chain(x, log(x.value()), r, -(r * r));
}

template <typename B>
HyperDual<B> sqrt(const HyperDual<B>& x) {
  using std::sqrt;
  const B s = sqrt(x.value());
  const B d1 = 0.5 / s;
  return HyperDual<B>::chain(x, s, d1, -0.5 * d1 / x.value());
}

template <typename B>
HyperDual<B> atan(const HyperDual<B>& x) {
  using std::atan;
  const B d1 = 1.0 / (1.0 + x.value() * x.value());
  return HyperDual<B>::chain(x, atan(x.value()), d1, -2.0 * x.value() * (d1 * d1));
}

template <typename B>
HyperDual<B> pow(const HyperDual<B>& x, int n) {
  using std::pow;
  if (n == 0) return HyperDual<B>(B(1.0));
  if (n == 1) return x;
  // n x^(n-1) and n (n-1) x^(n-2), all by integer powers (which Boost.Interval also has).
  const B xn2 = n >= 2 ? B(pow(x.value(), n - 2)) : B(1.0) / B(pow(x.value(), 2 - n));
  const B xn1 = xn2 * x.value();
  return HyperDual<B>::chain(x, xn1 * x.value(), double(n) * xn1, double(n) * double(n - 1) * xn2);
}

/// Value, Jacobian and the Hessian of every output of fn at x, by N (N + 1) / 2 evaluations of fn
/// on hyper-duals (one per unordered pair of inputs). fn maps Eigen::Matrix<HyperDual<B>, N, 1> to
/// Eigen::Matrix<HyperDual<B>, M, 1> (fixed sizes).
template <typename B, int N, int M>
struct HyperDualDerivatives {
  Eigen::Matrix<B, M, 1> value;
  Eigen::Matrix<B, M, N> jacobian;
  std::array<Eigen::Matrix<B, N, N>, M> hessian;  // hessian[k](i, j) = d^2 f_k / dx_i dx_j
};

template <typename B, int N, typename Fn>
auto hyper_dual_derivatives(Fn&& fn, const Eigen::Matrix<B, N, 1>& x) {
  using Hd = HyperDual<B>;
  using InVector = Eigen::Matrix<Hd, N, 1>;
  using OutVector = std::decay_t<decltype(fn(std::declval<const InVector&>()))>;
  constexpr int kM = OutVector::RowsAtCompileTime;
  static_assert(N > 0 && kM > 0, "hyper_dual_derivatives needs fixed sizes");
  HyperDualDerivatives<B, N, kM> out;
  InVector xd;
  for (int i = 0; i < N; ++i) xd(i) = Hd(x(i));
  for (int i = 0; i < N; ++i) {
    for (int j = i; j < N; ++j) {
      xd(i) = Hd::variable(x(i), true, i == j);
      if (j != i) xd(j) = Hd::variable(x(j), false, true);
      const OutVector y = fn(static_cast<const InVector&>(xd));
      for (int k = 0; k < kM; ++k) {
        out.hessian[k](i, j) = y(k).eps12();
        out.hessian[k](j, i) = y(k).eps12();
        if (i == j) out.jacobian(k, i) = y(k).eps1();
        if (i == 0 && j == 0) out.value(k) = y(k).value();
      }
      xd(i) = Hd(x(i));
      xd(j) = Hd(x(j));
    }
  }
  return out;
}

}  // namespace ocp::aircraft

namespace Eigen {

template <typename B>
struct NumTraits<ocp::aircraft::HyperDual<B>> : NumTraits<double> {
  using Real = ocp::aircraft::HyperDual<B>;
  using NonInteger = ocp::aircraft::HyperDual<B>;
  using Nested = ocp::aircraft::HyperDual<B>;
  using Literal = ocp::aircraft::HyperDual<B>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 4,
    AddCost = 16,
    MulCost = 32
  };
};

}  // namespace Eigen
