#include "sim/sensors/sensor_suite.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <numbers>

namespace ocp::sim {

namespace {

// Field names in messages read "SensorSuiteParams.gps.rate_hz".
std::string field(const std::string& name) { return "SensorSuiteParams." + name; }

template <int N>
void validate_sensor(const SensorParams<N>& p, double dt_s, const std::string& name) {
  static_cast<void>(SampleSchedule(p.timing(), dt_s, field(name)));
  validate_noise_params(p.noise, field(name + ".noise"));
}

// Validates, then hands the parameters to the member initialisers (members are built in
// declaration order, params_ first).
const SensorSuiteParams& validated(const SensorSuiteParams& params, double dt_s) {
  validate_sensor_suite_params(params, dt_s);
  return params;
}

template <int N>
Eigen::Matrix<double, N, N> bound_or_zero(const NoiseParams<N>& p) {
  if (!p.bounded) return Eigen::Matrix<double, N, N>::Zero();
  return total_error_bound(p);
}

double sample_period_s(const SampleSchedule& s, double dt_s) {
  return static_cast<double>(s.period_ticks()) * dt_s;
}

}  // namespace

double wrap_heading(double psi_rad) {
  const double two_pi = 2.0 * std::numbers::pi;
  double w = std::remainder(psi_rad, two_pi);  // [-pi, pi]
  if (w <= -std::numbers::pi) w += two_pi;
  return w;
}

void validate_sensor_suite_params(const SensorSuiteParams& params, double dt_s) {
  validate_sensor(params.gyro, dt_s, "gyro");
  validate_sensor(params.accel, dt_s, "accel");
  validate_sensor(params.air_data, dt_s, "air_data");
  validate_sensor(params.baro, dt_s, "baro");
  static_cast<void>(SampleSchedule(params.gps.timing(), dt_s, field("gps")));
  validate_noise_params(params.gps.position, field("gps.position"));
  validate_noise_params(params.gps.velocity, field("gps.velocity"));
  validate_sensor(params.attitude, dt_s, "attitude");
}

SensorErrorBounds sensor_error_bounds(const SensorSuiteParams& params) {
  validate_noise_params(params.gyro.noise, field("gyro.noise"));
  validate_noise_params(params.accel.noise, field("accel.noise"));
  validate_noise_params(params.air_data.noise, field("air_data.noise"));
  validate_noise_params(params.baro.noise, field("baro.noise"));
  validate_noise_params(params.gps.position, field("gps.position"));
  validate_noise_params(params.gps.velocity, field("gps.velocity"));
  validate_noise_params(params.attitude.noise, field("attitude.noise"));
  SensorErrorBounds b;
  b.gyro = bound_or_zero(params.gyro.noise);
  b.accel = bound_or_zero(params.accel.noise);
  b.air_data = bound_or_zero(params.air_data.noise);
  b.baro = bound_or_zero(params.baro.noise);
  b.gps_position = bound_or_zero(params.gps.position);
  b.gps_velocity = bound_or_zero(params.gps.velocity);
  b.attitude = bound_or_zero(params.attitude.noise);
  return b;
}

template <int N>
SensorSuite::Channel<N>::Channel(const SampleSchedule& s, const NoiseParams<N>& noise_params,
                                 double dt_s, std::uint64_t seed, SensorStream stream)
    : schedule(s),
      delay(s.latency_ticks()),
      noise(noise_params, sample_period_s(s, dt_s), seed, static_cast<std::uint64_t>(stream)) {}

template <int N>
bool SensorSuite::Channel<N>::step(std::int64_t tick, const Eigen::Matrix<double, N, 1>& truth,
                                   Eigen::Matrix<double, N, 1>* out) {
  if (!schedule.enabled()) return false;
  delay.push(truth);
  if (!schedule.reports_at(tick)) return false;
  // The noise is drawn only for reported samples, so a sensor's noise sequence depends on its
  // own schedule alone.
  *out = delay.delayed(schedule.latency_ticks()) + noise.draw();
  return true;
}

SensorSuite::SensorSuite(const SensorSuiteParams& params, double dt_s, std::uint64_t seed)
    : params_(validated(params, dt_s)),
      dt_s_(dt_s),
      gyro_(SampleSchedule(params_.gyro.timing(), dt_s, field("gyro")), params_.gyro.noise,
            dt_s, seed, SensorStream::kGyro),
      accel_(SampleSchedule(params_.accel.timing(), dt_s, field("accel")),
             params_.accel.noise, dt_s, seed, SensorStream::kAccel),
      air_data_(SampleSchedule(params_.air_data.timing(), dt_s, field("air_data")),
                params_.air_data.noise, dt_s, seed, SensorStream::kAirData),
      baro_(SampleSchedule(params_.baro.timing(), dt_s, field("baro")), params_.baro.noise,
            dt_s, seed, SensorStream::kBaro),
      gps_schedule_(params_.gps.timing(), dt_s, field("gps")),
      gps_position_(gps_schedule_, params_.gps.position, dt_s, seed, SensorStream::kGpsPosition),
      gps_velocity_(gps_schedule_, params_.gps.velocity, dt_s, seed, SensorStream::kGpsVelocity),
      gps_time_(gps_schedule_.latency_ticks()),
      attitude_(SampleSchedule(params_.attitude.timing(), dt_s, field("attitude")),
                params_.attitude.noise, dt_s, seed, SensorStream::kAttitude),
      bounds_(sensor_error_bounds(params_)) {}

SensorSample SensorSuite::step(double t_s, const aircraft::StateVector<double>& x,
                               const aircraft::InputVector<double>& u,
                               const Eigen::Vector3d& wind_ned_mps,
                               const aircraft::AircraftParams& p) {
  if (tick_ > 0 && !(std::abs(t_s - last_t_s_ - dt_s_) <= 1e-6 * dt_s_)) ++time_step_mismatches_;
  last_t_s_ = t_s;

  const IdealMeasurements<double> truth = ideal_measurements(x, u, wind_ned_mps, p);
  std::uint32_t mask = 0;
  if (gyro_.step(tick_, truth.gyro_radps, &sample_.gyro_radps)) mask |= kSensorGyro;
  if (accel_.step(tick_, truth.accel_mps2, &sample_.accel_mps2)) mask |= kSensorAccel;
  Eigen::Vector3d air_data;
  if (air_data_.step(tick_, truth.air_data, &air_data)) {
    sample_.airspeed_mps = air_data(kAirspeed);
    sample_.alpha_rad = air_data(kAlphaVane);
    sample_.beta_rad = air_data(kBetaVane);
    mask |= kSensorAirData;
  }
  Eigen::Matrix<double, 1, 1> baro;
  if (baro_.step(tick_, Eigen::Matrix<double, 1, 1>(truth.baro_altitude_m), &baro)) {
    sample_.baro_altitude_m = baro(0);
    mask |= kSensorBaro;
  }
  if (gps_schedule_.enabled()) {
    gps_time_.push(t_s);
    const bool position = gps_position_.step(tick_, truth.gps_position_m, &sample_.gps_position_m);
    const bool velocity =
        gps_velocity_.step(tick_, truth.gps_velocity_mps, &sample_.gps_velocity_mps);
    if (position && velocity) {  // one schedule: both or neither
      sample_.gps_time_s = gps_time_.delayed(gps_schedule_.latency_ticks());
      mask |= kSensorGps;
    }
  }
  if (attitude_.step(tick_, truth.attitude_rad, &sample_.attitude_rad)) {
    sample_.attitude_rad(kHeading) = wrap_heading(sample_.attitude_rad(kHeading));
    mask |= kSensorAttitude;
  }
  sample_.time_s = t_s;
  sample_.valid_mask = mask;
  ++tick_;
  return sample_;
}

}  // namespace ocp::sim
