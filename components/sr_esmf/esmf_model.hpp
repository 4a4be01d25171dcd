// What the SR-ESMF needs from a model (paper eqs. 7-9), and a helper that derives all of it from
// two functions written as templates on the scalar type.
//
//   x_k+1 = f(x_k, u_k) + w_k,   w_k in E(0, Q_k)                      (7), (9)
//   y_k+1 = h(x_k+1, u_k+1) + v_k+1,   v_k+1 in E(0, R_k+1)             (8), (9)
//
// EsmfModel: the state dimension is fixed at compile time (kStateDim); the measurement dimension
// may change from step to step (a sensor report carries whichever sensors sampled), so the
// measurement side uses dynamic sizes and the model's Measurement type says which rows it has.
//
//   f(x, u, dt), jacobian_f(x, u, dt)         B1 and A_k
//   remainder_f(c, s, u, dt)                  B2-B3: a guaranteed box for the remainder of f over
//                                             the box [c - s, c + s] (remainder.hpp)
//   process_bound_sqrt(dt)                    Q_k^(1/2) of eq. 9 (n x n)
//   measurement_values(y)                     the measured vector y_k+1
//   h(x, u, y), jacobian_h(x, u, y)           the rows y has, and C_k+1
//   remainder_h(c, s, u, y)                   B7-B8
//   measurement_bound_sqrt(y)                 R_k+1^(1/2) of eq. 9 for y's rows (m x m)
//   measurement_blocks(y)        (optional)   the rows as independently bounded blocks
//
// TemplatedModel<Derived, N, Input, Measurement> supplies f, h, their Jacobians (AutoDiff) and
// their remainder boxes (interval hyper-duals, remainder.hpp) from
//   template <typename T> Eigen::Matrix<T, N, 1> step(const Eigen::Matrix<T, N, 1>& x,
//                                                     const Input& u, double dt) const;
//   template <typename T> Eigen::Matrix<T, Eigen::Dynamic, 1> measure(
//       const Eigen::Matrix<T, N, 1>& x, const Input& u, const Measurement& y) const;
// in Derived, which also provides process_bound_sqrt, measurement_values and
// measurement_bound_sqrt. step and measure must not branch on their scalar (the interval
// evaluation must see every path), as the aircraft model does not.
#pragma once

#include "remainder.hpp"

#include <Eigen/Core>

#include <concepts>
#include <type_traits>
#include <vector>

namespace ocp::esmf {

/// Rows [first_row, first_row + rows) of a measurement whose error lies in its own ellipsoid
/// E(0, bound_sqrt bound_sqrt^T), whatever the other blocks' errors (one sensor of a report).
struct MeasurementBlock {
  int first_row = 0;
  int rows = 0;
  Eigen::MatrixXd bound_sqrt;
};

template <typename M>
concept EsmfModel = requires(const M& m, const Eigen::Matrix<double, M::kStateDim, 1>& x,
                             const typename M::Input& u, const typename M::Measurement& y,
                             double dt) {
  { M::kStateDim } -> std::convertible_to<int>;
  { m.f(x, u, dt) } -> std::convertible_to<Eigen::Matrix<double, M::kStateDim, 1>>;
  {
    m.jacobian_f(x, u, dt)
  } -> std::convertible_to<Eigen::Matrix<double, M::kStateDim, M::kStateDim>>;
  { m.remainder_f(x, x, u, dt) } -> std::same_as<RemainderBox>;
  { m.process_bound_sqrt(dt) } -> std::convertible_to<Eigen::MatrixXd>;
  { m.measurement_values(y) } -> std::convertible_to<Eigen::VectorXd>;
  { m.h(x, u, y) } -> std::convertible_to<Eigen::VectorXd>;
  { m.jacobian_h(x, u, y) } -> std::convertible_to<Eigen::MatrixXd>;
  { m.remainder_h(x, x, u, y) } -> std::same_as<RemainderBox>;
  { m.measurement_bound_sqrt(y) } -> std::convertible_to<Eigen::MatrixXd>;
};

/// Optional: a model whose measurement consists of independently bounded blocks lets the filter
/// intersect with one block at a time (SrEsmfOptions::sequential_blocks), each with its own
/// bound, instead of with the product bound of all of them (measurement_bound_sqrt).
template <typename M>
concept HasMeasurementBlocks = requires(const M& m, const typename M::Measurement& y) {
  { m.measurement_blocks(y) } -> std::convertible_to<std::vector<MeasurementBlock>>;
};

template <typename Derived, int N, typename InputT, typename MeasurementT>
class TemplatedModel {
 public:
  static constexpr int kStateDim = N;
  using Input = InputT;
  using Measurement = MeasurementT;
  using StateVector = Eigen::Matrix<double, N, 1>;
  using StateMatrix = Eigen::Matrix<double, N, N>;

  RemainderMethod remainder_method() const { return remainder_method_; }
  void set_remainder_method(RemainderMethod method) { remainder_method_ = method; }

  StateVector f(const StateVector& x, const Input& u, double dt) const {
    return self().template step<double>(x, u, dt);
  }
  StateMatrix jacobian_f(const StateVector& x, const Input& u, double dt) const {
    return autodiff_jacobian<N>(
        [&](const auto& xa) {
          using T = typename std::decay_t<decltype(xa)>::Scalar;
          return self().template step<T>(xa, u, dt);
        },
        x);
  }
  RemainderBox remainder_f(const StateVector& c, const StateVector& s, const Input& u,
                           double dt) const {
    return lagrange_remainder<N>(
        [&](const auto& xh) {
          using T = typename std::decay_t<decltype(xh)>::Scalar;
          return self().template step<T>(xh, u, dt);
        },
        c, s, remainder_method_);
  }

  Eigen::VectorXd h(const StateVector& x, const Input& u, const Measurement& y) const {
    return self().template measure<double>(x, u, y);
  }
  Eigen::MatrixXd jacobian_h(const StateVector& x, const Input& u, const Measurement& y) const {
    return autodiff_jacobian<N>(
        [&](const auto& xa) {
          using T = typename std::decay_t<decltype(xa)>::Scalar;
          return self().template measure<T>(xa, u, y);
        },
        x);
  }
  RemainderBox remainder_h(const StateVector& c, const StateVector& s, const Input& u,
                           const Measurement& y) const {
    return lagrange_remainder<N>(
        [&](const auto& xh) {
          using T = typename std::decay_t<decltype(xh)>::Scalar;
          return self().template measure<T>(xh, u, y);
        },
        c, s, remainder_method_);
  }

 protected:
  TemplatedModel() = default;

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }

  RemainderMethod remainder_method_ = RemainderMethod::kDirectional;
};

}  // namespace ocp::esmf
