// ocp.flight_computer.FlightComputer: the SE555 autopilot analog as a component. Core: flight_computer.hpp
// (inner loops, guidance, modes). The mode and its pattern come from the descriptor; at run
// time the payload may stream way points (external mode) or surface commands (pass-through,
// with fallback on timeout), and the ground station may send goto / loiter commands.
#include "excitation.hpp"
#include "flight_computer.hpp"

#include "components/aircraft_io/aircraft_io.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <algorithm>
#include <cmath>

namespace ocp::fc {
namespace {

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
    ctx.params("autopilot", params_);
    ctx.params("", plan_);
    ctx.params("excitation", excitation_);
    try {
      fc_ = std::make_unique<FlightComputer>(params_);
      if (!plan_.apply(*fc_))
        ctx.config_error("mode", std::string("a valid ") + FlightPlanConfig::kModeNames[static_cast<int>(plan_.mode)] + " command",
                         "parameters the flight computer rejected");
      last_ = fc_->trim_command();
    } catch (const std::invalid_argument& e) {
      ctx.config_error("autopilot", "parameters the flight computer accepts", e.what());
    }
    external_mode_ = plan_.mode == FlightPlanConfig::Kind::kExternal;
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
    if (const auto* s = state_.latest(); s != nullptr && state_.fresh()) nav = aircraft_io::to_state(*s);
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
    } else if (g.command() == msg::kCmdExternal) {
      external_mode_ = true;  // the next way points of the stream take over (command_external)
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
  FlightComputerParams params_;
  FlightPlanConfig plan_;
  ExcitationParams excitation_;
  bool external_mode_ = false;
};

}  // namespace ocp::fc

OCP_REGISTER_COMPONENT("ocp.flight_computer.FlightComputer", ocp::fc::FlightComputerComponent,
                       "SE555 autopilot analog: airspeed, altitude, course and attitude loops; "
                       "way points, orbit, box, bow-tie, external stream, pass-through");
