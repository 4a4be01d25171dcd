// The payload side of the autopilot link (bridge.hpp).
#include "bridge.hpp"

#include <array>
#include <numbers>

namespace ocp::mavlink {

namespace {

constexpr std::uint16_t kCmdDoSetMode = 176;       // MAV_CMD_DO_SET_MODE
constexpr std::uint8_t kModeFlagCustom = 1;        // MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
constexpr std::uint32_t kPx4MainOffboard = 6;      // PX4 custom main mode OFFBOARD (custom_mode bits 16-23)
constexpr std::uint32_t kArduPlaneGuided = 15;     // ArduPlane mode GUIDED
constexpr std::uint16_t kPositionOnly = 0x0DF8;    // type_mask: ignore velocity, acceleration, yaw, yaw rate
constexpr std::uint8_t kFrameLocalNed = 1;         // MAV_FRAME_LOCAL_NED
constexpr std::uint8_t kFrameGlobalRelativeAltInt = 6;
constexpr std::uint16_t kCmdNavWaypoint = 16;      // MAV_CMD_NAV_WAYPOINT
constexpr double kEarthRadiusM = 6378137.0;

}  // namespace

void Bridge::receive(const Frame& f, double t_s) {
  ++counts_.received;
  last_rx_s_ = t_s;
  const Message& m = f.message;
  switch (m.id()) {
    case 0:  // HEARTBEAT
      ++counts_.heartbeats_received;
      telemetry_.custom_mode = static_cast<std::uint32_t>(m.get_uint("custom_mode"));
      telemetry_.base_mode = static_cast<std::uint8_t>(m.get_uint("base_mode"));
      break;
    case 30:  // ATTITUDE
      telemetry_.attitude_t_s = t_s;
      telemetry_.roll = m.get("roll"), telemetry_.pitch = m.get("pitch"), telemetry_.yaw = m.get("yaw");
      telemetry_.p = m.get("rollspeed"), telemetry_.q = m.get("pitchspeed"), telemetry_.r = m.get("yawspeed");
      break;
    case 32:  // LOCAL_POSITION_NED
      telemetry_.position_t_s = t_s;
      telemetry_.position_boot_ms = static_cast<std::uint32_t>(m.get_uint("time_boot_ms"));
      telemetry_.north = m.get("x"), telemetry_.east = m.get("y"), telemetry_.down = m.get("z");
      telemetry_.v_north = m.get("vx"), telemetry_.v_east = m.get("vy"), telemetry_.v_down = m.get("vz");
      break;
    default:
      break;
  }
}

void Bridge::set_target(double north_m, double east_m, double up_m, double t_s, std::uint32_t basis_ms) {
  if (!std::isfinite(north_m) || !std::isfinite(east_m) || !std::isfinite(up_m) || !std::isfinite(t_s)) return;
  target_ = std::array<double, 4>{north_m, east_m, up_m, t_s};
  target_basis_ms_ = basis_ms;
}

bool Bridge::external_mode() const {
  if (!telemetry_.custom_mode) return false;
  if (p_.autopilot == BridgeParams::Autopilot::kPx4) return ((*telemetry_.custom_mode >> 16) & 0xFF) == kPx4MainOffboard;
  return *telemetry_.custom_mode == kArduPlaneGuided;
}

Message Bridge::setpoint() const {
  const auto& [north, east, up, t] = *target_;
  if (p_.autopilot == BridgeParams::Autopilot::kPx4) {
    Message m(*find("SET_POSITION_TARGET_LOCAL_NED"));
    m.set_uint("time_boot_ms", target_basis_ms_);  // the telemetry it was computed from (0: unknown)
    m.set_uint("target_system", static_cast<std::uint64_t>(p_.target_system));
    m.set_uint("target_component", static_cast<std::uint64_t>(p_.target_component));
    m.set_uint("coordinate_frame", kFrameLocalNed);
    m.set_uint("type_mask", kPositionOnly);
    m.set("x", north), m.set("y", east), m.set("z", -up);
    return m;
  }
  // ArduPlane guided: a MISSION_ITEM_INT with current = 2 (a "goto" target, not stored).
  const double lat0 = p_.origin_lat_deg * std::numbers::pi / 180.0;
  const double lat = p_.origin_lat_deg + north / kEarthRadiusM * 180.0 / std::numbers::pi;
  const double lon = p_.origin_lon_deg + east / (kEarthRadiusM * std::cos(lat0)) * 180.0 / std::numbers::pi;
  Message m(*find("MISSION_ITEM_INT"));
  m.set_uint("target_system", static_cast<std::uint64_t>(p_.target_system));
  m.set_uint("target_component", static_cast<std::uint64_t>(p_.target_component));
  m.set_uint("frame", kFrameGlobalRelativeAltInt);
  m.set_uint("command", kCmdNavWaypoint);
  m.set_uint("current", 2);
  m.set_int("x", static_cast<std::int64_t>(std::llround(lat * 1e7)));
  m.set_int("y", static_cast<std::int64_t>(std::llround(lon * 1e7)));
  m.set("z", up);
  return m;
}

Message Bridge::mode_request() const {
  Message m(*find("COMMAND_LONG"));
  m.set_uint("target_system", static_cast<std::uint64_t>(p_.target_system));
  m.set_uint("target_component", static_cast<std::uint64_t>(p_.target_component));
  m.set_uint("command", kCmdDoSetMode);
  m.set("param1", kModeFlagCustom);
  m.set("param2", p_.autopilot == BridgeParams::Autopilot::kPx4 ? kPx4MainOffboard : kArduPlaneGuided);
  return m;
}

std::vector<Message> Bridge::due(double t_s) {
  std::vector<Message> out;
  if (t_s >= next_heartbeat_s_) {
    Message hb(*find("HEARTBEAT"));
    hb.set_uint("type", 18);       // MAV_TYPE_ONBOARD_CONTROLLER
    hb.set_uint("autopilot", 8);   // MAV_AUTOPILOT_INVALID: not an autopilot
    hb.set_uint("system_status", 4);  // MAV_STATE_ACTIVE
    hb.set_uint("mavlink_version", 3);
    out.push_back(hb);
    next_heartbeat_s_ = t_s + 1.0 / p_.heartbeat_rate_hz;
  }
  const bool fresh = target_ && t_s - (*target_)[3] <= p_.max_target_age_s;
  if (target_ && !fresh && std::isfinite(stream_since_s_)) ++counts_.stale_targets;
  if (!fresh) {
    stream_since_s_ = std::numeric_limits<double>::quiet_NaN();  // an old target is never sent as new
  } else if (t_s >= next_setpoint_s_) {
    out.push_back(setpoint());
    ++counts_.setpoints;
    if (!std::isfinite(stream_since_s_)) stream_since_s_ = t_s;
    next_setpoint_s_ = t_s + 1.0 / p_.setpoint_rate_hz - 1e-9;
    if (t_s - stream_since_s_ >= p_.offboard_after_s && !external_mode() && t_s >= next_mode_request_s_) {
      out.push_back(mode_request());
      ++counts_.mode_requests;
      next_mode_request_s_ = t_s + 1.0;
    }
  }
  return out;
}

std::vector<std::vector<std::uint8_t>> Bridge::frames_due(double t_s) {
  std::vector<std::vector<std::uint8_t>> out;
  for (const Message& m : due(t_s)) {
    out.push_back(encode(m, Header{seq_++, static_cast<std::uint8_t>(p_.system_id), static_cast<std::uint8_t>(p_.component_id), 0, 0}));
    ++counts_.sent;
  }
  return out;
}

}  // namespace ocp::mavlink
