// ocp.ground_station.GroundStation: the mission timeline of a descriptor, published as ground commands, and
// the obstacle map those commands build, published as the obstacle set. Core: timeline.hpp.
#include "timeline.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/param_struct.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <limits>

namespace ocp::gs {
namespace {

const std::vector<std::string> kChannels = {"thrust", "elevator", "aileron", "rudder", "flap"};
const std::vector<std::string> kFailureKinds = {"clear", "effectiveness", "stuck", "floating"};

std::uint16_t command_code(EventKind k) {
  switch (k) {
    case EventKind::kStartComponent: return msg::kCmdStartComponent;
    case EventKind::kStopComponent: return msg::kCmdStopComponent;
    case EventKind::kPopupObstacle: return msg::kCmdPopupObstacle;
    case EventKind::kRemoveObstacle: return msg::kCmdRemoveObstacle;
    case EventKind::kActuatorFailure: return msg::kCmdActuatorFailure;
    case EventKind::kGotoWaypoint: return msg::kCmdGotoWaypoint;
    case EventKind::kLoiter: return msg::kCmdLoiter;
    case EventKind::kEndMission: return msg::kCmdEndMission;
    case EventKind::kMoveTarget: return msg::kCmdMoveTarget;
  }
  return msg::kCmdNone;
}

std::size_t index_of(const std::vector<std::string>& v, const std::string& s) {
  return static_cast<std::size_t>(std::find(v.begin(), v.end(), s) - v.begin());
}

/// One timeline row into an Event; problems are reported through the row (file:line:col).
std::optional<Event> read_event(TableRow& row, std::uint32_t id, const std::vector<std::string>& instances) {
  Event e;
  e.id = id;
  e.at_s = row.get<double>("at_s", {.unit = "s", .min = 0.0, .description = "mission time"});
  const auto kind_name = row.get<std::string>("command", {.choices = event_kind_names()});
  const auto kind = event_kind_from_name(kind_name);
  if (!kind) {
    row.finish();
    return std::nullopt;
  }
  e.kind = *kind;
  e.target = row.get<std::string>("target", {.default_value = ""});
  // A target must be an instance of the deployment (a misspelt name would be obeyed by nobody).
  if (!e.target.empty() && row.ok() && !instances.empty() && std::find(instances.begin(), instances.end(), e.target) == instances.end())
    row.error("target", "a component instance of this deployment", "'" + e.target + "'");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  switch (e.kind) {
    case EventKind::kStartComponent:
    case EventKind::kStopComponent:
      if (e.target.empty() && row.ok()) row.error("target", "a component instance name", "nothing");
      break;
    case EventKind::kPopupObstacle: {
      const bool ahead = row.has("distance_ahead_m");
      if (ahead) {
        e.relative_to_uav = true;
        e.args[0] = row.get<double>("distance_ahead_m", {.unit = "m", .min = 0.0});
        e.args[1] = row.get<double>("right_m", {.unit = "m", .default_value = 0.0});
      } else {
        e.args[0] = row.get<double>("north_m", {.unit = "m"});
        e.args[1] = row.get<double>("east_m", {.unit = "m"});
      }
      e.args[2] = row.get<double>("radius_m", {.unit = "m", .min = 0.0});
      e.args[3] = static_cast<double>(
          row.get<std::int64_t>("id", {.default_value = id, .min = 0.0, .max = 4.0e9}));
      e.args[4] = row.get<double>("v_north_mps", {.unit = "m/s", .default_value = 0.0});
      e.args[5] = row.get<double>("v_east_mps", {.unit = "m/s", .default_value = 0.0});
      break;
    }
    case EventKind::kRemoveObstacle:
      e.args[0] = static_cast<double>(row.get<std::int64_t>("id", {.min = 0.0, .max = 4.0e9}));
      break;
    case EventKind::kActuatorFailure: {
      e.args[0] = static_cast<double>(
          index_of(kChannels, row.get<std::string>("channel", {.choices = kChannels})));
      const auto k = row.get<std::string>("kind", {.choices = kFailureKinds});
      e.args[1] = static_cast<double>(index_of(kFailureKinds, k));
      if (k == "effectiveness") {
        e.args[2] = row.get<double>("value", {.min = 0.0, .max = 1.0});
      } else if (k == "stuck") {
        e.args[2] = row.get<double>("value", {.unit = "rad or N", .default_value = nan});
      }
      break;
    }
    case EventKind::kGotoWaypoint:
      e.args[0] = row.get<double>("north_m", {.unit = "m"});
      e.args[1] = row.get<double>("east_m", {.unit = "m"});
      e.args[2] = row.get<double>("up_m", {.unit = "m"});
      e.args[3] = row.get<double>("airspeed_mps", {.unit = "m/s", .default_value = nan});
      break;
    case EventKind::kLoiter:
      e.args[0] = row.get<double>("north_m", {.unit = "m"});
      e.args[1] = row.get<double>("east_m", {.unit = "m"});
      e.args[2] = row.get<double>("up_m", {.unit = "m"});
      e.args[3] = row.get<double>("radius_m", {.unit = "m", .description = "> 0 clockwise"});
      break;
    case EventKind::kEndMission:
      break;
    case EventKind::kMoveTarget:
      e.args[0] = row.get<double>("north_m", {.unit = "m", .default_value = nan});
      e.args[1] = row.get<double>("east_m", {.unit = "m", .default_value = nan});
      e.args[2] = row.get<double>("v_north_mps", {.unit = "m/s", .default_value = nan});
      e.args[3] = row.get<double>("v_east_mps", {.unit = "m/s", .default_value = nan});
      if (std::isnan(e.args[0]) != std::isnan(e.args[1]))
        row.error("north_m", "north_m and east_m together", "only one of them");
      else if (std::isnan(e.args[2]) != std::isnan(e.args[3]))
        row.error("v_north_mps", "v_north_mps and v_east_mps together", "only one of them");
      else if (std::isnan(e.args[0]) && std::isnan(e.args[2]))
        row.error("v_north_mps", "a new position, a new velocity or both", "neither");
      break;
  }
  if (!row.finish()) return std::nullopt;
  return e;
}

}  // namespace

class GroundStationComponent final : public Component {
 public:
  explicit GroundStationComponent(ComponentContext& ctx)
      : ctx_(ctx),
        uav_(ctx.input<msg::VehicleState>(
            "uav", {.required = false,
                    .description = "UAV telemetry, for obstacles placed relative to it"})),
        commands_(ctx.output<msg::GroundCommand>("commands", {.description = "timeline events"})),
        obstacles_(ctx.output<msg::Obstacles>(
            "obstacles", {.required = false, .description = "the obstacle set, every step"})),
        issued_(ctx.counter("commands_issued")) {
    std::vector<Event> events;
    const ConfigNode* table = ctx.param_table(
        "timeline",
        "events: {at_s, command, target, ...}; command one of start_component, "
        "stop_component, popup_obstacle (distance_ahead_m + right_m, or north_m + east_m; "
        "radius_m, id, v_north_mps, v_east_mps), remove_obstacle (id), actuator_failure "
        "(channel, kind, value), goto_waypoint, loiter, end_mission, move_target");
    std::uint32_t id = 1;
    for (TableRow& row : table_rows(ctx, table, "timeline")) {
      if (auto e = read_event(row, id, ctx.deployment_instances())) events.push_back(*e);
      ++id;
    }
    timeline_ = Timeline(std::move(events));
    along_course_ = ctx.param<std::string>("placement_direction",
                                           {.default_value = "heading",
                                            .description = "distance_ahead_m along the UAV's heading, or its course over ground (from successive states: in wind the track)",
                                            .choices = {"heading", "course"}}) == "course";
    ctx.periodic("step", this, &GroundStationComponent::step, {.default_rate_hz = 10.0});
  }

 private:
  void step(const Tick& tick) {
    std::optional<UavPose> pose;
    if (const auto* s = uav_.latest()) {
      if (std::isfinite(s->x_m()) && std::isfinite(s->y_m()) && std::isfinite(s->psi_rad())) {
        pose = UavPose{s->x_m(), s->y_m(), s->h_m(), s->psi_rad()};
        // The course over ground from the UAV's displacement since the last step (its heading
        // until it has moved half a metre).
        if (along_course_ && previous_ && std::hypot(s->x_m() - previous_->north_m, s->y_m() - previous_->east_m) > 0.5)
          pose->heading_rad = std::atan2(s->y_m() - previous_->east_m, s->x_m() - previous_->north_m);
        if (!previous_ || s->header().stamp_ns() != previous_stamp_) {
          previous_ = UavPose{s->x_m(), s->y_m(), s->h_m(), s->psi_rad()};
          previous_stamp_ = s->header().stamp_ns();
        }
      }
    }
    for (const Event& e : timeline_.due(tick.time_s(), pose)) issue(e, tick);
    if (timeline_.waiting_for_uav() && !warned_) {
      ctx_.report_anomaly("an obstacle placed relative to the UAV waits for UAV telemetry");
      warned_ = true;
    }
    msg::Obstacles out;
    const auto now = map_.at(tick.time_s());
    if (now.size() > kMaxObstacles && !warned_full_) {
      ctx_.report_anomaly(std::to_string(now.size()) + " obstacles: only the first " +
                          std::to_string(kMaxObstacles) + " fit the Obstacles message");
      warned_full_ = true;
    }
    for (const auto& o : now) {
      if (out.obstacles().size() == kMaxObstacles) break;
      msg::Obstacle m;
      m.id(o.id);
      m.center_m({o.north_m, o.east_m});
      m.velocity_mps({o.v_north_mps, o.v_east_mps});
      m.radius_m(o.radius_m);
      out.obstacles().push_back(m);
    }
    obstacles_.publish(out);
  }

  void issue(const Event& e, const Tick& tick) {
    msg::GroundCommand c;
    c.command(command_code(e.kind));
    c.command_id(e.id);
    c.target(e.target);
    std::array<double, 8> a = e.args;
    c.args(a);
    commands_.publish(c);
    issued_.increment();
    ctx_.log().info("t={:.2f} s: {} {}", tick.time_s(), event_kind_names()[int(e.kind)],
                    e.target);
    if (e.kind == EventKind::kPopupObstacle) {
      map_.place(Obstacle{static_cast<std::uint32_t>(e.args[3]), e.args[0], e.args[1], e.args[4],
                          e.args[5], e.args[2], tick.time_s()});
    } else if (e.kind == EventKind::kRemoveObstacle) {
      map_.remove(static_cast<std::uint32_t>(e.args[0]));
    } else if (e.kind == EventKind::kEndMission) {
      ctx_.request_stop("end of the mission timeline");
    }
  }

  ComponentContext ctx_;  // a copy: the constructor's argument does not outlive construction
  Input<msg::VehicleState> uav_;
  bool along_course_ = false;
  std::optional<UavPose> previous_;
  std::int64_t previous_stamp_ = -1;
  Output<msg::GroundCommand> commands_;
  Output<msg::Obstacles> obstacles_;
  Counter issued_;
  Timeline timeline_;
  ObstacleMap map_;
  bool warned_ = false;
  bool warned_full_ = false;
  static constexpr std::size_t kMaxObstacles = 32;  // idl/planning.idl: sequence<Obstacle, 32>
};

}  // namespace ocp::gs

OCP_REGISTER_COMPONENT("ocp.ground_station.GroundStation", ocp::gs::GroundStationComponent,
                       "mission timeline: ground commands (obstacles, failures, start/stop, "
                       "target moves, end) and the obstacle set");
