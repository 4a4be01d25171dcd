// Interval scalar used for guaranteed enclosures of the aircraft model (the SR-ESMF's bound on
// the linearisation error needs f, its Jacobian and its Hessians over a box of states).
//
// `Interval` is boost::numeric::interval<double> with the rounding policy OutwardRounding below.
// Why not Boost's own rounded_arith_std / rounded_transc_std behind save_state<>:
//  - they switch the FPU rounding mode for every operation, which is only correct if the compiler
//    does not move or constant-fold floating-point code across those switches; GCC needs
//    -frounding-math for that (it does not implement FENV_ACCESS), a flag every including
//    translation unit would have to carry;
//  - rounded_transc_std calls libm's sin/cos/exp/log under a directed rounding mode, but libm
//    does not promise a directed-rounded (or even correctly bounded) result in those modes.
// OutwardRounding instead computes every bound in the default round-to-nearest mode and then
// steps outward by one ulp (next_up / next_down, equal to std::nextafter towards +-inf). For + - * / and sqrt IEEE 754 guarantees the nearest result
// is within half an ulp, so one ulp outward is a bound. The transcendental functions carry no
// such standard guarantee: glibc aims at a few ulp and its own test suite rejects errors above
// 9 ulp ("Errors in Math Functions", glibc manual); published measurements of glibc's double
// exp, log, sin, cos on x86_64 find errors below 1 ulp. We step kTranscUlps = 10 ulp outward,
// beyond what glibc's test suite accepts, and clamp to the function's range. The enclosure is
// thus guaranteed up to that documented libm accuracy; the price is bounds 1 ulp (10 for
// transcendentals) looser than optimal.
//
// Checking policy: checking_strict, so an operation that would produce an empty or NaN interval
// throws instead of silently breaking an enclosure (a broken input is a programming error).
#pragma once

#include <boost/numeric/interval.hpp>

#include <Eigen/Core>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace ocp::aircraft {

struct OutwardRounding {
  // Boost.Interval asks its rounding policy for an "unprotected" variant (one that does not save
  // and restore the FPU state); ours never touches the FPU state, so it is its own.
  using unprotected_rounding = OutwardRounding;

  static constexpr int kTranscUlps = 10;

  /// The next double towards +infinity: std::nextafter(v, +inf) for every input (NaN stays NaN,
  /// +inf stays, -0 and +0 go to the smallest subnormal), by stepping the IEEE 754 bit pattern.
  /// std::nextafter is an out-of-line libm call that also raises the floating-point exception
  /// flags; this is inline, and an interval enclosure calls it for every bound it computes.
  [[gnu::always_inline]] static double next_up(double v) {
    if (std::isnan(v) || v == std::numeric_limits<double>::infinity()) return v;
    if (v == 0.0) return std::numeric_limits<double>::denorm_min();
    const auto bits = std::bit_cast<std::uint64_t>(v);
    return std::bit_cast<double>(v > 0.0 ? bits + 1 : bits - 1);
  }
  /// std::nextafter(v, -inf), by symmetry.
  [[gnu::always_inline]] static double next_down(double v) { return -next_up(-v); }
  [[gnu::always_inline]] static double down(double v, int ulps = 1) {
    for (int i = 0; i < ulps; ++i) v = next_down(v);
    return v;
  }
  [[gnu::always_inline]] static double up(double v, int ulps = 1) {
    for (int i = 0; i < ulps; ++i) v = next_up(v);
    return v;
  }
  static double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

  void init() {}
  // Conversions from double, float and 32-bit integers are exact; from wider types (long double,
  // 64-bit integers) the nearest double is within half an ulp, so one step outward bounds it.
  template <typename U>
  static constexpr bool kExactlyRepresentable =
      std::is_same_v<U, double> || std::is_same_v<U, float> ||
      (std::is_integral_v<U> && sizeof(U) <= 4);
  template <typename U>
  double conv_down(const U& v) {
    if constexpr (kExactlyRepresentable<U>) return static_cast<double>(v);
    else return down(static_cast<double>(v));
  }
  template <typename U>
  double conv_up(const U& v) {
    if constexpr (kExactlyRepresentable<U>) return static_cast<double>(v);
    else return up(static_cast<double>(v));
  }

  double add_down(double x, double y) { return down(x + y); }
  double add_up(double x, double y) { return up(x + y); }
  double sub_down(double x, double y) { return down(x - y); }
  double sub_up(double x, double y) { return up(x - y); }
  double mul_down(double x, double y) { return down(x * y); }
  double mul_up(double x, double y) { return up(x * y); }
  double div_down(double x, double y) { return down(x / y); }
  double div_up(double x, double y) { return up(x / y); }
  double median(double x, double y) { return 0.5 * x + 0.5 * y; }  // any point inside will do
  double sqrt_down(double x) { return clamp(down(std::sqrt(x)), 0.0, HUGE_VAL); }
  double sqrt_up(double x) { return up(std::sqrt(x)); }
  double int_down(double x) { return std::floor(x); }  // exact
  double int_up(double x) { return std::ceil(x); }     // exact

  double exp_down(double x) { return clamp(down(std::exp(x), kTranscUlps), 0.0, HUGE_VAL); }
  double exp_up(double x) { return up(std::exp(x), kTranscUlps); }
  double log_down(double x) { return down(std::log(x), kTranscUlps); }
  double log_up(double x) { return up(std::log(x), kTranscUlps); }
  double sin_down(double x) { return clamp(down(std::sin(x), kTranscUlps), -1.0, 1.0); }
  double sin_up(double x) { return clamp(up(std::sin(x), kTranscUlps), -1.0, 1.0); }
  double cos_down(double x) { return clamp(down(std::cos(x), kTranscUlps), -1.0, 1.0); }
  double cos_up(double x) { return clamp(up(std::cos(x), kTranscUlps), -1.0, 1.0); }
  double tan_down(double x) { return down(std::tan(x), kTranscUlps); }
  double tan_up(double x) { return up(std::tan(x), kTranscUlps); }
  double asin_down(double x) { return down(std::asin(x), kTranscUlps); }
  double asin_up(double x) { return up(std::asin(x), kTranscUlps); }
  double acos_down(double x) { return clamp(down(std::acos(x), kTranscUlps), 0.0, HUGE_VAL); }
  double acos_up(double x) { return up(std::acos(x), kTranscUlps); }
  double atan_down(double x) { return down(std::atan(x), kTranscUlps); }
  double atan_up(double x) { return up(std::atan(x), kTranscUlps); }
  double sinh_down(double x) { return down(std::sinh(x), kTranscUlps); }
  double sinh_up(double x) { return up(std::sinh(x), kTranscUlps); }
  double cosh_down(double x) { return clamp(down(std::cosh(x), kTranscUlps), 1.0, HUGE_VAL); }
  double cosh_up(double x) { return up(std::cosh(x), kTranscUlps); }
  double tanh_down(double x) { return clamp(down(std::tanh(x), kTranscUlps), -1.0, 1.0); }
  double tanh_up(double x) { return clamp(up(std::tanh(x), kTranscUlps), -1.0, 1.0); }
};

using IntervalPolicies =
    boost::numeric::interval_lib::policies<OutwardRounding,
                                           boost::numeric::interval_lib::checking_strict<double>>;
using Interval = boost::numeric::interval<double, IntervalPolicies>;

/// True when the point value v lies inside x (bounds included).
inline bool encloses(const Interval& x, double v) { return x.lower() <= v && v <= x.upper(); }

}  // namespace ocp::aircraft

namespace Eigen {

// Lets Eigen matrices hold intervals (storage, blocks, coefficient-wise arithmetic). Eigen needs
// no ordering of the scalar for that; decompositions that compare pivots are not meant for
// intervals.
template <>
struct NumTraits<ocp::aircraft::Interval> : NumTraits<double> {
  using Real = ocp::aircraft::Interval;
  using NonInteger = ocp::aircraft::Interval;
  using Nested = ocp::aircraft::Interval;
  using Literal = ocp::aircraft::Interval;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 2,
    AddCost = 4,
    MulCost = 8
  };
};

}  // namespace Eigen
