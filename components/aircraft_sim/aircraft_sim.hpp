// The SeaScan simulator core: the aircraft model (sim/aircraft) flown through the wind field
// (sim/wind), driven through the actuators (sim/actuators) and observed by the sensor suite
// (sim/sensors). Middleware-free; the component adapter is aircraft_sim_component.cpp.
//
// One step(t, command) covers [t, t + dt] (paper eq. 34, x_{k+1} = f(x_k, u_k, w_k)):
//   1. the actuators advance with the command held and give the achieved input u_k;
//   2. the wind model gives w(t) and its rate over the step;
//   3. the sensors sample the truth at t (state x_k, the input achieved at t, w(t));
//   4. one RK4 step of the wind-rate form of the model gives x_{k+1}.
// The outputs of a step are therefore the truth *at t* and the sensor sample at t, as a
// lockstep task at tick k publishes them, and the state then moves to t + dt.
//
// Ground contact, leaving the model's domain and a non-finite state are not errors of the
// simulator: they are reported in the step's status (the component turns them into health and,
// for a crash, the end of the run). After a crash or a non-finite integration the state stays
// at the last valid one; steps outside the model's domain (airspeed, pitch) are flagged and
// still integrated.
#pragma once

#include "sim/actuators/actuator_bank.hpp"
#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/trim.hpp"
#include "sim/sensors/sensor_suite.hpp"
#include "sim/wind/wind_model.hpp"

#include <array>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace ocp::sim {

inline constexpr double kDeg = std::numbers::pi / 180.0;

/// Where and how the flight starts: trimmed at this airspeed, altitude and turn rate.
struct InitialCondition {
  double airspeed_mps = 25.0;
  double altitude_m = 100.0;
  double heading_rad = 0.0;
  double north_m = 0.0;
  double east_m = 0.0;
  double turn_rate_radps = 0.0;     ///< steady coordinated turn (0: straight and level)

  template <class V>
  void visit(V& v) {
    v("airspeed_mps", airspeed_mps, {.unit = "m/s", .min = 10.0, .max = 60.0});
    v("altitude_m", altitude_m, {.unit = "m", .min = 1.0, .max = 10000.0});
    v("heading_deg", heading_rad, {.unit = "deg", .scale = kDeg});
    v("north_m", north_m, {.unit = "m"});
    v("east_m", east_m, {.unit = "m"});
    v("turn_rate_degps", turn_rate_radps, {.unit = "deg/s", .min = -30.0, .max = 30.0, .scale = kDeg});
  }
};

/// A sensor fault for fault-detection tests: while at_s <= t < until_s, `offset` is added to one
/// sensor's reported value (or, with `not_a_number`, the value is NaN: a broken receiver); its
/// bit stays set: a faulty reading, not a missing one. Sensors: gyro, accel, air_data (V, alpha,
/// beta), baro (offset(0)), gps_position, gps_velocity, attitude.
struct SensorFault {
  std::string sensor;
  double at_s = 0.0;
  double until_s = 0.0;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  bool not_a_number = false;
};

/// Applies the faults active at t_s to a sample (every field of the faulted sensor).
void apply_sensor_faults(const std::vector<SensorFault>& faults, double t_s, SensorSample& s);

struct AircraftSimParams {
  aircraft::AircraftParams aircraft;
  WindParams wind;
  SensorSuiteParams sensors;
  ActuatorParams actuators;
  std::vector<ScheduledFailure> failures;
  std::vector<SensorFault> sensor_faults;
  InitialCondition initial;
  double dt_s = 0.01;               ///< RK4 and sensor step (the component's task period)
  /// Domain of the model (aircraft_model.hpp): outside it the step is flagged.
  double min_airspeed_mps = 8.0;
  double max_abs_theta_rad = 1.4;   ///< 80 deg (Euler singularity at 90)
};

/// A scheduled actuator failure as a descriptor writes it (a row of `failures`).
struct FailureSpec {
  enum class Kind { kEffectiveness, kStuck, kFloating, kClear };
  double at_s = 0.0;
  aircraft::InputIndex channel = aircraft::kThrust;
  Kind kind = Kind::kEffectiveness;
  double value = std::numeric_limits<double>::quiet_NaN();  ///< effectiveness, or stuck position
  double time_constant_s = 0.0;                             ///< floating: the surface's lag

  template <class V>
  void visit(V& v) {
    v("at_s", at_s, {.unit = "s", .min = 0.0, .required = true});
    v("channel", channel, {.choices = {"thrust", "elevator", "aileron", "rudder", "flap"}, .required = true});
    v("kind", kind, {.choices = {"effectiveness", "stuck", "floating", "clear"}, .required = true});
    v("value", value, {.description = "effectiveness in [0, 1]; stuck: the position (NaN: where it is)"});
    v("time_constant_s", time_constant_s, {.unit = "s", .min = 0.0});
  }
  template <class E>
  void check(E& error) const {
    if (kind == Kind::kEffectiveness && !(value >= 0.0 && value <= 1.0))
      error("value", "an effectiveness in [0, 1]", std::to_string(value));
  }
};

/// The failure of a kind: clear, effectiveness (value), stuck (at value, or where it is when
/// value is NaN), floating (trailing towards value, or 0, with time constant tau).
Failure failure_of(FailureSpec::Kind kind, double value, double tau);

/// A sensor fault as a descriptor writes it (a row of `sensor_faults`).
struct SensorFaultSpec {
  enum class Kind { kOffset, kNaN };
  std::string sensor;
  double at_s = 0.0;
  double until_s = 0.0;
  Kind kind = Kind::kOffset;
  std::vector<double> offset;

  template <class V>
  void visit(V& v) {
    v("sensor", sensor, {.choices = {"gyro", "accel", "air_data", "baro", "gps_position", "gps_velocity", "attitude"}, .required = true});
    v("at_s", at_s, {.unit = "s", .min = 0.0, .required = true});
    v("until_s", until_s, {.unit = "s", .min = 0.0, .required = true});
    v("kind", kind, {.choices = {"offset", "nan"}});
    v("offset", offset, {.description = "per axis, in the sensor's unit (baro: one value); kind offset"});
  }
  std::size_t axes() const { return sensor == "baro" ? 1 : 3; }
  template <class E>
  void check(E& error) const {
    if (kind == Kind::kOffset && offset.size() != axes()) {
      error("offset", std::to_string(axes()) + " value(s) for " + sensor, std::to_string(offset.size()) + " value(s)");
    } else if (!(until_s > at_s)) {
      error("until_s", "a time after at_s = " + std::to_string(at_s), std::to_string(until_s));
    }
  }
  SensorFault fault() const;
};

/// The simulator as a descriptor configures it (the parameters of the component
/// ocp.aircraft_sim.Aircraft): the simulator's parameters, the presets that set some of them
/// (wind.turbulence, sensors.bounded), the failure and fault tables and the report rate.
struct AircraftSimConfig {
  enum class Turbulence { kNone, kLight, kModerate, kSevere };
  AircraftSimParams sim;            ///< dt_s: from the step rate (resolve)
  Turbulence turbulence = Turbulence::kNone;
  std::optional<double> turbulence_w20_mps;       ///< overrides `turbulence`
  bool sensors_bounded = false;                   ///< the default of each sensor's `bounded`
  /// Per sensor (gyro, accel, air data, baro, attitude, GPS): bounded mode; unset: sensors_bounded.
  std::array<std::optional<bool>, 6> sensor_bounded{};
  std::vector<FailureSpec> failures;
  std::vector<SensorFaultSpec> sensor_faults;
  double report_rate_hz = 20.0;

  template <class V>
  void visit(V& v);

  /// The simulator's parameters: the presets applied, the tables converted, dt_s set.
  AircraftSimParams resolve(double dt_s) const;
  /// Steps per sensor report at this step rate; 0 when report_rate_hz does not divide it.
  std::uint64_t steps_per_report(double step_hz) const;
};

/// Bits of StepResult::status.
enum SimStatus : std::uint32_t {
  kSimOk = 0,
  kSimCrashed = 1,            ///< altitude reached 0 (ground contact is not modelled)
  kSimOutOfDomain = 2,        ///< airspeed or pitch outside the model's domain
  kSimNonFinite = 4,          ///< the integration produced a non-finite state (state frozen)
  kSimInvalidCommand = 8,     ///< a non-finite command component (actuator kept its last)
};

struct StepResult {
  aircraft::StateVector<double> truth;      ///< x(t)
  aircraft::InputVector<double> achieved;   ///< input achieved at t
  SensorSample sensors;                     ///< sample at t
  WindSample wind;                          ///< w(t), its rate over [t, t + dt]
  std::uint32_t status = kSimOk;
};

class AircraftSimulator {
 public:
  /// Validates every parameter set and trims at the initial condition; throws
  /// std::invalid_argument naming the problem ("wind.gusts[0].duration_s = -1: ...",
  /// "initial: trim did not converge ...").
  AircraftSimulator(const AircraftSimParams& params, std::uint64_t seed);

  /// One step over [t, t + dt] with the command held (see the file comment). Never throws.
  StepResult step(double t_s, const aircraft::InputVector<double>& command);

  /// Injects (or clears, with Failure::none()) an actuator failure now.
  bool inject_failure(int channel, const Failure& f) { return actuators_.inject(channel, f); }

  const aircraft::StateVector<double>& state() const { return x_; }
  /// The trim input at the initial condition: the command to hold until a controller speaks.
  const aircraft::InputVector<double>& trim_input() const { return trim_u_; }
  const aircraft::TrimResult& trim() const { return trim_; }
  const AircraftSimParams& params() const { return params_; }
  const ActuatorBank& actuators() const { return actuators_; }
  const SensorSuite& sensors() const { return sensors_; }

 private:
  AircraftSimParams params_;
  aircraft::TrimResult trim_;
  aircraft::StateVector<double> x_;
  aircraft::InputVector<double> trim_u_;
  WindModel wind_;
  ActuatorBank actuators_;
  SensorSuite sensors_;
  bool crashed_ = false;
};

namespace detail {

template <class V, int N>
void visit_sensor(V& v, const std::string& name, const std::string& unit, SensorParams<N>& s,
                  std::optional<bool>& bounded) {
  const std::string k = "sensors." + name + ".";
  v(k + "enabled", s.enabled);
  v(k + "rate_hz", s.rate_hz, {.unit = "Hz", .min = 1e-3});
  v(k + "latency_s", s.latency_s, {.unit = "s", .min = 0.0, .max = 10.0});
  v(k + "sigma", s.noise.sigma, {.unit = unit, .min = 0.0, .description = "white noise, 1 sigma per axis"});
  v(k + "bias", s.noise.bias, {.unit = unit});
  v(k + "bias_random_walk", s.noise.bias_random_walk, {.unit = unit + "/sqrt(s)", .min = 0.0});
  v(k + "bounded", bounded, {.description = "noise uniform in the ellipsoid (N+2) diag(sigma^2), bias included in the bound; unset: sensors.bounded"});
}

}  // namespace detail

template <class V>
void AircraftSimConfig::visit(V& v) {
  v("aircraft", sim.aircraft);
  v("initial", sim.initial);
  auto& w = sim.wind;
  v("wind.speed_mps", w.steady_speed_mps, {.unit = "m/s", .min = 0.0, .max = 60.0, .description = "steady wind speed (at most a hurricane's)"});
  v("wind.from_deg", w.steady_from_deg, {.unit = "deg", .description = "direction it blows from, clockwise from north"});
  v("wind.ned_mps", w.steady_ned_mps, {.unit = "m/s", .description = "steady wind added as NED components"});
  v("wind.turbulence", turbulence, {.description = "Dryden (MIL-F-8785C low altitude): W20 15, 30, 45 kt; or set turbulence_w20_mps",
                                    .choices = {"none", "light", "moderate", "severe"}});
  v("wind.turbulence_w20_mps", turbulence_w20_mps, {.unit = "m/s", .min = 0.0, .max = 60.0, .description = "wind speed at 20 ft; overrides turbulence"});
  v("wind.turbulence_axes", w.turbulence_axes, {.choices = {"flight_path", "mean_wind"}});
  v("wind.turbulence_bounded", w.turbulence_bounded, {.description = "bounded Dryden turbulence (3 sigma; sim/wind README.md): for set-membership filters"});
  v("wind.turbulence_bounded_period_s", w.turbulence_bounded_period_s, {.unit = "s", .min = 1e-3, .max = 1.0, .description = "bounded mode: the forming filters' grid (linear in between)"});
  v("wind.gusts", w.gusts, {.description = "1-cosine gusts: {start_s, duration_s or length_m, amplitude_ned_mps: [n, e, d], hold}"});
  v("sensors.bounded", sensors_bounded, {.description = "every sensor in bounded-noise mode (set-membership filters)"});
  auto& ss = sim.sensors;
  detail::visit_sensor(v, "gyro", "rad/s", ss.gyro, sensor_bounded[0]);
  detail::visit_sensor(v, "accel", "m/s^2", ss.accel, sensor_bounded[1]);
  detail::visit_sensor(v, "air_data", "m/s, rad, rad", ss.air_data, sensor_bounded[2]);
  detail::visit_sensor(v, "baro", "m", ss.baro, sensor_bounded[3]);
  detail::visit_sensor(v, "attitude", "rad", ss.attitude, sensor_bounded[4]);
  v("sensors.gps.enabled", ss.gps.enabled);
  v("sensors.gps.rate_hz", ss.gps.rate_hz, {.unit = "Hz", .min = 1e-3});
  v("sensors.gps.latency_s", ss.gps.latency_s, {.unit = "s", .min = 0.0, .max = 10.0});
  v("sensors.gps.position_sigma", ss.gps.position.sigma, {.unit = "m", .min = 0.0});
  v("sensors.gps.velocity_sigma", ss.gps.velocity.sigma, {.unit = "m/s", .min = 0.0});
  v("sensors.gps.bounded", sensor_bounded[5], {.description = "unset: sensors.bounded"});
  for (int c = 0; c < kNumActuators; ++c) {
    auto& ch = sim.actuators.channels[static_cast<std::size_t>(c)];
    const std::string k = std::string("actuators.") + actuator_name(c) + ".";
    const std::string unit = c == aircraft::kThrust ? "N" : "rad";
    v(k + "min", ch.position_min, {.unit = unit});
    v(k + "max", ch.position_max, {.unit = unit});
    v(k + "rate_max", ch.rate_max_per_s, {.unit = unit + "/s", .min = 1e-9, .allow_infinite = true});
    v(k + "lag_s", ch.lag_time_constant_s, {.unit = "s", .min = 0.0});
  }
  v("failures", failures, {.description = "actuator failures: {at_s, channel, kind: effectiveness|stuck|floating|clear, value, time_constant_s}"});
  v("sensor_faults", sensor_faults, {.description = "sensor faults for fault-detection tests: {sensor, at_s, until_s, kind: offset|nan, offset: [..]}: the reported value offset, or NaN"});
  v("report_rate_hz", report_rate_hz, {.unit = "Hz", .min = 1e-3, .description = "sensor report publication rate; divides the step rate"});
}

}  // namespace ocp::sim
