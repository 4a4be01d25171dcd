// Tests of the SeaScan sensor suite: truth reproduced exactly without noise, the integer
// schedule (rates, latency), noise statistics, the bounded-noise guarantee, determinism and
// per-sensor stream independence, parameter validation.
#include "sim/sensors/noise.hpp"
#include "sim/sensors/sensor_schedule.hpp"
#include "sim/sensors/sensor_suite.hpp"

#include "sim/aircraft/aircraft_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>
#include <numbers>

namespace ocp::sim {
namespace {

using aircraft::AircraftParams;
using State = aircraft::StateVector<double>;
using Input = aircraft::InputVector<double>;

constexpr double kDt = 0.01;  // 100 Hz simulation

State cruise_state() {
  using namespace ocp::aircraft;
  State x;
  x(kV) = 25.0;
  x(kAlpha) = 0.065;
  x(kQ) = 0.01;
  x(kTheta) = 0.07;
  x(kP) = 0.02;
  x(kPhi) = 0.1;
  x(kR) = 0.03;
  x(kPsi) = 1.0;
  x(kBeta) = 0.01;
  x(kX) = 100.0;
  x(kY) = -50.0;
  x(kH) = 300.0;
  return x;
}

Input cruise_input() {
  Input u;
  u << 10.76, 0.005, 0.001, -0.002, 0.0;
  return u;
}

// Every sensor at 100 Hz, no noise, no latency.
SensorSuiteParams quiet_params() {
  SensorSuiteParams p;
  p.gyro.noise = NoiseParams<3>{};
  p.accel.noise = NoiseParams<3>{};
  p.air_data.noise = NoiseParams<3>{};
  p.baro.noise = NoiseParams<1>{};
  p.baro.rate_hz = 100.0;
  p.gps.rate_hz = 100.0;
  p.gps.position = NoiseParams<3>{};
  p.gps.velocity = NoiseParams<3>{};
  p.attitude.noise = NoiseParams<3>{};
  p.attitude.rate_hz = 100.0;
  return p;
}

// Runs `n` steps on a fixed truth and returns the reports.
std::vector<SensorSample> run(SensorSuite& suite, int n, const State& x = cruise_state(),
                              const Eigen::Vector3d& wind = Eigen::Vector3d::Zero()) {
  const AircraftParams ap;
  std::vector<SensorSample> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) out.push_back(suite.step(k * kDt, x, cruise_input(), wind, ap));
  return out;
}

TEST(SensorSuite, ZeroNoiseReproducesTheTruthExactly) {
  const AircraftParams ap;
  SensorSuite suite(quiet_params(), kDt, 1);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    State x = cruise_state();
    for (int i = 0; i < aircraft::kNumStates; ++i) x(i) += 0.2 * uni(rng);
    x(aircraft::kV) = 25.0 + 5.0 * uni(rng);
    x(aircraft::kX) = 1000.0 * uni(rng);
    x(aircraft::kH) = 500.0 + 400.0 * uni(rng);
    const Input u = cruise_input() + 0.05 * Input::Random();
    const Eigen::Vector3d wind(10.0 * uni(rng), 10.0 * uni(rng), 2.0 * uni(rng));

    const SensorSample s = suite.step(k * kDt, x, u, wind, ap);
    ASSERT_EQ(s.valid_mask,
              kSensorGyro | kSensorAccel | kSensorAirData | kSensorBaro | kSensorGps | kSensorAttitude);
    EXPECT_EQ(s.gyro_radps, Eigen::Vector3d(x(aircraft::kP), x(aircraft::kQ), x(aircraft::kR)));
    EXPECT_EQ(s.accel_mps2, aircraft::specific_force_body(x, u, ap));
    EXPECT_EQ(s.airspeed_mps, x(aircraft::kV));
    EXPECT_EQ(s.alpha_rad, x(aircraft::kAlpha));
    EXPECT_EQ(s.beta_rad, x(aircraft::kBeta));
    EXPECT_EQ(s.baro_altitude_m, x(aircraft::kH));
    EXPECT_EQ(s.gps_position_m, Eigen::Vector3d(x(aircraft::kX), x(aircraft::kY), x(aircraft::kH)));
    const Eigen::Vector3d v_ned = aircraft::ground_velocity_ned(x, wind);
    EXPECT_EQ(s.gps_velocity_mps, Eigen::Vector3d(v_ned(0), v_ned(1), -v_ned(2)));
    EXPECT_EQ(s.gps_time_s, k * kDt);
    EXPECT_EQ(s.time_s, k * kDt);
    EXPECT_EQ(s.attitude_rad(kRoll), x(aircraft::kPhi));
    EXPECT_EQ(s.attitude_rad(kPitch), x(aircraft::kTheta));
    EXPECT_EQ(s.attitude_rad(kHeading), wrap_heading(x(aircraft::kPsi)));
  }
}

TEST(SensorSuite, AttitudeHeadingIsWrappedToPlusMinusPi) {
  EXPECT_EQ(wrap_heading(0.25), 0.25);
  EXPECT_EQ(wrap_heading(std::numbers::pi), std::numbers::pi);
  EXPECT_NEAR(wrap_heading(-std::numbers::pi), std::numbers::pi, 1e-15);
  EXPECT_NEAR(wrap_heading(3.0 * std::numbers::pi + 0.5), -std::numbers::pi + 0.5, 1e-12);
  EXPECT_NEAR(wrap_heading(-2.0 * std::numbers::pi - 0.5), -0.5, 1e-12);
  SensorSuite suite(quiet_params(), kDt, 1);
  State x = cruise_state();
  x(aircraft::kPsi) = 7.0;  // more than a turn: the state's heading is not wrapped
  const SensorSample s = run(suite, 1, x).front();
  ASSERT_TRUE(s.has(kSensorAttitude));
  EXPECT_NEAR(s.attitude_rad(kHeading), 7.0 - 2.0 * std::numbers::pi, 1e-12);
}

TEST(SensorSuite, GpsVelocityIncludesTheWind) {
  // Level flight north at 25 m/s in a 10 m/s easterly-going wind with a 1 m/s downdraft.
  using namespace ocp::aircraft;
  State x = State::Zero();
  x(kV) = 25.0;
  x(kH) = 100.0;
  SensorSuite suite(quiet_params(), kDt, 1);
  const SensorSample s = suite.step(0.0, x, cruise_input(), Eigen::Vector3d(0.0, 10.0, 1.0),
                                    AircraftParams{});
  EXPECT_NEAR(s.gps_velocity_mps(0), 25.0, 1e-12);
  EXPECT_NEAR(s.gps_velocity_mps(1), 10.0, 1e-12);
  EXPECT_NEAR(s.gps_velocity_mps(2), -1.0, 1e-12);  // up = -down
  EXPECT_EQ(s.airspeed_mps, 25.0);                  // air data is air-relative
}

TEST(SensorSuite, ValidSampleCountOverTenSecondsIsRateTimesTen) {
  SensorSuiteParams p;  // default noise
  p.gyro.rate_hz = 100.0;
  p.accel.rate_hz = 50.0;
  p.air_data.rate_hz = 25.0;
  p.baro.rate_hz = 20.0;
  p.gps.rate_hz = 4.0;
  p.attitude.rate_hz = 20.0;
  SensorSuite suite(p, kDt, 3);
  const std::vector<SensorSample> samples = run(suite, 1000);  // 10 s
  int gyro = 0, accel = 0, air = 0, baro = 0, gps = 0, attitude = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const SensorSample& s = samples[k];
    gyro += s.has(kSensorGyro);
    accel += s.has(kSensorAccel);
    air += s.has(kSensorAirData);
    baro += s.has(kSensorBaro);
    gps += s.has(kSensorGps);
    attitude += s.has(kSensorAttitude);
    EXPECT_EQ(s.has(kSensorGps), k % 25 == 0) << "tick " << k;  // 4 Hz at 100 Hz: every 25th
  }
  EXPECT_EQ(attitude, 200);
  EXPECT_EQ(gyro, 1000);
  EXPECT_EQ(accel, 500);
  EXPECT_EQ(air, 250);
  EXPECT_EQ(baro, 200);
  EXPECT_EQ(gps, 40);
  EXPECT_EQ(suite.gps_schedule().period_ticks(), 25);
  EXPECT_EQ(suite.ticks(), 1000);
  EXPECT_EQ(suite.time_step_mismatches(), 0u);
}

TEST(SensorSuite, DisabledSensorNeverReports) {
  SensorSuiteParams p = quiet_params();
  p.air_data.enabled = false;
  p.gps.enabled = false;
  p.attitude.enabled = false;
  SensorSuite suite(p, kDt, 3);
  for (const SensorSample& s : run(suite, 100)) {
    EXPECT_EQ(s.valid_mask, kSensorGyro | kSensorAccel | kSensorBaro);
    EXPECT_TRUE(std::isnan(s.attitude_rad(kRoll)));
    EXPECT_TRUE(std::isnan(s.airspeed_mps));
    EXPECT_TRUE(std::isnan(s.gps_position_m(0)));
    EXPECT_TRUE(std::isnan(s.gps_time_s));
  }
}

TEST(SensorSuite, FieldsWithoutTheirBitHoldThePreviousSample) {
  SensorSuiteParams p;  // default noise, GPS at 4 Hz
  SensorSuite suite(p, kDt, 5);
  const std::vector<SensorSample> s = run(suite, 60);
  for (int k = 1; k < 25; ++k) {
    EXPECT_FALSE(s[k].has(kSensorGps));
    EXPECT_EQ(s[k].gps_position_m, s[0].gps_position_m);
    EXPECT_EQ(s[k].gps_time_s, 0.0);
  }
  EXPECT_TRUE(s[25].has(kSensorGps));
  EXPECT_NE(s[25].gps_position_m, s[0].gps_position_m);  // a new noise sample
  EXPECT_DOUBLE_EQ(s[25].gps_time_s, 0.25);
}

TEST(SensorSuite, LatencyDelaysAStepInTruthByExactlyTheLatency) {
  SensorSuiteParams p = quiet_params();
  p.gyro.latency_s = 0.05;  // 5 steps
  p.gps.rate_hz = 4.0;
  p.gps.latency_s = 0.25;   // 25 steps
  SensorSuite suite(p, kDt, 1);
  ASSERT_EQ(suite.gyro_schedule().latency_ticks(), 5);
  ASSERT_EQ(suite.gps_schedule().latency_ticks(), 25);

  const AircraftParams ap;
  const int kStepTick = 100;  // truth steps at t = 1.00 s
  State before = cruise_state();
  State after = before;
  after(aircraft::kP) += 0.5;
  after(aircraft::kX) += 10.0;
  for (int k = 0; k < 200; ++k) {
    const State& x = k < kStepTick ? before : after;
    const SensorSample s = suite.step(k * kDt, x, cruise_input(), Eigen::Vector3d::Zero(), ap);
    // Gyro: nothing before the first delayed sample, then the truth of 5 steps earlier.
    if (k < 5) {
      EXPECT_FALSE(s.has(kSensorGyro)) << k;
      EXPECT_TRUE(std::isnan(s.gyro_radps(0)));
    } else {
      ASSERT_TRUE(s.has(kSensorGyro)) << k;
      EXPECT_EQ(s.gyro_radps(0), (k - 5 < kStepTick ? before : after)(aircraft::kP)) << k;
    }
    // Baro has no latency: it sees the step at once.
    EXPECT_EQ(s.baro_altitude_m, after(aircraft::kH));
    // GPS: fixes of ticks 0, 25, 50, ... reported 25 ticks later, stamped with their own time.
    EXPECT_EQ(s.has(kSensorGps), k >= 25 && k % 25 == 0) << k;
    if (s.has(kSensorGps)) {
      EXPECT_DOUBLE_EQ(s.gps_time_s, (k - 25) * kDt);
      EXPECT_EQ(s.gps_position_m(0), (k - 25 < kStepTick ? before : after)(aircraft::kX)) << k;
    }
  }
}

TEST(SensorSchedule, LatencyIsQuantisedToTheNearestStep) {
  SensorTiming t;
  t.latency_s = 0.033;
  EXPECT_EQ(SampleSchedule(t, kDt, "s").latency_ticks(), 3);
  t.latency_s = 0.036;
  EXPECT_EQ(SampleSchedule(t, kDt, "s").latency_ticks(), 4);
  t.latency_s = 0.0;
  EXPECT_EQ(SampleSchedule(t, kDt, "s").latency_ticks(), 0);
}

TEST(SensorSchedule, ReportsOnWholeTickMultiplesOnly) {
  SensorTiming t;
  t.rate_hz = 10.0;
  t.latency_s = 0.02;
  const SampleSchedule s(t, kDt, "s");
  EXPECT_EQ(s.period_ticks(), 10);
  for (std::int64_t k = 0; k < 100000; ++k) {
    ASSERT_EQ(s.reports_at(k), k >= 2 && (k - 2) % 10 == 0) << k;
  }
}

TEST(SensorSuite, TimeStepMismatchesAreCountedNotActedOn) {
  SensorSuite suite(SensorSuiteParams{}, kDt, 1);
  const AircraftParams ap;
  suite.step(0.00, cruise_state(), cruise_input(), Eigen::Vector3d::Zero(), ap);
  suite.step(0.01, cruise_state(), cruise_input(), Eigen::Vector3d::Zero(), ap);
  suite.step(0.05, cruise_state(), cruise_input(), Eigen::Vector3d::Zero(), ap);  // a jump
  const SensorSample s = suite.step(0.06, cruise_state(), cruise_input(), Eigen::Vector3d::Zero(), ap);
  EXPECT_EQ(suite.time_step_mismatches(), 1u);
  EXPECT_EQ(suite.ticks(), 4);
  EXPECT_TRUE(s.has(kSensorGyro));
}

// Sample mean and standard deviation of column i of a list of vectors.
template <int N>
void mean_and_sigma(const std::vector<Eigen::Matrix<double, N, 1>>& v, int i, double* mean,
                    double* sigma) {
  double s = 0.0, s2 = 0.0;
  for (const auto& e : v) s += e(i);
  *mean = s / static_cast<double>(v.size());
  for (const auto& e : v) s2 += (e(i) - *mean) * (e(i) - *mean);
  *sigma = std::sqrt(s2 / static_cast<double>(v.size() - 1));
}

TEST(SensorSuite, WhiteNoiseHasTheConfiguredBiasAndSigma) {
  SensorSuiteParams p;
  const Eigen::Vector3d sigma(0.01, 0.02, 0.03);
  const Eigen::Vector3d bias(0.1, -0.2, 0.3);
  p.gyro.noise = white_noise<3>(sigma);
  p.gyro.noise.bias = bias;
  SensorSuite suite(p, kDt, 11);
  const State x = cruise_state();
  const Eigen::Vector3d truth(x(aircraft::kP), x(aircraft::kQ), x(aircraft::kR));
  constexpr int kN = 100000;
  std::vector<Eigen::Vector3d> err;
  err.reserve(kN);
  for (const SensorSample& s : run(suite, kN, x)) err.push_back(s.gyro_radps - truth);
  int within_one_sigma = 0;
  double cross = 0.0;
  for (int i = 0; i < 3; ++i) {
    double mean = 0.0, sd = 0.0;
    mean_and_sigma(err, i, &mean, &sd);
    EXPECT_NEAR(mean, bias(i), 5.0 * sigma(i) / std::sqrt(kN)) << i;
    EXPECT_NEAR(sd / sigma(i), 1.0, 0.015) << i;  // sd of the ratio is 1/sqrt(2N) = 0.0022
  }
  for (const auto& e : err) {
    within_one_sigma += std::abs(e(0) - bias(0)) < sigma(0);
    cross += (e(0) - bias(0)) * (e(1) - bias(1)) / (sigma(0) * sigma(1));
  }
  // Gaussian shape: P(|z| < 1) = 0.6827 (binomial sd 0.0015); axes uncorrelated (sd 0.003).
  EXPECT_NEAR(within_one_sigma / static_cast<double>(kN), 0.6827, 0.008);
  EXPECT_NEAR(cross / kN, 0.0, 0.015);
}

TEST(NoiseGenerator, BiasRandomWalkStepsHaveRateTimesSqrtPeriod) {
  NoiseParams<1> p;
  p.bias_random_walk(0) = 0.01;  // unit/sqrt(s)
  const double period_s = 0.02;  // 50 Hz
  NoiseGenerator<1> gen(p, period_s, 5, 2);
  constexpr int kN = 100000;
  std::vector<Eigen::Matrix<double, 1, 1>> steps;
  steps.reserve(kN);
  double previous = gen.draw()(0);
  for (int k = 0; k < kN; ++k) {
    const double e = gen.draw()(0);  // no white noise: e is the bias
    steps.push_back(Eigen::Matrix<double, 1, 1>(e - previous));
    previous = e;
  }
  double mean = 0.0, sd = 0.0;
  mean_and_sigma(steps, 0, &mean, &sd);
  const double expected = 0.01 * std::sqrt(period_s);
  EXPECT_NEAR(mean, 0.0, 5.0 * expected / std::sqrt(kN));
  EXPECT_NEAR(sd / expected, 1.0, 0.015);
}

TEST(NoiseGenerator, RandomWalkDoesNotChangeTheWhiteNoiseSequence) {
  NoiseParams<3> plain = white_noise<3>(Eigen::Vector3d(1.0, 2.0, 3.0));
  NoiseParams<3> walking = plain;
  walking.bias_random_walk = Eigen::Vector3d(0.1, 0.1, 0.1);
  NoiseGenerator<3> a(plain, 0.01, 9, 1);
  NoiseGenerator<3> b(walking, 0.01, 9, 1);
  for (int k = 0; k < 1000; ++k) {
    const Eigen::Vector3d bias_b = b.bias();
    const Eigen::Vector3d white_a = a.draw();
    const Eigen::Vector3d white_b = b.draw() - bias_b;  // exact up to the rounding of the sum
    ASSERT_LT((white_a - white_b).cwiseAbs().maxCoeff(), 1e-12) << k;
  }
}

// e^T E^-1 e.
template <int N>
double normalized_squared(const Eigen::Matrix<double, N, N>& e_shape,
                          const Eigen::Matrix<double, N, 1>& e) {
  return e.dot(Eigen::LLT<Eigen::Matrix<double, N, N>>(e_shape).solve(e));
}

TEST(SensorSuite, BoundedNoiseStaysInsideItsEllipsoidAndReachesItsBoundary) {
  SensorSuiteParams p;
  const Eigen::Vector3d sigma(0.01, 0.02, 0.03);
  p.gyro.noise = white_noise<3>(sigma);
  p.gyro.noise.bounded = true;
  SensorSuite suite(p, kDt, 13);
  const Eigen::Matrix3d bound = suite.error_bounds().gyro;
  EXPECT_TRUE(bound.isApprox(Eigen::Matrix3d((5.0 * sigma.array().square()).matrix().asDiagonal())));
  const State x = cruise_state();
  const Eigen::Vector3d truth(x(aircraft::kP), x(aircraft::kQ), x(aircraft::kR));
  constexpr int kN = 100000;
  double max_norm = 0.0;
  std::vector<Eigen::Vector3d> err;
  err.reserve(kN);
  for (const SensorSample& s : run(suite, kN, x)) {
    const Eigen::Vector3d e = s.gyro_radps - truth;
    err.push_back(e);
    const double n = std::sqrt(normalized_squared<3>(bound, e));
    ASSERT_LE(n, 1.0);
    max_norm = std::max(max_norm, n);
  }
  EXPECT_GT(max_norm, 0.99);
  // The default bound (N + 2) diag(sigma^2) keeps the Gaussian mode's covariance.
  for (int i = 0; i < 3; ++i) {
    double mean = 0.0, sd = 0.0;
    mean_and_sigma(err, i, &mean, &sd);
    EXPECT_NEAR(mean, 0.0, 5.0 * sigma(i) / std::sqrt(kN));
    EXPECT_NEAR(sd / sigma(i), 1.0, 0.015);
  }
}

TEST(SensorSuite, BoundedNoiseWithCorrelatedBoundAndBiasStaysInsideTheStatedBound) {
  SensorSuiteParams p;
  p.gps.rate_hz = 100.0;
  p.gps.position.bounded = true;
  Eigen::Matrix3d a;
  a << 2.0, 0.5, 0.0,  //
      0.3, 1.5, 0.2,   //
      -0.4, 0.1, 3.0;
  p.gps.position.bound = a * a.transpose();  // correlated axes
  p.gps.position.bias = Eigen::Vector3d(1.0, -0.5, 2.0);
  p.baro.rate_hz = 100.0;
  p.baro.noise.bounded = true;
  p.baro.noise.bias(0) = 0.7;  // 1-D: the bound (sqrt(3) sigma + |b|)^2 is tight
  SensorSuite suite(p, kDt, 17);
  const SensorErrorBounds& b = suite.error_bounds();
  EXPECT_NEAR(std::sqrt(b.baro(0, 0)), std::sqrt(3.0) * 1.0 + 0.7, 1e-12);
  const State x = cruise_state();
  const Eigen::Vector3d pos(x(aircraft::kX), x(aircraft::kY), x(aircraft::kH));
  double max_gps = 0.0, max_baro = 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  constexpr int kN = 100000;
  for (const SensorSample& s : run(suite, kN, x)) {
    const Eigen::Vector3d e = s.gps_position_m - pos;
    mean += e / kN;
    const double n = std::sqrt(normalized_squared<3>(b.gps_position, e));
    ASSERT_LE(n, 1.0);
    max_gps = std::max(max_gps, n);
    const Eigen::Matrix<double, 1, 1> eb(s.baro_altitude_m - x(aircraft::kH));
    const double nb = std::sqrt(normalized_squared<1>(b.baro, eb));
    ASSERT_LE(nb, 1.0);
    max_baro = std::max(max_baro, nb);
  }
  EXPECT_GT(max_gps, 0.9);
  EXPECT_GT(max_baro, 0.999);
  EXPECT_LT((mean - p.gps.position.bias).norm(), 0.05);
}

TEST(Noise, TotalErrorBoundContainsTheShiftedNoiseEllipsoid) {
  // Oracle: the boundary of {b + L z : |z| = 1} must lie inside E, for many bias directions.
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;  // test-only randomness: any algorithm is fine here
  for (int trial = 0; trial < 200; ++trial) {
    NoiseParams<3> p;
    Eigen::Matrix3d a;
    for (int i = 0; i < 9; ++i) a(i) = normal(rng);
    p.bound = a * a.transpose() + 0.1 * Eigen::Matrix3d::Identity();
    p.bias = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * (trial % 4);
    p.bounded = true;
    const Eigen::Matrix3d e = total_error_bound(p);
    const Eigen::Matrix3d l = Eigen::LLT<Eigen::Matrix3d>(p.bound).matrixL();
    double max_n = 0.0;
    for (int k = 0; k < 2000; ++k) {
      Eigen::Vector3d z(normal(rng), normal(rng), normal(rng));
      z.normalize();
      const double n = normalized_squared<3>(e, Eigen::Vector3d(p.bias + l * z));
      ASSERT_LE(n, 1.0 + 1e-12) << trial;
      max_n = std::max(max_n, n);
    }
    EXPECT_GT(max_n, 0.9) << trial;  // and it touches the set (least volume)
  }
}

TEST(Noise, TotalErrorBoundHasTheLeastVolumeOfTheMinkowskiFamily) {
  // Oracle: a brute-force search over c of det((1 + 1/c) E_w + (1 + c) b b^T).
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 50; ++trial) {
    NoiseParams<3> p;
    Eigen::Matrix3d a;
    for (int i = 0; i < 9; ++i) a(i) = normal(rng);
    p.bound = a * a.transpose() + 0.1 * Eigen::Matrix3d::Identity();
    p.bias = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * (0.2 + trial % 5);
    const double det = total_error_bound(p).determinant();
    double best = std::numeric_limits<double>::infinity();
    for (double log_c = -8.0; log_c <= 8.0; log_c += 1e-3) {
      const double c = std::exp(log_c);
      const Eigen::Matrix3d e = (1.0 + 1.0 / c) * p.bound + (1.0 + c) * p.bias * p.bias.transpose();
      best = std::min(best, e.determinant());
    }
    EXPECT_LE(det, best * (1.0 + 1e-9)) << trial;
    EXPECT_GT(det, best * (1.0 - 1e-5)) << trial;  // the grid's own resolution
  }
}

TEST(Noise, SensorErrorBoundsMatchTheSuiteAndAreZeroInGaussianMode) {
  SensorSuiteParams p;
  p.accel.noise.bounded = true;
  const SensorErrorBounds b = sensor_error_bounds(p);
  SensorSuite suite(p, kDt, 1);
  EXPECT_EQ(b.accel, suite.error_bounds().accel);
  EXPECT_TRUE(b.accel.isApprox(5.0 * 0.05 * 0.05 * Eigen::Matrix3d::Identity()));
  EXPECT_TRUE(b.gyro.isZero(0.0));
  EXPECT_TRUE(b.gps_position.isZero(0.0));
  EXPECT_TRUE(b.attitude.isZero(0.0));
  p.attitude.noise.bounded = true;
  const double roll = 0.5 * std::numbers::pi / 180.0;
  EXPECT_NEAR(sensor_error_bounds(p).attitude(0, 0), 5.0 * roll * roll, 1e-18);
}

TEST(NoiseRng, EngineIsTheStandardMt19937_64) {
  // [rand.predef]: the 10000th output of a default-constructed mt19937_64 is 9981545732273789042.
  NoiseRng rng(5489u);  // the engine's default seed
  for (int i = 0; i < 9999; ++i) rng.engine()();
  EXPECT_EQ(rng.engine()(), 9981545732273789042ULL);
}

TEST(NoiseRng, UniformsAreInTheirIntervalsAndNormalsAreStandard) {
  NoiseRng rng(42);
  double s = 0.0, s2 = 0.0, s4 = 0.0;
  constexpr int kN = 200000;
  for (int i = 0; i < kN; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    const double v = rng.uniform_positive();
    ASSERT_GT(v, 0.0);
    ASSERT_LE(v, 1.0);
    const double z = rng.normal();
    s += z;
    s2 += z * z;
    s4 += z * z * z * z;
  }
  EXPECT_NEAR(s / kN, 0.0, 0.01);
  EXPECT_NEAR(s2 / kN, 1.0, 0.01);
  EXPECT_NEAR(s4 / kN, 3.0, 0.06);  // Gaussian kurtosis
}

TEST(SensorSuite, SameSeedIsBitIdenticalAndDifferentSeedsDiffer) {
  SensorSuiteParams p;
  p.gyro.noise.bias_random_walk = Eigen::Vector3d::Constant(0.001);
  p.accel.noise.bounded = true;
  SensorSuite a(p, kDt, 2024);
  SensorSuite b(p, kDt, 2024);
  SensorSuite c(p, kDt, 2025);
  const std::vector<SensorSample> sa = run(a, 500);
  const std::vector<SensorSample> sb = run(b, 500);
  const std::vector<SensorSample> sc = run(c, 500);
  int differ = 0;
  for (std::size_t k = 0; k < sa.size(); ++k) {
    ASSERT_EQ(sa[k].gyro_radps, sb[k].gyro_radps);
    ASSERT_EQ(sa[k].accel_mps2, sb[k].accel_mps2);
    ASSERT_EQ(sa[k].airspeed_mps, sb[k].airspeed_mps);
    ASSERT_EQ(sa[k].alpha_rad, sb[k].alpha_rad);
    ASSERT_EQ(sa[k].beta_rad, sb[k].beta_rad);
    ASSERT_EQ(sa[k].baro_altitude_m, sb[k].baro_altitude_m);
    ASSERT_EQ(sa[k].gps_position_m, sb[k].gps_position_m);
    ASSERT_EQ(sa[k].gps_velocity_mps, sb[k].gps_velocity_mps);
    differ += sa[k].gyro_radps != sc[k].gyro_radps;
    differ += sa[k].gps_position_m != sc[k].gps_position_m;
  }
  EXPECT_GT(differ, 500);  // every gyro sample and the GPS samples
}

TEST(SensorSuite, GpsNoiseSettingsDoNotChangeTheGyroNoiseSequence) {
  SensorSuiteParams quiet_gps;
  quiet_gps.gps.position = NoiseParams<3>{};
  quiet_gps.gps.velocity = NoiseParams<3>{};
  SensorSuiteParams noisy_gps;
  noisy_gps.gps.rate_hz = 100.0;
  noisy_gps.gps.position.sigma *= 10.0;
  noisy_gps.gps.velocity.bounded = true;
  noisy_gps.gps.latency_s = 0.2;
  SensorSuiteParams no_gps;
  no_gps.gps.enabled = false;
  no_gps.baro.enabled = false;
  SensorSuite a(quiet_gps, kDt, 77);
  SensorSuite b(noisy_gps, kDt, 77);
  SensorSuite c(no_gps, kDt, 77);
  const std::vector<SensorSample> sa = run(a, 1000);
  const std::vector<SensorSample> sb = run(b, 1000);
  const std::vector<SensorSample> sc = run(c, 1000);
  for (std::size_t k = 0; k < sa.size(); ++k) {
    ASSERT_EQ(sa[k].gyro_radps, sb[k].gyro_radps) << k;
    ASSERT_EQ(sa[k].gyro_radps, sc[k].gyro_radps) << k;
    ASSERT_EQ(sa[k].accel_mps2, sc[k].accel_mps2) << k;
    ASSERT_EQ(sa[k].alpha_rad, sc[k].alpha_rad) << k;
  }
}

// Expects `fn` to throw std::invalid_argument whose message contains `text`.
template <typename Fn>
void expect_invalid(Fn fn, const std::string& text) {
  try {
    fn();
    ADD_FAILURE() << "no exception; expected one mentioning " << text;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(SensorSuite, InvalidParametersThrowNamingTheField) {
  const auto build = [](const SensorSuiteParams& p, double dt = kDt) {
    return [p, dt] { SensorSuite s(p, dt, 1); };
  };
  SensorSuiteParams p;
  p.gps.rate_hz = 3.0;  // 100 / 3 is not whole
  expect_invalid(build(p), "SensorSuiteParams.gps.rate_hz = 3");
  p = {};
  p.gyro.rate_hz = 200.0;  // faster than the simulation
  expect_invalid(build(p), "SensorSuiteParams.gyro.rate_hz = 200");
  p = {};
  p.accel.rate_hz = 0.0;
  expect_invalid(build(p), "SensorSuiteParams.accel.rate_hz");
  p = {};
  p.baro.latency_s = -0.1;
  expect_invalid(build(p), "SensorSuiteParams.baro.latency_s");
  p = {};
  p.air_data.latency_s = 11.0;
  expect_invalid(build(p), "SensorSuiteParams.air_data.latency_s");
  p = {};
  p.attitude.rate_hz = 30.0;
  expect_invalid(build(p), "SensorSuiteParams.attitude.rate_hz = 30");
  p = {};
  p.attitude.noise.sigma(2) = -1.0;
  expect_invalid(build(p), "SensorSuiteParams.attitude.noise.sigma");
  p = {};
  p.air_data.noise.sigma(1) = -1.0;
  expect_invalid(build(p), "SensorSuiteParams.air_data.noise.sigma");
  p = {};
  p.gps.velocity.bias(2) = std::nan("");
  expect_invalid(build(p), "SensorSuiteParams.gps.velocity.bias");
  p = {};
  p.gyro.noise.bounded = true;
  p.gyro.noise.bias_random_walk(0) = 0.01;
  expect_invalid(build(p), "SensorSuiteParams.gyro.noise.bias_random_walk");
  p = {};
  p.gps.position.bounded = true;
  p.gps.position.bound = Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal();
  expect_invalid(build(p), "SensorSuiteParams.gps.position.bound");
  p = {};
  p.gps.position.bounded = true;
  p.gps.position.sigma(2) = 0.0;  // the default bound would be singular
  expect_invalid(build(p), "SensorSuiteParams.gps.position.sigma");
  expect_invalid(build(SensorSuiteParams{}, 0.0), "dt_s");
  // The same parameters at 50 Hz: the 100 Hz defaults cannot be scheduled.
  expect_invalid(build(SensorSuiteParams{}, 0.02), "SensorSuiteParams.gyro.rate_hz = 100");
  EXPECT_NO_THROW(SensorSuite(SensorSuiteParams{}, kDt, 1));
}

}  // namespace
}  // namespace ocp::sim
