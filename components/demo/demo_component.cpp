// Demo components: a set point, a PI controller and a first-order plant, wired in a feedback
// loop by deployments/demo_feedback.yaml. They exercise the framework end to end (rates,
// one-tick delays, freshness, parameters, health) and are the reference a component author
// copies from.
#include "demo_blocks.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/signal_traits.hpp>

namespace ocp::demo {

namespace {
void set_scalar(msg::Signal& s, double v) {
  s.size(1);
  s.value()[0] = v;
}
}  // namespace

/// Publishes a square wave on `setpoint`.
class SetPointComponent final : public Component {
 public:
  explicit SetPointComponent(ComponentContext& ctx)
      : out_(ctx.output<msg::Signal>("setpoint", {.description = "set point, value[0]"})) {
    ctx.params("", wave_);
    // No default rate: the descriptor says how often the set point is published.
    ctx.periodic("step", this, &SetPointComponent::step);
  }

 private:
  void step(const Tick& tick) {
    msg::Signal s;
    set_scalar(s, wave_.at(tick.time_s()));
    out_.publish(s);
  }
  Output<msg::Signal> out_;
  SquareWave wave_;
};

/// PI controller: command = PI(setpoint - measurement). With a stale or missing input it
/// publishes the safe command 0 and resets its integral (counted in health).
class PiControllerComponent final : public Component {
 public:
  explicit PiControllerComponent(ComponentContext& ctx)
      : setpoint_(ctx.input<msg::Signal>("setpoint", {.description = "set point, value[0]"})),
        measurement_(ctx.input<msg::Signal>(
            "measurement", {.max_age_s = 0.1, .description = "plant output, value[0]"})),
        command_(ctx.output<msg::Signal>("command", {.description = "plant input, value[0]"})),
        pi_(ctx.params<PiGains>()),
        fallbacks_(ctx.counter("fallbacks")) {
    ctx.periodic("step", this, &PiControllerComponent::step, {.default_rate_hz = 50.0});
  }

 private:
  void step(const Tick& tick) {
    msg::Signal cmd;
    const bool sp_ok = setpoint_.fresh();
    const bool y_ok = measurement_.fresh();
    if (sp_ok && y_ok) {
      set_scalar(cmd, pi_.step(setpoint_.latest()->value()[0], measurement_.latest()->value()[0],
                               tick.period_s()));
    } else {
      pi_.reset();
      fallbacks_.increment();
      set_scalar(cmd, 0.0);
    }
    command_.publish(cmd);
  }
  Input<msg::Signal> setpoint_;
  Input<msg::Signal> measurement_;
  Output<msg::Signal> command_;
  PiController pi_;
  Counter fallbacks_;
};

/// First-order plant: measurement = x, dx/dt = -pole x + gain u (u = 0 until a command came).
class PlantComponent final : public Component {
 public:
  explicit PlantComponent(ComponentContext& ctx)
      : command_(ctx.input<msg::Signal>("command", {.description = "input u, value[0]"})),
        measurement_(ctx.output<msg::Signal>("measurement", {.description = "state x, value[0]"})),
        plant_(ctx.params<FirstOrderPlantParams>()) {
    ctx.periodic("step", this, &PlantComponent::step, {.default_rate_hz = 100.0});
  }

 private:
  void step(const Tick& tick) {
    const msg::Signal* u = command_.latest();
    // Publish the state at this tick, then advance it: the output at t_k is x(t_k).
    msg::Signal y;
    set_scalar(y, plant_.x());
    measurement_.publish(y);
    plant_.step(u ? u->value()[0] : 0.0, tick.period_s());
  }
  Input<msg::Signal> command_;
  Output<msg::Signal> measurement_;
  FirstOrderPlant plant_;
};

/// Running statistics of value[0] of every sample received: a message-triggered task.
class SignalStatsComponent final : public Component {
 public:
  explicit SignalStatsComponent(ComponentContext& ctx)
      : in_(ctx.input<msg::Signal>("in", {.policy = InputPolicy::kQueue,
                                          .description = "any signal; value[0] is used"})),
        stats_(ctx.output<msg::Signal>("stats", {.description = "[count, mean, min, max]"})) {
    ctx.on_message("update", in_, this, &SignalStatsComponent::update);
  }

 private:
  void update(const Tick&) {
    for (const auto& m : in_.take()) stats_acc_.add(m.value()[0]);
    msg::Signal s;
    s.size(4);
    s.value()[0] = static_cast<double>(stats_acc_.count);
    s.value()[1] = stats_acc_.mean;
    s.value()[2] = stats_acc_.min;
    s.value()[3] = stats_acc_.max;
    stats_.publish(s);
  }
  Input<msg::Signal> in_;
  Output<msg::Signal> stats_;
  RunningStats stats_acc_;
};

}  // namespace ocp::demo

OCP_REGISTER_COMPONENT("ocp.demo.SetPoint", ocp::demo::SetPointComponent,
                       "square-wave set point (demo)");
OCP_REGISTER_COMPONENT("ocp.demo.PiController", ocp::demo::PiControllerComponent,
                       "PI controller with saturation and anti-windup (demo)");
OCP_REGISTER_COMPONENT("ocp.demo.FirstOrderPlant", ocp::demo::PlantComponent,
                       "first-order plant dx/dt = -a x + b u (demo)");
OCP_REGISTER_COMPONENT("ocp.demo.SignalStats", ocp::demo::SignalStatsComponent,
                       "running count, mean, min, max of a signal, on every sample (demo)");
