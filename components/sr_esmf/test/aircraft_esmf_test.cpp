// The aircraft adapter: configuration errors, the measurement layout, the measurement bound, and
// the guarantee over a simulated manoeuvring flight driven by sim/aircraft and sim/sensors (no
// DDS) with bounded disturbances and bounded sensor noise.
//
// The flight test's length and number of seeds can be raised from the environment:
//   OCP_ESMF_FLIGHT_SEEDS (default 3), OCP_ESMF_FLIGHT_SECONDS (default 40),
//   OCP_ESMF_FLIGHT_SCALE (default 1: the default sensor suite in bounded mode; sensor bounds,
//   disturbance and initial set scaled together), OCP_ESMF_FLIGHT_SENSOR_SCALE and
//   OCP_ESMF_FLIGHT_DISTURBANCE_SCALE (further factors on the sensors or the disturbance alone),
//   OCP_ESMF_POSITION_WEIGHT (state_weights on x, y, h; default 1)
// e.g. the 50 seeds of 3 minutes: OCP_ESMF_FLIGHT_SEEDS=50 OCP_ESMF_FLIGHT_SECONDS=180.
#include "aircraft_esmf_model.hpp"
#include "aircraft_set_estimator.hpp"
#include "sr_esmf.hpp"

#include "test_models.hpp"

#include "sim/aircraft/trim.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <numbers>

namespace ocp::esmf {
namespace {

using namespace ocp::aircraft;

constexpr std::uint32_t kAllSensors = sim::kSensorGyro | sim::kSensorAccel |
                                      sim::kSensorAirData | sim::kSensorBaro | sim::kSensorGps |
                                      sim::kSensorAttitude;

AircraftEsmfConfig bounded_config() {
  AircraftEsmfConfig c;
  c.sensor_bounds = default_bounded_sensor_errors();
  return c;
}

std::string config_error(const AircraftEsmfConfig& c) {
  try {
    validate_aircraft_esmf_config(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(AircraftEsmfModel, ConfigurationErrorsNameTheField) {
  AircraftEsmfConfig c = bounded_config();
  EXPECT_EQ(config_error(c), "");
  c.rk4_substeps = 0;
  EXPECT_EQ(config_error(c), "AircraftEsmfConfig.rk4_substeps = 0: expected 1 to 1000");
  c = bounded_config();
  c.disturbance.body_rate_radps2 = -1.0;
  EXPECT_EQ(config_error(c),
            "AircraftEsmfConfig.disturbance.body_rate_radps2 = -1: expected a finite value >= 0");
  c = bounded_config();
  c.sensor_bounds.gyro(0, 0) = -1.0;
  EXPECT_NE(config_error(c).find("sensor_bounds.gyro"), std::string::npos);
  c = bounded_config();
  c.params.mass_kg = 0.0;
  EXPECT_NE(config_error(c).find("AircraftEsmfConfig.params"), std::string::npos);
  EXPECT_THROW(AircraftEsmfModel{c}, std::invalid_argument);
}

sim::SensorSample full_sample() {
  sim::SensorSample s;
  s.valid_mask = kAllSensors;
  s.gyro_radps << 0.1, 0.2, 0.3;
  s.accel_mps2 << 1.0, 2.0, 3.0;
  s.airspeed_mps = 25.0;
  s.alpha_rad = 0.05;
  s.beta_rad = -0.01;
  s.baro_altitude_m = 100.0;
  s.gps_position_m << 10.0, 20.0, 101.0;
  s.gps_velocity_mps << 24.0, 1.0, 0.5;
  s.attitude_rad << 0.1, 0.05, 3.0;
  return s;
}

TEST(AircraftEsmfModel, MeasurementTakesTheSensorsThatSampledAndHaveABound) {
  const AircraftEsmfModel model(bounded_config());
  EXPECT_EQ(model.usable_mask(), kAllSensors);
  sim::SensorSample s = full_sample();
  s.valid_mask = sim::kSensorGyro | sim::kSensorBaro | sim::kSensorGps;
  const AircraftMeasurement y = model.measurement(s);
  EXPECT_EQ(y.mask, s.valid_mask);
  EXPECT_EQ(y.rows, sim::measurement_row_indices(s.valid_mask));
  EXPECT_EQ(y.values, sim::select_measurement(s, s.valid_mask));
  ASSERT_EQ(y.values.size(), 10);
  EXPECT_EQ(y.values(3), 100.0);  // baro after the three gyro rows
  // A sensor without a bound (Gaussian mode) is not used.
  AircraftEsmfConfig c = bounded_config();
  c.sensor_bounds.accel.setZero();
  const AircraftEsmfModel partial(c);
  EXPECT_EQ(partial.usable_mask(), kAllSensors & ~sim::kSensorAccel);
  EXPECT_EQ(partial.measurement(full_sample()).values.size(), 16);
  // A GPS fix valid at another time (latency) is not the state at the report's time: left out.
  s = full_sample();
  s.time_s = 10.0;
  s.gps_time_s = 9.9;
  EXPECT_EQ(model.measurement(s).mask, kAllSensors & ~sim::kSensorGps);
  s.gps_time_s = 10.0;
  EXPECT_EQ(model.measurement(s).mask, kAllSensors);
}

TEST(AircraftEsmfModel, AttitudeRowsFollowTheSpfRowsWithTheHeadingUnwrappedNearTheSet) {
  const AircraftEsmfModel model(bounded_config());
  sim::SensorSample s = full_sample();
  const AircraftMeasurement y = model.measurement(s);
  ASSERT_EQ(y.values.size(), kNumAircraftMeasurementRows);
  EXPECT_EQ(y.rows.back(), kRowAttitudeHeading);
  EXPECT_EQ(y.values(16), 0.1);  // roll
  EXPECT_EQ(y.values(17), 0.05);
  EXPECT_EQ(y.values(18), 3.0);  // reference 0: already nearest
  // The set's centre has turned past +pi (psi = 3.4): a reported -2.9 is 2 pi - 2.9 away from
  // -2.9 + 2 pi = 3.38, the nearest.
  s.attitude_rad(2) = -2.9;
  EXPECT_NEAR(model.measurement(s, 0xffffffffu, 3.4).values(18), -2.9 + 2.0 * std::numbers::pi, 1e-15);
  // Several turns: psi = -13 (two turns left) and a reading of 0.1 rad.
  s.attitude_rad(2) = 0.1;
  EXPECT_NEAR(model.measurement(s, 0xffffffffu, -12.5).values(18), 0.1 - 4.0 * std::numbers::pi, 1e-12);
  // h: the state's phi, theta, psi (not wrapped).
  StateVector<double> x = trim(AircraftParams{}, TrimRequest{}).state;
  x(kPsi) = 7.0;
  const Eigen::VectorXd h = model.h(x, AircraftInput{}, y);
  EXPECT_EQ(h(16), x(kPhi));
  EXPECT_EQ(h(17), x(kTheta));
  EXPECT_EQ(h(18), 7.0);
}

TEST(AircraftEsmfModel, MeasurementIsTheSimulatorsIdealMeasurement) {
  const AircraftEsmfModel model(bounded_config());
  const TrimResult t = trim(AircraftParams{}, TrimRequest{});
  const AircraftMeasurement y = model.measurement(full_sample());
  const Eigen::VectorXd h = model.h(t.state, t.input, y);
  const auto m = sim::ideal_measurements(t.state, t.input, Eigen::Vector3d::Zero().eval(),
                                         AircraftParams{});
  ASSERT_EQ(h.size(), kNumAircraftMeasurementRows);
  EXPECT_EQ(h.segment<3>(sim::kRowAccelX), m.accel_mps2);
  EXPECT_EQ(h.segment<3>(sim::kRowGpsVelNorth), m.gps_velocity_mps);
  EXPECT_EQ(h(sim::kRowBaro), m.baro_altitude_m);
}

TEST(AircraftEsmfModel, PerSubstepInputsIntegrateExactlyWhatThePlantApplied) {
  // The plant's five 0.01 s RK4 steps with the aileron moving at its rate limit; f with the
  // per-substep inputs is the same computation, f with their mean is not.
  AircraftEsmfConfig c = bounded_config();
  c.rk4_substeps = 5;
  const AircraftEsmfModel model(c);
  const TrimResult t = trim(AircraftParams{}, TrimRequest{});
  AircraftInput u;
  StateVector<double> truth = t.state;
  InputVector<double> mean = InputVector<double>::Zero();
  for (int i = 0; i < 5; ++i) {
    InputVector<double> ui = t.input;
    ui(kAileron) += 0.035 * (i + 1);  // 3.5 rad/s
    u.substeps.push_back(ui);
    mean += ui / 5.0;
    truth = rk4_step(truth, ui, Eigen::Vector3d::Zero().eval(), AircraftParams{}, 0.01);
  }
  u.u = u.substeps.back();
  EXPECT_EQ(model.f(t.state, u, 0.05), truth);
  const StateVector<double> held = model.f(t.state, AircraftInput(mean), 0.05);
  EXPECT_GT(std::abs(held(kPhi) - truth(kPhi)), 1e-5);
  // Another count: one RK4 step per entry, of dt / count (here the plant at 80 Hz).
  AircraftInput four;
  StateVector<double> truth4 = t.state;
  for (int i = 0; i < 4; ++i) {
    four.substeps.push_back(u.substeps[static_cast<std::size_t>(i)]);
    truth4 = rk4_step(truth4, four.substeps.back(), Eigen::Vector3d::Zero().eval(), AircraftParams{}, 0.0125);
  }
  EXPECT_EQ(model.f(t.state, four, 0.05), truth4);
}

TEST(AircraftEsmfModel, ProductMeasurementBoundHoldsEveryStackOfSensorErrors) {
  // Each sensor's error in its own ellipsoid (boundary points included): the stacked error lies
  // in the combined bound of measurement_bound_sqrt().
  const AircraftEsmfModel model(bounded_config());
  const AircraftMeasurement y = model.measurement(full_sample());
  const Eigen::MatrixXd l = lower_triangular_sqrt(model.measurement_bound_sqrt(y));
  const sim::SensorErrorBounds b = default_bounded_sensor_errors();
  const Eigen::Matrix3d blocks[] = {b.gyro,         b.accel,        b.air_data,
                                    b.gps_position, b.gps_velocity, b.attitude};
  sim::NoiseRng rng(5);
  for (int k = 0; k < 2000; ++k) {
    Eigen::VectorXd e(kNumAircraftMeasurementRows);
    const auto draw3 = [&](const Eigen::Matrix3d& m) {
      return test::sample_in_ellipsoid<3>(rng, Eigen::Matrix3d(m.llt().matrixL()), 1.0);
    };
    e.segment<3>(0) = draw3(blocks[0]);
    e.segment<3>(3) = draw3(blocks[1]);
    e.segment<3>(6) = draw3(blocks[2]);
    e(9) = (rng.uniform() < 0.5 ? -1.0 : 1.0) * std::sqrt(b.baro(0, 0)) * sim::kBoundedRadius;
    e.segment<3>(10) = draw3(blocks[3]);
    e.segment<3>(13) = draw3(blocks[4]);
    e.segment<3>(16) = draw3(blocks[5]);
    EXPECT_LE(l.triangularView<Eigen::Lower>().solve(e).squaredNorm(), 1.0 + 1e-9);
  }
}

// --- Guarantee over a manoeuvring flight ----------------------------------------------------

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::max(1, std::atoi(v)) : fallback;
}

double env_double(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::atof(v) : fallback;
}

// A simple autopilot on the truth (the filter is told the inputs, not how they were made): bank
// to a schedule of turns, hold altitude through pitch, hold airspeed through thrust.
struct Autopilot {
  InputVector<double> trim_input;
  double trim_theta = 0.0;
  double altitude = 100.0;

  static double bank_command(double t) {
    const double deg = 3.14159265358979323846 / 180.0;
    const double cycle = std::fmod(t, 60.0);
    if (cycle < 5.0) return 0.0;
    if (cycle < 20.0) return 30.0 * deg;
    if (cycle < 35.0) return -30.0 * deg;
    if (cycle < 45.0) return 0.0;
    return 20.0 * deg;
  }

  InputVector<double> operator()(double t, const StateVector<double>& x) const {
    InputVector<double> u = trim_input;
    const double phi_cmd = bank_command(t);
    u(kAileron) = std::clamp(0.6 * (phi_cmd - x(kPhi)) - 0.15 * x(kP), -0.3, 0.3);
    const double theta_cmd = trim_theta + std::clamp(0.01 * (altitude - x(kH)), -0.1, 0.1) +
                             0.05 * std::abs(x(kPhi));
    u(kElevator) = std::clamp(trim_input(kElevator) + 0.8 * (theta_cmd - x(kTheta)) - 0.15 * x(kQ),
                              -0.3, 0.3);
    u(kThrust) = std::clamp(trim_input(kThrust) + 3.0 * (25.0 - x(kV)), 0.0, 30.0);
    u(kRudder) = std::clamp(0.3 * x(kBeta) - 0.2 * x(kR), -0.2, 0.2);
    return u;
  }
};

struct FlightSetup {
  double seconds = 40.0;
  // Scales the sensor noise bounds, the process disturbance bound and the initial set of the
  // default configuration together (1: the default sensor suite in bounded mode).
  double scale = 1.0;
  // Separate factors on top of `scale` (1: as `scale`).
  double sensor_scale = 1.0;
  double disturbance_scale = 1.0;
  // The flight computer's attitude solution (sim kSensorAttitude) among the measurements.
  bool attitude = true;
  SrEsmfOptions options;
};

struct FlightStats {
  int checks = 0;
  int inside = 0;
  int inside_before_first_failure = 0;
  int checks_before_first_failure = 0;
  int not_ok = 0;
  int averaged = 0;
  Eigen::Vector3d position_axes = Eigen::Vector3d::Zero();  // mean semi-axes, largest first
  Eigen::Vector3d attitude_axes = Eigen::Vector3d::Zero();
  Eigen::Vector3d final_attitude_axes = Eigen::Vector3d::Zero();
  double max_abs_phi = 0.0;
};

// The truth is sim/aircraft's model stepped by RK4 at 100 Hz with the inputs held over each
// 0.05 s filter step, plus a bounded disturbance per filter step (eq. 7), observed by
// sim::SensorSuite in bounded mode (eq. 8); the filter's f is the same five RK4 steps, its bounds
// the suite's own (sensor_error_bounds) and the disturbance bound.
FlightStats fly(std::uint64_t seed, const FlightSetup& setup) {
  constexpr double kSimDt = 0.01;  // the simulator's RK4 step
  constexpr int kSubsteps = 5;     // filter at 20 Hz, as in the pop-up missions
  constexpr double kFilterDt = kSimDt * kSubsteps;
  const AircraftParams params;
  TrimRequest request;
  request.altitude_m = 100.0;
  const TrimResult trimmed = trim(params, request);
  const Autopilot autopilot{trimmed.input, trimmed.state(kTheta), 100.0};

  sim::SensorSuiteParams sensor_params = bounded_sensor_suite_params();
  sensor_params.gyro.noise.sigma *= setup.scale * setup.sensor_scale;
  sensor_params.accel.noise.sigma *= setup.scale * setup.sensor_scale;
  sensor_params.air_data.noise.sigma *= setup.scale * setup.sensor_scale;
  sensor_params.baro.noise.sigma *= setup.scale * setup.sensor_scale;
  sensor_params.gps.position.sigma *= setup.scale * setup.sensor_scale;
  sensor_params.gps.velocity.sigma *= setup.scale * setup.sensor_scale;
  sensor_params.attitude.noise.sigma *= setup.scale * setup.sensor_scale;
  sensor_params.attitude.enabled = setup.attitude;
  AircraftEsmfConfig config;
  config.sensor_bounds = sim::sensor_error_bounds(sensor_params);
  config.rk4_substeps = kSubsteps;
  AircraftDisturbanceBound& d = config.disturbance;
  d.airspeed_mps2 *= setup.scale * setup.disturbance_scale;
  d.flow_angle_radps *= setup.scale * setup.disturbance_scale;
  d.body_rate_radps2 *= setup.scale * setup.disturbance_scale;
  d.attitude_radps *= setup.scale * setup.disturbance_scale;
  d.position_mps *= setup.scale * setup.disturbance_scale;
  const AircraftEsmfModel model(config);
  sim::SensorSuite sensors(sensor_params, kSimDt, seed);
  sim::NoiseRng rng(sim::stream_seed(seed, 1000));
  const Eigen::Matrix<double, 12, 12> q = model.process_bound_sqrt(kFilterDt);

  Eigen::Matrix<double, 12, 1> s0;
  s0 << 1.0, 0.03, 0.05, 0.05, 0.05, 0.05, 0.05, 0.1, 0.03, 5.0, 5.0, 5.0;
  s0 *= setup.scale;
  const Eigen::Matrix<double, 12, 12> l0 = s0.asDiagonal();
  StateVector<double> x = trimmed.state;
  SrEsmf filter(model, setup.options);
  filter.initialize(x - test::sample_in_ellipsoid<12>(rng, l0), l0);

  FlightStats st;
  bool failed = false;
  const auto check = [&] {
    const bool in = filter.ellipsoid().contains(x, 1e-9);
    ++st.checks;
    if (in) ++st.inside;
    if (!failed) {
      ++st.checks_before_first_failure;
      if (in) ++st.inside_before_first_failure;
    }
  };
  const Eigen::Vector3d calm = Eigen::Vector3d::Zero();
  const int steps = static_cast<int>(std::lround(setup.seconds / kFilterDt));
  std::int64_t tick = 0;
  for (int k = 0; k < steps; ++k) {
    const double t = k * kFilterDt;
    const InputVector<double> u = autopilot(t, x);
    // Update with the report of this tick (h at the surfaces now applied), then predict.
    const sim::SensorSample sample = sensors.step(tick * kSimDt, x, u, calm, params);
    ++tick;
    const Status s =
        filter.update(model.measurement(sample, 0xffffffffu, filter.center()(kPsi)), u);
    if (s.code != StatusCode::kOk) {
      ++st.not_ok;
      failed = true;
    }
    check();
    if (t >= 5.0) {
      const Ellipsoid<12> e = filter.ellipsoid();
      st.position_axes += projected_semi_axes(e, {kX, kY, kH}).head<3>();
      st.attitude_axes += projected_semi_axes(e, {kTheta, kPhi, kPsi}).head<3>();
      ++st.averaged;
    }
    if (!filter.predict(u, kFilterDt).ok()) {
      ++st.not_ok;
      failed = true;
    }
    // The truth: five RK4 steps with u held (the sensors sample at 100 Hz in between), then the
    // bounded disturbance of eq. 7.
    for (int i = 0; i < kSubsteps; ++i) {
      if (i > 0) {
        sensors.step(tick * kSimDt, x, u, calm, params);
        ++tick;
      }
      x = rk4_step(x, u, calm, params, kSimDt);
    }
    x += test::sample_in_ellipsoid<12>(rng, q);
    check();
    st.max_abs_phi = std::max(st.max_abs_phi, std::abs(x(kPhi)));
  }
  if (st.averaged > 0) {
    st.position_axes /= st.averaged;
    st.attitude_axes /= st.averaged;
  }
  st.final_attitude_axes = projected_semi_axes(filter.ellipsoid(), {kTheta, kPhi, kPsi}).head<3>();
  return st;
}

constexpr double kDeg = 57.29577951308232;

TEST(AircraftEsmf, GuaranteeOverAManoeuvringFlightWithBoundedNoise) {
  // The default sensor suite in bounded mode, the flight computer's attitude solution included
  // (without it: the next test). Turns of +-30 deg bank, altitude and airspeed hold.
  const int seeds = env_int("OCP_ESMF_FLIGHT_SEEDS", 3);
  FlightSetup setup;
  setup.seconds = env_int("OCP_ESMF_FLIGHT_SECONDS", 40);
  setup.scale = env_double("OCP_ESMF_FLIGHT_SCALE", 1.0);
  setup.sensor_scale = env_double("OCP_ESMF_FLIGHT_SENSOR_SCALE", 1.0);
  setup.disturbance_scale = env_double("OCP_ESMF_FLIGHT_DISTURBANCE_SCALE", 1.0);
  if (const double w = env_double("OCP_ESMF_POSITION_WEIGHT", 1.0); w != 1.0) {
    setup.options.state_weights = Eigen::VectorXd::Ones(12);
    setup.options.state_weights(kX) = setup.options.state_weights(kY) = w;
    setup.options.state_weights(kH) = w;
  }
  for (const ParameterChoice choice : {ParameterChoice::kTrace, ParameterChoice::kVolume}) {
    setup.options.parameter_choice = choice;
    int checks = 0;
    int inside = 0;
    int not_ok = 0;
    Eigen::Vector3d pos = Eigen::Vector3d::Zero();
    Eigen::Vector3d att = Eigen::Vector3d::Zero();
    double max_phi = 0.0;
    for (int seed = 1; seed <= seeds; ++seed) {
      const FlightStats st = fly(static_cast<std::uint64_t>(seed), setup);
      checks += st.checks;
      inside += st.inside;
      not_ok += st.not_ok;
      pos += st.position_axes / seeds;
      att += st.attitude_axes / seeds;
      max_phi = std::max(max_phi, st.max_abs_phi);
    }
    const char* name = choice == ParameterChoice::kTrace ? "trace" : "volume";
    EXPECT_EQ(inside, checks) << name;
    EXPECT_EQ(not_ok, 0) << name;
    std::printf(
        "[ flight ] scale %.2f, %s, %d seeds x %.0f s: inside %d/%d; mean semi-axes position "
        "%.2f %.2f %.2f m, attitude %.2f %.2f %.2f deg (max |phi| %.0f deg)\n",
        setup.scale, name, seeds, setup.seconds, inside, checks, pos(0), pos(1), pos(2),
        att(0) * kDeg, att(1) * kDeg, att(2) * kDeg, max_phi * kDeg);
    // Not a useless set (README.md "Measured": 29 / 18 m and 4.4 / 4.0 deg at the defaults).
    EXPECT_LT(pos(0), 40.0 * setup.scale) << name;
    EXPECT_LT(att(0) * kDeg, 6.0 * setup.scale) << name;
  }
}

TEST(AircraftEsmf, StateWeightsTradeAttitudeForPosition) {
  // Trace mode with position counted three times: a smaller position set, a larger attitude
  // set, the guarantee kept (measured over these 30 s: 29.4 -> 17.0 m, 4.5 -> 5.6 deg).
  FlightSetup setup;
  setup.seconds = 30.0;
  const FlightStats plain = fly(2, setup);
  setup.options.state_weights = Eigen::VectorXd::Ones(12);
  setup.options.state_weights(kX) = setup.options.state_weights(kY) = setup.options.state_weights(kH) = 3.0;
  const FlightStats weighted = fly(2, setup);
  std::printf("[ flight ] position weight 3: position %.1f -> %.1f m, attitude %.2f -> %.2f deg\n",
              plain.position_axes(0), weighted.position_axes(0), plain.attitude_axes(0) * kDeg,
              weighted.attitude_axes(0) * kDeg);
  EXPECT_EQ(weighted.inside, weighted.checks);
  EXPECT_EQ(weighted.not_ok, 0);
  EXPECT_LT(weighted.position_axes(0), 0.8 * plain.position_axes(0));
  EXPECT_GT(weighted.attitude_axes(0), plain.attitude_axes(0));
  // One weight per state, positive.
  SrEsmfOptions bad;
  bad.state_weights = Eigen::VectorXd::Ones(11);
  EXPECT_THROW((SrEsmf<AircraftEsmfModel>(AircraftEsmfModel(bounded_config()), bad)), std::invalid_argument);
  bad.state_weights = -Eigen::VectorXd::Ones(12);
  EXPECT_THROW(validate_options(bad), std::invalid_argument);
}

TEST(AircraftEsmf, WithoutTheAttitudeSolutionTheSetsGrowButAreNeverSilentlyWrong) {
  // Without the attitude rows, attitude is seen only through the GPS velocity at 4 Hz; at the
  // default suite's bounds the linearisation remainders of the accelerometer and GPS velocity
  // rows exceed those sensors' own bounds and the sets grow from step to step (README.md
  // "Limits"); the guarantee still holds at every step until a status says it no longer can
  // (the state box leaves the model's domain).
  FlightSetup setup;
  setup.seconds = 20.0;
  setup.scale = 1.0;
  setup.attitude = false;
  const FlightStats st = fly(1, setup);
  EXPECT_EQ(st.inside_before_first_failure, st.checks_before_first_failure);
  EXPECT_GT(st.checks_before_first_failure, 10);
  EXPECT_GT(st.not_ok, 0);  // the attitude rows are what keeps the default suite's sets bounded
  std::printf(
      "[ flight ] scale 1.00, no attitude, trace: inside %d/%d steps before the first failing status "
      "(%d failing), final attitude semi-axes %.1f %.1f %.1f deg\n",
      st.inside_before_first_failure, st.checks_before_first_failure, st.not_ok,
      st.final_attitude_axes(0) * kDeg, st.final_attitude_axes(1) * kDeg,
      st.final_attitude_axes(2) * kDeg);
}

TEST(AircraftEsmf, BoxOutsideTheModelsDomainIsAStatusAndTheSetIsKept) {
  const AircraftEsmfModel model(bounded_config());
  const TrimResult t = trim(AircraftParams{}, TrimRequest{});
  SrEsmf filter(model, SrEsmfOptions{});
  Eigen::Matrix<double, 12, 1> s = Eigen::Matrix<double, 12, 1>::Constant(0.01);
  s(kV) = 30.0;  // the box reaches V <= 0
  filter.initialize(t.state, s.asDiagonal());
  const PredictStatus st = filter.predict(t.input, 0.05);
  EXPECT_EQ(st.code, StatusCode::kRemainderNotFinite);
  EXPECT_EQ(filter.center(), t.state);
  EXPECT_EQ(filter.counters().remainder_failures, 1u);
}

// The horizontal position box (AircraftSetEstimator::position_box(), the position tube): over a
// turning flight observed by the bounded sensor suite, with the truth pushed by a disturbance
// inside eq. 9's bound (half of the steps on its boundary), every box holds the true north and
// east, none is wider than the set's own box, at a GPS fix none is wider than the fix's bound,
// and between fixes the box is several times tighter than the ellipsoid's projection (whose
// position directions grow by 1/(1 - rho) per update without a fix, B11).
TEST(AircraftSetEstimator, PositionBoxHoldsTheTruthAndIsTighterThanTheEllipsoidBetweenFixes) {
  constexpr double kSimDt = 0.01;
  constexpr int kSubsteps = 5;
  const AircraftParams params;
  TrimRequest request;
  request.altitude_m = 100.0;
  const TrimResult trimmed = trim(params, request);
  ASSERT_TRUE(trimmed.converged());
  const Autopilot autopilot{trimmed.input, trimmed.state(kTheta), 100.0};
  AircraftSetEstimatorConfig config;
  config.rk4_substeps = kSubsteps;
  const sim::SensorErrorBounds bounds = sim::sensor_error_bounds(config.sensors);
  const Eigen::Vector2d gps_half(std::sqrt(bounds.gps_position(0, 0)), std::sqrt(bounds.gps_position(1, 1)));
  const AircraftEsmfModel model(config.model_config());
  const Eigen::Matrix<double, 12, 12> q = model.process_bound_sqrt(kSimDt * kSubsteps);
  int reports = 0, boxes = 0, holding = 0, wider_than_set = 0, wider_than_fix = 0;
  std::int64_t breakdowns = 0;
  std::vector<double> ratio;  // between fixes: the set's largest horizontal half-width / the box's
  for (const std::uint64_t seed : {11u, 12u}) {
    AircraftSetEstimator est(config);
    sim::SensorSuite sensors(config.sensors, kSimDt, seed);
    sim::NoiseRng rng(sim::stream_seed(seed, 77));
    StateVector<double> x = trimmed.state;
    InputVector<double> u = trimmed.input;
    for (std::int64_t tick = 0; tick <= 6000; ++tick) {  // 60 s
      const std::int64_t stamp = tick * 10'000'000;
      const double t = tick * kSimDt;
      if (tick % kSubsteps == 0) u = autopilot(t, x);
      est.add_applied_input(stamp, u);
      const sim::SensorSample sample = sensors.step(t, x, u, Eigen::Vector3d::Zero().eval(), params);
      if (tick % kSubsteps == 0) {
        const SetStep step = est.step(stamp, sample);
        ASSERT_FALSE(step.invalid) << "t = " << t;
        ++reports;
        if (const std::optional<PositionBox>& box = est.position_box()) {
          ++boxes;
          holding += box->contains(Eigen::Vector2d(x(kX), x(kY)));
          const Eigen::Matrix<double, 12, 1> w = est.filter().level_set().half_widths();
          const Eigen::Vector2d set_half(w(kX), w(kY));
          wider_than_set += (box->half_width.array() > set_half.array() + 1e-9).any();
          if (sample.has(sim::kSensorGps)) {
            // (A breakdown's update is not kept, its fix not used: flagged, counted below.)
            if (!step.disjoint) wider_than_fix += (box->half_width.array() > gps_half.array() + 1e-9).any();
          } else if (t > 5.0) {
            ratio.push_back(set_half.maxCoeff() / box->half_width.maxCoeff());
          }
        }
      }
      x = rk4_step(x, u, Eigen::Vector3d::Zero().eval(), params, kSimDt);
      if ((tick + 1) % kSubsteps == 0) x += test::sample_in_ellipsoid<12>(rng, q);  // w_k of eq. 7
    }
    EXPECT_EQ(est.counts().position_box_resets, 0) << "seed " << seed;
    breakdowns += est.counts().disjoint_updates + est.counts().near_misses;
  }
  std::sort(ratio.begin(), ratio.end());
  ASSERT_FALSE(ratio.empty());
  std::printf("[ position box ] %d/%d boxes hold the truth (%d reports, %lld breakdowns); set / box half-width between fixes: median %.1f, least %.2f\n",
              holding, boxes, reports, static_cast<long long>(breakdowns), ratio[ratio.size() / 2], ratio.front());
  EXPECT_GE(boxes, reports - 2);  // every report but the first of each flight has one
  EXPECT_EQ(holding, boxes);
  EXPECT_EQ(wider_than_set, 0);
  EXPECT_EQ(wider_than_fix, 0);
  EXPECT_GT(ratio[ratio.size() / 2], 3.0);

  config.position_tube = false;
  AircraftSetEstimator off(config);
  sim::SensorSuite sensors(config.sensors, kSimDt, 11);
  off.step(0, sensors.step(0.0, trimmed.state, trimmed.input, Eigen::Vector3d::Zero().eval(), params));
  EXPECT_FALSE(off.position_box().has_value());
}

}  // namespace
}  // namespace ocp::esmf
