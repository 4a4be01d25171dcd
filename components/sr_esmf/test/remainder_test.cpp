// The interval remainder bounds (B2-B3, B7-B8) against the true remainder
// g(x) - g(x_hat) - J (x - x_hat) at points sampled in the ellipsoid, for the aircraft model's f
// (RK4 step) and h (all 16 sensor rows), with both Hessian methods.
#include "aircraft_esmf_model.hpp"
#include "remainder.hpp"

#include "test_models.hpp"

#include "sim/aircraft/trim.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace ocp::esmf {
namespace {

using aircraft::StateVector;
using Vector12 = Eigen::Matrix<double, 12, 1>;
using Matrix12 = Eigen::Matrix<double, 12, 12>;

// Half-widths of a set an estimator carries in flight (V, alpha, q, theta, p, phi, r, psi, beta,
// x, y, h), and a few times larger.
Vector12 flight_half_widths(double scale) {
  Vector12 s;
  s << 0.5, 0.02, 0.05, 0.02, 0.05, 0.03, 0.05, 0.05, 0.02, 3.0, 3.0, 3.0;
  return scale * s;
}

// A correlated square root with the given half-widths (row norms): diag(s) times a rotation.
Matrix12 correlated_sqrt(const Vector12& s, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Matrix12 g;
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 12; ++j) g(i, j) = n(rng);
  }
  const Matrix12 q = Eigen::HouseholderQR<Matrix12>(g).householderQ();
  return s.asDiagonal() * q;
}

struct Flight {
  StateVector<double> x;
  AircraftInput u;
};

std::vector<Flight> flight_conditions() {
  const aircraft::AircraftParams p;
  std::vector<Flight> out;
  aircraft::TrimRequest level;
  level.altitude_m = 100.0;
  const aircraft::TrimResult a = aircraft::trim(p, level);
  out.push_back({a.state, a.input});
  aircraft::TrimRequest turn = level;
  turn.turn_rate_radps = 0.2;
  turn.airspeed_mps = 30.0;
  const aircraft::TrimResult b = aircraft::trim(p, turn);
  out.push_back({b.state, b.input});
  // Off-trim: rolling, pitching, sideslipping, surfaces deflected.
  Flight c{a.state, a.input};
  c.x(aircraft::kP) = 0.6;
  c.x(aircraft::kQ) = -0.2;
  c.x(aircraft::kPhi) = 0.5;
  c.x(aircraft::kBeta) = 0.05;
  c.x(aircraft::kPsi) = 2.0;
  c.u.u(aircraft::kAileron) = 0.1;
  c.u.u(aircraft::kElevator) = -0.05;
  out.push_back(c);
  return out;
}

struct Coverage {
  int samples = 0;
  int outside = 0;
  double worst_ratio = 0.0;  // max over samples and components of |r_i| / bound_i
};

// Samples x in E(c, S S^T) (half on the boundary) and checks that the true remainder of g lies
// in the box (widened by the filter's own rounding allowance for the double evaluations).
template <typename G, typename J>
Coverage check_cover(const RemainderBox& box, const G& g, const J& jac, const Vector12& c,
                     const Matrix12& s, sim::NoiseRng& rng, int samples) {
  const Eigen::VectorXd g0 = g(c);
  const Eigen::MatrixXd a = jac(c);
  const Vector12 hw = s.rowwise().norm();
  const Eigen::VectorXd tol = 1e-12 * (g0.cwiseAbs() + a.cwiseAbs() * hw);
  const Eigen::VectorXd bound = box.magnitude();
  Coverage cov;
  for (int k = 0; k < samples; ++k) {
    const Vector12 x = c + test::sample_in_ellipsoid<12>(rng, s);
    const Eigen::VectorXd r = g(x) - g0 - a * (x - c);
    ++cov.samples;
    for (Eigen::Index i = 0; i < r.size(); ++i) {
      if (r(i) < box.lower(i) - tol(i) || r(i) > box.upper(i) + tol(i)) ++cov.outside;
      if (bound(i) > 0.0) cov.worst_ratio = std::max(cov.worst_ratio, std::abs(r(i)) / bound(i));
    }
  }
  return cov;
}

const char* method_name(RemainderMethod m) {
  return m == RemainderMethod::kDirectional ? "directional" : "full Hessian";
}

TEST(Remainder, AircraftStepRemainderEnclosesSampledTrueRemainders) {
  constexpr double kDt = 0.05;
  std::mt19937_64 rng(1);
  sim::NoiseRng noise(1);
  for (const RemainderMethod method : {RemainderMethod::kDirectional, RemainderMethod::kFullHessian}) {
    AircraftEsmfModel model;
    model.set_remainder_method(method);
    double ratio = 0.0;
    for (const Flight& fl : flight_conditions()) {
      for (const double scale : {1.0, 4.0}) {
        const Matrix12 s = correlated_sqrt(flight_half_widths(scale), rng);
        const RemainderBox box = model.remainder_f(fl.x, s.rowwise().norm(), fl.u, kDt);
        ASSERT_TRUE(box.finite());
        const Coverage cov = check_cover(
            box, [&](const Vector12& x) { return Eigen::VectorXd(model.f(x, fl.u, kDt)); },
            [&](const Vector12& x) { return Eigen::MatrixXd(model.jacobian_f(x, fl.u, kDt)); },
            fl.x, s, noise, 1000);
        EXPECT_EQ(cov.outside, 0) << method_name(method) << " scale " << scale;
        ratio = std::max(ratio, cov.worst_ratio);
      }
    }
    std::printf("[ remainder f ] %-12s largest sampled |r_i| / bound_i = %.3f\n",
                method_name(method), ratio);
  }
}

TEST(Remainder, AircraftMeasurementRemainderEnclosesSampledTrueRemainders) {
  std::mt19937_64 rng(2);
  sim::NoiseRng noise(2);
  AircraftMeasurement all;
  all.mask = sim::kSensorGyro | sim::kSensorAccel | sim::kSensorAirData | sim::kSensorBaro |
             sim::kSensorGps;
  for (int i = 0; i < sim::kNumMeasurementRows; ++i) all.rows.push_back(i);
  all.values = Eigen::VectorXd::Zero(sim::kNumMeasurementRows);
  for (const RemainderMethod method : {RemainderMethod::kDirectional, RemainderMethod::kFullHessian}) {
    AircraftEsmfModel model;
    model.set_remainder_method(method);
    double ratio = 0.0;
    for (const Flight& fl : flight_conditions()) {
      for (const double scale : {1.0, 4.0}) {
        const Matrix12 s = correlated_sqrt(flight_half_widths(scale), rng);
        const RemainderBox box = model.remainder_h(fl.x, s.rowwise().norm(), fl.u, all);
        ASSERT_TRUE(box.finite());
        ASSERT_EQ(box.lower.size(), sim::kNumMeasurementRows);
        // Rows that are states (gyro, air data, baro, GPS position) are linear: zero remainder.
        for (const int row : {sim::kRowGyroP, sim::kRowAirspeed, sim::kRowBaro, sim::kRowGpsEast}) {
          EXPECT_LT(box.magnitude()(row), 1e-300);
        }
        const Coverage cov = check_cover(
            box, [&](const Vector12& x) { return model.h(x, fl.u, all); },
            [&](const Vector12& x) { return model.jacobian_h(x, fl.u, all); }, fl.x, s, noise,
            1000);
        EXPECT_EQ(cov.outside, 0) << method_name(method) << " scale " << scale;
        ratio = std::max(ratio, cov.worst_ratio);
      }
    }
    std::printf("[ remainder h ] %-12s largest sampled |r_i| / bound_i = %.3f\n",
                method_name(method), ratio);
  }
}

TEST(Remainder, TheCoverageCheckCanFail) {
  // The same check with the box of a set ten times smaller than the one sampled: the property
  // test above has teeth.
  std::mt19937_64 rng(3);
  sim::NoiseRng noise(3);
  const AircraftEsmfModel model;
  const Flight fl = flight_conditions()[2];
  const Matrix12 s = correlated_sqrt(flight_half_widths(4.0), rng);
  const RemainderBox box = model.remainder_f(fl.x, 0.1 * s.rowwise().norm(), fl.u, 0.05);
  const Coverage cov = check_cover(
      box, [&](const Vector12& x) { return Eigen::VectorXd(model.f(x, fl.u, 0.05)); },
      [&](const Vector12& x) { return Eigen::MatrixXd(model.jacobian_f(x, fl.u, 0.05)); }, fl.x,
      s, noise, 200);
  EXPECT_GT(cov.outside, 0);
}

TEST(Remainder, QuadraticFunctionBoundsAreExactWithTheFullHessian) {
  // g(x) = (x0^2 + 3 x0 x1, x1^2): the remainder is (D0^2 + 3 D0 D1, D1^2) exactly. Over
  // D in [-1, 1] x [-2, 2] that is [-6, 7] and [0, 4]; B3 with the (constant) Hessian gives
  // [0, 1] + [-6, 6] and [0, 4].
  const auto g = [](const auto& x) {
    using T = typename std::decay_t<decltype(x)>::Scalar;
    Eigen::Matrix<T, 2, 1> y;
    y(0) = x(0) * x(0) + 3.0 * x(0) * x(1);
    y(1) = x(1) * x(1);
    return y;
  };
  const Eigen::Vector2d c(0.5, -0.25);
  const Eigen::Vector2d s(1.0, 2.0);
  const RemainderBox full = lagrange_remainder<2>(g, c, s, RemainderMethod::kFullHessian);
  EXPECT_NEAR(full.lower(0), -6.0, 1e-12);
  EXPECT_NEAR(full.upper(0), 7.0, 1e-12);
  EXPECT_NEAR(full.lower(1), 0.0, 1e-12);
  EXPECT_NEAR(full.upper(1), 4.0, 1e-12);
  // The directional jet takes x0 * x0 as a square as well: the same exact bounds here.
  const RemainderBox dir = lagrange_remainder<2>(g, c, s, RemainderMethod::kDirectional);
  EXPECT_NEAR(dir.lower(0), -6.0, 1e-12);
  EXPECT_NEAR(dir.upper(0), 7.0, 1e-12);
  EXPECT_NEAR(dir.lower(1), 0.0, 1e-12);
  EXPECT_NEAR(dir.upper(1), 4.0, 1e-12);
}

TEST(Remainder, DirectionalJetIsTheHyperDualDirectionalDerivative) {
  // In double, the jet's second-order part with direction D is D^T H D, H from sim/aircraft's
  // hyper-dual Hessians of the aircraft's RK4 step.
  const AircraftEsmfModel model;
  const Flight fl = flight_conditions()[2];
  const auto step = [&](const auto& x) {
    using T = typename std::decay_t<decltype(x)>::Scalar;
    return model.step<T>(x, fl.u, 0.05);
  };
  const auto hd = aircraft::hyper_dual_derivatives(step, Vector12(fl.x));
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 5; ++trial) {
    Vector12 d;
    for (int j = 0; j < 12; ++j) d(j) = 0.01 * n(rng);
    Eigen::Matrix<SecondOrderJet<double>, 12, 1> xj;
    for (int j = 0; j < 12; ++j) xj(j) = SecondOrderJet<double>(fl.x(j), d(j), 0.0);
    const auto y = step(xj);
    for (int i = 0; i < 12; ++i) {
      const double expected = d.dot(hd.hessian[i] * d);
      EXPECT_NEAR(y(i).dd(), expected, 1e-9 * (1.0 + std::abs(expected))) << i;
      EXPECT_NEAR(y(i).d(), hd.jacobian.row(i).dot(d), 1e-12 * (1.0 + d.norm()));
      EXPECT_NEAR(y(i).value(), hd.value(i), 1e-12 * (1.0 + std::abs(hd.value(i))));
    }
  }
}

TEST(Remainder, IntervalFailureIsReportedNotThrown) {
  // A box reaching V <= 0 leaves the model's domain (1 / V): no finite bound, no exception.
  const AircraftEsmfModel model;
  const Flight fl = flight_conditions()[0];
  Vector12 s = flight_half_widths(1.0);
  s(aircraft::kV) = 30.0;
  const RemainderBox box = model.remainder_f(fl.x, s, fl.u, 0.05);
  EXPECT_FALSE(box.finite());
}

}  // namespace
}  // namespace ocp::esmf
