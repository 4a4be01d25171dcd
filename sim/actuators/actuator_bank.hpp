// The SeaScan's five actuator channels for the simulator: what turns the commanded input into
// the u the aircraft model flies with, the paper's eq. (33) input
//
//   u = [T (N), delta_e, delta_a, delta_r, delta_f (rad)]   (ocp::aircraft::InputIndex order)
//
// Per channel, applied in this order every step of dt (deterministic, no randomness):
//   1. the command is clamped to the position limits;
//   2. an optional first-order lag (time constant tau, 0 = none), discretised exactly for dt:
//      p_lag = p + (c - p) (1 - e^(-dt / tau));
//   3. a rate limit: |p' - p| <= rate_max dt;
//   4. the position limits again.
// and a failure per channel, injected from a schedule or at any call (a ground command):
//   - loss of effectiveness k in [0, 1]: the servo still tracks, the achieved deflection is
//     k p (the paper's 50 % aileron failure, k = 0.5; on thrust, a partial power loss);
//   - stuck: the channel holds a position (the one it had when the failure began, or a given
//     one) whatever the command;
//   - floating: the surface is no longer driven; it relaxes from where it is to a float position
//     (the zero-hinge-moment angle, where a free surface trails) with a time constant,
//     p' = p_f + (p - p_f) e^(-dt / tau_f); on thrust, an engine-out spool-down to p_f;
//   - clear (FailureMode::kNone): the servo drives again from where the surface is, through the
//     rate limit, so clearing does not make the position jump.
//
// Middleware-free: std and Eigen (plus the aircraft model's input indices). Configuration errors
// throw std::invalid_argument naming the field; step(), inject() and clear() never throw.
#pragma once

#include "sim/aircraft/aircraft_model.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

namespace ocp::sim {

inline constexpr int kNumActuators = ocp::aircraft::kNumInputs;
using ActuatorVector = Eigen::Matrix<double, kNumActuators, 1>;

/// "thrust", "elevator", "aileron", "rudder", "flap" (the names errors use); "?" out of range.
const char* actuator_name(int channel);

/// One channel. Positions are in the channel's unit: N for thrust, rad for the surfaces.
struct ActuatorChannelParams {
  double position_min = 0.0;
  double position_max = 0.0;
  double rate_max_per_s = std::numeric_limits<double>::infinity();  // [unit/s]; inf = none
  double lag_time_constant_s = 0.0;                                 // 0 = no lag
};

/// The project defaults (chosen; see README.md): thrust 0..30 N (the aircraft's thrust_max_n),
/// 40 N/s, 0.25 s lag; elevator, aileron, rudder +-0.35 rad (20 deg), 3.5 rad/s, 0.02 s lag;
/// flap 0..0.35 rad (the model's flap terms assume delta_f >= 0), 0.5 rad/s, no lag.
struct ActuatorParams {
  std::array<ActuatorChannelParams, kNumActuators> channels = default_channels();
  static std::array<ActuatorChannelParams, kNumActuators> default_channels();
};

/// Throws std::invalid_argument naming the field (e.g. "aileron.rate_max_per_s") and value when
/// a value is NaN, a limit is infinite, position_min > position_max, rate_max_per_s <= 0 or the
/// lag is negative or infinite.
void validate_actuator_params(const ActuatorParams& params);

enum class FailureMode {
  kNone,           // nominal (injecting it clears a failure)
  kEffectiveness,  // achieved = effectiveness * position
  kStuck,          // position held at `position`
  kFloating,       // position relaxes to `position` with `time_constant_s`
};

const char* to_string(FailureMode mode);

struct Failure {
  FailureMode mode = FailureMode::kNone;
  double effectiveness = 1.0;        // kEffectiveness: k in [0, 1]
  bool at_current_position = false;  // kStuck: jam where the channel is when the failure begins
  double position = 0.0;             // kStuck: jam position; kFloating: float position [unit]
  double time_constant_s = 0.0;      // kFloating: relaxation time constant [s], 0 = at once

  static Failure none() { return Failure{}; }
  static Failure loss_of_effectiveness(double k) {
    return Failure{FailureMode::kEffectiveness, k, false, 0.0, 0.0};
  }
  static Failure stuck_at(double position) {
    return Failure{FailureMode::kStuck, 1.0, false, position, 0.0};
  }
  static Failure stuck_at_current() { return Failure{FailureMode::kStuck, 1.0, true, 0.0, 0.0}; }
  static Failure floating(double float_position, double time_constant_s) {
    return Failure{FailureMode::kFloating, 1.0, false, float_position, time_constant_s};
  }
};

/// A channel's present failure. For kStuck `failure.position` is the resolved jam position
/// (at_current_position already applied).
struct FailureState {
  Failure failure;
  double since_s = 0.0;  // when it began: the scheduled time, or the bank's time for inject()
};

/// A failure (or a clear: Failure::none()) to inject at time_s: applied by the first step()
/// whose t_s >= time_s - 1e-9 s, before that step advances the channels.
struct ScheduledFailure {
  double time_s = 0.0;
  int channel = 0;  // ocp::aircraft::InputIndex
  Failure failure;
};

class ActuatorBank {
 public:
  /// Validates params and schedule (throws std::invalid_argument naming e.g.
  /// "schedule[1].failure.effectiveness"); the channels start at initial_position clamped to
  /// their limits.
  explicit ActuatorBank(const ActuatorParams& params = ActuatorParams{},
                        std::vector<ScheduledFailure> schedule = {},
                        const ActuatorVector& initial_position = ActuatorVector::Zero());

  /// Advances every channel from t_s to t_s + dt_s with the command held, after applying the
  /// failures scheduled up to t_s, and returns the achieved input at t_s + dt_s, which the
  /// simulator holds over its step (paper eq. 34's u_k). A non-finite command component is
  /// ignored (that channel keeps its last valid command) and counted; dt_s <= 0 or a non-finite
  /// t_s or dt_s returns the present output unchanged and is counted. Never throws.
  ActuatorVector step(double t_s, double dt_s, const ActuatorVector& command);

  /// Injects a failure on a channel now (takes effect from the next step()). Returns false and
  /// changes nothing when the channel is out of range or the failure invalid (k outside [0, 1],
  /// a stuck or float position outside the channel's limits, a negative time constant, NaN).
  bool inject(int channel, const Failure& failure);
  /// Same as inject(channel, Failure::none()).
  bool clear(int channel);
  /// Puts the channels at `position` (clamped), keeps the failures and the schedule.
  void reset(const ActuatorVector& position);

  const std::array<FailureState, kNumActuators>& failures() const { return failures_; }
  /// Servo (drive) positions, before the effectiveness scaling.
  const ActuatorVector& positions() const { return position_; }
  /// Achieved input: what the last step() returned.
  const ActuatorVector& outputs() const { return output_; }
  const ActuatorParams& params() const { return params_; }
  /// step() calls with a non-finite command component or a bad t_s / dt_s.
  std::uint64_t invalid_input_count() const { return invalid_input_count_; }

 private:
  void apply(int channel, const Failure& failure, double since_s);
  void update_outputs();

  ActuatorParams params_;
  std::vector<ScheduledFailure> schedule_;  // sorted by time (stable)
  std::size_t next_scheduled_ = 0;
  std::array<FailureState, kNumActuators> failures_{};
  ActuatorVector position_ = ActuatorVector::Zero();
  ActuatorVector output_ = ActuatorVector::Zero();
  ActuatorVector last_command_ = ActuatorVector::Zero();
  double time_s_ = 0.0;  // end of the last step
  std::uint64_t invalid_input_count_ = 0;
};

}  // namespace ocp::sim
