// Tests of the SeaScan model library: parameters, trim, the equations of motion against
// independent oracles (a body-axis derivation, energy balances, finite differences), the RK4
// step's convergence order, and the AutoDiff, interval and hyper-dual instantiations of f.
#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"
#include "sim/aircraft/hyper_dual.hpp"
#include "sim/aircraft/interval.hpp"
#include "sim/aircraft/trim.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <unsupported/Eigen/AutoDiff>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp::aircraft {
namespace {

constexpr double kDegPerRad = 57.29577951308232;

using State = StateVector<double>;
using Input = InputVector<double>;
using Vec3 = Vector3<double>;

// A state/input/wind point drawn uniformly from a broad flight envelope (including sideslip,
// bank, climb, rates and wind), for the oracle tests that must hold everywhere.
struct Point {
  State x;
  Input u;
  Vec3 wind;
  Vec3 wind_rate;
};

Point random_point(std::mt19937& rng) {
  auto uni = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  Point pt;
  pt.x(kV) = uni(15.0, 35.0);
  pt.x(kAlpha) = uni(-0.25, 0.30);
  pt.x(kQ) = uni(-1.0, 1.0);
  pt.x(kTheta) = uni(-1.2, 1.2);
  pt.x(kP) = uni(-2.0, 2.0);
  pt.x(kPhi) = uni(-1.5, 1.5);
  pt.x(kR) = uni(-1.0, 1.0);
  pt.x(kPsi) = uni(-3.14, 3.14);
  pt.x(kBeta) = uni(-0.3, 0.3);
  pt.x(kX) = uni(-1000.0, 1000.0);
  pt.x(kY) = uni(-1000.0, 1000.0);
  pt.x(kH) = uni(0.0, 3000.0);
  pt.u(kThrust) = uni(0.0, 30.0);
  pt.u(kElevator) = uni(-0.3, 0.3);
  pt.u(kAileron) = uni(-0.3, 0.3);
  pt.u(kRudder) = uni(-0.3, 0.3);
  pt.u(kFlap) = uni(0.0, 0.3);
  for (int i = 0; i < 3; ++i) {
    pt.wind(i) = uni(-12.0, 12.0);
    pt.wind_rate(i) = uni(-3.0, 3.0);
  }
  return pt;
}

TrimResult level_trim_25() {
  TrimRequest req;
  req.airspeed_mps = 25.0;
  req.altitude_m = 0.0;
  return trim(AircraftParams{}, req);
}

// ---------------------------------------------------------------------------------------------
// Parameters

TEST(AircraftParams, DefaultsAreTheTable1MassPropertiesAndTable2TwoStepDerivatives) {
  const AircraftParams p;
  EXPECT_DOUBLE_EQ(p.ixx_kgm2, 3.7560);
  EXPECT_DOUBLE_EQ(p.iyy_kgm2, 1.3447);
  EXPECT_DOUBLE_EQ(p.izz_kgm2, 4.6774);
  EXPECT_DOUBLE_EQ(p.ixz_kgm2, 0.0225);
  EXPECT_DOUBLE_EQ(p.wing_span_m, 3.04);
  EXPECT_DOUBLE_EQ(p.wing_area_m2, 0.72);
  EXPECT_GE(p.mass_kg, 11.0);
  EXPECT_LE(p.mass_kg, 15.4);
  // Table 2, "two step" column, with the reading of the garbled labels.
  const std::map<std::string, double> table2 = {
      {"C_D_alpha", 0.157},   {"C_D_delta_e", 0.168},  {"C_Y_beta", -0.300},
      {"C_Y_r", 0.110},       {"C_Y_p", -0.084},       {"C_Y_delta_r", -0.148},
      {"C_L_alpha", 4.95},    {"C_L_q", 0.692},        {"C_L_delta_f", 0.270},
      {"C_l_beta", -0.121},   {"C_l_r", 0.083},        {"C_l_p", -0.601},
      {"C_l_delta_r", -0.010}, {"C_l_delta_a", 0.411}, {"C_m_alpha", -1.01},
      {"C_m_q", -4.58},       {"C_m_delta_e", 1.05},   {"C_n_beta", 0.034},
      {"C_n_r", -0.018},      {"C_n_p", -0.039},       {"C_n_delta_r", 0.026},
      {"C_n_delta_a", -0.013}};
  ASSERT_EQ(table2.size(), 22u);
  const std::map<std::string, double> values = to_map(p);
  for (const auto& [key, value] : table2) {
    ASSERT_EQ(values.count(key), 1u) << key;
    EXPECT_DOUBLE_EQ(values.at(key), value) << key;
  }
}

TEST(AircraftParams, TableHasUniqueKeysWithUnitsAndSources) {
  const std::vector<ParamInfo> rows = aircraft_param_info();
  std::map<std::string, int> seen;
  for (const ParamInfo& row : rows) {
    EXPECT_EQ(seen[row.key]++, 0) << "duplicate key " << row.key;
    EXPECT_FALSE(row.unit.empty()) << row.key;
    EXPECT_FALSE(row.source.empty()) << row.key;
  }
  EXPECT_EQ(rows.size(), to_map(AircraftParams{}).size());
}

TEST(AircraftParams, MapOverridesOnlyTheGivenKeysAndRoundTrips) {
  const AircraftParams p = aircraft_params_from_map({{"mass_kg", 15.4}, {"C_l_delta_a", 0.2055}});
  EXPECT_DOUBLE_EQ(p.mass_kg, 15.4);
  EXPECT_DOUBLE_EQ(p.aero.c_roll_delta_a, 0.2055);
  EXPECT_DOUBLE_EQ(p.aero.c_lift_alpha, AircraftParams{}.aero.c_lift_alpha);
  const AircraftParams q = aircraft_params_from_map(to_map(p));
  EXPECT_EQ(to_map(q), to_map(p));
}

TEST(AircraftParams, UnknownKeyIsRejectedWithTheClosestKnownKey) {
  try {
    aircraft_params_from_map({{"C_L_alfa", 5.0}});
    FAIL() << "an unknown key was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'C_L_alfa'"), std::string::npos) << what;
    EXPECT_NE(what.find("did you mean 'C_L_alpha'"), std::string::npos) << what;
  }
}

TEST(AircraftParams, NonPhysicalValuesAreRejectedNamingTheKey) {
  const auto message_for = [](const std::map<std::string, double>& values) -> std::string {
    try {
      aircraft_params_from_map(values);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message_for({{"mass_kg", -1.0}}).find("mass_kg"), std::string::npos);
  EXPECT_NE(message_for({{"wing_area_m2", 0.0}}).find("wing_area_m2"), std::string::npos);
  EXPECT_NE(message_for({{"C_m_q", std::nan("")}}).find("C_m_q"), std::string::npos);
  // Ixz^2 > Ixx Izz: not a positive definite inertia matrix.
  EXPECT_NE(message_for({{"Ixz_kgm2", 5.0}}).find("Ixz_kgm2"), std::string::npos);
  EXPECT_EQ(message_for({{"Ixz_kgm2", 0.0}}), "");  // a valid override passes
}

// ---------------------------------------------------------------------------------------------
// Trim

TEST(Trim, LevelFlightAt25mpsIsAnEquilibrium) {
  const TrimResult t = level_trim_25();
  ASSERT_TRUE(t.converged()) << to_string(t.status);
  std::printf("trim 25 m/s, sea level: alpha %.4f deg, elevator %.4f deg, thrust %.4f N, "
              "theta %.4f deg, %d iterations, residual %.2e\n",
              t.state(kAlpha) * kDegPerRad, t.input(kElevator) * kDegPerRad, t.input(kThrust),
              t.state(kTheta) * kDegPerRad, t.iterations, t.residual_norm);
  // Every state except the north position is stationary.
  for (int i = 0; i < kNumStates; ++i) {
    if (i == kX) continue;
    EXPECT_LT(std::abs(t.state_derivative(i)), 1e-8) << "state " << i;
  }
  EXPECT_NEAR(t.state_derivative(kX), 25.0, 1e-8);
  // Wings level, symmetric: no sideslip, bank or lateral controls.
  EXPECT_NEAR(t.state(kBeta), 0.0, 1e-10);
  EXPECT_NEAR(t.state(kPhi), 0.0, 1e-10);
  EXPECT_NEAR(t.input(kAileron), 0.0, 1e-10);
  EXPECT_NEAR(t.input(kRudder), 0.0, 1e-10);
  // Level: pitch attitude equals angle of attack.
  EXPECT_NEAR(t.state(kTheta), t.state(kAlpha), 1e-10);
  // A plausible cruise: a few degrees of alpha, a small elevon, thrust inside the limit.
  EXPECT_GT(t.state(kAlpha), 0.0);
  EXPECT_LT(t.state(kAlpha), 8.0 / kDegPerRad);
  EXPECT_LT(std::abs(t.input(kElevator)), 2.0 / kDegPerRad);
  EXPECT_TRUE(t.thrust_within_limit);
  // Lift balances weight to first order (thrust is along the body x axis, tilted by alpha).
  const AircraftParams p;
  const ForcesAndMoments<double> fm = forces_and_moments(t.state, t.input, p);
  EXPECT_NEAR(fm.lift_n + t.input(kThrust) * std::sin(t.state(kAlpha)), p.mass_kg * p.gravity_mps2,
              1e-8);
}

TEST(Trim, IsHeldFor60SecondsOpenLoopInCalmAir) {
  const TrimResult t = level_trim_25();
  ASSERT_TRUE(t.converged());
  const AircraftModel model;
  State x = t.state;
  const Vec3 calm = Vec3::Zero();
  const double dt_s = 0.01;
  for (int k = 0; k < 6000; ++k) x = model.step(x, t.input, calm, dt_s);
  State expected = t.state;
  expected(kX) += 25.0 * 60.0;
  const State drift = x - expected;
  std::printf("drift after 60 s open loop: V %.2e m/s, alpha %.2e rad, theta %.2e rad, "
              "phi %.2e rad, psi %.2e rad, h %.2e m, x %.2e m, y %.2e m\n",
              drift(kV), drift(kAlpha), drift(kTheta), drift(kPhi), drift(kPsi), drift(kH),
              drift(kX), drift(kY));
  EXPECT_LT(std::abs(drift(kV)), 1e-9);
  EXPECT_LT(std::abs(drift(kH)), 1e-7);
  EXPECT_LT(std::abs(drift(kX)), 1e-7);
  for (int i : {kAlpha, kQ, kTheta, kP, kPhi, kR, kPsi, kBeta}) {
    EXPECT_LT(std::abs(drift(i)), 1e-10) << "state " << i;
  }
}

TEST(Trim, CoordinatedTurnIsSteadyAndKeepsAltitude) {
  TrimRequest req;
  req.airspeed_mps = 25.0;
  req.altitude_m = 500.0;
  req.turn_rate_radps = 0.2;  // 31 s per circle, radius 125 m
  const AircraftParams p;
  const TrimResult t = trim(p, req);
  ASSERT_TRUE(t.converged()) << to_string(t.status);
  std::printf("turn 0.2 rad/s at 25 m/s: bank %.3f deg, beta %.4f deg, aileron %.4f deg, "
              "rudder %.4f deg, thrust %.3f N\n",
              t.state(kPhi) * kDegPerRad, t.state(kBeta) * kDegPerRad,
              t.input(kAileron) * kDegPerRad, t.input(kRudder) * kDegPerRad, t.input(kThrust));
  for (int i : {kV, kAlpha, kQ, kTheta, kP, kPhi, kR, kBeta, kH}) {
    EXPECT_LT(std::abs(t.state_derivative(i)), 1e-8) << "state " << i;
  }
  EXPECT_NEAR(t.state_derivative(kPsi), 0.2, 1e-10);
  // Coordinated: no lateral specific force; the bank of a point mass, tan(phi) = V Omega / g,
  // holds to within the small tilt of lift and thrust.
  EXPECT_NEAR(specific_force_body(t.state, t.input, p)(1), 0.0, 1e-10);
  EXPECT_NEAR(t.state(kPhi), std::atan(25.0 * 0.2 / p.gravity_mps2), 0.5 / kDegPerRad);
  EXPECT_GT(t.input(kThrust), level_trim_25().input(kThrust));  // load factor > 1: more drag

  // Fly it open loop for 20 s: altitude, airspeed and bank hold, heading turns at 0.2 rad/s and
  // the ground track stays on a circle of radius V / Omega.
  const AircraftModel model(p);
  State x = t.state;
  const Vec3 calm = Vec3::Zero();
  const double radius_m = 25.0 / 0.2;  // level: the ground speed is V
  // Centre to the right of the initial track angle chi0 (a right turn).
  const Vec3 v0 = ground_velocity_ned(t.state, calm);
  const double chi0 = std::atan2(v0(1), v0(0));
  const double centre_x = -radius_m * std::sin(chi0);
  const double centre_y = radius_m * std::cos(chi0);
  for (int k = 0; k < 2000; ++k) x = model.step(x, t.input, calm, 0.01);
  EXPECT_NEAR(x(kH), 500.0, 1e-6);
  EXPECT_NEAR(x(kV), 25.0, 1e-8);
  EXPECT_NEAR(x(kPhi), t.state(kPhi), 1e-8);
  EXPECT_NEAR(x(kPsi), 0.2 * 20.0, 1e-7);
  EXPECT_NEAR(std::hypot(x(kX) - centre_x, x(kY) - centre_y), radius_m, 1e-4);
}

TEST(Trim, ClimbAtTheRequestedPathAngle) {
  TrimRequest req;
  req.flight_path_angle_rad = 0.05;
  const TrimResult t = trim(AircraftParams{}, req);
  ASSERT_TRUE(t.converged()) << to_string(t.status);
  EXPECT_NEAR(t.state_derivative(kH), 25.0 * std::sin(0.05), 1e-10);
  EXPECT_NEAR(t.state(kTheta) - t.state(kAlpha), 0.05, 1e-10);
  EXPECT_GT(t.input(kThrust), level_trim_25().input(kThrust));
}

TEST(Trim, BadRequestsAndNonConvergenceAreStatusesNotExceptions) {
  TrimRequest bad;
  bad.airspeed_mps = -3.0;
  EXPECT_EQ(trim(AircraftParams{}, bad).status, TrimStatus::kInvalidRequest);
  bad = TrimRequest{};
  bad.altitude_m = std::nan("");
  EXPECT_EQ(trim(AircraftParams{}, bad).status, TrimStatus::kInvalidRequest);

  TrimOptions tight;
  tight.max_iterations = 1;
  tight.residual_tolerance = 1e-300;  // unreachable
  EXPECT_EQ(trim(AircraftParams{}, TrimRequest{}, tight).status, TrimStatus::kMaxIterations);

  // Ailerons with no effect: the Newton system loses a column.
  AircraftParams no_aileron;
  no_aileron.aero.c_roll_delta_a = 0.0;
  no_aileron.aero.c_yaw_delta_a = 0.0;
  EXPECT_EQ(trim(no_aileron, TrimRequest{}).status, TrimStatus::kSingularJacobian);
}

TEST(Trim, LinearisedModesAreThoseOfASmallTaillessAircraft) {
  const TrimResult t = level_trim_25();
  ASSERT_TRUE(t.converged());
  const Linearization lin = linearize(AircraftParams{}, t.state, t.input);
  const Eigen::EigenSolver<Eigen::Matrix<double, kNumStates, kNumStates>> es(lin.a);
  const auto ev = es.eigenvalues();
  int oscillatory_stable = 0;
  int unstable = 0;
  for (int i = 0; i < kNumStates; ++i) {
    std::printf("eigenvalue %2d: %+.5f %+.5fi\n", i, ev(i).real(), ev(i).imag());
    if (ev(i).real() < -1e-6 && std::abs(ev(i).imag()) > 1e-6) ++oscillatory_stable;
    if (ev(i).real() > 1e-6) ++unstable;
  }
  // Short period, phugoid and Dutch roll pairs are damped oscillations; at most the spiral mode
  // is unstable (slowly: time to double > 10 s).
  EXPECT_EQ(oscillatory_stable, 6);
  EXPECT_LE(unstable, 1);
  for (int i = 0; i < kNumStates; ++i) EXPECT_LT(ev(i).real(), std::log(2.0) / 10.0);
}

// ---------------------------------------------------------------------------------------------
// Equations of motion against independent oracles

// The 12 state derivatives derived in body axes with Eigen's geometry module and a generic
// inertia solve: an independent check of the wind-axes equations and the c1..c9 constants.
State body_axis_derivative(const Point& pt, const AircraftParams& p) {
  const State& x = pt.x;
  const Eigen::Matrix3d c_nb = (Eigen::AngleAxisd(x(kPsi), Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(x(kTheta), Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(x(kPhi), Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  const Eigen::Vector3d vb = body_air_velocity(x);
  const ForcesAndMoments<double> fm = forces_and_moments(x, pt.u, p);
  const Eigen::Vector3d omega(x(kP), x(kQ), x(kR));
  const Eigen::Vector3d gravity_b = c_nb.transpose() * Eigen::Vector3d(0.0, 0.0, p.gravity_mps2);
  // Inertial acceleration = d/dt(v_air + C_bn w) in the rotating frame.
  const Eigen::Vector3d vb_dot = fm.force_body_n / p.mass_kg + gravity_b - omega.cross(vb) -
                                 c_nb.transpose() * pt.wind_rate;
  Eigen::Matrix3d inertia;
  inertia << p.ixx_kgm2, 0.0, -p.ixz_kgm2, 0.0, p.iyy_kgm2, 0.0, -p.ixz_kgm2, 0.0, p.izz_kgm2;
  const Eigen::Vector3d omega_dot =
      inertia.ldlt().solve(fm.moment_body_nm - omega.cross(inertia * omega));
  Eigen::Matrix3d euler_rates_to_omega;
  const double sphi = std::sin(x(kPhi)), cphi = std::cos(x(kPhi));
  const double sth = std::sin(x(kTheta)), cth = std::cos(x(kTheta));
  euler_rates_to_omega << 1.0, 0.0, -sth, 0.0, cphi, sphi * cth, 0.0, -sphi, cphi * cth;
  const Eigen::Vector3d euler_dot = euler_rates_to_omega.lu().solve(omega);  // phi, theta, psi
  const Eigen::Vector3d ground_velocity = c_nb * vb + pt.wind;

  const double v = vb.norm();
  const double uw2 = vb(0) * vb(0) + vb(2) * vb(2);
  State out;
  out(kV) = vb.dot(vb_dot) / v;
  out(kAlpha) = (vb(0) * vb_dot(2) - vb(2) * vb_dot(0)) / uw2;
  out(kBeta) = (vb_dot(1) * v - vb(1) * out(kV)) / (v * std::sqrt(uw2));
  out(kP) = omega_dot(0);
  out(kQ) = omega_dot(1);
  out(kR) = omega_dot(2);
  out(kPhi) = euler_dot(0);
  out(kTheta) = euler_dot(1);
  out(kPsi) = euler_dot(2);
  out(kX) = ground_velocity(0);
  out(kY) = ground_velocity(1);
  out(kH) = -ground_velocity(2);
  return out;
}

TEST(Dynamics, WindAxesEquationsAgreeWithABodyAxisDerivation) {
  std::mt19937 rng(7);
  const AircraftParams p;
  for (int n = 0; n < 500; ++n) {
    const Point pt = random_point(rng);
    const State f_wind = dynamics(pt.x, pt.u, pt.wind, pt.wind_rate, p);
    const State f_body = body_axis_derivative(pt, p);
    for (int i = 0; i < kNumStates; ++i) {
      EXPECT_NEAR(f_wind(i), f_body(i), 1e-9 * (1.0 + std::abs(f_body(i))))
          << "state " << i << " sample " << n;
    }
  }
}

TEST(Dynamics, SteadyWindShiftsOnlyTheGroundVelocity) {
  std::mt19937 rng(11);
  const AircraftParams p;
  for (int n = 0; n < 100; ++n) {
    const Point pt = random_point(rng);
    const State with_wind = dynamics(pt.x, pt.u, pt.wind, p);
    const State calm = dynamics(pt.x, pt.u, Vec3::Zero().eval(), p);
    const State difference = with_wind - calm;
    for (int i = 0; i < kX; ++i) EXPECT_EQ(difference(i), 0.0) << "state " << i;
    EXPECT_NEAR(difference(kX), pt.wind(0), 1e-12);
    EXPECT_NEAR(difference(kY), pt.wind(1), 1e-12);
    EXPECT_NEAR(difference(kH), -pt.wind(2), 1e-12);
    // Ground velocity helper agrees with the kinematics.
    const Vec3 vg = ground_velocity_ned(pt.x, pt.wind);
    EXPECT_NEAR(vg(0), with_wind(kX), 1e-12);
    EXPECT_NEAR(vg(1), with_wind(kY), 1e-12);
    EXPECT_NEAR(vg(2), -with_wind(kH), 1e-12);
  }
}

TEST(Dynamics, EnergyRatesEqualThePowerOfTheForcesAndMoments) {
  // In calm air: d/dt (m V^2 / 2 + m g h) = thrust power - drag power (lift and side force are
  // normal to the velocity), and d/dt (omega' J omega / 2) = omega . M (gyroscopic terms do no
  // work). Checks Vdot, hdot and the moment equations against physics, not against a rewrite.
  std::mt19937 rng(3);
  const AircraftParams p;
  Eigen::Matrix3d inertia;
  inertia << p.ixx_kgm2, 0.0, -p.ixz_kgm2, 0.0, p.iyy_kgm2, 0.0, -p.ixz_kgm2, 0.0, p.izz_kgm2;
  for (int n = 0; n < 300; ++n) {
    const Point pt = random_point(rng);
    const State& x = pt.x;
    const State xdot = dynamics(x, pt.u, Vec3::Zero().eval(), p);
    const ForcesAndMoments<double> fm = forces_and_moments(x, pt.u, p);
    const double v = x(kV);
    const double translational_rate =
        p.mass_kg * v * xdot(kV) + p.mass_kg * p.gravity_mps2 * xdot(kH);
    const double power = pt.u(kThrust) * body_air_velocity(x)(0) - fm.drag_n * v;
    EXPECT_NEAR(translational_rate, power, 1e-9 * (1.0 + std::abs(power)));

    const Eigen::Vector3d omega(x(kP), x(kQ), x(kR));
    const Eigen::Vector3d omega_dot(xdot(kP), xdot(kQ), xdot(kR));
    const double rotational_rate = omega.dot(inertia * omega_dot);
    const double moment_power = omega.dot(fm.moment_body_nm);
    EXPECT_NEAR(rotational_rate, moment_power, 1e-9 * (1.0 + std::abs(moment_power)));
  }
}

TEST(Dynamics, PitchUpElevatorStepRaisesAlphaAndPitchRate) {
  const TrimResult t = level_trim_25();
  ASSERT_TRUE(t.converged());
  const AircraftModel model;
  const Vec3 calm = Vec3::Zero();
  for (const double step_rad : {+2.0 / kDegPerRad, -2.0 / kDegPerRad}) {
    Input u = t.input;
    u(kElevator) += step_rad;
    const State xdot0 = model.f(t.state, u, calm);
    EXPECT_GT(xdot0(kQ) * step_rad, 0.0) << "initial pitch acceleration has the step's sign";
    State x = t.state;
    for (int k = 0; k < 50; ++k) x = model.step(x, u, calm, 0.01);  // 0.5 s: short period
    EXPECT_GT((x(kAlpha) - t.state(kAlpha)) * step_rad, 0.0);
    EXPECT_GT(x(kQ) * step_rad, 0.0);
    EXPECT_GT((x(kTheta) - t.state(kTheta)) * step_rad, 0.0);
    // Lateral states stay untouched by a symmetric input.
    EXPECT_NEAR(x(kP), 0.0, 1e-12);
    EXPECT_NEAR(x(kBeta), 0.0, 1e-12);
  }
}

TEST(Dynamics, PositiveAileronRollsRightWingDownAndRudderYawsRight) {
  const TrimResult t = level_trim_25();
  ASSERT_TRUE(t.converged());
  const AircraftModel model;
  const Vec3 calm = Vec3::Zero();
  Input u = t.input;
  u(kAileron) += 0.05;
  EXPECT_GT(model.f(t.state, u, calm)(kP), 0.0);
  u = t.input;
  u(kRudder) += 0.05;
  EXPECT_GT(model.f(t.state, u, calm)(kR), 0.0);
}

TEST(Dynamics, DensityFollowsTheIsaTroposphere) {
  const AircraftParams p;
  EXPECT_DOUBLE_EQ(air_density(0.0, p), 1.225);
  // Independent route: rho = p / (R T) with the ISA pressure p0 (T / T0)^5.25588 (h taken as
  // geopotential altitude; tables in geometric altitude differ by < 0.1 % below 5 km).
  for (double h : {500.0, 1000.0, 3000.0, 5000.0}) {
    const double temperature_k = 288.15 - 0.0065 * h;
    const double pressure_pa = 101325.0 * std::pow(temperature_k / 288.15, 5.255876);
    EXPECT_NEAR(air_density(h, p), pressure_pa / (287.05287 * temperature_k), 2e-5) << h;
  }
}

TEST(Rk4, ErrorFallsSixteenfoldWhenTheStepHalves) {
  const TrimResult t = level_trim_25();
  ASSERT_TRUE(t.converged());
  const AircraftModel model;
  // A lively manoeuvre: perturbed in every axis, with a changing wind.
  State x0 = t.state;
  x0(kAlpha) += 0.08;
  x0(kQ) = 0.3;
  x0(kP) = 0.5;
  x0(kBeta) = 0.05;
  x0(kR) = -0.2;
  Input u = t.input;
  u(kAileron) = 0.05;
  u(kElevator) += 0.03;
  const Vec3 wind(3.0, -4.0, 0.5);
  const Vec3 wind_rate(0.5, 0.3, -0.2);
  const auto integrate = [&](double dt_s, double duration_s) {
    State x = x0;
    const int steps = static_cast<int>(std::lround(duration_s / dt_s));
    Vec3 w = wind;
    for (int k = 0; k < steps; ++k) {
      x = model.step(x, u, w, wind_rate, dt_s);
      w += wind_rate * dt_s;
    }
    return x;
  };
  const double duration_s = 1.0;
  const State reference = integrate(0.0005, duration_s);
  const double e1 = (integrate(0.04, duration_s) - reference).norm();
  const double e2 = (integrate(0.02, duration_s) - reference).norm();
  const double e3 = (integrate(0.01, duration_s) - reference).norm();
  std::printf("RK4 global error: dt 0.04 %.3e, 0.02 %.3e, 0.01 %.3e; ratios %.2f %.2f\n", e1, e2,
              e3, e1 / e2, e2 / e3);
  EXPECT_GT(e1 / e2, 12.0);
  EXPECT_LT(e1 / e2, 20.0);
  EXPECT_GT(e2 / e3, 12.0);
  EXPECT_LT(e2 / e3, 20.0);
}

TEST(AircraftModelClass, BindsParametersAndMatchesTheFreeFunctions) {
  std::mt19937 rng(5);
  AircraftParams p;
  p.mass_kg = 15.4;
  const AircraftModel model(p);
  const Point pt = random_point(rng);
  EXPECT_EQ(model.f(pt.x, pt.u, pt.wind), dynamics(pt.x, pt.u, pt.wind, p));
  EXPECT_EQ(model.step(pt.x, pt.u, pt.wind, 0.01), rk4_step(pt.x, pt.u, pt.wind, p, 0.01));
  AircraftParams bad;
  bad.mass_kg = 0.0;
  EXPECT_THROW(AircraftModel{bad}, std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// AutoDiff

using AdScalar = Eigen::AutoDiffScalar<Eigen::VectorXd>;
constexpr int kNumArgs = kNumStates + kNumInputs;  // z = [x; u]
using ArgVector = Eigen::Matrix<double, kNumArgs, 1>;

State f_of_args(const ArgVector& z, const Vec3& wind, const AircraftParams& p) {
  return dynamics(State(z.head<kNumStates>()), Input(z.tail<kNumInputs>()), wind, p);
}

Eigen::Matrix<double, kNumStates, kNumArgs> jacobian_by_autodiff(const ArgVector& z,
                                                                   const Vec3& wind,
                                                                   const AircraftParams& p) {
  StateVector<AdScalar> x;
  InputVector<AdScalar> u;
  Vector3<AdScalar> w;
  for (int i = 0; i < kNumStates; ++i) x(i) = AdScalar(z(i), kNumArgs, i);
  for (int i = 0; i < kNumInputs; ++i) u(i) = AdScalar(z(kNumStates + i), kNumArgs, kNumStates + i);
  for (int i = 0; i < 3; ++i) w(i) = AdScalar(wind(i));
  const StateVector<AdScalar> xdot = dynamics(x, u, w, p);
  Eigen::Matrix<double, kNumStates, kNumArgs> jac;
  for (int i = 0; i < kNumStates; ++i) {
    EXPECT_NEAR(xdot(i).value(), f_of_args(z, wind, p)(i), 1e-12);
    jac.row(i) = xdot(i).derivatives().transpose();
  }
  return jac;
}

TEST(AutoDiff, JacobianEqualsCentralFiniteDifferences) {
  std::mt19937 rng(13);
  const AircraftParams p;
  for (int n = 0; n < 20; ++n) {
    const Point pt = random_point(rng);
    ArgVector z;
    z << pt.x, pt.u;
    const auto jac = jacobian_by_autodiff(z, pt.wind, p);
    for (int j = 0; j < kNumArgs; ++j) {
      const double h = 1e-6 * (1.0 + std::abs(z(j)));
      ArgVector zp = z, zm = z;
      zp(j) += h;
      zm(j) -= h;
      const State column = (f_of_args(zp, pt.wind, p) - f_of_args(zm, pt.wind, p)) / (2.0 * h);
      for (int i = 0; i < kNumStates; ++i) {
        EXPECT_NEAR(jac(i, j), column(i), 1e-6 * (1.0 + std::abs(column(i))))
            << "d f_" << i << " / d z_" << j << " sample " << n;
      }
    }
    // The library's linearize() (fixed-size AutoDiff) gives the same A and B.
    const Linearization lin = linearize(p, pt.x, pt.u, pt.wind);
    EXPECT_LT((lin.a - jac.leftCols<kNumStates>()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((lin.b - jac.rightCols<kNumInputs>()).cwiseAbs().maxCoeff(), 1e-12);
    // f is affine in the wind with d(xdot, ydot, hdot)/dw = diag(1, 1, -1).
    EXPECT_DOUBLE_EQ(lin.w(kX, 0), 1.0);
    EXPECT_DOUBLE_EQ(lin.w(kY, 1), 1.0);
    EXPECT_DOUBLE_EQ(lin.w(kH, 2), -1.0);
  }
}

TEST(AutoDiff, DerivativesWithRespectToAerodynamicDerivatives) {
  // The parameter scalar may be the AutoDiff scalar itself (an estimator's Jacobian with respect
  // to the derivatives it estimates). A fixed-size derivative type keeps every operand's
  // derivative vector the same size (Eigen's AutoDiff silently drops derivatives when a dynamic
  // size-0 expression meets a sized one). Oracle: dVdot/dC_D_0 = -qS/m, dqdot/dC_m_0 = qSc/Iyy.
  using Ad2 = Eigen::AutoDiffScalar<Eigen::Vector2d>;
  const TrimResult t = level_trim_25();
  AircraftParamsT<Ad2> p = AircraftParams{}.cast<Ad2>();
  p.aero.c_drag_0 = Ad2(p.aero.c_drag_0.value(), 2, 0);
  p.aero.c_pitch_0 = Ad2(p.aero.c_pitch_0.value(), 2, 1);
  const StateVector<Ad2> x = t.state.cast<Ad2>();
  const InputVector<Ad2> u = t.input.cast<Ad2>();
  const StateVector<Ad2> xdot = dynamics(x, u, Vector3<Ad2>::Zero().eval(), p);
  const AircraftParams pd;
  const double qs = 0.5 * 1.225 * 25.0 * 25.0 * pd.wing_area_m2;
  EXPECT_NEAR(xdot(kV).derivatives()(0), -qs / pd.mass_kg, 1e-10);
  EXPECT_NEAR(xdot(kV).derivatives()(1), 0.0, 1e-12);
  EXPECT_NEAR(xdot(kQ).derivatives()(1), qs * pd.mean_chord_m / pd.iyy_kgm2, 1e-9);
  EXPECT_NEAR(xdot(kQ).value(), 0.0, 1e-10);
}

// ---------------------------------------------------------------------------------------------
// Intervals

struct Box {
  StateVector<Interval> x;
  InputVector<Interval> u;
  Vector3<Interval> wind;
  Vector3<Interval> wind_rate;
};

// A box around a point with the given half widths (state, input, wind, wind rate).
Box box_around(const Point& c, double scale) {
  const State dx = (State() << 0.5, 0.02, 0.05, 0.02, 0.05, 0.02, 0.05, 0.02, 0.02, 1.0, 1.0, 1.0)
                       .finished() *
                   scale;
  const Input du = (Input() << 0.5, 0.01, 0.01, 0.01, 0.01).finished() * scale;
  Box b;
  for (int i = 0; i < kNumStates; ++i) b.x(i) = Interval(c.x(i) - dx(i), c.x(i) + dx(i));
  for (int i = 0; i < kNumInputs; ++i) b.u(i) = Interval(c.u(i) - du(i), c.u(i) + du(i));
  for (int i = 0; i < 3; ++i) {
    b.wind(i) = Interval(c.wind(i) - scale, c.wind(i) + scale);
    b.wind_rate(i) = Interval(c.wind_rate(i) - 0.5 * scale, c.wind_rate(i) + 0.5 * scale);
  }
  return b;
}

Point sample_in(const Box& b, std::mt19937& rng) {
  auto pick = [&](const Interval& i) {
    return std::uniform_real_distribution<double>(i.lower(), i.upper())(rng);
  };
  Point pt;
  for (int i = 0; i < kNumStates; ++i) pt.x(i) = pick(b.x(i));
  for (int i = 0; i < kNumInputs; ++i) pt.u(i) = pick(b.u(i));
  for (int i = 0; i < 3; ++i) {
    pt.wind(i) = pick(b.wind(i));
    pt.wind_rate(i) = pick(b.wind_rate(i));
  }
  return pt;
}

TEST(Interval, OutwardRoundingEnclosesElementaryFunctions) {
  // Reference values in long double (64-bit mantissa) must lie inside the double enclosures.
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> wide(-10.0, 10.0);
  for (int n = 0; n < 20000; ++n) {
    const double a = wide(rng);
    const double b = std::abs(wide(rng)) + 1e-3;
    const Interval ia(a), ib(b);
    const auto inside = [](const Interval& i, long double v) {
      return static_cast<long double>(i.lower()) <= v && v <= static_cast<long double>(i.upper());
    };
    const long double la = a, lb = b;
    ASSERT_TRUE(inside(sin(ia), sinl(la))) << a;
    ASSERT_TRUE(inside(cos(ia), cosl(la))) << a;
    ASSERT_TRUE(inside(exp(ia), expl(la))) << a;
    ASSERT_TRUE(inside(log(ib), logl(lb))) << b;
    ASSERT_TRUE(inside(sqrt(ib), sqrtl(lb))) << b;
    ASSERT_TRUE(inside(ia * ib, la * lb)) << a << " " << b;
    ASSERT_TRUE(inside(ia / ib, la / lb)) << a << " " << b;
    ASSERT_TRUE(inside(ia + ib, la + lb)) << a << " " << b;
    ASSERT_TRUE(inside(ia - ib, la - lb)) << a << " " << b;
    // ...and stay tight: a few ulps, not a loose bound.
    EXPECT_LE(width(sin(ia)), 1e-14 * (1.0 + std::abs(a)));  // argument reduction by 2 pi
    EXPECT_LE(width(exp(ia)), 1e-14 * std::exp(a) + 1e-300);
  }
}

TEST(Interval, OneUlpStepsEqualNextafterBitForBit) {
  // The enclosures' outward step must be exactly std::nextafter towards +-inf: specials, the
  // subnormal and overflow edges, and random bit patterns of every exponent.
  using OR = OutwardRounding;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const auto same = [](double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); };
  std::vector<double> values{0.0, -0.0, kInf, -kInf, std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::denorm_min(), -std::numeric_limits<double>::denorm_min(),
                             std::numeric_limits<double>::min(), -std::numeric_limits<double>::min(),
                             std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(), 1.0, -1.0};
  std::mt19937_64 rng(5);
  for (int n = 0; n < 200000; ++n) values.push_back(std::bit_cast<double>(rng()));
  for (const double v : values) {
    const double up = std::nextafter(v, kInf), down = std::nextafter(v, -kInf);
    if (std::isnan(v)) {
      ASSERT_TRUE(std::isnan(OR::next_up(v)) && std::isnan(OR::next_down(v)));
      continue;
    }
    ASSERT_TRUE(same(OR::next_up(v), up)) << std::hexfloat << v;
    ASSERT_TRUE(same(OR::next_down(v), down)) << std::hexfloat << v;
    ASSERT_TRUE(same(OR::up(v, 3), std::nextafter(std::nextafter(up, kInf), kInf))) << std::hexfloat << v;
  }
}

TEST(Interval, EvaluationOverABoxEnclosesPointEvaluations) {
  const TrimResult t = level_trim_25();
  ASSERT_TRUE(t.converged());
  Point centre{t.state, t.input, Vec3(2.0, -3.0, 0.5), Vec3(0.2, 0.1, -0.1)};
  centre.x(kPhi) = 0.3;
  centre.x(kBeta) = 0.03;
  centre.x(kP) = 0.1;
  const Box box = box_around(centre, 1.0);
  const AircraftParams p;
  const StateVector<Interval> enclosure = dynamics(box.x, box.u, box.wind, box.wind_rate, p);
  for (int i = 0; i < kNumStates; ++i) {
    // Finite and not absurdly wide (the box is small).
    EXPECT_TRUE(std::isfinite(enclosure(i).lower()) && std::isfinite(enclosure(i).upper()));
    EXPECT_LT(width(enclosure(i)), 50.0) << "state " << i;
  }
  std::mt19937 rng(19);
  for (int n = 0; n < 1000; ++n) {
    const Point pt = sample_in(box, rng);
    const State f = dynamics(pt.x, pt.u, pt.wind, pt.wind_rate, p);
    for (int i = 0; i < kNumStates; ++i) {
      ASSERT_TRUE(encloses(enclosure(i), f(i)))
          << "state " << i << " value " << f(i) << " not in [" << enclosure(i).lower() << ", "
          << enclosure(i).upper() << "] at sample " << n;
    }
  }
  // The check can fail: a point well outside the box lies outside the enclosure.
  Point outside = centre;
  outside.x(kV) += 5.0;
  const State f_out = dynamics(outside.x, outside.u, outside.wind, outside.wind_rate, p);
  bool any_outside = false;
  for (int i = 0; i < kNumStates; ++i) any_outside |= !encloses(enclosure(i), f_out(i));
  EXPECT_TRUE(any_outside);

  // A degenerate box encloses the double evaluation at its point, and tightly.
  Box point_box;
  for (int i = 0; i < kNumStates; ++i) point_box.x(i) = Interval(centre.x(i));
  for (int i = 0; i < kNumInputs; ++i) point_box.u(i) = Interval(centre.u(i));
  for (int i = 0; i < 3; ++i) {
    point_box.wind(i) = Interval(centre.wind(i));
    point_box.wind_rate(i) = Interval(centre.wind_rate(i));
  }
  const StateVector<Interval> at_point =
      dynamics(point_box.x, point_box.u, point_box.wind, point_box.wind_rate, p);
  const State f_centre = dynamics(centre.x, centre.u, centre.wind, centre.wind_rate, p);
  for (int i = 0; i < kNumStates; ++i) {
    EXPECT_TRUE(encloses(at_point(i), f_centre(i))) << "state " << i;
    EXPECT_LT(width(at_point(i)), 1e-10 * (1.0 + std::abs(f_centre(i)))) << "state " << i;
  }
}

TEST(Interval, Rk4StepEnclosesPointSteps) {
  const TrimResult t = level_trim_25();
  const Point centre{t.state, t.input, Vec3(1.0, 1.0, 0.0), Vec3::Zero()};
  const Box box = box_around(centre, 0.2);
  const AircraftParams p;
  const StateVector<Interval> enclosure = rk4_step(box.x, box.u, box.wind, box.wind_rate, p, 0.05);
  std::mt19937 rng(23);
  for (int n = 0; n < 300; ++n) {
    const Point pt = sample_in(box, rng);
    const State x1 = rk4_step(pt.x, pt.u, pt.wind, pt.wind_rate, p, 0.05);
    for (int i = 0; i < kNumStates; ++i) ASSERT_TRUE(encloses(enclosure(i), x1(i))) << i;
  }
}

// ---------------------------------------------------------------------------------------------
// Hyper-dual Hessians of f

template <typename S>
StateVector<S> f_of_hyper_args(const Eigen::Matrix<S, kNumArgs, 1>& z, const AircraftParams& p) {
  StateVector<S> x = z.template head<kNumStates>();
  InputVector<S> u = z.template tail<kNumInputs>();
  Vector3<S> w;
  w(0) = S(2.0);
  w(1) = S(-1.0);
  w(2) = S(0.0);
  return dynamics(x, u, w, p);
}

TEST(HyperDualModel, HessianOfFMatchesFiniteDifferences) {
  std::mt19937 rng(29);
  const AircraftParams p;
  for (int n = 0; n < 3; ++n) {
    const Point pt = random_point(rng);
    ArgVector z;
    z << pt.x, pt.u;
    const auto d = hyper_dual_derivatives(
        [&](const Eigen::Matrix<HyperDual<double>, kNumArgs, 1>& zz) {
          return f_of_hyper_args(zz, p);
        },
        z);
    const Vec3 wind(2.0, -1.0, 0.0);
    // First derivatives equal AutoDiff's.
    const auto jac = jacobian_by_autodiff(z, wind, p);
    EXPECT_LT((d.jacobian - jac).cwiseAbs().maxCoeff(), 1e-10);
    // Second derivatives: central differences of the AutoDiff Jacobian (h^2 truncation), and
    // plain second differences of f (looser: they divide rounding noise by h^2).
    for (int j = 0; j < kNumArgs; ++j) {
      const double h = 1e-5 * (1.0 + std::abs(z(j)));
      ArgVector zp = z, zm = z;
      zp(j) += h;
      zm(j) -= h;
      const Eigen::Matrix<double, kNumStates, kNumArgs> dj =
          (jacobian_by_autodiff(zp, wind, p) - jacobian_by_autodiff(zm, wind, p)) / (2.0 * h);
      for (int k = 0; k < kNumStates; ++k) {
        for (int i = 0; i < kNumArgs; ++i) {
          EXPECT_NEAR(d.hessian[k](i, j), dj(k, i), 1e-6 * (1.0 + std::abs(dj(k, i))))
              << "d2 f_" << k << " / d z_" << i << " d z_" << j;
        }
      }
    }
    for (int i = 0; i < kNumArgs; ++i) {
      for (int j = 0; j < kNumArgs; ++j) {
        const double hi = 1e-4 * (1.0 + std::abs(z(i)));
        const double hj = 1e-4 * (1.0 + std::abs(z(j)));
        ArgVector zpp = z, zpm = z, zmp = z, zmm = z;
        zpp(i) += hi; zpp(j) += hj;
        zpm(i) += hi; zpm(j) -= hj;
        zmp(i) -= hi; zmp(j) += hj;
        zmm(i) -= hi; zmm(j) -= hj;
        const State second = (f_of_args(zpp, wind, p) - f_of_args(zpm, wind, p) -
                              f_of_args(zmp, wind, p) + f_of_args(zmm, wind, p)) /
                             (4.0 * hi * hj);
        for (int k = 0; k < kNumStates; ++k) {
          EXPECT_NEAR(d.hessian[k](i, j), second(k), 1e-4 * (1.0 + std::abs(second(k))))
              << "d2 f_" << k << " / d z_" << i << " d z_" << j;
        }
      }
    }
  }
}

TEST(HyperDualModel, IntervalHessiansEnclosePointHessians) {
  const TrimResult t = level_trim_25();
  ASSERT_TRUE(t.converged());
  Point centre{t.state, t.input, Vec3::Zero(), Vec3::Zero()};
  centre.x(kPhi) = 0.2;
  centre.x(kP) = 0.1;
  const Box box = box_around(centre, 0.5);
  Eigen::Matrix<Interval, kNumArgs, 1> zbox;
  zbox << box.x, box.u;
  const AircraftParams p;
  const auto enclosure = hyper_dual_derivatives(
      [&](const Eigen::Matrix<HyperDual<Interval>, kNumArgs, 1>& zz) {
        return f_of_hyper_args(zz, p);
      },
      zbox);
  double widest = 0.0;
  for (int k = 0; k < kNumStates; ++k) {
    for (int i = 0; i < kNumArgs; ++i) {
      for (int j = 0; j < kNumArgs; ++j) {
        const Interval& h = enclosure.hessian[k](i, j);
        ASSERT_TRUE(std::isfinite(h.lower()) && std::isfinite(h.upper()));
        widest = std::max(widest, width(h));
      }
    }
  }
  std::printf("widest Hessian enclosure entry over the box: %.3g\n", widest);
  std::mt19937 rng(31);
  for (int n = 0; n < 100; ++n) {
    const Point pt = sample_in(box, rng);
    ArgVector z;
    z << pt.x, pt.u;
    const auto d = hyper_dual_derivatives(
        [&](const Eigen::Matrix<HyperDual<double>, kNumArgs, 1>& zz) {
          return f_of_hyper_args(zz, p);
        },
        z);
    for (int k = 0; k < kNumStates; ++k) {
      ASSERT_TRUE(encloses(enclosure.value(k), d.value(k))) << k;
      for (int i = 0; i < kNumArgs; ++i) {
        ASSERT_TRUE(encloses(enclosure.jacobian(k, i), d.jacobian(k, i))) << k << " " << i;
        for (int j = 0; j < kNumArgs; ++j) {
          ASSERT_TRUE(encloses(enclosure.hessian[k](i, j), d.hessian[k](i, j)))
              << "d2 f_" << k << " / d z_" << i << " d z_" << j << ": " << d.hessian[k](i, j)
              << " not in [" << enclosure.hessian[k](i, j).lower() << ", "
              << enclosure.hessian[k](i, j).upper() << "]";
        }
      }
    }
  }
}

}  // namespace
}  // namespace ocp::aircraft
