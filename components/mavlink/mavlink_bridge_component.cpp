// ocp.io.MavlinkBridge: the payload's MAVLink link to an autopilot (bridge.hpp over udp.hpp).
// Each `io` cycle reads every datagram waiting, parses it (mavlink.hpp), gives the frames to the
// bridge, publishes the vehicle state when the telemetry moved on, takes the newest way point
// stream's active way point as the position target, and sends what is due (heartbeat,
// setpoint, mode request). Over UDP the link's timing is the wall clock's (real time); over
// topics (`transport: topic`, datagram_link_component.hpp) a lockstep run is deterministic. README.md has
// ports, parameters, health.
#include "bridge.hpp"
#include "datagram_link_component.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <cmath>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace ocp::mavlink {

class MavlinkBridgeComponent final : public Component {
 public:
  explicit MavlinkBridgeComponent(ComponentContext& ctx)
      : ctx_(ctx),
        waypoints_(ctx.input<msg::Waypoints>("waypoints", {.max_age_s = 2.0, .required = false, .description = "the payload's way points (a planner republishes them at least every 2 s): while fresh, the active one is the position target streamed to the autopilot"})),
        state_(ctx.output<msg::VehicleState>("state", {.required = false, .description = "the vehicle from the autopilot's ATTITUDE and LOCAL_POSITION_NED (airspeed: the ground speed; no flow angles in that telemetry)"})),
        sent_(ctx.counter("sent")), received_(ctx.counter("received")), setpoints_(ctx.counter("setpoints")),
        mode_requests_(ctx.counter("mode_requests")), stale_(ctx.counter("stale_targets")), bad_crc_(ctx.counter("bad_crc")),
        unknown_(ctx.counter("unknown_messages")), link_losses_(ctx.counter("link_losses")) {
    BridgeParams bp;
    ctx.params("", bp);
    UdpParams up;
    up.bind_port = 14540;
    up.remote_port = 14580;
    link_.emplace(ctx, up);
    ctx.periodic("io", this, &MavlinkBridgeComponent::io, {.default_rate_hz = 50.0, .description = "datagrams in, state out, setpoints and heartbeats out"});
    bridge_.emplace(bp);
  }

 private:
  void io(const Tick& tick) {
    std::string error;
    const auto datagrams = link_->receive(&error);
    if (!error.empty()) ctx_.report_anomaly("mavlink: no link: " + error);
    if (!datagrams) return;
    const double t = tick.time_s();
    for (const auto& d : *datagrams)
      for (const Frame& f : parser_.feed(d)) bridge_->receive(f, t);
    // The newest way points while fresh: the target re-asserted every cycle; a planner gone
    // silent for the port's max age stops the stream (the bridge never sends it as new).
    if (waypoints_.bound() && waypoints_.fresh() && !waypoints_.latest()->waypoints().empty()) {
      const msg::Waypoints& w = *waypoints_.latest();
      const std::size_t i = std::min<std::size_t>(w.current(), w.waypoints().size() - 1);
      const auto& p = w.waypoints()[i].position_m();
      bridge_->set_target(p[0], p[1], p[2], t, basis_ms(w.basis_stamp_ns()));
    }
    publish_state();
    for (const auto& f : bridge_->frames_due(t)) link_->send(f);
    const bool alive = bridge_->link_alive(t);
    if (was_alive_ && !alive) {
      link_losses_.increment();
      ctx_.report_anomaly("mavlink: link lost: nothing from the autopilot for " + std::to_string(bridge_->params().link_timeout_s) + " s");
    }
    was_alive_ = alive;
    const BridgeCounts& c = bridge_->counts();
    sent_.set(static_cast<std::int64_t>(c.sent));
    received_.set(static_cast<std::int64_t>(c.received));
    setpoints_.set(static_cast<std::int64_t>(c.setpoints));
    mode_requests_.set(static_cast<std::int64_t>(c.mode_requests));
    stale_.set(static_cast<std::int64_t>(c.stale_targets));
    bad_crc_.set(static_cast<std::int64_t>(parser_.counts().bad_crc));
    unknown_.set(static_cast<std::int64_t>(parser_.counts().unknown_message));
  }

  void publish_state() {
    const Telemetry& m = bridge_->telemetry();
    if (!state_.bound() || !std::isfinite(m.attitude_t_s) || !std::isfinite(m.position_t_s)) return;
    if (m.attitude_t_s == published_attitude_s_ && m.position_t_s == published_position_s_) return;
    published_attitude_s_ = m.attitude_t_s;
    published_position_s_ = m.position_t_s;
    msg::VehicleState s;
    s.airspeed_mps(std::sqrt(m.v_north * m.v_north + m.v_east * m.v_east + m.v_down * m.v_down));
    s.alpha_rad(0.0);
    s.beta_rad(0.0);
    s.phi_rad(m.roll), s.theta_rad(m.pitch), s.psi_rad(m.yaw);
    s.p_radps(m.p), s.q_radps(m.q), s.r_radps(m.r);
    s.x_m(m.north), s.y_m(m.east), s.h_m(-m.down);
    state_.publish(s);
    // Which telemetry this state is (its stamp, set by publish): a planner's way points name the
    // state they were decided from, the setpoint then names the autopilot's sample time.
    published_.push_back({s.header().stamp_ns(), m.position_boot_ms});
    if (published_.size() > 256) published_.pop_front();
  }

  /// The autopilot's sample time of the state published with this stamp (0: not one of ours,
  /// or too old).
  std::uint32_t basis_ms(std::int64_t stamp_ns) const {
    if (stamp_ns == 0) return 0;
    for (auto it = published_.rbegin(); it != published_.rend(); ++it)
      if (it->first == stamp_ns) return it->second;
    return 0;
  }

  ComponentContext ctx_;  // a copy: the constructor's argument does not outlive construction
  Input<msg::Waypoints> waypoints_;
  Output<msg::VehicleState> state_;
  Counter sent_, received_, setpoints_, mode_requests_, stale_, bad_crc_, unknown_, link_losses_;
  std::optional<Bridge> bridge_;
  std::optional<DatagramLink> link_;
  Parser parser_;
  bool was_alive_ = false;
  double published_attitude_s_ = std::nan(""), published_position_s_ = std::nan("");
  std::deque<std::pair<std::int64_t, std::uint32_t>> published_;  // (state stamp, autopilot time_boot_ms)
};

}  // namespace ocp::mavlink

OCP_REGISTER_COMPONENT("ocp.io.MavlinkBridge", ocp::mavlink::MavlinkBridgeComponent,
                       "the payload's MAVLink v2 link to an autopilot over UDP: telemetry in, position "
                       "setpoints (PX4 offboard or ArduPlane guided) and heartbeats out");
