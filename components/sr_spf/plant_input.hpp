// The input u the SR-SPF's aircraft models are given: the plant's applied input, reconstructed
// from the commanded surfaces (AERO.md, "The input u"). Continuous model: the commands' zero-order
// hold, delayed by the plant's one tick, drives a first-order actuator lag with a rate limit per
// channel (actuator_input.hpp, exact for piecewise-constant commands); u over a filter step is
// that signal's average over the step. Plant-step model (plant_step_s): the plant's own discrete
// actuator steps, reproduced exactly, and the input of each step (pieces()). With an input fault (the paper's failure report, experiment 2)
// the aileron signal the filter is given is scaled from a time on. Middleware-free.
#pragma once

#include "sim/aircraft/aircraft_model.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <deque>
#include <utility>

namespace ocp::spf {

struct PlantInputParams {
  /// First-order lag per input (thrust, elevator, aileron, rudder, flap): the simulator's defaults.
  std::array<double, aircraft::kNumInputs> lag_s{0.25, 0.02, 0.02, 0.02, 0.0};
  /// Rate limit per input [N/s, rad/s]; 0: none. The simulator's defaults.
  std::array<double, aircraft::kNumInputs> rate_max{40.0, 3.5, 3.5, 3.5, 0.5};
  /// From a command's stamp to its effect on the plant, before the lag. The simulator's step at
  /// t_j uses the newest command stamped before t_j (one 0.01 s tick later) and holds the
  /// actuator output of the step's end over the step (half a step earlier on average): 0.005 s
  /// net at 100 Hz for the continuous model. Damping derivatives are sensitive to it
  /// (docs/results.md); plant_step_s models that timing exactly instead.
  double delay_s = 0.005;
  /// > 0: the plant's own discretization, exactly: on its grid t_j = j h the plant takes the
  /// newest command stamped before t_j, moves each actuator one discrete step (the exact lag
  /// fraction -expm1(-h/tau), the change clamped to R h) and holds the actuator's new output
  /// over [t_j, t_j + h). The command delay is then part of the model and delay_s is an extra
  /// transport delay on top (0 for the simulator). 0: the continuous model above.
  double plant_step_s = 0.0;
  double fault_at_s = -1.0;           ///< from this time on the aileron is scaled; < 0: never
  double fault_aileron_scale = 1.0;   ///< 0.5: the paper's experiment 2

  template <class V>
  void visit(V& v) {
    v("input_fault.at_s", fault_at_s, {.unit = "s", .description = "from this time on the aileron signal given to the filter is scaled (the paper's failure report); < 0: never"});
    v("input_fault.aileron_scale", fault_aileron_scale, {.description = "0.5: the paper's experiment 2"});
    v("actuator_lag_s", lag_s, {.unit = "s", .min = 0.0, .max = 10.0, .description = "the filter's actuator model: first-order lag per input (thrust, elevator, aileron, rudder, flap); the simulator's defaults"});
    v("actuator_rate_max", rate_max, {.unit = "N/s, rad/s", .min = 0.0, .description = "the filter's actuator model: rate limit per input (thrust, elevator, aileron, rudder, flap), 0: none; the simulator's defaults"});
    v("input_delay_s", delay_s, {.unit = "s", .min = 0.0, .max = 1.0, .description = "from a command's stamp to its effect on the plant, before the actuator lag; with plant_step_s an extra transport delay on top of the plant's own"});
    v("plant_step_s", plant_step_s, {.unit = "s", .min = 0.0, .max = 1.0, .description = "> 0: the plant's discretization reproduced exactly (its step; the newest command stamped before each step, one discrete actuator step, the output held over the step); 0: a continuous lag with input_delay_s"});
  }
};

class PlantInputModel {
 public:
  explicit PlantInputModel(const PlantInputParams& params = {});

  /// A command stamped `stamp_ns` (non-finite ones are left out). The first one also sets the
  /// actuators' state: they start where it puts them (trim).
  void add_command(std::int64_t stamp_ns, const aircraft::InputVector<double>& u);

  /// The input the plant applied over [t0, t1), averaged per channel (the actuator state moves
  /// to t1; the commands in force before t1 are consumed). Call with consecutive intervals.
  aircraft::InputVector<double> held_input(std::int64_t t0_ns, std::int64_t t1_ns);

  /// With plant_step_s, the plant's inputs over the last held_input interval, one column per
  /// plant step (5 x m), when the interval falls on the plant's grid; otherwise empty. Their
  /// mean is held_input's value; the last column is what the plant applies at t1's sensors.
  const Eigen::MatrixXd& pieces() const { return pieces_; }

 private:
  aircraft::InputVector<double> continuous_average(std::int64_t a, std::int64_t b);
  aircraft::InputVector<double> plant_step_average(std::int64_t a, std::int64_t b);
  void advance_plant_step();  // one step of the plant's grid: step_u_ over the next step

  PlantInputParams params_;
  std::array<double, aircraft::kNumInputs> rate_max_{};   // infinity for none
  std::int64_t delay_ns_ = 0;
  std::deque<std::pair<std::int64_t, aircraft::InputVector<double>>> commands_;  // (acts from, u)
  aircraft::InputVector<double> held_ = aircraft::InputVector<double>::Zero();       // in force
  aircraft::InputVector<double> lag_state_ = aircraft::InputVector<double>::Zero();  // outputs
  bool initialized_ = false;
  std::int64_t step_ns_ = 0;                 // the plant's step; 0: continuous
  std::int64_t next_step_ = 0;               // index of the next plant step to take
  aircraft::InputVector<double> step_u_ = aircraft::InputVector<double>::Zero();  // over step next_step_ - 1
  Eigen::MatrixXd pieces_;
};

}  // namespace ocp::spf
