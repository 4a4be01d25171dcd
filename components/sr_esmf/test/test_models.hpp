// Models and helpers shared by the SR-ESMF tests.
#pragma once

#include "esmf_model.hpp"
#include "set_kernels.hpp"

#include "sim/sensors/noise.hpp"

#include <Eigen/Core>
#include <Eigen/QR>

#include <cmath>

namespace ocp::esmf::test {

/// A point of E(0, L L^T): uniform in the ellipsoid, or on its boundary (radius 1 - 1e-9, the
/// worst case for a guarantee) with probability boundary_fraction.
template <int N>
Eigen::Matrix<double, N, 1> sample_in_ellipsoid(sim::NoiseRng& rng,
                                                const Eigen::Matrix<double, N, N>& l,
                                                double boundary_fraction = 0.5) {
  Eigen::Matrix<double, N, 1> z = rng.unit_ball<N>();
  if (rng.uniform() < boundary_fraction) z *= sim::kBoundedRadius / z.norm();
  else z *= sim::kBoundedRadius;
  return l * z;
}

struct VectorMeasurement {
  Eigen::VectorXd values;
};

/// A damped pendulum driven by a torque, observed through the bob's position:
///   theta' = omega, omega' = -(g / l) sin(theta) - c omega + u         (RK4 over dt)
///   y = (l sin(theta), l (1 - cos(theta)))
/// Nonlinear in both f and h, with curvature of both signs over a swing.
class Pendulum : public TemplatedModel<Pendulum, 2, double, VectorMeasurement> {
 public:
  struct Params {
    double g_over_l = 9.81;
    double length = 1.0;
    double damping = 0.1;
    Eigen::Vector2d process_semi_axes{1e-3, 1e-2};
    Eigen::Vector2d measurement_semi_axes{0.05, 0.05};
  };
  Pendulum() = default;
  explicit Pendulum(const Params& p) : p_(p) {}
  const Params& params() const { return p_; }

  template <typename T>
  Eigen::Matrix<T, 2, 1> rhs(const Eigen::Matrix<T, 2, 1>& x, double u) const {
    using std::sin;
    Eigen::Matrix<T, 2, 1> d;
    d(0) = x(1);
    d(1) = -p_.g_over_l * sin(x(0)) - p_.damping * x(1) + u;
    return d;
  }

  template <typename T>
  Eigen::Matrix<T, 2, 1> step(const Eigen::Matrix<T, 2, 1>& x, const double& u, double dt) const {
    // Coefficient-wise (no Eigen scalar-times-matrix with a double) so every scalar works.
    const auto axpy = [](const Eigen::Matrix<T, 2, 1>& a, const Eigen::Matrix<T, 2, 1>& b,
                         double s) {
      Eigen::Matrix<T, 2, 1> out;
      for (int i = 0; i < 2; ++i) out(i) = a(i) + b(i) * s;
      return out;
    };
    const Eigen::Matrix<T, 2, 1> k1 = rhs(x, u);
    const Eigen::Matrix<T, 2, 1> k2 = rhs(axpy(x, k1, 0.5 * dt), u);
    const Eigen::Matrix<T, 2, 1> k3 = rhs(axpy(x, k2, 0.5 * dt), u);
    const Eigen::Matrix<T, 2, 1> k4 = rhs(axpy(x, k3, dt), u);
    Eigen::Matrix<T, 2, 1> out;
    for (int i = 0; i < 2; ++i) out(i) = x(i) + (k1(i) + 2.0 * k2(i) + 2.0 * k3(i) + k4(i)) * (dt / 6.0);
    return out;
  }

  template <typename T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> measure(const Eigen::Matrix<T, 2, 1>& x, const double&,
                                              const VectorMeasurement&) const {
    using std::cos;
    using std::sin;
    Eigen::Matrix<T, Eigen::Dynamic, 1> y(2);
    y(0) = p_.length * sin(x(0));
    y(1) = p_.length * (1.0 - cos(x(0)));
    return y;
  }

  Eigen::MatrixXd process_bound_sqrt(double) const {
    return Eigen::MatrixXd(p_.process_semi_axes.asDiagonal());
  }
  Eigen::VectorXd measurement_values(const VectorMeasurement& y) const { return y.values; }
  Eigen::MatrixXd measurement_bound_sqrt(const VectorMeasurement&) const {
    return Eigen::MatrixXd(p_.measurement_semi_axes.asDiagonal());
  }

 private:
  Params p_;
};

/// A linear model x+ = A x + B u, y = C x, for the oracle against the full-covariance formulas.
class LinearModel : public TemplatedModel<LinearModel, 3, double, VectorMeasurement> {
 public:
  Eigen::Matrix3d a;
  Eigen::Vector3d b;
  Eigen::Matrix<double, 2, 3> c;
  Eigen::Matrix3d q_sqrt;
  Eigen::Matrix2d r_sqrt;

  template <typename T>
  Eigen::Matrix<T, 3, 1> step(const Eigen::Matrix<T, 3, 1>& x, const double& u, double) const {
    Eigen::Matrix<T, 3, 1> out;
    for (int i = 0; i < 3; ++i) {
      out(i) = T(b(i) * u);
      for (int j = 0; j < 3; ++j) out(i) += x(j) * a(i, j);
    }
    return out;
  }
  template <typename T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> measure(const Eigen::Matrix<T, 3, 1>& x, const double&,
                                              const VectorMeasurement&) const {
    Eigen::Matrix<T, Eigen::Dynamic, 1> y(2);
    for (int i = 0; i < 2; ++i) {
      y(i) = T(0.0);
      for (int j = 0; j < 3; ++j) y(i) += x(j) * c(i, j);
    }
    return y;
  }
  Eigen::MatrixXd process_bound_sqrt(double) const { return q_sqrt; }
  Eigen::VectorXd measurement_values(const VectorMeasurement& y) const { return y.values; }
  Eigen::MatrixXd measurement_bound_sqrt(const VectorMeasurement&) const { return r_sqrt; }
};

/// log det(L L^T) of a square root.
inline double log_det(const Eigen::MatrixXd& l) {
  return 2.0 * Eigen::HouseholderQR<Eigen::MatrixXd>(l).logAbsDeterminant();
}

}  // namespace ocp::esmf::test
