// The vehicle side of the autopilot link (vehicle_link.hpp).
#include "vehicle_link.hpp"

#include <algorithm>
#include <cmath>

namespace ocp::mavlink {

namespace {

constexpr std::uint16_t kCmdDoSetMode = 176;
constexpr std::uint32_t kPx4MainOffboard = 6;
constexpr std::uint32_t kPx4AutoLoiter = (4u << 16) | (3u << 24);  // main mode AUTO, sub mode LOITER
constexpr std::uint8_t kResultAccepted = 0, kResultTemporarilyRejected = 1;

}  // namespace

void LatencyStats::add(std::int64_t ms) {
  if (bins_.empty()) bins_.assign(static_cast<std::size_t>(kBins), 0);
  const std::int64_t b = std::clamp<std::int64_t>(ms, 0, kBins - 1);
  ++bins_[static_cast<std::size_t>(b)];
  max_ = count_ == 0 ? ms : std::max(max_, ms);
  ++count_;
}

std::int64_t LatencyStats::quantile(double q) const {
  if (count_ == 0) return -1;
  // The smallest bin with at least ceil(q n) samples at or below it (q = 1: the largest).
  const auto rank = static_cast<std::uint64_t>(std::max(1.0, std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (std::int64_t b = 0; b < kBins; ++b) {
    seen += bins_[static_cast<std::size_t>(b)];
    if (seen >= rank) return b;
  }
  return kBins - 1;
}

const char* to_string(VehicleLink::Mode m) {
  switch (m) {
    case VehicleLink::Mode::kOwn: return "own";
    case VehicleLink::Mode::kExternal: return "external";
    case VehicleLink::Mode::kFailsafeLoiter: return "failsafe_loiter";
  }
  return "?";
}

void VehicleLink::change(Mode to, double t_s, const std::string& why) {
  if (to == mode_) return;
  transitions_.push_back({t_s, mode_, to, why});
  mode_ = to;
}

std::vector<VehicleLink::Transition> VehicleLink::take_transitions() {
  std::vector<Transition> out;
  out.swap(transitions_);
  return out;
}

std::uint32_t VehicleLink::custom_mode() const { return mode_ == Mode::kExternal ? kPx4MainOffboard << 16 : kPx4AutoLoiter; }

void VehicleLink::receive(const Frame& f, double t_s) {
  const Message& m = f.message;
  if (m.id() == 84) {  // SET_POSITION_TARGET_LOCAL_NED (position)
    const double n = m.get("x"), e = m.get("y"), up = -m.get("z");
    if (!std::isfinite(n) || !std::isfinite(e) || !std::isfinite(up)) return;
    if (!target_ || t_s - (*target_)[3] > p_.max_setpoint_gap_s) stream_since_s_ = t_s;
    target_ = std::array<double, 4>{n, e, up, t_s};
    // time_boot_ms: the sample time of our telemetry the setpoint was computed from (0: the
    // payload did not say). Each basis counts once: the stream repeats a setpoint until the
    // next one.
    const std::uint64_t basis = m.get_uint("time_boot_ms");
    if (basis > last_basis_ms_ && static_cast<double>(basis) <= 1e3 * t_s + 1.0) {
      last_basis_ms_ = basis;
      latency_.add(std::llround(1e3 * t_s - static_cast<double>(basis)));
    }
  } else if (m.id() == 76 && m.get_uint("command") == kCmdDoSetMode) {
    const bool wants_external = static_cast<std::uint32_t>(m.get("param2")) == kPx4MainOffboard;
    const bool streaming = target_ && t_s - (*target_)[3] <= p_.max_setpoint_gap_s && t_s - stream_since_s_ >= p_.min_stream_s;
    Message ack(*find("COMMAND_ACK"));
    ack.set_uint("command", kCmdDoSetMode);
    if (wants_external && streaming) {
      change(Mode::kExternal, t_s, "requested by the payload, setpoints streaming");
      ack.set_uint("result", kResultAccepted);
    } else {
      ack.set_uint("result", kResultTemporarilyRejected);
    }
    ack.set_uint("target_system", f.header.sysid);
    ack.set_uint("target_component", f.header.compid);
    replies_.push_back(ack);
  }
}

std::vector<std::vector<std::uint8_t>> VehicleLink::step(double t_s, const VehicleReport& state) {
  last_state_ = state;
  if (mode_ == Mode::kExternal && (!target_ || t_s - (*target_)[3] > p_.failsafe_timeout_s)) {
    loiter_ = {state.north, state.east, -state.down};
    change(Mode::kFailsafeLoiter, t_s, "no setpoint for " + std::to_string(p_.failsafe_timeout_s) + " s");
  }
  std::vector<Message> out;
  out.swap(replies_);
  if (t_s >= next_heartbeat_s_) {
    Message hb(*find("HEARTBEAT"));
    hb.set_uint("type", 1);        // MAV_TYPE_FIXED_WING
    hb.set_uint("autopilot", 12);  // MAV_AUTOPILOT_PX4
    hb.set_uint("base_mode", 1);   // MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    hb.set_uint("custom_mode", custom_mode());
    hb.set_uint("system_status", 4);
    hb.set_uint("mavlink_version", 3);
    out.push_back(hb);
    next_heartbeat_s_ = t_s + 1.0 / p_.heartbeat_rate_hz - 1e-9;
  }
  if (t_s >= next_telemetry_s_) {
    // Stamped with the state's sample time (truncated to ms: a latency measured from it is
    // never below the true one).
    const double sampled = std::isfinite(state.sample_t_s) ? state.sample_t_s : t_s;
    const auto ms = static_cast<std::uint64_t>(std::max(0.0, std::floor(1e3 * sampled + 1e-6)));
    Message att(*find("ATTITUDE"));
    att.set_uint("time_boot_ms", ms);
    att.set("roll", state.roll), att.set("pitch", state.pitch), att.set("yaw", state.yaw);
    att.set("rollspeed", state.p), att.set("pitchspeed", state.q), att.set("yawspeed", state.r);
    out.push_back(att);
    Message pos(*find("LOCAL_POSITION_NED"));
    pos.set_uint("time_boot_ms", ms);
    pos.set("x", state.north), pos.set("y", state.east), pos.set("z", state.down);
    pos.set("vx", state.v_north), pos.set("vy", state.v_east), pos.set("vz", state.v_down);
    out.push_back(pos);
    next_telemetry_s_ = t_s + 1.0 / p_.telemetry_rate_hz - 1e-9;
  }
  std::vector<std::vector<std::uint8_t>> frames;
  for (const Message& m : out)
    frames.push_back(encode(m, Header{seq_++, static_cast<std::uint8_t>(p_.system_id), static_cast<std::uint8_t>(p_.component_id), 0, 0}));
  return frames;
}

}  // namespace ocp::mavlink
