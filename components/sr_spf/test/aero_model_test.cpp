// Tests of the 34-state estimation model (aero_model.hpp): f against the aircraft model's own
// RK4 (bit for bit), the random walk, the derivatives' effect on the trajectory, h against the
// sensor suite's measurement models for all 32 masks and against a real SensorSuite report,
// observability of the derivatives (instantaneous through the accelerometer, through f for the
// moments, and the rank of the sensitivity of a manoeuvre's measurements), defaults, errors.
#include "components/sr_spf/aero_model.hpp"

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"
#include "sim/aircraft/trim.hpp"
#include "sim/sensors/sensor_suite.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <unsupported/Eigen/AutoDiff>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>

namespace ocp::spf {
namespace {

using aircraft::AircraftParams;
using State12 = aircraft::StateVector<double>;
using Input = aircraft::InputVector<double>;
using namespace ocp::aircraft;  // StateIndex, InputIndex

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr std::uint32_t kAllSensors = 31;

// A point inside the estimator's envelope: moderate angles, rates and deflections.
struct Point {
  State12 x;
  Input u;
};

Point random_point(std::mt19937& rng) {
  auto uni = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  Point pt;
  pt.x << uni(18.0, 35.0), uni(-0.1, 0.2), uni(-0.5, 0.5), uni(-0.5, 0.5), uni(-1.0, 1.0),
      uni(-0.8, 0.8), uni(-0.5, 0.5), uni(-3.0, 3.0), uni(-0.15, 0.15), uni(-500.0, 500.0),
      uni(-500.0, 500.0), uni(50.0, 2000.0);
  pt.u << uni(0.0, 30.0), uni(-0.2, 0.2), uni(-0.2, 0.2), uni(-0.2, 0.2), uni(0.0, 0.2);
  return pt;
}

Vec full_state(const State12& x, const Derivatives& theta) {
  Vec out(kAeroNumStates);
  out << x, theta;
  return out;
}

Vec to_vec(const Input& u) { return Vec(u); }

aircraft::TrimResult level_trim_25() {
  aircraft::TrimRequest req;
  req.airspeed_mps = 25.0;
  req.altitude_m = 300.0;
  return aircraft::trim(AircraftParams{}, req);
}

// ---------------------------------------------------------------------------------------------
// Layout

TEST(AeroModelLayout, Table2KeysAreTheTwentyTwoDerivativesInTable2Order) {
  // Table 2, "two step" column, top to bottom (C_{v_r} = C_Y_r, C_{l delta_nu} = C_l_delta_r,
  // C_{m delta_a} = C_m_delta_e, C_{n delta} = C_n_delta_r).
  const std::vector<std::pair<std::string, double>> table2{
      {"C_D_alpha", 0.157},  {"C_D_delta_e", 0.168}, {"C_Y_beta", -0.300},  {"C_Y_r", 0.110},
      {"C_Y_p", -0.084},     {"C_Y_delta_r", -0.148}, {"C_L_alpha", 4.95},  {"C_L_q", 0.692},
      {"C_L_delta_f", 0.270}, {"C_l_beta", -0.121},  {"C_l_r", 0.083},      {"C_l_p", -0.601},
      {"C_l_delta_r", -0.010}, {"C_l_delta_a", 0.411}, {"C_m_alpha", -1.01}, {"C_m_q", -4.58},
      {"C_m_delta_e", 1.05}, {"C_n_beta", 0.034},    {"C_n_r", -0.018},     {"C_n_p", -0.039},
      {"C_n_delta_r", 0.026}, {"C_n_delta_a", -0.013}};
  ASSERT_EQ(table2_keys().size(), 22u);
  ASSERT_EQ(kNumDerivatives, 22);
  EXPECT_EQ(kAeroNumStates, 34);
  const Derivatives defaults = table2_defaults();
  for (int i = 0; i < kNumDerivatives; ++i) {
    EXPECT_EQ(table2_keys()[i], table2[i].first) << i;
    EXPECT_EQ(defaults(i), table2[i].second) << table2[i].first;
  }
  EXPECT_EQ(table2_keys()[kCLAlpha], "C_L_alpha");
  EXPECT_EQ(table2_keys()[kClP], "C_l_p");
  EXPECT_EQ(table2_keys()[kCnDeltaA], "C_n_delta_a");
  EXPECT_EQ(derivative_state(kCDAlpha), 12);
  EXPECT_EQ(derivative_state(kCnDeltaA), 33);
}

TEST(AeroModelLayout, EachDerivativeStateSetsExactlyItsOwnParameter) {
  const AircraftParams known;
  const std::map<std::string, double> base = to_map(known);
  for (int i = 0; i < kNumDerivatives; ++i) {
    Derivatives theta = derivatives_of(known);
    theta(i) = 123.0 + i;
    const std::map<std::string, double> m = to_map(params_with_derivatives<double>(known, theta));
    for (const auto& [key, value] : m) {
      if (key == table2_keys()[i]) {
        EXPECT_EQ(value, 123.0 + i) << key;
      } else {
        EXPECT_EQ(value, base.at(key)) << "setting " << table2_keys()[i] << " changed " << key;
      }
    }
  }
}

TEST(AeroModelLayout, MeasurementRowsFollowTheMaskInTheDocumentedOrder) {
  EXPECT_EQ(measurement_rows(0), 0);
  EXPECT_EQ(measurement_rows(sim::kSensorGyro), 3);
  EXPECT_EQ(measurement_rows(sim::kSensorAccel), 3);
  EXPECT_EQ(measurement_rows(sim::kSensorAirData), 3);
  EXPECT_EQ(measurement_rows(sim::kSensorBaro), 1);
  EXPECT_EQ(measurement_rows(sim::kSensorGps), 6);
  EXPECT_EQ(measurement_rows(kAllSensors), 16);
  EXPECT_EQ(measurement_rows(0xFFFFFFE0u), 0);  // unknown bits are ignored
  EXPECT_EQ(measurement_row_indices(sim::kSensorBaro | sim::kSensorAccel),
            (std::vector<int>{3, 4, 5, 9}));
  std::vector<int> all(16);
  for (int i = 0; i < 16; ++i) all[i] = i;
  EXPECT_EQ(measurement_row_indices(kAllSensors), all);
}

// ---------------------------------------------------------------------------------------------
// Process model

TEST(AeroModelF, WithoutNoiseAndWithTheDefaultDerivativesIsTheAircraftModelsRk4Step) {
  const AeroModel model;  // known = defaults, dt 0.05, one RK4 step, zero wind
  const AircraftParams truth;
  std::mt19937 rng(11);
  const Vec w0 = Vec::Zero(AeroModel::kProcessNoiseDim);
  for (int k = 0; k < 200; ++k) {
    const Point pt = random_point(rng);
    const Vec x = full_state(pt.x, table2_defaults());
    const Vec next = aero_f(model, x, to_vec(pt.u), w0);
    const State12 expected =
        rk4_step(pt.x, pt.u, aircraft::Vector3<double>::Zero().eval(), truth, 0.05);
    ASSERT_EQ(next.size(), 34);
    for (int i = 0; i < 12; ++i) EXPECT_EQ(next(i), expected(i)) << "state " << i;
    for (int i = 12; i < 34; ++i) EXPECT_EQ(next(i), x(i)) << "derivative " << i - 12;
  }
}

TEST(AeroModelF, SubstepsAndAConfiguredWindAreRepeatedRk4StepsInThatWind) {
  AeroModelConfig cfg;
  cfg.dt_s = 0.1;
  cfg.rk4_substeps = 4;
  cfg.wind_ned_mps = Eigen::Vector3d(3.0, -2.0, 0.5);
  const AeroModel model(cfg);
  std::mt19937 rng(12);
  for (int k = 0; k < 50; ++k) {
    const Point pt = random_point(rng);
    const Vec next =
        aero_f(model, full_state(pt.x, table2_defaults()), to_vec(pt.u), Vec::Zero(34));
    State12 expected = pt.x;
    for (int s = 0; s < 4; ++s) {
      expected = rk4_step(expected, pt.u, aircraft::Vector3<double>(cfg.wind_ned_mps),
                          AircraftParams{}, 0.025);
    }
    for (int i = 0; i < 12; ++i) EXPECT_EQ(next(i), expected(i)) << "state " << i;
  }
}

TEST(AeroModelF, OneRk4StepAt20HzIsAccurateWellBelowTheGyroNoise) {
  // What one RK4 step of 0.05 s (the default) and two substeps lose against 64 substeps, over
  // random excited states (|p| up to 1 rad/s; the roll subsidence, -8.2 rad/s, is the fastest
  // mode: lambda dt = 0.41).
  AeroModelConfig two_cfg;
  two_cfg.rk4_substeps = 2;
  AeroModelConfig fine_cfg;
  fine_cfg.rk4_substeps = 64;
  const AeroModel one;
  const AeroModel two(two_cfg);
  const AeroModel fine(fine_cfg);
  std::mt19937 rng(13);
  std::array<double, 2> worst_rate{0.0, 0.0};
  std::array<double, 2> worst_angle{0.0, 0.0};
  for (int k = 0; k < 100; ++k) {
    const Point pt = random_point(rng);
    const Vec x = full_state(pt.x, table2_defaults());
    const Vec reference = aero_f(fine, x, to_vec(pt.u), Vec::Zero(34));
    for (int m = 0; m < 2; ++m) {
      const Vec d = aero_f(m == 0 ? one : two, x, to_vec(pt.u), Vec::Zero(34)) - reference;
      for (int i : {kP, kQ, kR}) worst_rate[m] = std::max(worst_rate[m], std::abs(d(i)));
      for (int i : {kAlpha, kBeta, kTheta, kPhi}) {
        worst_angle[m] = std::max(worst_angle[m], std::abs(d(i)));
      }
    }
  }
  std::printf("RK4 vs 64 substeps over 0.05 s, max |error|: 1 step: rates %.2e rad/s, angles "
              "%.2e rad; 2 substeps: %.2e rad/s, %.2e rad\n",
              worst_rate[0], worst_angle[0], worst_rate[1], worst_angle[1]);
  EXPECT_LT(worst_rate[0], 0.2 * 0.005);  // a fifth of the gyro's 1-sigma, at the worst point
  EXPECT_LT(worst_angle[0], 2e-4);
  EXPECT_LT(worst_rate[1], worst_rate[0] / 16.0);  // fourth order
}

TEST(AeroModelF, ProcessNoiseIsAdditiveAndTheDerivativesAreARandomWalk) {
  const AeroModel model;
  std::mt19937 rng(14);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int k = 0; k < 20; ++k) {
    const Point pt = random_point(rng);
    Derivatives theta = table2_defaults();
    for (int i = 0; i < kNumDerivatives; ++i) theta(i) *= 1.0 + 0.3 * normal(rng);
    const Vec x = full_state(pt.x, theta);
    Vec w(34);
    for (int i = 0; i < 34; ++i) w(i) = 0.01 * normal(rng);
    const Vec with_noise = aero_f(model, x, to_vec(pt.u), w);
    const Vec without = aero_f(model, x, to_vec(pt.u), Vec::Zero(34));
    for (int i = 0; i < 12; ++i) EXPECT_NEAR(with_noise(i) - without(i), w(i), 1e-12);
    // theta_{k+1} = theta_k + w_theta, exactly.
    for (int i = 0; i < kNumDerivatives; ++i) {
      EXPECT_EQ(with_noise(12 + i), theta(i) + w(12 + i));
      EXPECT_EQ(without(12 + i), theta(i));
    }
  }
  // Jacobian of the derivative block: identity in theta, zero in the aircraft states.
  using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 34, 1>>;
  const Point pt = random_point(rng);
  AeroModel::State<Ad> xa;
  const Vec x = full_state(pt.x, table2_defaults());
  for (int i = 0; i < 34; ++i) xa(i) = Ad(x(i), 34, i);
  const aircraft::InputVector<Ad> ua = pt.u.cast<Ad>();
  const AeroModel::State<Ad> next = model.step(xa, ua);
  for (int i = 12; i < 34; ++i) {
    for (int j = 0; j < 34; ++j) EXPECT_EQ(next(i).derivatives()(j), i == j ? 1.0 : 0.0);
  }
  // ... while the aircraft states do depend on the derivatives (through the loads).
  EXPECT_NE(next(kQ).derivatives()(derivative_state(kCmAlpha)), 0.0);
}

TEST(AeroModelF, EveryDerivativeInTheStateChangesThePrediction) {
  const AeroModel model;
  Point pt;
  pt.x << 25.0, 0.08, 0.2, 0.05, 0.4, 0.3, -0.2, 0.5, 0.06, 0.0, 0.0, 300.0;
  pt.u << 11.0, 0.03, 0.05, -0.04, 0.05;
  const Vec x = full_state(pt.x, table2_defaults());
  const Vec base = aero_f(model, x, to_vec(pt.u), Vec::Zero(34));
  for (int i = 0; i < kNumDerivatives; ++i) {
    Vec xp = x;
    xp(derivative_state(i)) *= 1.5;
    const Vec d = aero_f(model, xp, to_vec(pt.u), Vec::Zero(34)) - base;
    EXPECT_GT(d.head<12>().norm(), 1e-7) << table2_keys()[i] << " does not affect f";
  }
}

TEST(AeroModelF, MoreNegativeRollDampingInTheStateDampsARollRateFaster) {
  const aircraft::TrimResult t = level_trim_25();
  ASSERT_TRUE(t.converged());
  const AeroModel model;
  State12 x0 = t.state;
  x0(kP) = 0.5;  // rad/s roll-rate perturbation
  // Two filter steps (0.1 s, less than the roll subsidence's time constant of 0.12 s).
  const auto roll_rate_after_tenth_second = [&](double c_l_p) {
    Derivatives theta = table2_defaults();
    theta(kClP) = c_l_p;
    Vec x = full_state(x0, theta);
    for (int k = 0; k < 2; ++k) x = aero_f(model, x, to_vec(t.input), Vec::Zero(34));
    return x(kP);
  };
  const double nominal = roll_rate_after_tenth_second(-0.601);
  const double more_damping = roll_rate_after_tenth_second(-0.9);
  const double less_damping = roll_rate_after_tenth_second(-0.3);
  std::printf("p after 0.1 s from 0.5 rad/s: C_l_p -0.3: %.4f, -0.601: %.4f, -0.9: %.4f rad/s\n",
              less_damping, nominal, more_damping);
  // Roll subsidence: about 0.5 exp(-8.2 * 0.1) = 0.22 rad/s at the nominal damping.
  EXPECT_NEAR(nominal, 0.5 * std::exp(-8.233 * 0.1), 0.03);
  EXPECT_LT(more_damping, nominal);
  EXPECT_GT(less_damping, nominal);

  // Pitch damping: a larger |C_m_q| brings a pitch-rate perturbation down faster over 0.1 s.
  State12 xq = t.state;
  xq(kQ) = 0.3;
  const auto pitch_rate_after = [&](double c_m_q) {
    Derivatives theta = table2_defaults();
    theta(kCmQ) = c_m_q;
    Vec x = full_state(xq, theta);
    for (int k = 0; k < 2; ++k) x = aero_f(model, x, to_vec(t.input), Vec::Zero(34));
    return x(kQ);
  };
  EXPECT_LT(pitch_rate_after(-8.0), pitch_rate_after(-4.58));
}

// ---------------------------------------------------------------------------------------------
// Measurement model

TEST(AeroModelH, WithoutNoiseEqualsTheIdealMeasurementRowsForEveryMask) {
  const AeroModel model;
  std::mt19937 rng(21);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int k = 0; k < 20; ++k) {
    const Point pt = random_point(rng);
    Derivatives theta = table2_defaults();
    for (int i = 0; i < kNumDerivatives; ++i) theta(i) *= 1.0 + 0.3 * normal(rng);
    const Vec x = full_state(pt.x, theta);
    // The oracle: the sensor suite's own models at the state's derivatives, field by field.
    const sim::IdealMeasurements<double> m = sim::ideal_measurements(
        pt.x, pt.u, aircraft::Vector3<double>::Zero().eval(), model.params_at(x));
    sim::SensorSample s;
    s.gyro_radps = m.gyro_radps;
    s.accel_mps2 = m.accel_mps2;
    s.airspeed_mps = m.air_data(sim::kAirspeed);
    s.alpha_rad = m.air_data(sim::kAlphaVane);
    s.beta_rad = m.air_data(sim::kBetaVane);
    s.baro_altitude_m = m.baro_altitude_m;
    s.gps_position_m = m.gps_position_m;
    s.gps_velocity_mps = m.gps_velocity_mps;
    Vec v(16);
    for (int i = 0; i < 16; ++i) v(i) = normal(rng);
    for (std::uint32_t mask = 0; mask < 32; ++mask) {
      s.valid_mask = mask;
      const Vec y = aero_h(model, x, to_vec(pt.u), Vec::Zero(16), mask);
      const Vec y_sample = select_measurement(s, mask);
      ASSERT_EQ(y.size(), measurement_rows(mask)) << mask;
      ASSERT_EQ(y_sample.size(), y.size()) << mask;
      // Row by row against the documented layout.
      int row = 0;
      const auto expect_rows = [&](std::uint32_t bit, std::initializer_list<double> values) {
        if ((mask & bit) == 0) return;
        for (double value : values) {
          EXPECT_EQ(y(row), value) << "mask " << mask << " row " << row;
          EXPECT_EQ(y_sample(row), value) << "mask " << mask << " row " << row;
          ++row;
        }
      };
      expect_rows(sim::kSensorGyro, {m.gyro_radps(0), m.gyro_radps(1), m.gyro_radps(2)});
      expect_rows(sim::kSensorAccel, {m.accel_mps2(0), m.accel_mps2(1), m.accel_mps2(2)});
      expect_rows(sim::kSensorAirData, {m.air_data(0), m.air_data(1), m.air_data(2)});
      expect_rows(sim::kSensorBaro, {m.baro_altitude_m});
      expect_rows(sim::kSensorGps, {m.gps_position_m(0), m.gps_position_m(1), m.gps_position_m(2),
                                    m.gps_velocity_mps(0), m.gps_velocity_mps(1),
                                    m.gps_velocity_mps(2)});
      EXPECT_EQ(row, y.size());
      // Additive noise: the mask's rows of v.
      const Vec yv = aero_h(model, x, to_vec(pt.u), v, mask);
      MeasurementVector vfull = v;
      const Vec vsel = select_rows(vfull, mask);
      for (int i = 0; i < y.size(); ++i) EXPECT_NEAR(yv(i) - y(i), vsel(i), 1e-12);
    }
  }
}

TEST(AeroModelH, MatchesANoiseFreeSensorSuiteReport) {
  // The real interface: a SensorSuite with the noise off, fed the truth (default parameters),
  // gives the y that aero_h predicts at the truth with the default derivatives.
  sim::SensorSuiteParams sp;
  sp.gyro.noise = sim::NoiseParams<3>{};
  sp.accel.noise = sim::NoiseParams<3>{};
  sp.air_data.noise = sim::NoiseParams<3>{};
  sp.baro.noise = sim::NoiseParams<1>{};
  sp.gps.position = sim::NoiseParams<3>{};
  sp.gps.velocity = sim::NoiseParams<3>{};
  // Steps of the filter's 0.05 s: every sensor at 20 Hz but the GPS (4 Hz).
  sp.gyro.rate_hz = sp.accel.rate_hz = sp.air_data.rate_hz = sp.baro.rate_hz = 20.0;
  sp.gps.rate_hz = 4.0;
  sim::SensorSuite suite(sp, 0.05, 7);
  AeroModelConfig cfg;
  cfg.wind_ned_mps = Eigen::Vector3d(4.0, -3.0, 0.0);
  const AeroModel model(cfg);
  std::mt19937 rng(22);
  std::set<std::uint32_t> seen;
  for (int k = 0; k < 40; ++k) {
    const Point pt = random_point(rng);
    const sim::SensorSample s = suite.step(k * 0.05, pt.x, pt.u, cfg.wind_ned_mps, AircraftParams{});
    // The attitude solution (kSensorAttitude, 20 Hz) is in every report; the SR-SPF's rows
    // ignore it (y and h below take the full mask).
    EXPECT_TRUE(s.has(sim::kSensorAttitude));
    seen.insert(s.valid_mask & ~sim::kSensorAttitude);
    const Vec y = select_measurement(s, s.valid_mask);
    const Vec yh = aero_h(model, full_state(pt.x, table2_defaults()), to_vec(pt.u), Vec::Zero(16),
                          s.valid_mask);
    ASSERT_EQ(y.size(), yh.size());
    for (int i = 0; i < y.size(); ++i) EXPECT_NEAR(y(i), yh(i), 1e-12) << "row " << i;
  }
  EXPECT_TRUE(seen.count(kAllSensors));          // every 5th report at 20 Hz has the GPS
  EXPECT_TRUE(seen.count(kAllSensors & ~sim::kSensorGps));
}

TEST(AeroModelH, AccelerometerRowsDependOnTheForceDerivativesOnly) {
  // Observability sanity: the accelerometer is where the force derivatives appear in h
  // (central differences and AutoDiff agree); the moment derivatives do not appear in h at all
  // and become visible through f, in the gyros one step later.
  const AeroModel model;
  Point pt;
  pt.x << 25.0, 0.08, 0.2, 0.05, 0.4, 0.3, -0.2, 0.5, 0.06, 0.0, 0.0, 300.0;
  pt.u << 11.0, 0.03, 0.05, -0.04, 0.05;
  const Vec x = full_state(pt.x, table2_defaults());
  const Vec u = to_vec(pt.u);
  const Vec v0 = Vec::Zero(16);

  using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 34, 1>>;
  AeroModel::State<Ad> xa;
  for (int i = 0; i < 34; ++i) xa(i) = Ad(x(i), 34, i);
  const aircraft::InputVector<Ad> ua = pt.u.cast<Ad>();
  const auto ya = model.measure_all(xa, ua);

  const std::set<int> force{kCDAlpha, kCDDeltaE, kCYBeta, kCYR, kCYP, kCYDeltaR,
                            kCLAlpha, kCLQ, kCLDeltaF};
  for (int i = 0; i < kNumDerivatives; ++i) {
    const double step = 1e-4;
    Vec xp = x, xm = x;
    xp(derivative_state(i)) += step;
    xm(derivative_state(i)) -= step;
    const Vec fd = (aero_h(model, xp, u, v0, kAllSensors) - aero_h(model, xm, u, v0, kAllSensors)) /
                   (2.0 * step);
    for (int r = 0; r < 16; ++r) {
      EXPECT_NEAR(fd(r), ya(r).derivatives()(derivative_state(i)), 1e-7)
          << table2_keys()[i] << " row " << r;
    }
    const double accel_sensitivity = fd.segment<3>(kRowAccelX).norm();
    if (force.count(i)) {
      EXPECT_GT(accel_sensitivity, 1e-3) << table2_keys()[i];
    } else {
      EXPECT_EQ(accel_sensitivity, 0.0) << table2_keys()[i];
    }
    // Only the accelerometer rows depend on any derivative.
    EXPECT_EQ(fd.head<3>().norm() + fd.tail<10>().norm(), 0.0) << table2_keys()[i];
  }
  // C_L_alpha: d a_z / d C_L_alpha = -q S alpha cos(alpha) / m (lift along -z_w).
  const double qbar = 0.5 * aircraft::air_density(300.0, AircraftParams{}) * 25.0 * 25.0;
  EXPECT_NEAR(ya(kRowAccelZ).derivatives()(derivative_state(kCLAlpha)),
              -qbar * 0.72 * 0.08 * std::cos(0.08) / 13.2, 1e-9);

  // One step later the gyros see every moment derivative.
  const AeroModel::State<Ad> next = model.step(xa, ua);
  const auto y_next = model.measure_all(next, ua);
  for (int i = 0; i < kNumDerivatives; ++i) {
    if (force.count(i)) continue;
    const double gyro_sensitivity =
        y_next.segment<3>(kRowGyroP).unaryExpr([&](const Ad& a) {
          return a.derivatives()(derivative_state(i));
        }).norm();
    EXPECT_GT(gyro_sensitivity, 1e-5) << table2_keys()[i];
  }
}

TEST(AeroModelH, AllStatesAndDerivativesAreLocallyObservableOverADoubletManoeuvre) {
  // The sensitivity of 10 s of 20 Hz measurements (all sensors, each row scaled by its sigma)
  // to the initial 34-state, each column scaled by its initial sigma, from level flight with
  // elevator, aileron, rudder, flap and thrust doublets. Full column rank means every state and
  // derivative is locally observable along this manoeuvre; the prior-plus-data information
  // J^T J + I gives a Cramer-Rao-style 1-sigma per derivative (no process noise, ideal rates).
  const aircraft::TrimResult t = level_trim_25();
  ASSERT_TRUE(t.converged());
  const AeroModel model;
  using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 34, 1>>;
  const Derivatives theta0 = table2_defaults();
  const Vec x0 = full_state(t.state, theta0);
  Vec s0(34);
  s0 << default_initial_state_sigma(), derivative_sigma(theta0);
  const MeasurementVector sr = default_measurement_noise_sigma();

  AeroModel::State<Ad> x;
  for (int i = 0; i < 34; ++i) x(i) = Ad(x0(i), 34, i);
  const int steps = 200;
  Eigen::MatrixXd jac(16 * steps, 34);
  for (int k = 0; k < steps; ++k) {
    const double time = 0.05 * k;
    Input u = t.input;
    const auto doublet = [&](double start, double amplitude) {
      if (time >= start && time < start + 0.5) return amplitude;
      if (time >= start + 0.5 && time < start + 1.0) return -amplitude;
      return 0.0;
    };
    u(kElevator) += doublet(0.5, 2.0 * kDeg);
    u(kAileron) += doublet(2.0, 3.0 * kDeg);
    u(kRudder) += doublet(3.5, 4.0 * kDeg);
    u(kFlap) += (time >= 5.0 && time < 7.0) ? 3.0 * kDeg : 0.0;
    u(kThrust) += doublet(7.5, 3.0);
    const aircraft::InputVector<Ad> ua = u.cast<Ad>();
    x = model.step(x, ua);
    const auto y = model.measure_all(x, ua);
    for (int r = 0; r < 16; ++r) {
      for (int j = 0; j < 34; ++j) jac(16 * k + r, j) = y(r).derivatives()(j) * s0(j) / sr(r);
    }
  }
  ASSERT_TRUE(jac.allFinite());
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(jac);
  const Eigen::VectorXd sv = svd.singularValues();
  std::printf("sensitivity of 10 s of measurements to the 34 initial states (sigma-scaled): "
              "largest singular value %.3g, smallest %.3g\n", sv(0), sv(33));
  EXPECT_GT(sv(33), 1e-6 * sv(0));  // full rank: 34

  const Eigen::MatrixXd info = jac.transpose() * jac + Eigen::MatrixXd::Identity(34, 34);
  const Eigen::MatrixXd cov = info.inverse();
  std::printf("  derivative      prior 1-sigma  after 10 s\n");
  for (int i = 0; i < kNumDerivatives; ++i) {
    const int j = derivative_state(i);
    const double post = std::sqrt(cov(j, j)) * s0(j);
    std::printf("  %-13s  %10.4f  %10.4f\n", table2_keys()[i].c_str(), s0(j), post);
    EXPECT_LT(post, s0(j)) << table2_keys()[i] << " learns nothing from the manoeuvre";
  }
}

// ---------------------------------------------------------------------------------------------
// Defaults and errors

TEST(AeroModelDefaults, MeasurementNoiseIsTheSimulatedSensorsDefaultSigma) {
  const MeasurementVector s = default_measurement_noise_sigma();
  MeasurementVector expected;
  expected << 0.005, 0.005, 0.005, 0.05, 0.05, 0.05, 0.3, 0.5 * kDeg, 0.5 * kDeg, 1.0, 1.5, 1.5,
      3.0, 0.1, 0.1, 0.2;
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(s(i), expected(i), 1e-15) << i;
  const Eigen::MatrixXd r = measurement_noise_sqrt(s);
  ASSERT_EQ(r.rows(), 16);
  EXPECT_TRUE(r.isApprox(Eigen::MatrixXd(Vec(s).asDiagonal())));
  // A re-tuned suite is followed.
  sim::SensorSuiteParams sp;
  sp.gps.position.sigma = Eigen::Vector3d(2.0, 2.5, 4.0);
  EXPECT_EQ(measurement_noise_sigma(sp)(kRowGpsEast), 2.5);
  // The wind allowance widens the GPS velocity rows only.
  const MeasurementVector w = with_wind_allowance(s, 1.0);
  EXPECT_NEAR(w(kRowGpsVelNorth), std::hypot(0.1, 1.0), 1e-15);
  EXPECT_NEAR(w(kRowGpsVelUp), std::hypot(0.2, 0.5), 1e-15);
  for (int i = 0; i < kRowGpsVelNorth; ++i) EXPECT_EQ(w(i), s(i)) << i;
}

TEST(AeroModelDefaults, InitialAndProcessNoiseSquareRootsAreDiagonalWithTheDocumentedLevels) {
  const Derivatives guess = table2_defaults();
  const Derivatives sig = derivative_sigma(guess);
  EXPECT_DOUBLE_EQ(sig(kCLAlpha), 0.3 * 4.95);
  EXPECT_DOUBLE_EQ(sig(kClDeltaR), 0.01);  // floor: 30 % of 0.010 is below it
  EXPECT_DOUBLE_EQ(sig(kCnR), 0.01);
  const Eigen::MatrixXd s0 = aero_initial_sqrt_covariance(default_initial_state_sigma(), sig);
  ASSERT_EQ(s0.rows(), 34);
  ASSERT_EQ(s0.cols(), 34);
  EXPECT_TRUE(s0.isDiagonal());
  EXPECT_EQ(s0(derivative_state(kCLAlpha), derivative_state(kCLAlpha)), sig(kCLAlpha));
  EXPECT_EQ(s0(kV, kV), 1.0);

  const AeroModel model;
  const Eigen::MatrixXd q = aero_process_noise_sqrt(model);
  ASSERT_EQ(q.rows(), 34);
  EXPECT_TRUE(q.isDiagonal());
  EXPECT_NEAR(q(kV, kV), 1.5 * 0.05, 1e-15);
  EXPECT_NEAR(q(kAlpha, kAlpha), 0.06 * 0.05, 1e-15);
  EXPECT_NEAR(q(kP, kP), 0.05 * 0.05, 1e-15);
  const int j = derivative_state(kCLAlpha);
  EXPECT_NEAR(q(j, j), 0.01 * 4.95 * std::sqrt(0.05), 1e-15);
  const int jr = derivative_state(kClDeltaR);
  EXPECT_NEAR(q(jr, jr), 0.01 * 0.01 * std::sqrt(0.05), 1e-15);
  for (int i = 0; i < 34; ++i) EXPECT_GT(q(i, i), 0.0) << i;
}

TEST(AeroModelConfigErrors, NameTheFieldAndTheValue) {
  const auto message = [](const AeroModelConfig& cfg) {
    try {
      AeroModel m(cfg);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  AeroModelConfig c;
  c.dt_s = 0.0;
  EXPECT_NE(message(c).find("AeroModelConfig.dt_s = 0"), std::string::npos) << message(c);
  c = AeroModelConfig{};
  c.rk4_substeps = 0;
  EXPECT_NE(message(c).find("AeroModelConfig.rk4_substeps = 0"), std::string::npos);
  c = AeroModelConfig{};
  c.wind_ned_mps(1) = std::nan("");
  EXPECT_NE(message(c).find("wind_ned_mps[1]"), std::string::npos);
  c = AeroModelConfig{};
  c.known.mass_kg = -1.0;
  EXPECT_NE(message(c).find("AeroModelConfig.known"), std::string::npos);
  EXPECT_NE(message(c).find("mass_kg"), std::string::npos);
  EXPECT_EQ(message(AeroModelConfig{}), "no error");
}

TEST(AeroModelDeathTest, AWrongSizedVectorIsABrokenInvariant) {
  const AeroModel model;
  EXPECT_DEATH(aero_f(model, Vec::Zero(33), Vec::Zero(5), Vec::Zero(34)),
               "aero_f: x has 33 rows, expected 34");
  EXPECT_DEATH(aero_h(model, Vec::Zero(34), Vec::Zero(5), Vec::Zero(10), kAllSensors),
               "aero_h: v has 10 rows, expected 16");
}

}  // namespace
}  // namespace ocp::spf
