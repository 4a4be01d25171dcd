// A forward-mode second-order jet in one direction, over any base scalar B (double, or Interval
// for guaranteed enclosures): the type behind RemainderMethod::kDirectional (remainder.hpp).
//
//     x = v + d t + dd t^2 / 2,   propagated so that for any composition g,
//     g(x)'s d part is g'(v) d and its dd part is g'(v) dd + g''(v) d^2,
//
// i.e. with x_j = xi_j + D_j t (dd = 0 on the inputs), the dd part of every output is the
// directional second derivative D^T H(xi) D. This is sim/aircraft's HyperDual<B> seeded with
// e1 = e2 = D, with the two identical first-order parts stored once: about a third fewer interval
// operations per product, and d^2 is taken as a square (>= 0) where HyperDual forms e1 e2 as a
// product of two intervals (a symmetric interval around zero): never looser. HyperDual remains
// the type for full Hessians (RemainderMethod::kFullHessian) and the reference in the tests.
//
// Supported: + - * / with jets, base scalars and plain numbers; sin, cos, tan, exp, log, sqrt,
// atan. No comparisons or abs: models must not branch on their scalar.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <type_traits>

namespace ocp::esmf {

namespace detail {
// x^2 for the base: Boost.Interval's square() (tight, >= 0) found by argument-dependent lookup,
// x * x for plain numbers.
template <typename B>
B base_square(const B& x) {
  if constexpr (std::is_arithmetic_v<B>) {
    return x * x;
  } else {
    return square(x);
  }
}
}  // namespace detail

template <typename B>
class SecondOrderJet {
 public:
  using Base = B;

  SecondOrderJet() : v_(0.0), d_(0.0), dd_(0.0) {}
  // Implicit on purpose: constants mix freely in expressions (as with HyperDual).
  SecondOrderJet(const B& value) : v_(value), d_(0.0), dd_(0.0) {}  // NOLINT
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> && !std::is_same_v<S, B>>>
  SecondOrderJet(S value) : v_(B(static_cast<double>(value))), d_(0.0), dd_(0.0) {}  // NOLINT
  SecondOrderJet(const B& value, const B& d, const B& dd) : v_(value), d_(d), dd_(dd) {}

  const B& value() const { return v_; }
  const B& d() const { return d_; }
  const B& dd() const { return dd_; }

  SecondOrderJet& operator+=(const SecondOrderJet& o) {
    v_ += o.v_;
    d_ += o.d_;
    dd_ += o.dd_;
    return *this;
  }
  SecondOrderJet& operator-=(const SecondOrderJet& o) {
    v_ -= o.v_;
    d_ -= o.d_;
    dd_ -= o.dd_;
    return *this;
  }
  SecondOrderJet& operator*=(const SecondOrderJet& o) { return *this = *this * o; }
  SecondOrderJet& operator/=(const SecondOrderJet& o) { return *this = *this / o; }

  friend SecondOrderJet operator-(const SecondOrderJet& a) {
    return SecondOrderJet(-a.v_, -a.d_, -a.dd_);
  }
  friend SecondOrderJet operator+(const SecondOrderJet& a) { return a; }
  friend SecondOrderJet operator+(const SecondOrderJet& a, const SecondOrderJet& b) {
    return SecondOrderJet(a.v_ + b.v_, a.d_ + b.d_, a.dd_ + b.dd_);
  }
  friend SecondOrderJet operator-(const SecondOrderJet& a, const SecondOrderJet& b) {
    return SecondOrderJet(a.v_ - b.v_, a.d_ - b.d_, a.dd_ - b.dd_);
  }
  friend SecondOrderJet operator*(const SecondOrderJet& a, const SecondOrderJet& b) {
    // (a b)'' = a'' b + 2 a' b' + a b''; a * a (the same object) takes a'^2 as a square.
    const B cross = &a == &b ? detail::base_square(a.d_) : a.d_ * b.d_;
    return SecondOrderJet(a.v_ * b.v_, a.v_ * b.d_ + a.d_ * b.v_,
                          a.v_ * b.dd_ + a.dd_ * b.v_ + 2.0 * cross);
  }
  friend SecondOrderJet operator/(const SecondOrderJet& a, const SecondOrderJet& b) {
    return a * reciprocal(b);
  }

  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend SecondOrderJet operator+(const SecondOrderJet& a, const S& c) {
    return SecondOrderJet(a.v_ + c, a.d_, a.dd_);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend SecondOrderJet operator+(const S& c, const SecondOrderJet& a) {
    return SecondOrderJet(c + a.v_, a.d_, a.dd_);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend SecondOrderJet operator-(const SecondOrderJet& a, const S& c) {
    return SecondOrderJet(a.v_ - c, a.d_, a.dd_);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend SecondOrderJet operator-(const S& c, const SecondOrderJet& a) {
    return SecondOrderJet(c - a.v_, -a.d_, -a.dd_);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend SecondOrderJet operator*(const SecondOrderJet& a, const S& c) {
    return SecondOrderJet(a.v_ * c, a.d_ * c, a.dd_ * c);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend SecondOrderJet operator*(const S& c, const SecondOrderJet& a) {
    return SecondOrderJet(c * a.v_, c * a.d_, c * a.dd_);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend SecondOrderJet operator/(const SecondOrderJet& a, const S& c) {
    return SecondOrderJet(a.v_ / c, a.d_ / c, a.dd_ / c);
  }
  template <typename S, typename = std::enable_if_t<std::is_arithmetic_v<S> || std::is_same_v<S, B>>>
  friend SecondOrderJet operator/(const S& c, const SecondOrderJet& a) {
    return c * reciprocal(a);
  }

  /// g(x) from g(v), g'(v), g''(v): the rule every elementary function below uses.
  static SecondOrderJet chain(const SecondOrderJet& x, const B& g0, const B& g1, const B& g2) {
    return SecondOrderJet(g0, g1 * x.d_, g1 * x.dd_ + g2 * detail::base_square(x.d_));
  }

  friend SecondOrderJet reciprocal(const SecondOrderJet& x) {
    const B r = 1.0 / x.v_;
    const B r2 = detail::base_square(r);
    return chain(x, r, -r2, 2.0 * (r2 * r));
  }

 private:
  B v_;
  B d_;
  B dd_;
};

// Elementary functions: `using std::f` serves B = double; for Interval the base function is
// found by argument-dependent lookup (Boost.Interval's, with sim/aircraft's outward rounding).
template <typename B>
SecondOrderJet<B> sin(const SecondOrderJet<B>& x) {
  using std::cos;
  using std::sin;
  const B s = sin(x.value());
  return SecondOrderJet<B>::chain(x, s, cos(x.value()), -s);
}

template <typename B>
SecondOrderJet<B> cos(const SecondOrderJet<B>& x) {
  using std::cos;
  using std::sin;
  const B c = cos(x.value());
  return SecondOrderJet<B>::chain(x, c, -sin(x.value()), -c);
}

template <typename B>
SecondOrderJet<B> tan(const SecondOrderJet<B>& x) {
  using std::cos;
  using std::sin;
  const B c = cos(x.value());
  const B t = sin(x.value()) / c;
  const B sec2 = 1.0 / detail::base_square(c);
  return SecondOrderJet<B>::chain(x, t, sec2, 2.0 * t * sec2);
}

template <typename B>
SecondOrderJet<B> exp(const SecondOrderJet<B>& x) {
  using std::exp;
  const B e = exp(x.value());
  return SecondOrderJet<B>::chain(x, e, e, e);
}

template <typename B>
SecondOrderJet<B> log(const SecondOrderJet<B>& x) {
  using std::log;
  const B r = 1.0 / x.value();
  return SecondOrderJet<B>::chain(x, log(x.value()), r, -detail::base_square(r));
}

template <typename B>
SecondOrderJet<B> sqrt(const SecondOrderJet<B>& x) {
  using std::sqrt;
  const B s = sqrt(x.value());
  const B d1 = 0.5 / s;
  return SecondOrderJet<B>::chain(x, s, d1, -0.5 * d1 / x.value());
}

template <typename B>
SecondOrderJet<B> atan(const SecondOrderJet<B>& x) {
  using std::atan;
  const B d1 = 1.0 / (1.0 + detail::base_square(x.value()));
  return SecondOrderJet<B>::chain(x, atan(x.value()), d1,
                                  -2.0 * x.value() * detail::base_square(d1));
}

}  // namespace ocp::esmf

namespace Eigen {

template <typename B>
struct NumTraits<ocp::esmf::SecondOrderJet<B>> : NumTraits<double> {
  using Real = ocp::esmf::SecondOrderJet<B>;
  using NonInteger = ocp::esmf::SecondOrderJet<B>;
  using Nested = ocp::esmf::SecondOrderJet<B>;
  using Literal = ocp::esmf::SecondOrderJet<B>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 3,
    AddCost = 12,
    MulCost = 24
  };
};

}  // namespace Eigen
