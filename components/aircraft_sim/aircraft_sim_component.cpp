// ocp.sim.Aircraft: the SeaScan simulator as a component. Core: aircraft_sim.hpp (model, wind,
// actuators, sensors). Publishes the truth and the sensor sample at t, then advances to t + dt
// with the newest command stamped before t (the one-tick delay of lockstep).
#include "aircraft_sim.hpp"
#include "aircraft_sim_component.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/param_struct.hpp>

#include <cmath>
#include <numbers>

namespace ocp::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const std::vector<std::string> kChannels = {"thrust", "elevator", "aileron", "rudder", "flap"};

/// One sensor's parameters under `sensors.<name>.`.
template <int N>
void read_sensor(ComponentContext& ctx, const std::string& name, const std::string& unit,
                 SensorParams<N>& s, bool bounded_default) {
  const std::string k = "sensors." + name + ".";
  const auto sz = static_cast<std::size_t>(N);
  s.enabled = ctx.param<bool>(k + "enabled", {.default_value = s.enabled});
  s.rate_hz = ctx.param<double>(k + "rate_hz", {.unit = "Hz", .default_value = s.rate_hz, .min = 1e-3});
  s.latency_s = ctx.param<double>(k + "latency_s", {.unit = "s", .default_value = s.latency_s, .min = 0.0, .max = 10.0});
  s.noise.sigma = to_vec<N>(ctx.param<std::vector<double>>(
      k + "sigma", {.unit = unit, .default_value = from_vec<N>(s.noise.sigma), .min = 0.0,
                    .description = "white noise, 1 sigma per axis", .size = sz}));
  s.noise.bias = to_vec<N>(ctx.param<std::vector<double>>(
      k + "bias", {.unit = unit, .default_value = from_vec<N>(s.noise.bias), .size = sz}));
  s.noise.bias_random_walk = to_vec<N>(ctx.param<std::vector<double>>(
      k + "bias_random_walk", {.unit = unit + "/sqrt(s)", .default_value = from_vec<N>(s.noise.bias_random_walk),
                               .min = 0.0, .size = sz}));
  s.noise.bounded = ctx.param<bool>(
      k + "bounded", {.default_value = bounded_default,
                      .description = "noise uniform in the ellipsoid (N+2) diag(sigma^2), bias included in the bound"});
}

WindParams read_wind(ComponentContext& ctx) {
  WindParams w;
  w.steady_speed_mps = ctx.param<double>("wind.speed_mps", {.unit = "m/s", .default_value = 0.0, .min = 0.0, .description = "steady wind speed"});
  w.steady_from_deg = ctx.param<double>("wind.from_deg", {.unit = "deg", .default_value = 0.0, .description = "direction it blows from, clockwise from north"});
  w.steady_ned_mps = to_vec<3>(ctx.param<std::vector<double>>(
      "wind.ned_mps", {.unit = "m/s", .default_value = std::vector<double>{0, 0, 0}, .description = "steady wind added as NED components", .size = 3}));
  const auto severity = ctx.param<std::string>(
      "wind.turbulence", {.default_value = "none", .description = "Dryden (MIL-F-8785C low altitude): W20 15, 30, 45 kt; or set turbulence_w20_mps",
                          .choices = {"none", "light", "moderate", "severe"}});
  double w20 = 0.0;
  if (severity == "light") w20 = w20_mps(TurbulenceSeverity::kLight);
  if (severity == "moderate") w20 = w20_mps(TurbulenceSeverity::kModerate);
  if (severity == "severe") w20 = w20_mps(TurbulenceSeverity::kSevere);
  w.turbulence_w20_mps = ctx.param<double>("wind.turbulence_w20_mps", {.unit = "m/s", .default_value = w20, .min = 0.0, .description = "wind speed at 20 ft; overrides turbulence"});
  const auto axes = ctx.param<std::string>("wind.turbulence_axes", {.default_value = "flight_path", .choices = {"flight_path", "mean_wind"}});
  w.turbulence_axes = axes == "mean_wind" ? TurbulenceAxes::kMeanWind : TurbulenceAxes::kFlightPath;
  const ConfigNode* gusts = ctx.param_table("wind.gusts", "1-cosine gusts: {start_s, duration_s or length_m, amplitude_ned_mps: [n, e, d], hold}");
  for (TableRow& row : table_rows(ctx, gusts, "wind.gusts")) {
    DiscreteGust g;
    g.start_s = row.get<double>("start_s", {.unit = "s", .min = 0.0});
    g.duration_s = row.get<double>("duration_s", {.unit = "s", .default_value = 0.0, .min = 0.0});
    g.length_m = row.get<double>("length_m", {.unit = "m", .default_value = 0.0, .min = 0.0});
    g.amplitude_ned_mps = to_vec<3>(row.get<std::vector<double>>("amplitude_ned_mps", {.unit = "m/s", .size = 3}));
    g.hold_after_peak = row.get<bool>("hold", {.default_value = false});
    if (row.finish()) {
      if ((g.duration_s > 0.0) == (g.length_m > 0.0))
        row.error("duration_s", "exactly one of duration_s, length_m > 0", "both or neither");
      else
        w.gusts.push_back(g);
    }
  }
  return w;
}

ActuatorParams read_actuators(ComponentContext& ctx) {
  ActuatorParams a;
  for (int c = 0; c < kNumActuators; ++c) {
    auto& ch = a.channels[static_cast<std::size_t>(c)];
    const std::string k = "actuators." + kChannels[static_cast<std::size_t>(c)] + ".";
    const std::string unit = c == 0 ? "N" : "rad";
    ch.position_min = ctx.param<double>(k + "min", {.unit = unit, .default_value = ch.position_min});
    ch.position_max = ctx.param<double>(k + "max", {.unit = unit, .default_value = ch.position_max});
    ch.rate_max_per_s = ctx.param<double>(k + "rate_max", {.unit = unit + "/s", .default_value = ch.rate_max_per_s, .min = 1e-9});
    ch.lag_time_constant_s = ctx.param<double>(k + "lag_s", {.unit = "s", .default_value = ch.lag_time_constant_s, .min = 0.0});
  }
  return a;
}

/// A failure from a table row or a ground command: kind and value as in idl/ground.idl.
std::optional<Failure> make_failure(const std::string& kind, double value, double tau) {
  if (kind == "clear") return Failure::none();
  if (kind == "effectiveness") return Failure::loss_of_effectiveness(value);
  if (kind == "stuck") return std::isnan(value) ? Failure::stuck_at_current() : Failure::stuck_at(value);
  if (kind == "floating") return Failure::floating(std::isnan(value) ? 0.0 : value, tau);
  return std::nullopt;
}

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
    AircraftSimParams p;
    // Aircraft: every key of the parameter table, defaults from the table (Table 1 and 2).
    std::map<std::string, double> values;
    for (const auto& info : aircraft::aircraft_param_info())
      values[info.key] = ctx.param<double>("aircraft." + info.key,
                                           {.unit = info.unit, .default_value = info.default_value,
                                            .description = info.source});
    auto& ic = p.initial;
    ic.airspeed_mps = ctx.param<double>("initial.airspeed_mps", {.unit = "m/s", .default_value = 25.0, .min = 10.0, .max = 60.0});
    ic.altitude_m = ctx.param<double>("initial.altitude_m", {.unit = "m", .default_value = 100.0, .min = 1.0, .max = 10000.0});
    ic.heading_rad = kDeg * ctx.param<double>("initial.heading_deg", {.unit = "deg", .default_value = 0.0});
    ic.north_m = ctx.param<double>("initial.north_m", {.unit = "m", .default_value = 0.0});
    ic.east_m = ctx.param<double>("initial.east_m", {.unit = "m", .default_value = 0.0});
    ic.turn_rate_radps = kDeg * ctx.param<double>("initial.turn_rate_degps", {.unit = "deg/s", .default_value = 0.0, .min = -30.0, .max = 30.0});
    p.wind = read_wind(ctx);
    const bool bounded = ctx.param<bool>("sensors.bounded", {.default_value = false, .description = "every sensor in bounded-noise mode (set-membership filters)"});
    read_sensor<3>(ctx, "gyro", "rad/s", p.sensors.gyro, bounded);
    read_sensor<3>(ctx, "accel", "m/s^2", p.sensors.accel, bounded);
    read_sensor<3>(ctx, "air_data", "m/s, rad, rad", p.sensors.air_data, bounded);
    read_sensor<1>(ctx, "baro", "m", p.sensors.baro, bounded);
    read_sensor<3>(ctx, "attitude", "rad", p.sensors.attitude, bounded);
    auto& gps = p.sensors.gps;
    gps.enabled = ctx.param<bool>("sensors.gps.enabled", {.default_value = true});
    gps.rate_hz = ctx.param<double>("sensors.gps.rate_hz", {.unit = "Hz", .default_value = gps.rate_hz, .min = 1e-3});
    gps.latency_s = ctx.param<double>("sensors.gps.latency_s", {.unit = "s", .default_value = gps.latency_s, .min = 0.0, .max = 10.0});
    gps.position.sigma = to_vec<3>(ctx.param<std::vector<double>>("sensors.gps.position_sigma", {.unit = "m", .default_value = from_vec<3>(gps.position.sigma), .min = 0.0, .size = 3}));
    gps.velocity.sigma = to_vec<3>(ctx.param<std::vector<double>>("sensors.gps.velocity_sigma", {.unit = "m/s", .default_value = from_vec<3>(gps.velocity.sigma), .min = 0.0, .size = 3}));
    gps.position.bounded = gps.velocity.bounded = ctx.param<bool>("sensors.gps.bounded", {.default_value = bounded});
    p.actuators = read_actuators(ctx);
    const ConfigNode* failures = ctx.param_table("failures", "actuator failures: {at_s, channel, kind: effectiveness|stuck|floating|clear, value, time_constant_s}");
    for (TableRow& row : table_rows(ctx, failures, "failures")) {
      ScheduledFailure f;
      f.time_s = row.get<double>("at_s", {.unit = "s", .min = 0.0});
      const auto ch = row.get<std::string>("channel", {.choices = kChannels});
      f.channel = static_cast<int>(std::find(kChannels.begin(), kChannels.end(), ch) - kChannels.begin());
      const auto kind = row.get<std::string>("kind", {.choices = {"effectiveness", "stuck", "floating", "clear"}});
      const double value = row.get<double>("value", {.default_value = std::numeric_limits<double>::quiet_NaN()});
      const double tau = row.get<double>("time_constant_s", {.unit = "s", .default_value = 0.0, .min = 0.0});
      if (!row.finish()) continue;
      if (kind == "effectiveness" && !(value >= 0.0 && value <= 1.0)) {
        row.error("value", "an effectiveness in [0, 1]", std::to_string(value));
        continue;
      }
      f.failure = *make_failure(kind, value, tau);
      p.failures.push_back(f);
    }
    const ConfigNode* faults = ctx.param_table("sensor_faults", "sensor faults for fault-detection tests: {sensor, at_s, until_s, offset: [..]} added to the reported value");
    for (TableRow& row : table_rows(ctx, faults, "sensor_faults")) {
      SensorFault f;
      f.sensor = row.get<std::string>("sensor", {.choices = {"gyro", "accel", "air_data", "baro", "gps_position", "gps_velocity", "attitude"}});
      f.at_s = row.get<double>("at_s", {.unit = "s", .min = 0.0});
      f.until_s = row.get<double>("until_s", {.unit = "s", .min = 0.0});
      const auto kind = row.get<std::string>("kind", {.default_value = std::string("offset"), .choices = {"offset", "nan"}});
      const auto offset = row.get<std::vector<double>>("offset", {.default_value = std::vector<double>{}, .description = "per axis, in the sensor's unit (baro: one value); kind offset"});
      if (!row.finish()) continue;
      f.not_a_number = kind == "nan";
      const std::size_t n = f.sensor == "baro" ? 1 : 3;
      if (!f.not_a_number && offset.size() != n) {
        row.error("offset", std::to_string(n) + " value(s) for " + f.sensor, std::to_string(offset.size()) + " value(s)");
        continue;
      }
      if (!(f.until_s > f.at_s)) {
        row.error("until_s", "a time after at_s = " + std::to_string(f.at_s), std::to_string(f.until_s));
        continue;
      }
      for (std::size_t i = 0; i < n && i < offset.size(); ++i) f.offset(static_cast<int>(i)) = offset[i];
      p.sensor_faults.push_back(f);
    }
    report_every_ = 1;
    const double step_hz = ctx.task_rate_hz("step", 100.0);
    const double report_hz = ctx.param<double>("report_rate_hz", {.unit = "Hz", .default_value = 20.0, .min = 1e-3, .description = "sensor report publication rate; divides the step rate"});
    const double ratio = step_hz / report_hz;
    if (std::abs(ratio - std::round(ratio)) > 1e-9 || ratio < 1.0) {
      ctx.config_error("report_rate_hz", "a rate dividing the step rate " + std::to_string(step_hz) + " Hz", std::to_string(report_hz));
    } else {
      report_every_ = static_cast<std::uint64_t>(std::llround(ratio));
    }
    p.dt_s = 1.0 / step_hz;
    try {
      p.aircraft = aircraft::aircraft_params_from_map(values);
      sim_ = std::make_unique<AircraftSimulator>(p, ctx.seed());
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
        hold_ << c->thrust_n(), c->elevator_rad(), c->aileron_rad(), c->rudder_rad(), c->flap_rad();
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
      msg::ControlSurfaces s;
      s.thrust_n(r.achieved(0));
      s.elevator_rad(r.achieved(1));
      s.aileron_rad(r.achieved(2));
      s.rudder_rad(r.achieved(3));
      s.flap_rad(r.achieved(4));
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
      static const char* kKinds[] = {"clear", "effectiveness", "stuck", "floating"};
      const auto f = (kind >= 0 && kind < 4) ? make_failure(kKinds[kind], c.args()[2], 0.0) : std::nullopt;
      if (f && sim_->inject_failure(channel, *f)) {
        failures_.increment();
        ctx_.log().info("actuator failure on {}: {}", channel >= 0 && channel < 5 ? kChannels[static_cast<std::size_t>(channel)] : "?", kKinds[kind]);
      } else {
        ctx_.report_anomaly("ground command " + std::to_string(c.command_id()) + ": invalid actuator failure ignored");
      }
    }
  }

  void publish_state(const StepResult& r) {
    using namespace ocp::aircraft;
    const auto& x = r.truth;
    msg::VehicleState s;
    s.airspeed_mps(x(kV));
    s.alpha_rad(x(kAlpha));
    s.q_radps(x(kQ));
    s.theta_rad(x(kTheta));
    s.p_radps(x(kP));
    s.phi_rad(x(kPhi));
    s.r_radps(x(kR));
    s.psi_rad(x(kPsi));
    s.beta_rad(x(kBeta));
    s.x_m(x(kX));
    s.y_m(x(kY));
    s.h_m(x(kH));
    state_.publish(s);
  }

  // The report carries each sensor's newest sample; a bit is set when that sensor sampled at
  // any step since the last report.
  void accumulate(const SensorSample& s) {
    pending_mask_ |= s.valid_mask;
    last_ = s;
  }
  void publish_report() {
    msg::SensorReport m = to_report(last_, pending_mask_);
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

OCP_REGISTER_COMPONENT("ocp.sim.Aircraft", ocp::sim::AircraftSimComponent,
                       "SeaScan simulator: 6-DOF model, wind (steady, 1-cos gusts, Dryden), "
                       "actuators with failures, sensors (gyro, accel, air data, baro, GPS, attitude)");
