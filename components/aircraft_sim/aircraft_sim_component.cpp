// ocp.aircraft_sim.Aircraft: the SeaScan simulator as a component. Core: aircraft_sim.hpp (model, wind,
// actuators, sensors). Publishes the truth and the sensor sample at t, then advances to t + dt
// with the newest command stamped before t (the one-tick delay of lockstep).
#include "aircraft_sim.hpp"

#include "components/aircraft_io/aircraft_io.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <cmath>
#include <optional>

namespace ocp::sim {
namespace {

// A ground command's failure kinds (idl/ground.idl, kCmdActuatorFailure args[1]).
const char* const kKinds[] = {"clear", "effectiveness", "stuck", "floating"};
constexpr FailureSpec::Kind kFailureKinds[] = {FailureSpec::Kind::kClear, FailureSpec::Kind::kEffectiveness,
                                               FailureSpec::Kind::kStuck, FailureSpec::Kind::kFloating};

}  // namespace

class AircraftSimComponent final : public Component {
 public:
  explicit AircraftSimComponent(ComponentContext& ctx)
      : ctx_(ctx),
        command_(ctx.input<msg::ControlSurfaces>(
            "command", {.max_age_s = 0.5, .description = "commanded thrust and surfaces (eq. 33); trim until the first"})),
        ground_(ctx.input<msg::GroundCommand>(
            "ground", {.policy = InputPolicy::kQueue, .required = false,
                       .description = "actuator failures (kCmdActuatorFailure) for this instance"})),
        state_(ctx.output<msg::VehicleState>("state", {.description = "truth, the 12 states of eq. 32, at t"})),
        sensors_(ctx.output<msg::SensorReport>("sensors", {.description = "sensor report, newest sample of each sensor"})),
        wind_(ctx.output<msg::WindTruth>("wind", {.required = false, .description = "wind at the aircraft (eq. 34's w_k)"})),
        surfaces_(ctx.output<msg::ControlSurfaces>("surfaces", {.required = false, .description = "input achieved by the actuators"})),
        out_of_domain_(ctx.counter("out_of_domain_steps")),
        invalid_commands_(ctx.counter("invalid_commands")),
        stale_commands_(ctx.counter("stale_commands")),
        failures_(ctx.counter("failures_injected")) {
    ctx.params("", config_);
    const double step_hz = ctx.task_rate_hz("step", 100.0);
    report_every_ = config_.steps_per_report(step_hz);
    if (report_every_ == 0) {
      ctx.config_error("report_rate_hz", "a rate dividing the step rate " + std::to_string(step_hz) + " Hz",
                       std::to_string(config_.report_rate_hz));
      report_every_ = 1;
    }
    try {
      sim_ = std::make_unique<AircraftSimulator>(config_.resolve(1.0 / step_hz), ctx.seed());
      hold_ = sim_->trim_input();
    } catch (const std::invalid_argument& e) {
      ctx.config_error("", "parameters the simulator accepts", e.what());
    }
    ctx.periodic("step", this, &AircraftSimComponent::step, {.default_rate_hz = 100.0, .description = "RK4 step, sensors, wind, actuators"});
  }

 private:
  void step(const Tick& tick) {
    if (!sim_) return;
    apply_ground_commands();
    if (const auto* c = command_.latest()) {
      if (command_.fresh()) {
        hold_ = aircraft_io::to_input(*c);
      } else {
        stale_commands_.increment();  // the actuators hold the last command
      }
    }
    const StepResult r = sim_->step(tick.time_s(), hold_);
    if (r.status & kSimInvalidCommand) invalid_commands_.increment();
    if (r.status & kSimOutOfDomain) out_of_domain_.increment();
    if ((r.status & kSimNonFinite) && !nonfinite_reported_) {
      ctx_.report_anomaly("the integration produced a non-finite state; frozen at the last finite one");
      nonfinite_reported_ = true;
    }
    publish_state(r);
    accumulate(r.sensors);
    if (steps_++ % report_every_ == 0) publish_report();
    if (wind_.bound()) {
      msg::WindTruth w;
      for (int i = 0; i < 3; ++i) {
        w.velocity_mps()[static_cast<std::size_t>(i)] = r.wind.w_ned_mps(i);
        w.rate_mps2()[static_cast<std::size_t>(i)] = r.wind.wdot_ned_mps2(i);
      }
      wind_.publish(w);
    }
    if (surfaces_.bound()) {
      msg::ControlSurfaces s = aircraft_io::to_surfaces(r.achieved);
      surfaces_.publish(s);
    }
    if ((r.status & kSimCrashed) && !crash_reported_) {
      crash_reported_ = true;
      ctx_.report_anomaly("the aircraft reached the ground at t = " + std::to_string(tick.time_s()) + " s");
      ctx_.request_stop("crashed");
    }
  }

  void apply_ground_commands() {
    for (const auto& c : ground_.take()) {
      if (c.command() != msg::kCmdActuatorFailure) continue;
      const std::string target = c.target().to_string();
      if (!target.empty() && target != ctx_.name()) continue;
      const double ch_arg = c.args()[0], kind_arg = c.args()[1];
      const bool in_range = std::isfinite(ch_arg) && std::isfinite(kind_arg) && ch_arg >= 0 &&
                            ch_arg < 5 && kind_arg >= 0 && kind_arg < 4;
      const int channel = in_range ? static_cast<int>(ch_arg) : -1;
      const int kind = in_range ? static_cast<int>(kind_arg) : -1;
      const auto f = kind >= 0 ? std::optional<Failure>(failure_of(kFailureKinds[kind], c.args()[2], 0.0)) : std::nullopt;
      if (f && sim_->inject_failure(channel, *f)) {
        failures_.increment();
        ctx_.log().info("actuator failure on {}: {}", actuator_name(channel), kKinds[kind]);
      } else {
        ctx_.report_anomaly("ground command " + std::to_string(c.command_id()) + ": invalid actuator failure ignored");
      }
    }
  }

  void publish_state(const StepResult& r) {
    msg::VehicleState s = aircraft_io::to_vehicle_state(r.truth);
    state_.publish(s);
  }

  // The report carries each sensor's newest sample; a bit is set when that sensor sampled at
  // any step since the last report.
  void accumulate(const SensorSample& s) {
    pending_mask_ |= s.valid_mask;
    last_ = s;
  }
  void publish_report() {
    msg::SensorReport m = aircraft_io::to_report(last_, pending_mask_);
    sensors_.publish(m);
    pending_mask_ = 0;
  }

  ComponentContext ctx_;  // a copy: the constructor's argument does not outlive construction
  Input<msg::ControlSurfaces> command_;
  Input<msg::GroundCommand> ground_;
  Output<msg::VehicleState> state_;
  Output<msg::SensorReport> sensors_;
  Output<msg::WindTruth> wind_;
  Output<msg::ControlSurfaces> surfaces_;
  Counter out_of_domain_, invalid_commands_, stale_commands_, failures_;
  AircraftSimConfig config_;
  std::unique_ptr<AircraftSimulator> sim_;
  aircraft::InputVector<double> hold_ = aircraft::InputVector<double>::Zero();
  std::uint64_t report_every_ = 5;
  std::uint64_t steps_ = 0;
  std::uint32_t pending_mask_ = 0;
  SensorSample last_;
  bool crash_reported_ = false;
  bool nonfinite_reported_ = false;
};

}  // namespace ocp::sim

OCP_REGISTER_COMPONENT("ocp.aircraft_sim.Aircraft", ocp::sim::AircraftSimComponent,
                       "SeaScan simulator: 6-DOF model, wind (steady, 1-cos gusts, Dryden), "
                       "actuators with failures, sensors (gyro, accel, air data, baro, GPS, attitude)");
