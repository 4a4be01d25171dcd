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

#include <cstdint>
#include <string>
#include <vector>

namespace ocp::sim {

/// Where and how the flight starts: trimmed at this airspeed, altitude and turn rate.
struct InitialCondition {
  double airspeed_mps = 25.0;
  double altitude_m = 100.0;
  double heading_rad = 0.0;
  double north_m = 0.0;
  double east_m = 0.0;
  double turn_rate_radps = 0.0;     ///< steady coordinated turn (0: straight and level)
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

}  // namespace ocp::sim
