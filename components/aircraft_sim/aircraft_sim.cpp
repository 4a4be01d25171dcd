#include "aircraft_sim.hpp"

#include <cmath>
#include <stdexcept>

namespace ocp::sim {
namespace {

aircraft::TrimResult trim_or_throw(const AircraftSimParams& p) {
  aircraft::TrimRequest req;
  req.airspeed_mps = p.initial.airspeed_mps;
  req.altitude_m = p.initial.altitude_m;
  req.turn_rate_radps = p.initial.turn_rate_radps;
  req.heading_rad = p.initial.heading_rad;
  const aircraft::TrimResult t = aircraft::trim(p.aircraft, req);
  if (!t.converged()) {
    throw std::invalid_argument("initial: no trim at " + std::to_string(p.initial.airspeed_mps) +
                                " m/s, " + std::to_string(p.initial.altitude_m) + " m, turn " +
                                std::to_string(p.initial.turn_rate_radps) +
                                " rad/s: " + aircraft::to_string(t.status));
  }
  return t;
}

void validate(const AircraftSimParams& p) {
  aircraft::validate_aircraft_params(p.aircraft);
  if (!(p.dt_s > 0.0) || !std::isfinite(p.dt_s))
    throw std::invalid_argument("dt_s = " + std::to_string(p.dt_s) + ": expected > 0");
  if (!(p.initial.altitude_m > 0.0))
    throw std::invalid_argument("initial.altitude_m: expected > 0 (ground contact is not modelled)");
  if (!std::isfinite(p.initial.north_m) || !std::isfinite(p.initial.east_m) ||
      !std::isfinite(p.initial.heading_rad))
    throw std::invalid_argument("initial: position and heading must be finite");
}

}  // namespace

AircraftSimulator::AircraftSimulator(const AircraftSimParams& params, std::uint64_t seed)
    : params_((validate(params), params)),
      trim_(trim_or_throw(params_)),
      x_(trim_.state),
      trim_u_(trim_.input),
      // Independent streams: the wind and the sensors draw from seeds derived from one.
      wind_(params_.wind, seed ^ 0x57494e44ull),  // "WIND"
      actuators_(params_.actuators, params_.failures, trim_.input),
      sensors_(params_.sensors, params_.dt_s, seed ^ 0x53454e53ull) {  // "SENS"
  x_(aircraft::kX) = params_.initial.north_m;
  x_(aircraft::kY) = params_.initial.east_m;
}

Failure failure_of(FailureSpec::Kind kind, double value, double tau) {
  switch (kind) {
    case FailureSpec::Kind::kClear: return Failure::none();
    case FailureSpec::Kind::kEffectiveness: return Failure::loss_of_effectiveness(value);
    case FailureSpec::Kind::kStuck:
      return std::isnan(value) ? Failure::stuck_at_current() : Failure::stuck_at(value);
    case FailureSpec::Kind::kFloating: return Failure::floating(std::isnan(value) ? 0.0 : value, tau);
  }
  return Failure::none();
}

SensorFault SensorFaultSpec::fault() const {
  SensorFault f;
  f.sensor = sensor;
  f.at_s = at_s;
  f.until_s = until_s;
  f.not_a_number = kind == Kind::kNaN;
  for (std::size_t i = 0; i < axes() && i < offset.size(); ++i) f.offset(static_cast<int>(i)) = offset[i];
  return f;
}

AircraftSimParams AircraftSimConfig::resolve(double dt_s) const {
  AircraftSimParams p = sim;
  p.dt_s = dt_s;
  double w20 = 0.0;
  if (turbulence == Turbulence::kLight) w20 = w20_mps(TurbulenceSeverity::kLight);
  if (turbulence == Turbulence::kModerate) w20 = w20_mps(TurbulenceSeverity::kModerate);
  if (turbulence == Turbulence::kSevere) w20 = w20_mps(TurbulenceSeverity::kSevere);
  p.wind.turbulence_w20_mps = turbulence_w20_mps.value_or(w20);
  auto& s = p.sensors;
  s.gyro.noise.bounded = sensor_bounded[0].value_or(sensors_bounded);
  s.accel.noise.bounded = sensor_bounded[1].value_or(sensors_bounded);
  s.air_data.noise.bounded = sensor_bounded[2].value_or(sensors_bounded);
  s.baro.noise.bounded = sensor_bounded[3].value_or(sensors_bounded);
  s.attitude.noise.bounded = sensor_bounded[4].value_or(sensors_bounded);
  s.gps.position.bounded = s.gps.velocity.bounded = sensor_bounded[5].value_or(sensors_bounded);
  for (const FailureSpec& f : failures)
    p.failures.push_back(ScheduledFailure{f.at_s, f.channel, failure_of(f.kind, f.value, f.time_constant_s)});
  for (const SensorFaultSpec& f : sensor_faults) p.sensor_faults.push_back(f.fault());
  return p;
}

std::uint64_t AircraftSimConfig::steps_per_report(double step_hz) const {
  const double ratio = step_hz / report_rate_hz;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 || ratio < 1.0) return 0;
  return static_cast<std::uint64_t>(std::llround(ratio));
}

void apply_sensor_faults(const std::vector<SensorFault>& faults, double t_s, SensorSample& s) {
  // Every field of the sensor, sampled in this step or held from an earlier one: the report
  // carries the newest sample of each sensor, which may be an earlier step's.
  for (const SensorFault& f : faults) {
    if (!(t_s >= f.at_s && t_s < f.until_s)) continue;
    const Eigen::Vector3d offset =
        f.not_a_number ? Eigen::Vector3d::Constant(SensorSample::kNaN) : f.offset;
    if (f.sensor == "gyro") s.gyro_radps += offset;
    if (f.sensor == "accel") s.accel_mps2 += offset;
    if (f.sensor == "air_data") {
      s.airspeed_mps += offset(0);
      s.alpha_rad += offset(1);
      s.beta_rad += offset(2);
    }
    if (f.sensor == "baro") s.baro_altitude_m += offset(0);
    if (f.sensor == "gps_position") s.gps_position_m += offset;
    if (f.sensor == "gps_velocity") s.gps_velocity_mps += offset;
    if (f.sensor == "attitude") s.attitude_rad += offset;
  }
}

StepResult AircraftSimulator::step(double t_s, const aircraft::InputVector<double>& command) {
  using namespace ocp::aircraft;
  const double dt = params_.dt_s;
  StepResult r;
  r.truth = x_;
  if (!command.allFinite()) r.status |= kSimInvalidCommand;
  // The input achieved at t (before this step's actuator motion): what the sensors see.
  r.achieved = actuators_.outputs();
  const InputVector<double> u = actuators_.step(t_s, dt, command);
  r.wind = wind_.step(t_s, dt, x_(kV), x_(kH), x_(kPsi));
  r.sensors = sensors_.step(t_s, x_, r.achieved, r.wind.w_ned_mps, params_.aircraft);
  apply_sensor_faults(params_.sensor_faults, t_s, r.sensors);
  if (crashed_) {
    r.status |= kSimCrashed;
    return r;  // on the ground: the state stays where it hit
  }
  if (x_(kV) < params_.min_airspeed_mps || std::abs(x_(kTheta)) > params_.max_abs_theta_rad)
    r.status |= kSimOutOfDomain;
  const StateVector<double> next =
      rk4_step(x_, u, r.wind.w_ned_mps, r.wind.wdot_ned_mps2, params_.aircraft, dt);
  if (!next.allFinite()) {
    r.status |= kSimNonFinite;  // frozen at the last finite state
    return r;
  }
  x_ = next;
  if (x_(kH) <= 0.0) {
    crashed_ = true;
    r.status |= kSimCrashed;
  }
  return r;
}

}  // namespace ocp::sim
