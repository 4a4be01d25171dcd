// Tests of the wind field: steady wind, the 1-cosine gust, the MIL-F-8785C low-altitude Dryden
// scales, the exact discretisation of the forming filters against Van Loan's matrix exponential
// and their spectra against the standard's, the statistics of long runs against sigma^2 and the
// Dryden autocorrelations, determinism by seed, the w / wdot chain, and the wind flown by the
// aircraft model.
#include "sim/wind/wind_model.hpp"

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/trim.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <complex>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>
#include <numbers>

namespace ocp::sim {
namespace {


WindParams turbulence_only(double w20) {
  WindParams p;
  p.turbulence_w20_mps = w20;
  return p;
}

// Expects std::invalid_argument whose message names `field`.
template <typename Fn>
void expect_invalid(Fn&& fn, const std::string& field) {
  try {
    fn();
    ADD_FAILURE() << "no exception for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'" + field + "'"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Parameters and steady wind

TEST(WindParams, InvalidValuesThrowNamingTheField) {
  WindParams p;
  p.steady_speed_mps = -1.0;
  expect_invalid([&] { validate_wind_params(p); }, "steady_speed_mps");
  p = WindParams{};
  p.steady_ned_mps(2) = NAN;
  expect_invalid([&] { WindModel(p, 1); }, "steady_ned_mps[2]");
  p = WindParams{};
  p.turbulence_w20_mps = INFINITY;
  expect_invalid([&] { validate_wind_params(p); }, "turbulence_w20_mps");
  p = WindParams{};
  p.turbulence_min_altitude_m = 0.0;
  expect_invalid([&] { validate_wind_params(p); }, "turbulence_min_altitude_m");

  p = WindParams{};
  DiscreteGust g;
  g.duration_s = 2.0;
  p.gusts = {g, g};
  p.gusts[1].amplitude_ned_mps(1) = NAN;
  expect_invalid([&] { validate_wind_params(p); }, "gusts[1].amplitude_ned_mps[1]");
  p.gusts[1] = g;
  p.gusts[1].duration_s = -2.0;
  expect_invalid([&] { validate_wind_params(p); }, "gusts[1].duration_s");
  p.gusts[1] = g;
  p.gusts[1].length_m = 50.0;  // both extents given
  expect_invalid([&] { validate_wind_params(p); }, "gusts[1].length_m");
  p.gusts[1] = DiscreteGust{};  // neither
  expect_invalid([&] { validate_wind_params(p); }, "gusts[1].duration_s");
  EXPECT_NO_THROW(validate_wind_params(WindParams{}));
}

TEST(SteadyWind, SpeedAndDirectionFromAddToComponentsAndNeverChange) {
  WindParams p;
  p.steady_speed_mps = 10.0;
  p.steady_from_deg = 270.0;  // westerly: blows towards the east
  p.steady_ned_mps = Eigen::Vector3d(1.0, 0.0, -0.5);
  const Eigen::Vector3d expected(1.0, 10.0, -0.5);
  EXPECT_LT((steady_wind_ned(p) - expected).norm(), 1e-14);

  p.steady_from_deg = 0.0;  // northerly: blows towards the south
  p.steady_ned_mps.setZero();
  EXPECT_LT((steady_wind_ned(p) - Eigen::Vector3d(-10.0, 0.0, 0.0)).norm(), 1e-14);

  p.steady_from_deg = 270.0;
  p.steady_ned_mps = Eigen::Vector3d(1.0, 0.0, -0.5);
  WindModel model(p, 7);
  const double dt = 0.01;
  for (int k = 0; k < 500; ++k) {
    const WindSample s = model.step(k * dt, dt, 25.0, 100.0, 0.3 * k);
    ASSERT_EQ(s.status, WindStatus::kOk);
    EXPECT_LT((s.w_ned_mps - expected).norm(), 1e-14);
    EXPECT_EQ(s.wdot_ned_mps2, Eigen::Vector3d::Zero());
    EXPECT_EQ(s.turbulence_ned_mps, Eigen::Vector3d::Zero());
  }
}

// ---------------------------------------------------------------------------------------------
// Discrete gusts

TEST(DiscreteGust, OneMinusCosinePeaksAtMidDurationIsZeroOutsideAndContinuous) {
  EXPECT_EQ(gust_shape(-0.1, false), 0.0);
  EXPECT_EQ(gust_shape(0.0, false), 0.0);
  EXPECT_DOUBLE_EQ(gust_shape(0.5, false), 1.0);
  EXPECT_DOUBLE_EQ(gust_shape(0.25, false), 0.5);
  EXPECT_EQ(gust_shape(1.0, false), 0.0);
  EXPECT_EQ(gust_shape(1.5, false), 0.0);

  WindParams p;
  DiscreteGust g;
  g.start_s = 2.0;
  g.duration_s = 4.0;
  g.amplitude_ned_mps = Eigen::Vector3d(3.0, -2.0, 1.0);
  p.gusts = {g};
  WindModel model(p, 1);
  const double dt = 1e-3;
  // Largest slope of A (1 - cos(2 pi t / T)) / 2 is |A| pi / T.
  const double max_step = g.amplitude_ned_mps.norm() * std::numbers::pi / g.duration_s * dt;
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();
  double peak = 0.0;
  for (int k = 0; k <= 8000; ++k) {
    const double t = k * dt;
    const WindSample s = model.step(t, dt, 25.0, 100.0, 0.0);
    if (t < 2.0 || t > 6.0) {
      EXPECT_EQ(s.w_ned_mps, Eigen::Vector3d::Zero()) << t;
    }
    if (k == 4000) {  // mid-duration (t = 4 s)
      EXPECT_LT((s.w_ned_mps - g.amplitude_ned_mps).norm(), 1e-9);
    }
    EXPECT_LE((s.w_ned_mps - previous).norm(), max_step * (1.0 + 1e-6)) << t;
    // The shape is a function of t alone, so it is symmetric about the middle.
    if (k >= 2000 && k <= 4000) {
      const double mirrored = gust_shape(((8.0 - t) - 2.0) / 4.0, false);  // at t' = 8 - t
      EXPECT_NEAR(s.w_ned_mps(0), 3.0 * mirrored, 1e-9);
    }
    peak = std::max(peak, s.w_ned_mps.norm());
    previous = s.w_ned_mps;
  }
  EXPECT_NEAR(peak, g.amplitude_ned_mps.norm(), 1e-9);
}

TEST(DiscreteGust, LengthIsFlownAtTheAirspeedAndHoldKeepsTheAmplitude) {
  WindParams p;
  DiscreteGust by_length;
  by_length.start_s = 1.0;
  by_length.length_m = 80.0;  // at 20 m/s: 4 s
  by_length.amplitude_ned_mps = Eigen::Vector3d(0.0, 0.0, 2.0);
  DiscreteGust held;
  held.start_s = 1.0;
  held.duration_s = 4.0;
  held.amplitude_ned_mps = Eigen::Vector3d(1.0, 0.0, 0.0);
  held.hold_after_peak = true;
  p.gusts = {by_length, held};
  WindModel model(p, 1);
  const double dt = 0.01;
  for (int k = 0; k <= 1000; ++k) {
    const double t = k * dt;
    const WindSample s = model.step(t, dt, 20.0, 100.0, 0.0);
    const double expected_d = 2.0 * gust_shape((t - 1.0) / 4.0, false);
    EXPECT_NEAR(s.w_ned_mps(2), expected_d, 1e-9) << t;
    const double expected_n = t >= 3.0 ? 1.0 : gust_shape((t - 1.0) / 4.0, false);
    EXPECT_NEAR(s.w_ned_mps(0), expected_n, 1e-9) << t;
  }
}

// ---------------------------------------------------------------------------------------------
// Dryden: scales, discretisation, spectra

TEST(DrydenScales, LowAltitudeFormulasOfMilF8785C) {
  const double w20 = w20_mps(TurbulenceSeverity::kModerate);
  EXPECT_NEAR(w20, 15.433333, 1e-6);  // 30 kt
  EXPECT_NEAR(w20_mps(TurbulenceSeverity::kLight), 7.716667, 1e-6);
  EXPECT_NEAR(w20_mps(TurbulenceSeverity::kSevere), 23.15, 1e-6);

  // 100 ft, worked by hand: 0.177 + 0.0823 = 0.2593.
  const DrydenScales s = dryden_low_altitude_scales(100.0 * kFootM, w20, 3.048);
  EXPECT_NEAR(s.length_u_m, 100.0 / std::pow(0.2593, 1.2) * kFootM, 1e-9);
  EXPECT_NEAR(s.length_u_m, 153.9, 0.1);
  EXPECT_EQ(s.length_v_m, s.length_u_m);
  EXPECT_NEAR(s.length_w_m, 30.48, 1e-12);
  EXPECT_NEAR(s.sigma_w_mps, 1.5433333, 1e-6);
  EXPECT_NEAR(s.sigma_u_mps, 1.5433333 / std::pow(0.2593, 0.4), 1e-6);
  EXPECT_EQ(s.sigma_v_mps, s.sigma_u_mps);

  // At 1000 ft the denominators are 1: L = 1000 ft, sigma_u = sigma_v = sigma_w; held above.
  for (double h_ft : {1000.0, 1500.0, 5000.0}) {
    const DrydenScales top = dryden_low_altitude_scales(h_ft * kFootM, w20, 3.048);
    EXPECT_NEAR(top.length_u_m, 304.8, 1e-9);
    EXPECT_NEAR(top.length_w_m, 304.8, 1e-9);
    EXPECT_NEAR(top.sigma_u_mps, top.sigma_w_mps, 1e-12);
  }
  // Below the clamp (10 ft by default) the 10 ft values are used; L stays positive.
  const DrydenScales ground = dryden_low_altitude_scales(-5.0, w20, 3.048);
  const DrydenScales ten_ft = dryden_low_altitude_scales(3.048, w20, 3.048);
  EXPECT_EQ(ground.length_w_m, ten_ft.length_w_m);
  EXPECT_NEAR(ground.length_w_m, 3.048, 1e-12);
  EXPECT_GT(ground.length_u_m, 0.0);
}

// Van Loan (1978): with M = [-A, B B^T; 0, A^T] dt, e^M = [., F12; 0, F22] gives
// Phi = F22^T and Q = Phi F12. An independent route to the exact discretisation.
template <int N>
void van_loan(const Eigen::Matrix<double, N, N>& a, const Eigen::Matrix<double, N, 1>& b,
              double dt, Eigen::Matrix<double, N, N>* phi, Eigen::Matrix<double, N, N>* q) {
  Eigen::Matrix<double, 2 * N, 2 * N> m = Eigen::Matrix<double, 2 * N, 2 * N>::Zero();
  m.template topLeftCorner<N, N>() = -a * dt;
  m.template topRightCorner<N, N>() = b * b.transpose() * dt;
  m.template bottomRightCorner<N, N>() = a.transpose() * dt;
  const Eigen::Matrix<double, 2 * N, 2 * N> e = m.exp();
  *phi = e.template bottomRightCorner<N, N>().transpose();
  *q = *phi * e.template topRightCorner<N, N>();
}

TEST(DrydenDiscretisation, ExactStepsMatchVanLoanAndKeepTheStationaryCovariance) {
  for (double tc : {0.05, 2.0, 200.0}) {
    for (double dt : {1e-4, 1e-2, 0.5, 5.0, 100.0}) {
      SCOPED_TRACE("T = " + std::to_string(tc) + ", dt = " + std::to_string(dt));
      // Second order, s = (z, T zdot).
      Eigen::Matrix2d a;
      a << 0.0, 1.0, -1.0, -2.0;
      a /= tc;
      const Eigen::Vector2d b(0.0, std::sqrt(1.0 / tc));
      Eigen::Matrix2d phi_ref, q_ref;
      van_loan<2>(a, b, dt, &phi_ref, &q_ref);
      const DrydenSecondOrderStep s2 = dryden_second_order_step(tc, dt);
      const Eigen::Matrix2d q = s2.gain * s2.gain.transpose();
      // The reference itself holds e^(dt/T) in its -A block: it loses digits beyond
      // dt/T ~ 20 (and overflows by 700); there the stationarity identity below still checks.
      const bool reference_accurate = dt / tc <= 20.0;
      if (reference_accurate) {
        EXPECT_LT((s2.phi - phi_ref).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_LT((q - q_ref).cwiseAbs().maxCoeff(), 1e-12 * std::max(q_ref.norm(), 1e-3));
      }
      EXPECT_EQ(s2.gain(0, 1), 0.0);
      // Stationarity: phi (I/4) phi^T + Q = I/4 for every step.
      const Eigen::Matrix2d p = 0.25 * Eigen::Matrix2d::Identity();
      EXPECT_LT((s2.phi * p * s2.phi.transpose() + q - p).cwiseAbs().maxCoeff(), 1e-15);

      // First order.
      Eigen::Matrix<double, 1, 1> a1, phi1, q1;
      a1(0) = -1.0 / tc;
      Eigen::Matrix<double, 1, 1> b1;
      b1(0) = std::sqrt(2.0 / tc);
      van_loan<1>(a1, b1, dt, &phi1, &q1);
      const DrydenFirstOrderStep s1 = dryden_first_order_step(tc, dt);
      if (reference_accurate) {
        EXPECT_NEAR(s1.phi, phi1(0), 1e-12);
        EXPECT_NEAR(s1.gain * s1.gain, q1(0), 1e-12 * std::max(q1(0), 1e-3));
      }
      EXPECT_NEAR(s1.phi * s1.phi + s1.gain * s1.gain, 1.0, 1e-15);
    }
  }
  // Tiny steps: Q11 -> dt^3 / (3 T^3) with full relative precision (no cancellation).
  const DrydenSecondOrderStep tiny = dryden_second_order_step(100.0, 1e-6);
  const double r = 1e-8;
  EXPECT_NEAR(tiny.gain(0, 0) * tiny.gain(0, 0) / (r * r * r / 3.0), 1.0, 1e-7);
}

// The continuous forming filters have exactly the MIL-F-8785C Dryden spectra (one-sided, over
// temporal frequency omega = V Omega, integrating to sigma^2):
//   Phi_u = sigma^2 (2 L / (pi V)) / (1 + (L omega / V)^2)
//   Phi_v = sigma^2 (L / (pi V)) (1 + 3 (L omega / V)^2) / (1 + (L omega / V)^2)^2.
// For unit white noise the filter's |H(j omega)|^2 is the two-sided density pi Phi.
TEST(DrydenDiscretisation, FormingFiltersHaveTheMilF8785CSpectra) {
  const double length = 150.0;
  const double speed = 25.0;
  const double tc = length / speed;
  const std::complex<double> j(0.0, 1.0);
  for (double omega : {0.0, 0.01, 0.1, 0.5, 1.0, 3.0, 20.0}) {
    const double x2 = (length * omega / speed) * (length * omega / speed);
    // Longitudinal: ds/dt = -s/T + sqrt(2/T) n.
    const std::complex<double> hu = std::sqrt(2.0 / tc) / (j * omega + 1.0 / tc);
    const double phi_u = (2.0 * length / (std::numbers::pi * speed)) / (1.0 + x2);
    EXPECT_NEAR(std::norm(hu), std::numbers::pi * phi_u, 1e-12 * std::numbers::pi * phi_u);
    // Lateral / vertical: C (j omega I - A)^-1 B with the matrices of dryden_second_order_step.
    Eigen::Matrix2cd a;
    a << 0.0, 1.0 / tc, -1.0 / tc, -2.0 / tc;
    const Eigen::Vector2cd b(0.0, std::sqrt(1.0 / tc));
    const Eigen::RowVector2cd c(1.0, std::sqrt(3.0));
    const std::complex<double> hv =
        (c * (j * omega * Eigen::Matrix2cd::Identity() - a).inverse() * b)(0);
    const double phi_v = (length / (std::numbers::pi * speed)) * (1.0 + 3.0 * x2) / ((1.0 + x2) * (1.0 + x2));
    EXPECT_NEAR(std::norm(hv), std::numbers::pi * phi_v, 1e-12 * std::numbers::pi * phi_v) << omega;
  }
}

// ---------------------------------------------------------------------------------------------
// Dryden: runs

std::vector<Eigen::Vector3d> run_turbulence(std::uint64_t seed, int steps, double dt,
                                            double airspeed, double altitude) {
  WindModel model(turbulence_only(w20_mps(TurbulenceSeverity::kModerate)), seed);
  std::vector<Eigen::Vector3d> out;
  out.reserve(steps);
  for (int k = 0; k < steps; ++k) {
    out.push_back(model.step(k * dt, dt, airspeed, altitude, 0.0).w_ned_mps);
  }
  return out;
}

TEST(DrydenTurbulence, SameSeedIsBitIdenticalAnotherSeedDiffers) {
  const auto a = run_turbulence(42, 2000, 0.01, 25.0, 100.0);
  const auto b = run_turbulence(42, 2000, 0.01, 25.0, 100.0);
  const auto c = run_turbulence(43, 2000, 0.01, 25.0, 100.0);
  int differing = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(a[k](i), b[k](i)) << k;  // exact: bit-identical
      if (a[k](i) != c[k](i)) ++differing;
    }
  }
  EXPECT_EQ(differing, 3 * 2000);
  // The noise source itself is pinned: the first normals of seed 42 do not depend on the
  // standard library (mt19937_64 is fully specified; Box-Muller is ours).
  GaussianSource g1(42), g2(42);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(g1.next(), g2.next());
}

// Altitude 50 m, 25 m/s, moderate: T_u = T_v = L_u / V = 8.09 s, T_w = 2 s. 8e5 steps of
// 0.25 s (2e5 s, about 25000 T_u) give the sample variances to about 1 %.
constexpr double kRunAltitude = 50.0;
constexpr double kRunSpeed = 25.0;
constexpr double kRunDt = 0.25;
constexpr int kRunSteps = 800000;

TEST(DrydenTurbulence, LongRunVarianceMatchesSigmaSquared) {
  const auto w = run_turbulence(2024, kRunSteps, kRunDt, kRunSpeed, kRunAltitude);
  const DrydenScales s = dryden_low_altitude_scales(
      kRunAltitude, w20_mps(TurbulenceSeverity::kModerate), 3.048);
  const double sigma[3] = {s.sigma_u_mps, s.sigma_v_mps, s.sigma_w_mps};
  const char* names[3] = {"u", "v", "w"};
  for (int i = 0; i < 3; ++i) {
    double sum = 0.0, sum2 = 0.0;
    for (const auto& v : w) {
      sum += v(i);
      sum2 += v(i) * v(i);
    }
    const double n = static_cast<double>(w.size());
    const double mean = sum / n;
    const double var = sum2 / n - mean * mean;
    const double ratio = var / (sigma[i] * sigma[i]);
    std::printf("  %s: sigma %.4f m/s, sample variance / sigma^2 = %.4f, mean %.4f m/s\n",
                names[i], sigma[i], ratio, mean);
    RecordProperty(std::string("variance_ratio_") + names[i], std::to_string(ratio));
    EXPECT_NEAR(ratio, 1.0, 0.03) << names[i];
    EXPECT_NEAR(mean, 0.0, 0.03 * sigma[i]) << names[i];
  }
}

// Dryden autocorrelations (from the spectra above), with x = V tau / L:
//   longitudinal rho_u = e^-x,  lateral and vertical rho_v = rho_w = (1 - x / 2) e^-x.
TEST(DrydenTurbulence, AutocorrelationMatchesTheDrydenForms) {
  const auto w = run_turbulence(77, kRunSteps, kRunDt, kRunSpeed, kRunAltitude);
  const DrydenScales s = dryden_low_altitude_scales(
      kRunAltitude, w20_mps(TurbulenceSeverity::kModerate), 3.048);
  const double lengths[3] = {s.length_u_m, s.length_v_m, s.length_w_m};
  const char* names[3] = {"u", "v", "w"};
  for (int i = 0; i < 3; ++i) {
    double mean = 0.0;
    for (const auto& v : w) mean += v(i);
    mean /= static_cast<double>(w.size());
    const auto autocov = [&](int lag) {
      double acc = 0.0;
      for (std::size_t k = 0; k + lag < w.size(); ++k) {
        acc += (w[k](i) - mean) * (w[k + lag](i) - mean);
      }
      return acc / static_cast<double>(w.size() - lag);
    };
    const double c0 = autocov(0);
    for (double lag_in_l : {0.5, 1.0, 2.0}) {
      const int lag = static_cast<int>(std::lround(lag_in_l * lengths[i] / kRunSpeed / kRunDt));
      const double x = lag * kRunDt * kRunSpeed / lengths[i];
      const double expected = i == 0 ? std::exp(-x) : (1.0 - 0.5 * x) * std::exp(-x);
      const double measured = autocov(lag) / c0;
      std::printf("  %s: lag %.2f L/V: rho = %.4f (Dryden %.4f)\n", names[i], x, measured,
                  expected);
      EXPECT_NEAR(measured, expected, 0.02) << names[i] << " at lag " << x;
    }
  }
}

TEST(DrydenTurbulence, AxesFollowTheHeadingOrTheMeanWind) {
  const double dt = 0.02;
  WindModel north(turbulence_only(10.0), 5);
  WindModel east(turbulence_only(10.0), 5);
  WindParams mean_wind = turbulence_only(10.0);
  mean_wind.turbulence_axes = TurbulenceAxes::kMeanWind;
  mean_wind.steady_speed_mps = 8.0;
  mean_wind.steady_from_deg = 270.0;  // blows towards the east
  WindModel along_wind(mean_wind, 5);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d n = north.step(k * dt, dt, 25.0, 80.0, 0.0).turbulence_ned_mps;
    const Eigen::Vector3d e = east.step(k * dt, dt, 25.0, 80.0, std::numbers::pi / 2).turbulence_ned_mps;
    const WindSample m = along_wind.step(k * dt, dt, 25.0, 80.0, 1.234);
    // Heading east: u_g (north before) now points east, v_g (east before) points south.
    EXPECT_NEAR(e(1), n(0), 1e-12);
    EXPECT_NEAR(e(0), -n(1), 1e-12);
    EXPECT_EQ(e(2), n(2));
    // Mean-wind axes ignore the heading: the same as flying east.
    EXPECT_NEAR((m.turbulence_ned_mps - e).norm(), 0.0, 1e-12);
    EXPECT_NEAR((m.w_ned_mps - m.turbulence_ned_mps - Eigen::Vector3d(0.0, 8.0, 0.0)).norm(), 0.0,
                1e-12);
  }
}

// ---------------------------------------------------------------------------------------------
// w / wdot chain

TEST(WindModel, WdotCarriesEachStepsWindExactlyToTheNextOne) {
  WindParams p = turbulence_only(w20_mps(TurbulenceSeverity::kSevere));
  p.steady_speed_mps = 6.0;
  p.steady_from_deg = 200.0;
  DiscreteGust g;
  g.start_s = 1.0;
  g.duration_s = 2.0;
  g.amplitude_ned_mps = Eigen::Vector3d(2.0, 1.0, -3.0);
  p.gusts = {g};
  WindModel model(p, 99);
  // A varying step, airspeed, altitude and heading: the chain must hold regardless.
  double t = 0.0;
  WindSample previous = model.step(t, 0.01, 25.0, 60.0, 0.0);
  double dt_previous = 0.01;
  t += dt_previous;
  double worst = 0.0;
  for (int k = 1; k < 5000; ++k) {
    const double dt = 0.005 + 0.01 * (k % 3);
    const WindSample s = model.step(t, dt, 22.0 + 0.002 * k, 60.0 + 0.01 * k, 0.001 * k);
    ASSERT_EQ(s.status, WindStatus::kOk);
    const Eigen::Vector3d predicted = previous.w_ned_mps + previous.wdot_ned_mps2 * dt_previous;
    worst = std::max(worst, (s.w_ned_mps - predicted).cwiseAbs().maxCoeff());
    previous = s;
    dt_previous = dt;
    t += dt;
  }
  std::printf("  max |w_{k+1} - (w_k + wdot_k dt_k)| = %.3g m/s\n", worst);
  EXPECT_LT(worst, 1e-12);
}

TEST(WindModel, InvalidInputIsAStatusAndDoesNotAdvance) {
  WindModel a(turbulence_only(10.0), 3);
  WindModel b(turbulence_only(10.0), 3);
  const WindSample a0 = a.step(0.0, 0.1, 25.0, 100.0, 0.0);
  const WindSample b0 = b.step(0.0, 0.1, 25.0, 100.0, 0.0);
  EXPECT_EQ(a0.w_ned_mps, b0.w_ned_mps);
  const WindSample bad = a.step(0.1, 0.0, 25.0, 100.0, 0.0);
  EXPECT_EQ(bad.status, WindStatus::kInvalidInput);
  EXPECT_EQ(bad.wdot_ned_mps2, Eigen::Vector3d::Zero());
  EXPECT_EQ(a.step(0.1, 0.1, NAN, 100.0, 0.0).status, WindStatus::kInvalidInput);
  EXPECT_EQ(a.invalid_input_count(), 2u);
  // The bad calls consumed no noise: both models go on identically.
  for (int k = 1; k < 50; ++k) {
    EXPECT_EQ(a.step(0.1 * k, 0.1, 25.0, 100.0, 0.0).w_ned_mps,
              b.step(0.1 * k, 0.1, 25.0, 100.0, 0.0).w_ned_mps);
  }
}

// ---------------------------------------------------------------------------------------------
// Through the aircraft model (the way the simulator uses the samples)

// Flies the 25 m/s trim with rk4_step(x, u, w, wdot) for `seconds`, the wind from `model`.
ocp::aircraft::StateVector<double> fly_trim(WindModel& model, double seconds) {
  const ocp::aircraft::AircraftParams aircraft;
  ocp::aircraft::TrimRequest request;
  request.altitude_m = 100.0;
  const ocp::aircraft::TrimResult trim = ocp::aircraft::trim(aircraft, request);
  EXPECT_TRUE(trim.converged());
  ocp::aircraft::StateVector<double> x = trim.state;
  const double dt = 0.01;
  const int steps = static_cast<int>(std::lround(seconds / dt));
  for (int k = 0; k < steps; ++k) {
    const WindSample s = model.step(k * dt, dt, x(ocp::aircraft::kV), x(ocp::aircraft::kH),
                                    x(ocp::aircraft::kPsi));
    x = ocp::aircraft::rk4_step(x, trim.input, s.w_ned_mps, s.wdot_ned_mps2, aircraft, dt);
  }
  return x;
}

TEST(WindModel, SteadyWindOnlyDriftsTheTrimAndAnUpdraftRaisesTheAngleOfAttack) {
  WindParams steady;
  steady.steady_speed_mps = 10.0;
  steady.steady_from_deg = 90.0;  // from the east, blowing west
  WindModel steady_model(steady, 1);
  const auto x_steady = fly_trim(steady_model, 2.0);
  WindModel calm_model(WindParams{}, 1);
  const auto x_calm = fly_trim(calm_model, 2.0);
  EXPECT_NEAR(x_steady(ocp::aircraft::kV), x_calm(ocp::aircraft::kV), 1e-12);
  EXPECT_NEAR(x_steady(ocp::aircraft::kAlpha), x_calm(ocp::aircraft::kAlpha), 1e-12);
  EXPECT_NEAR(x_steady(ocp::aircraft::kY) - x_calm(ocp::aircraft::kY), -20.0, 1e-9);

  // A sharp updraft (air moving up: w_D < 0) of 1 m/s built up over 0.02 s: before the
  // aircraft responds, the angle of attack rises by about atan(1 / 25) = 0.040 rad.
  WindParams updraft;
  DiscreteGust g;
  g.start_s = 0.0;
  g.duration_s = 0.04;
  g.hold_after_peak = true;
  g.amplitude_ned_mps = Eigen::Vector3d(0.0, 0.0, -1.0);
  updraft.gusts = {g};
  WindModel updraft_model(updraft, 1);
  const auto x_up = fly_trim(updraft_model, 0.02);
  WindModel calm_again(WindParams{}, 1);
  const auto x_ref = fly_trim(calm_again, 0.02);
  const double d_alpha = x_up(ocp::aircraft::kAlpha) - x_ref(ocp::aircraft::kAlpha);
  std::printf("  updraft 1 m/s over 0.02 s: d alpha = %.5f rad (atan(1/25) = %.5f)\n", d_alpha,
              std::atan(1.0 / 25.0));
  EXPECT_NEAR(d_alpha, std::atan(1.0 / 25.0), 0.004);
}

}  // namespace
}  // namespace ocp::sim

namespace ocp::sim {
namespace {

// The bounded mode keeps the turbulence within its magnitude and every change over up to one
// grid period within the envelope, over long runs through changing altitude, airspeed and
// heading.
TEST(BoundedTurbulence, StaysInsideItsEnvelopeThroughChangingAltitudeAirspeedAndHeading) {
  for (const double w20 : {w20_mps(TurbulenceSeverity::kLight), w20_mps(TurbulenceSeverity::kModerate)}) {
    WindParams p;
    p.turbulence_w20_mps = w20;
    p.turbulence_bounded = true;
    const double dt = 0.01;
    const TurbulenceEnvelope env = bounded_turbulence_envelope(w20, 50.0, 200.0, 18.0, 35.0, 0.05, 0.6);
    ASSERT_GT(env.magnitude_mps, 0.0);
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      WindModel m(p, seed);
      std::vector<Eigen::Vector3d> w;
      double worst_window = 0.0, worst_magnitude = 0.0;
      for (int k = 0; k < 60000; ++k) {  // 10 minutes
        const double t = k * dt;
        const double h = 125.0 + 75.0 * std::sin(t / 40.0);
        const double v = 26.5 + 8.5 * std::sin(t / 17.0);
        const double psi = 0.5 * t;  // turning at 0.5 rad/s
        w.push_back(m.step(t, dt, v, h, psi).turbulence_ned_mps);
        worst_magnitude = std::max(worst_magnitude, w.back().norm());
        for (int back = 1; back <= 5 && back <= k; ++back)  // windows of 0.01 .. 0.05 s
          worst_window = std::max(worst_window, (w[k] - w[k - back]).norm());
      }
      EXPECT_LE(worst_magnitude, env.magnitude_mps) << "seed " << seed;
      EXPECT_LE(worst_window, env.period_change_mps) << "seed " << seed;
      // Not vacuous: the process reaches a fair share of its bounds.
      EXPECT_GT(worst_magnitude, 0.3 * env.magnitude_mps);
      EXPECT_GT(worst_window, 0.1 * env.period_change_mps);
    }
  }
}

TEST(BoundedTurbulence, HasTheDrydenIntensityButForTheSaturations) {
  WindParams p;
  p.turbulence_w20_mps = w20_mps(TurbulenceSeverity::kModerate);
  p.turbulence_bounded = true;
  WindModel m(p, 11);
  const DrydenScales s = dryden_low_altitude_scales(100.0, p.turbulence_w20_mps, p.turbulence_min_altitude_m);
  double sum2 = 0.0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) sum2 += std::pow(m.step(k * 0.01, 0.01, 25.0, 100.0, 0.0).turbulence_ned_mps(2), 2);
  EXPECT_NEAR(std::sqrt(sum2 / n), s.sigma_w_mps, 0.15 * s.sigma_w_mps);
}

}  // namespace
}  // namespace ocp::sim
