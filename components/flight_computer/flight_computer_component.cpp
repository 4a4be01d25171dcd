// ocp.fc.FlightComputer: the SE555 autopilot analog as a component. Core: flight_computer.hpp
// (inner loops, guidance, modes). The mode and its pattern come from the descriptor; at run
// time the payload may stream way points (external mode) or surface commands (pass-through,
// with fallback on timeout), and the ground station may send goto / loiter commands.
#include "excitation.hpp"
#include "flight_computer.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/param_struct.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ocp::fc {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::uint8_t ap_mode(Mode m) {
  switch (m) {
    case Mode::kWaypoints: return msg::kApModeWaypoints;
    case Mode::kOrbit: return msg::kApModeOrbit;
    case Mode::kBox:
    case Mode::kBowTie: return msg::kApModePattern;
    case Mode::kExternal: return msg::kApModeExternal;
    case Mode::kPassThrough: return msg::kApModePassThrough;
    case Mode::kHold: return msg::kApModeHold;
  }
  return msg::kApModeHold;
}

}  // namespace

class FlightComputerComponent final : public Component {
 public:
  explicit FlightComputerComponent(ComponentContext& ctx)
      : ctx_(ctx),
        state_(ctx.input<msg::VehicleState>("state", {.max_age_s = 0.2, .description = "navigation state (eq. 32): the autopilot's own solution"})),
        sensors_(ctx.input<msg::SensorReport>("sensors", {.max_age_s = 1.0, .required = false, .description = "GPS velocity for the ground course (wind)"})),
        waypoints_(ctx.input<msg::Waypoints>("waypoints", {.policy = InputPolicy::kQueue, .depth = 8, .required = false, .description = "external way-point stream (payload planner), used in external mode"})),
        payload_(ctx.input<msg::ControlSurfaces>("payload_surfaces", {.policy = InputPolicy::kQueue, .depth = 8, .required = false, .description = "payload surface commands: pass-through while they keep coming"})),
        ground_(ctx.input<msg::GroundCommand>("ground", {.policy = InputPolicy::kQueue, .required = false, .description = "goto_waypoint, loiter"})),
        surfaces_(ctx.output<msg::ControlSurfaces>("surfaces", {.description = "thrust and surface commands (eq. 33)"})),
        status_(ctx.output<msg::AutopilotStatus>("status", {.required = false, .description = "mode, errors, commands, flags"})),
        nav_invalid_(ctx.counter("nav_invalid_steps")),
        rejected_(ctx.counter("rejected_commands")),
        passthrough_timeouts_(ctx.counter("passthrough_timeouts")) {
    std::map<std::string, double> gains;
    for (const auto& info : flight_computer_param_info()) {
      if (info.is_integer)
        gains[info.key] = static_cast<double>(ctx.param<std::int64_t>(
            "autopilot." + info.key, {.unit = info.unit, .default_value = static_cast<std::int64_t>(info.default_value), .description = info.description}));
      else
        gains[info.key] = ctx.param<double>("autopilot." + info.key, {.unit = info.unit, .default_value = info.default_value, .description = info.description});
    }
    const auto mode = ctx.param<std::string>("mode", {.default_value = "hold", .description = "initial mode",
                                                      .choices = {"hold", "waypoints", "orbit", "box", "bow_tie", "external", "passthrough"}});
    const double alt = ctx.param<double>("altitude_m", {.unit = "m", .default_value = 100.0, .description = "orbit, box and external default altitude"});
    const double speed = ctx.param<double>("airspeed_mps", {.unit = "m/s", .default_value = 0.0, .description = "commanded airspeed; <= 0: cruise"});
    // Pattern geometry (box, bow_tie, orbit).
    const double cn = ctx.param<double>("pattern.center_north_m", {.unit = "m", .default_value = 0.0});
    const double ce = ctx.param<double>("pattern.center_east_m", {.unit = "m", .default_value = 0.0});
    const double len = ctx.param<double>("pattern.length_m", {.unit = "m", .default_value = 800.0, .min = 1.0});
    const double wid = ctx.param<double>("pattern.width_m", {.unit = "m", .default_value = 400.0, .min = 1.0});
    const double hdg = kDeg * ctx.param<double>("pattern.heading_deg", {.unit = "deg", .default_value = 0.0});
    const double alt_b = ctx.param<double>("pattern.altitude_b_m", {.unit = "m", .default_value = 150.0, .description = "bow_tie: second diagonal's altitude (first: altitude_m)"});
    const double radius = ctx.param<double>("pattern.radius_m", {.unit = "m", .default_value = 150.0, .min = 1.0, .description = "orbit radius"});
    const auto dir = ctx.param<std::int64_t>("pattern.direction", {.default_value = 1, .min = -1.0, .max = 1.0, .description = "+1 clockwise, -1 counter-clockwise"});
    const bool loop = ctx.param<bool>("loop", {.default_value = false, .description = "waypoints: start again after the last"});
    WaypointPlan plan;
    plan.loop = loop;
    const ConfigNode* table = ctx.param_table("waypoints", "way-point list: {north_m, east_m, altitude_m, airspeed_mps}");
    for (TableRow& row : table_rows(ctx, table, "waypoints")) {
      Waypoint w;
      w.north_m = row.get<double>("north_m", {.unit = "m"});
      w.east_m = row.get<double>("east_m", {.unit = "m"});
      w.altitude_m = row.get<double>("altitude_m", {.unit = "m", .default_value = alt});
      w.airspeed_mps = row.get<double>("airspeed_mps", {.unit = "m/s", .default_value = speed});
      if (row.finish()) plan.waypoints.push_back(w);
    }
    if (mode == "waypoints" && plan.waypoints.empty() && table == nullptr)
      ctx.config_error("waypoints", "a way-point list for mode waypoints", "nothing");
    external_altitude_m_ = alt;
    try {
      fc_ = std::make_unique<FlightComputer>(flight_computer_params_from_map(gains));
      bool ok = true;
      if (mode == "waypoints") ok = plan.waypoints.empty() || fc_->command_waypoints(plan);
      if (mode == "orbit") ok = fc_->command_orbit({cn, ce, radius, alt, speed, static_cast<int>(dir)});
      if (mode == "box") ok = fc_->command_box({cn, ce, len, wid, hdg, alt, speed, dir >= 0 ? 1 : -1});
      if (mode == "bow_tie") ok = fc_->command_bow_tie({cn, ce, len, wid, hdg, alt, alt_b, speed});
      if (!ok) ctx.config_error("mode", "a valid " + mode + " command", "parameters the flight computer rejected");
      last_ = fc_->trim_command();
    } catch (const std::invalid_argument& e) {
      ctx.config_error("autopilot", "parameters the flight computer accepts", e.what());
    }
    external_mode_ = mode == "external";
    excitation_.start_s = ctx.param<double>("excitation.start_s", {.unit = "s", .default_value = 10.0, .min = 0.0, .description = "first doublet (system identification)"});
    excitation_.spacing_s = ctx.param<double>("excitation.spacing_s", {.unit = "s", .default_value = 10.0, .min = 0.01, .description = "between doublets; channels take turns: elevator, aileron, rudder"});
    excitation_.pulse_s = ctx.param<double>("excitation.pulse_s", {.unit = "s", .default_value = 0.5, .min = 0.001, .description = "half-width of a doublet"});
    excitation_.elevator_rad = kDeg * ctx.param<double>("excitation.elevator_deg", {.unit = "deg", .default_value = 0.0, .description = "doublet amplitude; 0: none"});
    excitation_.aileron_rad = kDeg * ctx.param<double>("excitation.aileron_deg", {.unit = "deg", .default_value = 0.0});
    excitation_.rudder_rad = kDeg * ctx.param<double>("excitation.rudder_deg", {.unit = "deg", .default_value = 0.0});
    ctx.periodic("control", this, &FlightComputerComponent::control, {.default_rate_hz = 50.0, .description = "guidance and inner loops"});
  }

 private:
  void control(const Tick& tick) {
    if (!fc_) return;
    const double t = tick.time_s();
    for (const auto& g : ground_.take()) handle_ground(g);
    for (const auto& w : waypoints_.take()) handle_waypoints(w, t);
    for (const auto& p : payload_.take()) {
      if (!fc_->command_passthrough({p.thrust_n(), p.elevator_rad(), p.aileron_rad(), p.rudder_rad(), p.flap_rad()}, t))
        rejected_.increment();
    }
    NavState nav = NavState::Constant(std::numeric_limits<double>::quiet_NaN());
    if (const auto* s = state_.latest(); s != nullptr && state_.fresh()) {
      nav << s->airspeed_mps(), s->alpha_rad(), s->q_radps(), s->theta_rad(), s->p_radps(), s->phi_rad(),
          s->r_radps(), s->psi_rad(), s->beta_rad(), s->x_m(), s->y_m(), s->h_m();
    }
    std::optional<Eigen::Vector3d> vg;
    if (const auto* r = sensors_.latest(); r != nullptr && sensors_.fresh()) {
      const auto& v = r->gps_velocity_mps();
      if (std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2])) vg = Eigen::Vector3d(v[0], v[1], -v[2]);
    }
    // A period from the descriptor's rate, not from wall-clock differences: lockstep-exact.
    const StepResult r = fc_->step(nav, t, tick.period_s(), vg);
    const auto& st = r.status;
    if (!st.nav_valid) nav_invalid_.increment();
    if (st.passthrough_timed_out) passthrough_timeouts_.increment();
    msg::ControlSurfaces out;
    // Doublets on top of the loops' commands (not in pass-through: the payload commands then).
    const auto ex = (excitation_.enabled() && st.mode != Mode::kPassThrough && st.nav_valid)
                        ? excitation_at(excitation_, t)
                        : std::array<double, 3>{0.0, 0.0, 0.0};
    const auto& prm = fc_->params();
    out.thrust_n(r.command.thrust_n);
    out.elevator_rad(std::clamp(r.command.elevator_rad + ex[0], -prm.elevator_limit_rad, prm.elevator_limit_rad));
    out.aileron_rad(std::clamp(r.command.aileron_rad + ex[1], -prm.aileron_limit_rad, prm.aileron_limit_rad));
    out.rudder_rad(std::clamp(r.command.rudder_rad + ex[2], -prm.rudder_limit_rad, prm.rudder_limit_rad));
    out.flap_rad(r.command.flap_rad);
    surfaces_.publish(out);
    msg::AutopilotStatus a;
    a.mode(st.nav_valid ? ap_mode(st.mode) : msg::kApModeHold);
    a.waypoint_index(static_cast<std::uint16_t>(std::max(0, st.active_waypoint)));
    std::uint32_t flags = 0;
    if (!st.nav_valid) flags |= msg::kApNavInvalid;
    if (st.saturated.any_surface()) flags |= msg::kApSaturated;
    if (st.passthrough_timed_out) flags |= msg::kApPassThroughTimeout;
    if (st.plan_complete) flags |= msg::kApRouteComplete;
    a.flags(flags);
    a.cross_track_m(st.cross_track_error_m);
    a.altitude_error_m(st.altitude_error_m);
    a.airspeed_error_mps(st.airspeed_error_mps);
    a.bank_command_rad(st.bank_command_rad);
    a.pitch_command_rad(st.pitch_command_rad);
    a.course_command_rad(st.course_command_rad);
    status_.publish(a);
  }

  void handle_waypoints(const msg::Waypoints& w, double t) {
    if (!external_mode_ || w.waypoints().empty()) return;
    const std::size_t i = std::min<std::size_t>(w.current(), w.waypoints().size() - 1);
    const auto& p = w.waypoints()[i];
    ExternalTarget target;
    target.north_m = p.position_m()[0];
    target.east_m = p.position_m()[1];
    target.altitude_m = p.position_m()[2];
    target.airspeed_mps = p.airspeed_mps();
    if (i > 0) {
      target.has_start = true;
      target.start_north_m = w.waypoints()[i - 1].position_m()[0];
      target.start_east_m = w.waypoints()[i - 1].position_m()[1];
    }
    if (i + 1 < w.waypoints().size()) {  // the route goes on: fly by this one, onto the next leg
      target.has_next = true;
      target.next_north_m = w.waypoints()[i + 1].position_m()[0];
      target.next_east_m = w.waypoints()[i + 1].position_m()[1];
    }
    if (!fc_->command_external(target, t)) rejected_.increment();
  }

  void handle_ground(const msg::GroundCommand& g) {
    const std::string target = g.target().to_string();
    if (!target.empty() && target != ctx_.name()) return;
    const auto& a = g.args();
    bool ok = true;
    if (g.command() == msg::kCmdGotoWaypoint) {
      ok = fc_->command_waypoints({{Waypoint{a[0], a[1], a[2], std::isfinite(a[3]) ? a[3] : 0.0}}, false});
      external_mode_ = false;
    } else if (g.command() == msg::kCmdLoiter) {
      ok = fc_->command_orbit({a[0], a[1], std::abs(a[3]), a[2], 0.0, a[3] >= 0 ? 1 : -1});
      external_mode_ = false;
    } else {
      return;
    }
    if (!ok) {
      rejected_.increment();
      ctx_.report_anomaly("ground command " + std::to_string(g.command_id()) + " rejected by the flight computer");
    }
  }

  ComponentContext ctx_;  // a copy: the constructor's argument does not outlive construction
  Input<msg::VehicleState> state_;
  Input<msg::SensorReport> sensors_;
  Input<msg::Waypoints> waypoints_;
  Input<msg::ControlSurfaces> payload_;
  Input<msg::GroundCommand> ground_;
  Output<msg::ControlSurfaces> surfaces_;
  Output<msg::AutopilotStatus> status_;
  Counter nav_invalid_, rejected_, passthrough_timeouts_;
  std::unique_ptr<FlightComputer> fc_;
  SurfaceCommands last_;
  double external_altitude_m_ = 100.0;
  bool external_mode_ = false;
  ExcitationParams excitation_;
};

}  // namespace ocp::fc

OCP_REGISTER_COMPONENT("ocp.fc.FlightComputer", ocp::fc::FlightComputerComponent,
                       "SE555 autopilot analog: airspeed, altitude, course and attitude loops; "
                       "way points, orbit, box, bow-tie, external stream, pass-through");
