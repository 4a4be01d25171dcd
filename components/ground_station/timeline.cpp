#include "timeline.hpp"

#include <algorithm>
#include <cmath>

namespace ocp::gs {

const std::vector<std::string>& event_kind_names() {
  static const std::vector<std::string> names = {
      "start_component", "stop_component", "popup_obstacle", "remove_obstacle",
      "actuator_failure", "goto_waypoint", "loiter", "end_mission", "move_target"};
  return names;
}

std::optional<EventKind> event_kind_from_name(const std::string& name) {
  const auto& n = event_kind_names();
  const auto it = std::find(n.begin(), n.end(), name);
  if (it == n.end()) return std::nullopt;
  return static_cast<EventKind>(it - n.begin());
}

std::array<double, 2> point_ahead(const UavPose& uav, double ahead_m, double right_m) {
  // Heading psi from north, positive east: forward = (cos psi, sin psi), right = (-sin, cos).
  const double c = std::cos(uav.heading_rad);
  const double s = std::sin(uav.heading_rad);
  return {uav.north_m + ahead_m * c - right_m * s, uav.east_m + ahead_m * s + right_m * c};
}

Timeline::Timeline(std::vector<Event> events) : events_(std::move(events)) {
  std::stable_sort(events_.begin(), events_.end(),
                   [](const Event& a, const Event& b) { return a.at_s < b.at_s; });
}

std::vector<Event> Timeline::due(double t_s, const std::optional<UavPose>& uav) {
  std::vector<Event> out;
  waiting_for_uav_ = false;
  while (next_ < events_.size() && events_[next_].at_s <= t_s) {
    Event e = events_[next_];
    if (e.relative_to_uav) {
      if (!uav) {
        waiting_for_uav_ = true;  // later events wait too: the timeline keeps its order
        break;
      }
      const auto p = point_ahead(*uav, e.args[0], e.args[1]);
      e.args[0] = p[0];
      e.args[1] = p[1];
      e.relative_to_uav = false;
    }
    out.push_back(e);
    ++next_;
  }
  return out;
}

void ObstacleMap::place(const Obstacle& o) {
  remove(o.id);
  obstacles_.push_back(o);
}

bool ObstacleMap::remove(std::uint32_t id) {
  const auto it = std::remove_if(obstacles_.begin(), obstacles_.end(),
                                 [id](const Obstacle& o) { return o.id == id; });
  const bool found = it != obstacles_.end();
  obstacles_.erase(it, obstacles_.end());
  return found;
}

std::vector<Obstacle> ObstacleMap::at(double t_s) const {
  std::vector<Obstacle> out = obstacles_;
  for (auto& o : out) {
    const double dt = t_s - o.placed_at_s;
    o.north_m += o.v_north_mps * dt;
    o.east_m += o.v_east_mps * dt;
    o.placed_at_s = t_s;
  }
  return out;
}

}  // namespace ocp::gs
