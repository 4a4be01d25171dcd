// The vehicle side of the autopilot link (middleware-free): what an autopilot does with a
// payload's MAVLink stream, as PX4 does in offboard mode. Time is given by the caller.
//
//  - the external mode (PX4 offboard) is entered on request (COMMAND_LONG MAV_CMD_DO_SET_MODE)
//    only while position setpoints stream and have streamed for min_stream_s; the request is
//    answered with COMMAND_ACK (accepted, or temporarily rejected);
//  - failsafe: in the external mode, no setpoint for failsafe_timeout_s (0.5 s by default; PX4's
//    offboard loss default is 1.0 s, ArduPlane's short failsafe 1.5 s) leaves it for loiter at
//    the position of that moment; the vehicle resumes the external mode only on a new request,
//    once setpoints stream again;
//  - heartbeats (a PX4 fixed wing: custom mode 6 << 16 in offboard, AUTO.LOITER otherwise) and
//    ATTITUDE + LOCAL_POSITION_NED from the vehicle state at telemetry_rate_hz.
#pragma once

#include "mavlink.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace ocp::mavlink {

struct VehicleLinkParams {
  int system_id = 1, component_id = 1;  ///< the autopilot's
  double failsafe_timeout_s = 0.5;
  double min_stream_s = 0.5;            ///< setpoints must have streamed this long before the external mode
  double max_setpoint_gap_s = 0.5;      ///< a gap longer than this restarts the stream count
  double telemetry_rate_hz = 50.0;
  double heartbeat_rate_hz = 1.0;

  template <class V>
  void visit(V& v) {
    v("system_id", system_id, {.min = 1.0, .max = 255.0});
    v("component_id", component_id, {.min = 1.0, .max = 255.0});
    v("failsafe_timeout_s", failsafe_timeout_s, {.unit = "s", .min = 0.05, .max = 60.0, .description = "no setpoint this long in the external mode: loiter"});
    v("min_stream_s", min_stream_s, {.unit = "s", .min = 0.0, .max = 60.0});
    v("max_setpoint_gap_s", max_setpoint_gap_s, {.unit = "s", .min = 0.01, .max = 60.0});
    v("telemetry_rate_hz", telemetry_rate_hz, {.unit = "Hz", .min = 1.0, .max = 500.0});
    v("heartbeat_rate_hz", heartbeat_rate_hz, {.unit = "Hz", .min = 0.2, .max = 50.0});
  }
};

/// The vehicle state the link reports (NED, rad).
struct VehicleReport {
  double north = 0, east = 0, down = 0, v_north = 0, v_east = 0, v_down = 0;
  double roll = 0, pitch = 0, yaw = 0, p = 0, q = 0, r = 0;
  double sample_t_s = std::numeric_limits<double>::quiet_NaN();  ///< when it was sampled (NaN: now)
};

/// End-to-end latency of the payload's loop as the vehicle sees it (whole milliseconds): from
/// the sample time of the telemetry a setpoint was computed from (the setpoint's time_boot_ms,
/// which the bridge sets to it) to the setpoint's arrival, once per new basis.
class LatencyStats {
 public:
  void add(std::int64_t ms);
  std::uint64_t count() const { return count_; }
  /// The q-quantile (0..1) of every sample so far, -1 before the first.
  std::int64_t quantile(double q) const;
  std::int64_t max() const { return count_ > 0 ? max_ : -1; }

 private:
  static constexpr std::int64_t kBins = 60000;  // 1 ms bins to 60 s; beyond: the last bin
  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
  std::int64_t max_ = 0;
};

class VehicleLink {
 public:
  enum class Mode { kOwn, kExternal, kFailsafeLoiter };
  struct Transition {
    double t_s;
    Mode from, to;
    std::string why;
  };

  explicit VehicleLink(VehicleLinkParams params) : p_(std::move(params)) {}

  /// A frame from the payload at t.
  void receive(const Frame& f, double t_s);
  /// Checks the failsafe at t (call every control step) and returns the frames due: COMMAND_ACK
  /// replies, heartbeat, telemetry of `state`.
  std::vector<std::vector<std::uint8_t>> step(double t_s, const VehicleReport& state);

  Mode mode() const { return mode_; }
  /// The newest setpoint (north, east, up) and its time.
  std::optional<std::array<double, 4>> target() const { return target_; }
  /// Where the failsafe loiter is centred (north, east, up).
  std::array<double, 3> loiter_center() const { return loiter_; }
  /// Every mode change, in order (taken: the list is emptied).
  std::vector<Transition> take_transitions();
  const LatencyStats& latency() const { return latency_; }

 private:
  void change(Mode to, double t_s, const std::string& why);
  std::uint32_t custom_mode() const;

  VehicleLinkParams p_;
  Mode mode_ = Mode::kOwn;
  std::optional<std::array<double, 4>> target_;
  double stream_since_s_ = std::numeric_limits<double>::quiet_NaN();
  std::array<double, 3> loiter_{0, 0, 0};
  VehicleReport last_state_;
  std::vector<Message> replies_;
  std::vector<Transition> transitions_;
  LatencyStats latency_;
  std::uint64_t last_basis_ms_ = 0;
  double next_heartbeat_s_ = 0.0, next_telemetry_s_ = 0.0;
  std::uint8_t seq_ = 0;
};

const char* to_string(VehicleLink::Mode m);

}  // namespace ocp::mavlink
