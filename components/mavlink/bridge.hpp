// The payload side of the autopilot link (middleware-free; the component ocp.io.MavlinkBridge
// is the adapter): what the payload sends an autopilot over MAVLink and when, and what it
// makes of the autopilot's telemetry. Time is given by the caller (no clock inside).
//
//  - heartbeats at heartbeat_rate_hz (an onboard computer: MAV_TYPE_ONBOARD_CONTROLLER);
//  - the payload's position target streamed at setpoint_rate_hz while it is fresh (never an
//    old target sent as new: a target older than max_target_age_s stops the stream):
//      PX4: SET_POSITION_TARGET_LOCAL_NED (position only), and after offboard_after_s of
//           stream a request for offboard mode (COMMAND_LONG MAV_CMD_DO_SET_MODE, PX4 main
//           mode 6), repeated each second until the autopilot's heartbeat says offboard — PX4
//           accepts offboard only after receiving setpoints above 2 Hz;
//      ArduPilot Plane: MISSION_ITEM_INT with current = 2 (a guided-mode target, global
//           coordinates from the local ones by a flat earth about origin_lat/lon) and a
//           request for GUIDED (custom mode 15) the same way;
//  - telemetry in: ATTITUDE and LOCAL_POSITION_NED become a vehicle state, HEARTBEAT the
//    autopilot's mode; the link is alive while anything arrived within link_timeout_s.
#pragma once

#include "mavlink.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace ocp::mavlink {

struct BridgeParams {
  enum class Autopilot { kPx4, kArduPlane };
  Autopilot autopilot = Autopilot::kPx4;
  int system_id = 1;             ///< the payload's (an onboard computer shares the vehicle's system id)
  int component_id = 191;        ///< MAV_COMP_ID_ONBOARD_COMPUTER
  int target_system = 1, target_component = 1;
  double setpoint_rate_hz = 20.0;
  double heartbeat_rate_hz = 1.0;
  double offboard_after_s = 1.0;
  double max_target_age_s = 0.5;
  double link_timeout_s = 1.5;
  double origin_lat_deg = 0.0, origin_lon_deg = 0.0;  ///< ArduPlane: the local frame's origin

  template <class V>
  void visit(V& v) {
    v("autopilot", autopilot, {.description = "px4: offboard position setpoints; ardupilot: guided MISSION_ITEM_INT", .choices = {"px4", "ardupilot"}});
    v("system_id", system_id, {.min = 1.0, .max = 255.0});
    v("component_id", component_id, {.min = 1.0, .max = 255.0});
    v("target_system", target_system, {.min = 1.0, .max = 255.0});
    v("target_component", target_component, {.min = 0.0, .max = 255.0});
    v("setpoint_rate_hz", setpoint_rate_hz, {.unit = "Hz", .min = 2.5, .max = 200.0, .description = "PX4 leaves offboard below 2 Hz"});
    v("heartbeat_rate_hz", heartbeat_rate_hz, {.unit = "Hz", .min = 0.2, .max = 50.0});
    v("offboard_after_s", offboard_after_s, {.unit = "s", .min = 0.0, .max = 60.0, .description = "stream this long before asking for the external mode"});
    v("max_target_age_s", max_target_age_s, {.unit = "s", .min = 0.01, .max = 60.0, .description = "an older target is not streamed"});
    v("link_timeout_s", link_timeout_s, {.unit = "s", .min = 0.05, .max = 600.0});
    v("origin_lat_deg", origin_lat_deg, {.unit = "deg", .min = -90.0, .max = 90.0});
    v("origin_lon_deg", origin_lon_deg, {.unit = "deg", .min = -180.0, .max = 180.0});
  }
};

/// The vehicle as its telemetry says (NED position and velocity, attitude, body rates).
struct Telemetry {
  double attitude_t_s = std::numeric_limits<double>::quiet_NaN();
  double roll = 0, pitch = 0, yaw = 0, p = 0, q = 0, r = 0;
  double position_t_s = std::numeric_limits<double>::quiet_NaN();
  std::uint32_t position_boot_ms = 0;  ///< the autopilot's sample time of the position (its time_boot_ms)
  double north = 0, east = 0, down = 0, v_north = 0, v_east = 0, v_down = 0;
  std::optional<std::uint32_t> custom_mode;  ///< the autopilot's, from its heartbeat
  std::uint8_t base_mode = 0;
};

struct BridgeCounts {
  std::uint64_t sent = 0, received = 0, setpoints = 0, mode_requests = 0, stale_targets = 0, heartbeats_received = 0;
};

class Bridge {
 public:
  explicit Bridge(BridgeParams params) : p_(std::move(params)) {}

  /// A frame from the autopilot at time t.
  void receive(const Frame& f, double t_s);
  /// The payload's position target (north, east, up in the local frame) as of t, computed from
  /// the autopilot's telemetry sampled at basis_ms (its time_boot_ms; 0: not known). The
  /// setpoint carries basis_ms as its time_boot_ms: the autopilot's end-to-end latency.
  void set_target(double north_m, double east_m, double up_m, double t_s, std::uint32_t basis_ms = 0);
  /// The messages due at t (heartbeat, setpoint, mode request), in order.
  std::vector<Message> due(double t_s);
  /// Frames of them, sequence numbers counted.
  std::vector<std::vector<std::uint8_t>> frames_due(double t_s);

  bool link_alive(double t_s) const { return std::isfinite(last_rx_s_) && t_s - last_rx_s_ <= p_.link_timeout_s; }
  /// The autopilot reports the external mode (PX4 offboard, ArduPlane GUIDED).
  bool external_mode() const;
  const Telemetry& telemetry() const { return telemetry_; }
  const BridgeCounts& counts() const { return counts_; }
  const BridgeParams& params() const { return p_; }

 private:
  Message setpoint() const;
  Message mode_request() const;

  BridgeParams p_;
  Telemetry telemetry_;
  BridgeCounts counts_;
  double last_rx_s_ = std::numeric_limits<double>::quiet_NaN();
  std::optional<std::array<double, 4>> target_;  ///< north, east, up, time
  std::uint32_t target_basis_ms_ = 0;
  double next_heartbeat_s_ = 0.0, next_setpoint_s_ = 0.0, next_mode_request_s_ = 0.0;
  double stream_since_s_ = std::numeric_limits<double>::quiet_NaN();
  std::uint8_t seq_ = 0;
};

}  // namespace ocp::mavlink
