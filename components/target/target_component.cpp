// ocp.target.Target: the pursuit target (constant velocity, moved by the descriptor's schedule or a
// ground command) and its pseudorange and bearing measurements from the UAV (the paper's
// sigma_R = 1 m, sigma_theta = 1 deg). Core: sim/target.
#include "sim/target/target.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/target_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <cmath>
#include <limits>
#include <numbers>

namespace ocp::sim {

class TargetComponent final : public Component {
 public:
  explicit TargetComponent(ComponentContext& ctx)
      : ctx_(ctx),
        uav_(ctx.input<msg::VehicleState>("uav", {.max_age_s = 0.5, .description = "UAV truth: where the measurements are taken from"})),
        ground_(ctx.input<msg::GroundCommand>("ground", {.policy = InputPolicy::kQueue, .required = false,
                                                         .description = "kCmdMoveTarget for this instance"})),
        measurement_(ctx.output<msg::TargetMeasurement>("measurement", {.description = "pseudorange and bearing"})),
        truth_(ctx.output<msg::TargetState>("truth", {.required = false, .description = "the target's true state"})),
        no_uav_(ctx.counter("steps_without_uav")),
        rejected_(ctx.counter("rejected_commands")) {
    const auto config = ctx.params<TargetConfig>();
    id_ = config.id;
    stop_after_passes_ = config.stop_after_passes;
    pass_range_m_ = config.pass_range_m;
    stop_delay_s_ = config.stop_delay_s;
    const double rate = ctx.task_rate_hz("step", 10.0);
    const RangeBearingSensorParams s = config.sensor(rate);
    sigma_ = s.noise.sigma;
    try {
      trajectory_ = std::make_unique<TargetTrajectory>(config.trajectory());
      sensor_ = std::make_unique<RangeBearingSensor>(s, 1.0 / rate, ctx.seed());
    } catch (const std::invalid_argument& e) {
      ctx.config_error("", "parameters the target model accepts", e.what());
    }
    ctx.periodic("step", this, &TargetComponent::step, {.default_rate_hz = 10.0, .description = "move, measure"});
  }

 private:
  void step(const Tick& tick) {
    if (!trajectory_) return;
    const double t = tick.time_s();
    for (const auto& c : ground_.take()) {
      if (c.command() != msg::kCmdMoveTarget) continue;
      const std::string target = c.target().to_string();
      if (!target.empty() && target != ctx_.name()) continue;
      TargetCommand m;
      m.time_s = t;
      m.set_position = std::isfinite(c.args()[0]) && std::isfinite(c.args()[1]);
      m.position_ne_m = {c.args()[0], c.args()[1]};
      m.set_velocity = std::isfinite(c.args()[2]) && std::isfinite(c.args()[3]);
      m.velocity_ne_mps = {c.args()[2], c.args()[3]};
      if (!trajectory_->command(m)) rejected_.increment();
    }
    const TargetState<double> x = trajectory_->state_at(t);
    if (truth_.bound()) {
      msg::TargetState ts;
      ts.target_id(id_);
      ts.position_m({x(0), x(1), trajectory_->altitude_m()});
      ts.velocity_mps({x(2), x(3), 0.0});
      truth_.publish(ts);
    }
    const auto* uav = uav_.latest();
    if (uav == nullptr || !uav_.fresh()) {
      no_uav_.increment();
      return;
    }
    // The geometry at t: the UAV state is the newest stamped before t (in lockstep one tick
    // older), so it is carried to t with its velocity over the last two states this step saw
    // (a 10 ms extrapolation; the error in a 30 deg bank turn is millimetres). Without it the
    // UAV end of the line of sight lags 0.25 m at 25 m/s, which a tracker using its own
    // navigation at the measurement's stamp would see as a bias.
    const double t_uav = to_seconds(uav->header().stamp_ns());
    Eigen::Vector2d p_uav(uav->x_m(), uav->y_m());
    if (std::isfinite(previous_t_s_) && t_uav > previous_t_s_ && t_uav - previous_t_s_ <= 0.5)
      p_uav += (p_uav - previous_uav_) * ((t - t_uav) / (t_uav - previous_t_s_));
    previous_uav_ = Eigen::Vector2d(uav->x_m(), uav->y_m());
    previous_t_s_ = t_uav;
    count_passes(t, (p_uav - Eigen::Vector2d(x(0), x(1))).norm());
    const RangeBearingMeasurement m = sensor_->step(t, x, p_uav);
    if (!m.valid) return;
    msg::TargetMeasurement out;
    out.target_id(id_);
    out.range_m(m.range_m);
    out.bearing_rad(m.bearing_rad);
    out.sigma_range_m(sigma_(0));
    out.sigma_bearing_rad(sigma_(1));
    out.uav_position_m({p_uav.x(), p_uav.y(), uav->h_m()});
    measurement_.publish(out);
  }

  // A pass: one encounter, the UAV inside pass_range_m and out again (its closest approach is
  // the pass; flying alongside after it makes no second one). After stop_after_passes of them
  // and stop_delay_s, the run is asked to stop (the mission's event-based end).
  void count_passes(double t, double d) {
    if (stop_after_passes_ <= 0) return;
    if (d < pass_range_m_) {
      inside_ = true;
    } else if (inside_) {
      inside_ = false;
      if (++passes_ == stop_after_passes_) stop_at_s_ = t + stop_delay_s_;
    }
    if (t >= stop_at_s_ && !stop_requested_) {
      stop_requested_ = true;
      ctx_.request_stop(std::to_string(passes_) + " passes of the UAV");
    }
  }

  ComponentContext ctx_;  // a copy: the constructor's argument does not outlive construction
  Input<msg::VehicleState> uav_;
  Input<msg::GroundCommand> ground_;
  Output<msg::TargetMeasurement> measurement_;
  Output<msg::TargetState> truth_;
  Counter no_uav_, rejected_;
  std::unique_ptr<TargetTrajectory> trajectory_;
  std::unique_ptr<RangeBearingSensor> sensor_;
  Eigen::Vector2d sigma_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d previous_uav_ = Eigen::Vector2d::Zero();  // the UAV state the last step saw
  double previous_t_s_ = std::numeric_limits<double>::quiet_NaN();
  std::uint32_t id_ = 1;
  int stop_after_passes_ = 0, passes_ = 0;
  double pass_range_m_ = 150.0, stop_delay_s_ = 2.0;
  bool inside_ = false;
  double stop_at_s_ = std::numeric_limits<double>::infinity();
  bool stop_requested_ = false;
};

}  // namespace ocp::sim

OCP_REGISTER_COMPONENT("ocp.target.Target", ocp::sim::TargetComponent,
                       "pursuit target at constant velocity; pseudorange and bearing from the UAV");
