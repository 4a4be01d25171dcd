// Guaranteed bounds on the linearisation remainder of a model function (paper B2-B3, B7-B8),
// and the Jacobians the SR-ESMF linearises with, for any function written as a template on its
// scalar type (the aircraft model, sim/aircraft/aircraft_model.hpp, is one).
//
// For a C^2 function g and a box X = [c - s, c + s] (B2, B7: the box of the state ellipsoid),
// Taylor's theorem with the Lagrange remainder gives, for every x in X and each component i,
//     g_i(x) - g_i(c) - J_i(c) (x - c) = 1/2 (x - c)^T H_i(xi_i) (x - c),   xi_i in X,
// so an enclosure of { 1/2 D^T H_i(xi) D : xi in X, D in [-s, s] } bounds the remainder
// (B3, B8: the paper's X_R = diag(X^T) [H_1 ... H_n] X). Two ways to compute it, both with
// Boost.Interval (sim/aircraft/interval.hpp) and the hyper-dual numbers of
// sim/aircraft/hyper_dual.hpp, so both are enclosures, not samples:
//
//  - RemainderMethod::kDirectional (default): one evaluation of g on second-order jets over
//    intervals (second_order_jet.hpp: sim/aircraft's hyper-dual x = X + D e1 + D e2 with its two
//    equal first-order parts stored once), x_j = X_j + D_j t with D_j = [-s_j, s_j]. For any point
//    xi in X and D in the box, the second-order part of g(xi + D t) is exactly D^T H_i(xi) D;
//    evaluated over the intervals it is an enclosure of that quadratic form over the whole box,
//    for every output at once. Cost: about four interval evaluations of g.
//  - RemainderMethod::kFullHessian: the interval Hessians H_i(X) themselves, one hyper-dual
//    evaluation per pair (j, l) of coordinates with s_j, s_l > 0 (n (n + 1) / 2 of them), then
//    the quadratic form B3 literally: sum_j H_jj [0, s_j^2] + 2 sum_{j<l} H_jl [-s_j s_l, s_j s_l].
//
// Neither is uniformly tighter (interval evaluation depends on the order of the operations); the
// tests check both against sampled remainders. Jacobians use Eigen's AutoDiff in double.
//
// Interval evaluation over a box outside the model's domain (e.g. an airspeed interval reaching
// zero) throws from Boost.Interval's checking policy or produces infinite bounds; both end up as a
// non-finite RemainderBox (finite() false), never as an exception out of these functions.
#pragma once

#include "second_order_jet.hpp"

#include "sim/aircraft/hyper_dual.hpp"
#include "sim/aircraft/interval.hpp"

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include <cmath>
#include <exception>
#include <type_traits>

namespace ocp::esmf {

using aircraft::HyperDual;
using aircraft::Interval;

/// How the Hessian enclosure is computed (see the header comment).
enum class RemainderMethod : int {
  kDirectional = 0,
  kFullHessian = 1,
};

/// Per component, [lower_i, upper_i] holds g_i(x) - g_i(c) - J_i(c) (x - c) for all x in the box.
struct RemainderBox {
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;
  bool valid = true;  // false: the interval evaluation failed (left the model's domain)

  bool finite() const { return valid && lower.allFinite() && upper.allFinite(); }
  /// max(|lower_i|, |upper_i|): the half-width of the zero-centred box (the paper's zero-mean
  /// bound, B4).
  Eigen::VectorXd magnitude() const { return lower.cwiseAbs().cwiseMax(upper.cwiseAbs()); }
  Eigen::VectorXd midpoint() const { return 0.5 * (lower + upper); }
  Eigen::VectorXd radius() const { return 0.5 * (upper - lower); }
};

namespace detail {

inline RemainderBox failed_box() {
  RemainderBox out;
  out.valid = false;
  return out;
}

// [c - s, c + s] as an interval: both ends rounded outward by the interval arithmetic itself.
inline Interval box_interval(double c, double s) { return Interval(c) + Interval(-s, s); }

template <typename V>
RemainderBox box_from_half_quadratic_forms(const V& q) {
  RemainderBox out{Eigen::VectorXd(q.size()), Eigen::VectorXd(q.size()), true};
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const Interval r = 0.5 * q(i);
    out.lower(i) = r.lower();
    out.upper(i) = r.upper();
  }
  return out;
}

}  // namespace detail

/// Encloses the Lagrange remainder of fn over the box [c - s, c + s] (s >= 0). fn is a generic
/// callable taking Eigen::Matrix<T, N, 1> and returning an Eigen column vector of T (fixed or
/// dynamic size), for T = SecondOrderJet<Interval> (kDirectional) and HyperDual<Interval>
/// (kFullHessian). Never throws.
template <int N, typename Fn>
RemainderBox lagrange_remainder(Fn&& fn, const Eigen::Matrix<double, N, 1>& c,
                                const Eigen::Matrix<double, N, 1>& s, RemainderMethod method) {
  using Hd = HyperDual<Interval>;
  using In = Eigen::Matrix<Hd, N, 1>;
  using Jet = SecondOrderJet<Interval>;
  using JetIn = Eigen::Matrix<Jet, N, 1>;
  try {
    if (method == RemainderMethod::kDirectional) {
      JetIn xj;
      for (int j = 0; j < N; ++j) {
        xj(j) = Jet(detail::box_interval(c(j), s(j)), Interval(-s(j), s(j)), Interval(0.0));
      }
      const auto y = fn(static_cast<const JetIn&>(xj));
      Eigen::Matrix<Interval, Eigen::Dynamic, 1> q(y.size());
      for (Eigen::Index i = 0; i < y.size(); ++i) q(i) = y(i).dd();
      return detail::box_from_half_quadratic_forms(q);
    }
    In x;
    for (int j = 0; j < N; ++j) x(j) = Hd(detail::box_interval(c(j), s(j)));
    // Full Hessian: B3 with the interval Hessian H_i(X), pair by pair. Coordinates with s_j = 0
    // contribute nothing to the quadratic form and are skipped.
    Eigen::Matrix<Interval, Eigen::Dynamic, 1> q;
    for (int j = 0; j < N; ++j) {
      if (!(s(j) > 0.0)) continue;
      for (int l = j; l < N; ++l) {
        if (!(s(l) > 0.0)) continue;
        In xs = x;
        xs(j) = Hd(x(j).value(), Interval(1.0), Interval(j == l ? 1.0 : 0.0), Interval(0.0));
        if (l != j) xs(l) = Hd(x(l).value(), Interval(0.0), Interval(1.0), Interval(0.0));
        const auto y = fn(static_cast<const In&>(xs));
        if (q.size() == 0) q = Eigen::Matrix<Interval, Eigen::Dynamic, 1>::Constant(y.size(), Interval(0.0));
        // D_j D_l over the box: [0, s_j^2] on the diagonal (a square), [-s_j s_l, s_j s_l] off it,
        // counted twice by symmetry.
        const Interval dd = j == l ? square(Interval(0.0, s(j)))
                                   : Interval(-s(j), s(j)) * Interval(-s(l), s(l)) * 2.0;
        for (Eigen::Index i = 0; i < y.size(); ++i) q(i) += y(i).eps12() * dd;
      }
    }
    if (q.size() == 0) {
      // Zero box: the remainder is exactly zero; one plain evaluation tells the output size.
      const auto y = fn(static_cast<const In&>(x));
      q = Eigen::Matrix<Interval, Eigen::Dynamic, 1>::Constant(y.size(), Interval(0.0));
    }
    return detail::box_from_half_quadratic_forms(q);
  } catch (const std::exception&) {
    // Boost.Interval's checking policy: an empty or NaN interval (the box left the domain).
    return detail::failed_box();
  }
}

/// Value and Jacobian of fn at x by forward-mode AutoDiff (one evaluation). fn takes
/// Eigen::Matrix<AutoDiffScalar, N, 1> and returns a column vector of the same scalar.
template <int N, typename Fn>
Eigen::MatrixXd autodiff_jacobian(Fn&& fn, const Eigen::Matrix<double, N, 1>& x,
                                  Eigen::VectorXd* value = nullptr) {
  using Derivative = Eigen::Matrix<double, N, 1>;
  using Ad = Eigen::AutoDiffScalar<Derivative>;
  using In = Eigen::Matrix<Ad, N, 1>;
  In xa;
  for (int j = 0; j < N; ++j) xa(j) = Ad(x(j), Derivative::Unit(j));
  const auto y = fn(static_cast<const In&>(xa));
  Eigen::MatrixXd jac(y.size(), N);
  if (value != nullptr) value->resize(y.size());
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    // A constant output has an empty derivative vector (Eigen's AutoDiff sizes lazily).
    if (y(i).derivatives().size() == N) {
      jac.row(i) = y(i).derivatives().transpose();
    } else {
      jac.row(i).setZero();
    }
    if (value != nullptr) (*value)(i) = y(i).value();
  }
  return jac;
}

}  // namespace ocp::esmf
