// Ground station core: the mission timeline and the obstacle map it maintains. Middleware-free.
//
// The paper's ground station sends commands through the autopilot to the payload: starting and
// stopping estimators, placing obstacles for avoidance (the pop-up threat experiment), and, in
// this rebuild, failures and target moves. A mission lists them in its descriptor as a timeline;
// this core decides which events are due and turns "an obstacle d metres ahead of the UAV"
// into earth coordinates.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ocp::gs {

enum class EventKind {
  kStartComponent,
  kStopComponent,
  kPopupObstacle,
  kRemoveObstacle,
  kActuatorFailure,
  kGotoWaypoint,
  kLoiter,
  kEndMission,
  kMoveTarget,
};

/// Names as written in a descriptor ("popup_obstacle", ...), in EventKind order.
const std::vector<std::string>& event_kind_names();
std::optional<EventKind> event_kind_from_name(const std::string& name);

struct Event {
  double at_s = 0.0;               ///< mission time the event is due
  EventKind kind = EventKind::kEndMission;
  std::string target;              ///< component instance it is for ("" = every instance)
  std::array<double, 8> args{};    ///< as in idl/ground.idl, per kind
  /// Pop-up obstacle placed relative to the UAV: args[0] distance ahead along its heading,
  /// args[1] to the right of it; resolved when the event fires (needs the UAV's state).
  bool relative_to_uav = false;
  std::uint32_t id = 0;            ///< command id: position in the timeline, from 1
};

/// The UAV as the ground station sees it (its telemetry).
struct UavPose {
  double north_m = 0.0;
  double east_m = 0.0;
  double up_m = 0.0;
  double heading_rad = 0.0;
};

/// Earth position of a point `ahead_m` along the heading and `right_m` to its right.
std::array<double, 2> point_ahead(const UavPose& uav, double ahead_m, double right_m);

class Timeline {
 public:
  Timeline() = default;
  /// Events sorted by time (stable: events at the same time keep their order).
  explicit Timeline(std::vector<Event> events);

  /// Events due at time t (at_s <= t) not yet issued, in order; marks them issued.
  /// `uav` resolves relative placements; an event that needs it while it is absent stays
  /// pending (and `waiting_for_uav()` says so) until the UAV state arrives.
  std::vector<Event> due(double t_s, const std::optional<UavPose>& uav);

  bool waiting_for_uav() const { return waiting_for_uav_; }
  std::size_t pending() const { return events_.size() - next_; }
  const std::vector<Event>& events() const { return events_; }

 private:
  std::vector<Event> events_;
  std::size_t next_ = 0;
  bool waiting_for_uav_ = false;
};

struct Obstacle {
  std::uint32_t id = 0;
  double north_m = 0.0;
  double east_m = 0.0;
  double v_north_mps = 0.0;
  double v_east_mps = 0.0;
  double radius_m = 0.0;
  double placed_at_s = 0.0;        ///< centre is (north, east) at this time, then moves
};

/// The obstacles known to the ground station; moving ones move at constant velocity.
class ObstacleMap {
 public:
  /// Adds or replaces (same id) an obstacle.
  void place(const Obstacle& o);
  bool remove(std::uint32_t id);
  /// The obstacles with their centres at time t.
  std::vector<Obstacle> at(double t_s) const;
  std::size_t size() const { return obstacles_.size(); }

 private:
  std::vector<Obstacle> obstacles_;
};

}  // namespace ocp::gs
