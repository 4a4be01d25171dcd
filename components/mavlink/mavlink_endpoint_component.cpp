// ocp.fc.MavlinkEndpoint: the vehicle side of the MAVLink link (vehicle_link.hpp over udp.hpp),
// beside the flight computer. Each `io` cycle reads the payload's datagrams, steps the link with
// the vehicle state (the failsafe), sends heartbeats, telemetry and replies, and drives the
// flight computer: in the external mode the payload's setpoint as a way point stream (its
// `waypoints` input), on a failsafe a loiter command where the aircraft is, on resumption the
// external mode again (its `ground` input). Over UDP in real time; over topics
// (`transport: topic`, datagram_link_component.hpp) deterministic in lockstep. README.md has ports and
// parameters.
#include "datagram_link_component.hpp"
#include "vehicle_link.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <cmath>
#include <memory>
#include <optional>
#include <string>

namespace ocp::mavlink {

/// The endpoint's own parameters beside the link's.
struct EndpointParams {
  double loiter_radius_m = 150.0;
  std::string flight_computer;  ///< the instance the commands are for ("" = every instance)
  template <class V>
  void visit(V& v) {
    v("loiter_radius_m", loiter_radius_m, {.unit = "m", .min = 10.0, .max = 5000.0, .description = "the failsafe's orbit (clockwise)"});
    v("flight_computer", flight_computer, {.description = "the flight computer instance the commands are for; empty: every instance"});
  }
};

class MavlinkEndpointComponent final : public Component {
 public:
  explicit MavlinkEndpointComponent(ComponentContext& ctx)
      : ctx_(ctx),
        state_(ctx.input<msg::VehicleState>("state", {.max_age_s = 0.5, .description = "the vehicle, reported as ATTITUDE and LOCAL_POSITION_NED"})),
        waypoints_(ctx.output<msg::Waypoints>("waypoints", {.description = "the payload's setpoint as a way point stream (the flight computer's external mode)"})),
        commands_(ctx.output<msg::GroundCommand>("commands", {.description = "loiter on a failsafe, external mode on resumption (the flight computer's ground input)"})),
        failsafes_(ctx.counter("failsafes")), resumptions_(ctx.counter("resumptions")), received_(ctx.counter("received")),
        bad_crc_(ctx.counter("bad_crc")), latency_samples_(ctx.counter("latency_samples")),
        latency_p50_(ctx.counter("latency_p50_ms")), latency_p99_(ctx.counter("latency_p99_ms")),
        latency_max_(ctx.counter("latency_max_ms")) {
    VehicleLinkParams lp;
    ctx.params("", lp);
    ctx.params("", ep_);
    UdpParams up;
    up.bind_port = 14580;
    up.remote_port = 14540;
    datagrams_.emplace(ctx, up);
    ctx.periodic("io", this, &MavlinkEndpointComponent::io, {.default_rate_hz = 50.0, .description = "datagrams in, failsafe, telemetry out, flight computer commands"});
    link_.emplace(lp);
  }

 private:
  void io(const Tick& tick) {
    std::string error;
    const auto datagrams = datagrams_->receive(&error);
    if (!error.empty()) ctx_.report_anomaly("mavlink: no link: " + error);
    if (!datagrams) return;
    const double t = tick.time_s();
    for (const auto& d : *datagrams)
      for (const Frame& f : parser_.feed(d)) {
        link_->receive(f, t);
        received_.increment();
      }
    VehicleReport r;
    if (const auto* s = state_.latest(); s != nullptr && state_.fresh()) {
      const double V = s->airspeed_mps();
      r.north = s->x_m(), r.east = s->y_m(), r.down = -s->h_m();
      r.v_north = V * std::cos(s->psi_rad()), r.v_east = V * std::sin(s->psi_rad());  // air-relative: the state has no ground velocity
      r.roll = s->phi_rad(), r.pitch = s->theta_rad(), r.yaw = s->psi_rad();
      r.p = s->p_radps(), r.q = s->q_radps(), r.r = s->r_radps();
      r.sample_t_s = to_seconds(s->header().stamp_ns());
    }
    for (const auto& f : link_->step(t, r)) datagrams_->send(f);
    for (const VehicleLink::Transition& x : link_->take_transitions()) transition(x);
    if (link_->mode() == VehicleLink::Mode::kExternal && link_->target()) {
      const std::array<double, 4> tg = *link_->target();
      msg::Waypoints w;
      w.current(0);
      msg::Waypoint p;
      p.position_m({tg[0], tg[1], tg[2]});
      w.waypoints().push_back(p);
      waypoints_.publish(w);
    }
    bad_crc_.set(static_cast<std::int64_t>(parser_.counts().bad_crc));
    const LatencyStats& l = link_->latency();
    if (static_cast<std::int64_t>(l.count()) != latency_samples_.value()) {
      latency_samples_.set(static_cast<std::int64_t>(l.count()));
      latency_p50_.set(l.quantile(0.5));
      latency_p99_.set(l.quantile(0.99));
      latency_max_.set(l.max());
    }
  }

  void transition(const VehicleLink::Transition& x) {
    msg::GroundCommand c;
    c.command_id(++command_id_);
    c.target(ep_.flight_computer);
    if (x.to == VehicleLink::Mode::kFailsafeLoiter) {
      failsafes_.increment();
      const auto centre = link_->loiter_center();
      c.command(msg::kCmdLoiter);
      c.args({centre[0], centre[1], centre[2], ep_.loiter_radius_m, 0, 0, 0, 0});
      ctx_.report_anomaly(std::string("mavlink: failsafe: ") + x.why + ": loiter at the present position");
    } else if (x.to == VehicleLink::Mode::kExternal) {
      if (x.from == VehicleLink::Mode::kFailsafeLoiter) resumptions_.increment();
      c.command(msg::kCmdExternal);
    } else {
      return;
    }
    commands_.publish(c);
  }

  ComponentContext ctx_;  // a copy: the constructor's argument does not outlive construction
  Input<msg::VehicleState> state_;
  Output<msg::Waypoints> waypoints_;
  Output<msg::GroundCommand> commands_;
  Counter failsafes_, resumptions_, received_, bad_crc_;
  Counter latency_samples_, latency_p50_, latency_p99_, latency_max_;  // end-to-end, see LatencyStats
  EndpointParams ep_;
  std::optional<VehicleLink> link_;
  std::optional<DatagramLink> datagrams_;
  Parser parser_;
  std::uint32_t command_id_ = 0;
};

}  // namespace ocp::mavlink

OCP_REGISTER_COMPONENT("ocp.fc.MavlinkEndpoint", ocp::mavlink::MavlinkEndpointComponent,
                       "the vehicle side of the MAVLink link beside the flight computer: external mode on "
                       "request, failsafe loiter when the payload's setpoints stop, telemetry out");
