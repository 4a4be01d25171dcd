// The SeaScan sensor suite, simulated from the aircraft model's truth (paper, section "SeaScan
// UAV", Hardware: roll, pitch and yaw rate gyros; vertical, lateral and longitudinal
// accelerometers; pitot, alpha and beta air data; barometric altitude; a GPS receiver for
// position and velocity).
//
//   input   (t, x, u, wind, aircraft params) once per simulation step of dt   (x: eq. 32 order)
//   output  SensorSample: each sensor's latest measurement and valid_mask, the bits of the
//           sensors that produced a new sample in this report (kSensorGyro ... kSensorGps,
//           the same bits as idl/vehicle.idl's SensorReport)
//
// Each sensor has its own rate (an integer number of steps per sample), latency (a delay line:
// the value reported at t is the truth at t - latency, quantised to the step), white noise,
// constant and random-walk bias, or bounded noise inside a stated ellipsoid (noise.hpp); see
// sensor_schedule.hpp for the schedule and README.md for the parameter table.
//
// Measurement models (ideal_measurements(), templated so that estimators can reuse them):
//   gyro      = (p, q, r)                                 body axes [rad/s]
//   accel     = specific_force_body(x, u)                 body axes [m/s^2] (aero + thrust) / m
//   air data  = (V, alpha, beta)                          true airspeed [m/s], vanes [rad]
//   baro      = h                                         [m], up
//   GPS pos   = (x, y, h)                                 north, east, up [m]
//   GPS vel   = (v_N, v_E, -v_D), v = ground_velocity_ned(x, wind)   north, east, up [m/s]
//
// Determinism: one seed; each sensor draws from its own streams (SensorStream ids), so enabling,
// disabling or re-tuning one sensor never changes another's noise sequence.
#pragma once

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"
#include "sim/sensors/noise.hpp"
#include "sim/sensors/sensor_schedule.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <numbers>

namespace ocp::sim {

/// valid_mask bits (idl/vehicle.idl: kSensorGyro ... kSensorGps).
inline constexpr std::uint32_t kSensorGyro = 1;
inline constexpr std::uint32_t kSensorAccel = 2;
inline constexpr std::uint32_t kSensorAirData = 4;
inline constexpr std::uint32_t kSensorBaro = 8;
inline constexpr std::uint32_t kSensorGps = 16;
inline constexpr std::uint32_t kSensorAttitude = 32;

/// Indices of the attitude vector (roll, pitch, heading).
enum AttitudeIndex : int {
  kRoll = 0,     // phi [rad]
  kPitch = 1,    // theta [rad]
  kHeading = 2,  // psi [rad], reported wrapped to (-pi, pi]
};

/// Heading wrapped to (-pi, pi].
double wrap_heading(double psi_rad);

/// Indices of the air-data vector (V, alpha, beta).
enum AirDataIndex : int {
  kAirspeed = 0,   // true airspeed [m/s]
  kAlphaVane = 1,  // angle of attack [rad]
  kBetaVane = 2,   // sideslip [rad]
};

/// One N-axis sensor: schedule and noise.
template <int N>
struct SensorParams {
  bool enabled = true;     // false: never reports
  double rate_hz = 100.0;  // must divide the step rate 1/dt
  double latency_s = 0.0;  // quantised to the nearest step, <= 10 s
  NoiseParams<N> noise;    // units of the measurement

  SensorTiming timing() const { return SensorTiming{enabled, rate_hz, latency_s}; }
};

/// The GPS receiver: one schedule, position and velocity noise (north, east, up).
struct GpsParams {
  bool enabled = true;
  double rate_hz = 4.0;
  double latency_s = 0.0;
  NoiseParams<3> position = white_noise<3>(Eigen::Vector3d(1.5, 1.5, 3.0));  // [m]
  NoiseParams<3> velocity = white_noise<3>(Eigen::Vector3d(0.1, 0.1, 0.2));  // [m/s]

  SensorTiming timing() const { return SensorTiming{enabled, rate_hz, latency_s}; }
};

/// The whole suite. Defaults: README.md's table (and why).
struct SensorSuiteParams {
  // Body rates p, q, r [rad/s].
  SensorParams<3> gyro{true, 100.0, 0.0, white_noise<3>(Eigen::Vector3d::Constant(0.005))};
  // Body specific force [m/s^2].
  SensorParams<3> accel{true, 100.0, 0.0, white_noise<3>(Eigen::Vector3d::Constant(0.05))};
  // True airspeed [m/s], alpha and beta vanes [rad].
  SensorParams<3> air_data{true, 100.0, 0.0,
                           white_noise<3>(Eigen::Vector3d(0.3, 0.5 * std::numbers::pi / 180.0,
                                                          0.5 * std::numbers::pi / 180.0))};
  // Barometric altitude [m], up.
  SensorParams<1> baro{true, 20.0, 0.0, white_noise<1>(Eigen::Matrix<double, 1, 1>(1.0))};
  // GPS position [m] and velocity [m/s], north, east, up.
  GpsParams gps;
  // The flight computer's attitude solution (AHRS) as the payload receives it: roll, pitch,
  // heading [rad] (README.md).
  SensorParams<3> attitude{true, 20.0, 0.0,
                           white_noise<3>(Eigen::Vector3d(0.5 * std::numbers::pi / 180.0, 0.5 * std::numbers::pi / 180.0,
                                                          1.0 * std::numbers::pi / 180.0))};
};

/// Throws std::invalid_argument naming the field ("SensorSuiteParams.gps.rate_hz = 3: expected
/// the step rate 100 Hz divided by a whole number ...") when a value is invalid for steps of dt_s.
void validate_sensor_suite_params(const SensorSuiteParams& params, double dt_s);

/// Bounded-mode error ellipsoids {e : e^T E^-1 e <= 1}, one per measurement vector, including
/// the constant bias (total_error_bound()). A sensor in Gaussian mode has E = 0 (no bound).
struct SensorErrorBounds {
  Eigen::Matrix3d gyro = Eigen::Matrix3d::Zero();          // [rad/s]^2
  Eigen::Matrix3d accel = Eigen::Matrix3d::Zero();         // [m/s^2]^2
  Eigen::Matrix3d air_data = Eigen::Matrix3d::Zero();      // (V, alpha, beta)
  Eigen::Matrix<double, 1, 1> baro = Eigen::Matrix<double, 1, 1>::Zero();  // [m^2]
  Eigen::Matrix3d gps_position = Eigen::Matrix3d::Zero();  // [m^2], north, east, up
  Eigen::Matrix3d gps_velocity = Eigen::Matrix3d::Zero();  // [m/s]^2, north, east, up
  Eigen::Matrix3d attitude = Eigen::Matrix3d::Zero();      // [rad^2], roll, pitch, heading
};

/// The bounds the suite built from `params` will honour (for configuring an estimator without
/// building a suite). Validates the noise parameters (throws like validate_sensor_suite_params).
SensorErrorBounds sensor_error_bounds(const SensorSuiteParams& params);

/// Noise-free, undelayed measurements at (x, u, wind): the suite's measurement models, templated
/// on the scalar like the aircraft model (estimators evaluate them at sigma points, with AutoDiff
/// or with intervals).
template <typename T>
struct IdealMeasurements {
  aircraft::Vector3<T> gyro_radps;        // body p, q, r
  aircraft::Vector3<T> accel_mps2;        // body specific force
  aircraft::Vector3<T> air_data;          // V [m/s], alpha [rad], beta [rad] (AirDataIndex)
  T baro_altitude_m;                      // up
  aircraft::Vector3<T> gps_position_m;    // north, east, up
  aircraft::Vector3<T> gps_velocity_mps;  // north, east, up (ground velocity, wind included)
  aircraft::Vector3<T> attitude_rad;      // roll phi, pitch theta, heading psi (not wrapped)
};

template <typename T, typename P>
IdealMeasurements<T> ideal_measurements(const aircraft::StateVector<T>& x,
                                        const aircraft::InputVector<T>& u,
                                        const aircraft::Vector3<T>& wind_ned_mps,
                                        const aircraft::AircraftParamsT<P>& p) {
  using namespace ocp::aircraft;
  IdealMeasurements<T> m;
  m.gyro_radps << x(kP), x(kQ), x(kR);
  m.accel_mps2 = specific_force_body(x, u, p);
  m.air_data << x(kV), x(kAlpha), x(kBeta);
  m.baro_altitude_m = x(kH);
  m.gps_position_m << x(kX), x(kY), x(kH);
  const Vector3<T> v_ned = ground_velocity_ned(x, wind_ned_mps);
  m.gps_velocity_mps << v_ned(0), v_ned(1), -v_ned(2);
  m.attitude_rad << x(kPhi), x(kTheta), x(kPsi);
  return m;
}

/// One report. A field whose bit is clear in valid_mask holds that sensor's previous
/// measurement (NaN before its first).
struct SensorSample {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  double time_s = kNaN;              // time of this report (the t passed to step())
  std::uint32_t valid_mask = 0;      // kSensor* bits of the sensors sampled in this report
  Eigen::Vector3d gyro_radps = Eigen::Vector3d::Constant(kNaN);   // body p, q, r
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Constant(kNaN);   // body specific force
  double airspeed_mps = kNaN;        // true airspeed
  double alpha_rad = kNaN;           // angle-of-attack vane
  double beta_rad = kNaN;            // sideslip vane
  double baro_altitude_m = kNaN;     // up
  Eigen::Vector3d gps_position_m = Eigen::Vector3d::Constant(kNaN);    // north, east, up
  Eigen::Vector3d gps_velocity_mps = Eigen::Vector3d::Constant(kNaN);  // north, east, up
  double gps_time_s = kNaN;          // time of validity of the GPS fix (report time - latency)
  Eigen::Vector3d attitude_rad = Eigen::Vector3d::Constant(kNaN);  // roll, pitch, heading

  bool has(std::uint32_t bit) const { return (valid_mask & bit) != 0; }
};

/// The suite. Construction validates (throws std::invalid_argument naming the field); step()
/// never throws.
class SensorSuite {
 public:
  /// `dt_s`: the simulation step (step() is called once per step); `seed`: all noise streams.
  SensorSuite(const SensorSuiteParams& params, double dt_s, std::uint64_t seed);

  /// One simulation step at time t_s with the truth (x, u, wind). Call exactly once per step, in
  /// order: the schedule counts calls (ticks), t_s only stamps the report. A t_s that is not the
  /// previous one + dt is counted in time_step_mismatches() and otherwise ignored.
  SensorSample step(double t_s, const aircraft::StateVector<double>& x,
                    const aircraft::InputVector<double>& u, const Eigen::Vector3d& wind_ned_mps,
                    const aircraft::AircraftParams& p);

  const SensorSuiteParams& params() const { return params_; }
  double dt_s() const { return dt_s_; }
  /// Steps taken so far.
  std::int64_t ticks() const { return tick_; }
  /// Steps whose t_s differed from the previous t_s + dt (by more than 1e-6 dt).
  std::uint64_t time_step_mismatches() const { return time_step_mismatches_; }
  /// Bounded-mode error ellipsoids (zero for Gaussian-mode sensors).
  const SensorErrorBounds& error_bounds() const { return bounds_; }
  /// Steps per sample and steps of latency of each sensor, as quantised.
  const SampleSchedule& gyro_schedule() const { return gyro_.schedule; }
  const SampleSchedule& accel_schedule() const { return accel_.schedule; }
  const SampleSchedule& air_data_schedule() const { return air_data_.schedule; }
  const SampleSchedule& baro_schedule() const { return baro_.schedule; }
  const SampleSchedule& gps_schedule() const { return gps_schedule_; }
  const SampleSchedule& attitude_schedule() const { return attitude_.schedule; }

 private:
  template <int N>
  struct Channel {
    Channel(const SampleSchedule& s, const NoiseParams<N>& noise_params, double dt_s,
            std::uint64_t seed, SensorStream stream);
    // Records this tick's truth; true (and *out set) when the channel reports at `tick`.
    bool step(std::int64_t tick, const Eigen::Matrix<double, N, 1>& truth,
              Eigen::Matrix<double, N, 1>* out);

    SampleSchedule schedule;
    DelayLine<Eigen::Matrix<double, N, 1>> delay;
    NoiseGenerator<N> noise;
  };

  SensorSuiteParams params_;  // validated first: the members below are built from it
  double dt_s_;

  Channel<3> gyro_;
  Channel<3> accel_;
  Channel<3> air_data_;
  Channel<1> baro_;
  SampleSchedule gps_schedule_;
  Channel<3> gps_position_;
  Channel<3> gps_velocity_;
  DelayLine<double> gps_time_;  // truth times, for the fix's time of validity
  Channel<3> attitude_;

  SensorErrorBounds bounds_;
  SensorSample sample_;
  std::int64_t tick_ = 0;
  double last_t_s_ = 0.0;
  std::uint64_t time_step_mismatches_ = 0;
};

}  // namespace ocp::sim
