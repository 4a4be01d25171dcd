// ocp.spp.Spp: the streamline path planner (planner.hpp) as a component (README.md).
//
// Task `plan` (1 Hz in pursuit, up to 20 Hz when guiding the NMPC): one planning cycle from the
// newest vehicle state, the goal (a fixed point) or the target estimate (pursuit, eq. 36), and
// the ground station's obstacles; publishes the reference trajectory x_pla,k (eq. 30, for eq. 31)
// on `path`, the options it considered on `options`. Task `guide` (10 Hz): the plan's way points
// for the flight computer's external mode, the active one advanced as the UAV passes them; in
// pursuit, inside `terminal_range_m` of the target, the leg re-aimed every cycle at the
// intercept point (README.md, "Terminal guidance").
#include "guard.hpp"
#include "planner.hpp"
#include "pursuit.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace ocp::spp {
namespace {


std::uint8_t option_code(OptionStatus s) {
  switch (s) {
    case OptionStatus::kAccepted: return msg::kOptionAccepted;
    case OptionStatus::kEntersObstacle: return msg::kOptionEntersObstacle;
    case OptionStatus::kNoSink: return msg::kOptionNoSink;
    case OptionStatus::kStagnation: return msg::kOptionStagnation;
  }
  return msg::kOptionStagnation;
}

class SppComponent final : public Component {
 public:
  explicit SppComponent(ComponentContext& ctx)
      : ctx_(ctx),
        state_(ctx.input<msg::VehicleState>("state", {.max_age_s = 0.5, .description = "the UAV (truth or estimate)"})),
        sensors_(ctx.input<msg::SensorReport>("sensors", {.max_age_s = 1.0, .required = false,
            .description = "GPS velocity: the course and speed over ground (planning is in the ground frame)"})),
        target_(ctx.input<msg::TargetEstimate>("target", {.max_age_s = 2.0, .required = false,
            .description = "target track (mode pursuit)"})),
        obstacles_(ctx.input<msg::Obstacles>("obstacles", {.required = false, .description = "obstacle set (ground station)"})),
        path_(ctx.output<msg::Path>("path", {.required = false, .description = "reference trajectory x_pla,k (eq. 30)"})),
        waypoints_(ctx.output<msg::Waypoints>("waypoints", {.required = false, .description = "the path as way points (flight computer, external mode)"})),
        options_out_(ctx.output<msg::PathOptions>("options", {.required = false, .description = "every option of the last cycle (plots)"})),
        plans_(ctx.counter("plans")),
        no_path_(ctx.counter("no_path")),
        stale_(ctx.counter("stale_inputs")) {
    const auto mode = ctx.param<std::string>("mode", {.default_value = "goal", .description = "goal: a fixed point; pursuit: the target estimate",
                                                      .choices = {"goal", "pursuit"}});
    pursuit_ = mode == "pursuit";
    goal_ne_ = Vec2(ctx.param<double>("goal.north_m", {.unit = "m", .default_value = 0.0}),
                    ctx.param<double>("goal.east_m", {.unit = "m", .default_value = 0.0}));
    altitude_m_ = ctx.param<double>("altitude_m", {.unit = "m", .default_value = std::nan(""),
        .description = "way points' altitude; NaN: the UAV's at plan time"});
    airspeed_mps_ = ctx.param<double>("airspeed_mps", {.unit = "m/s", .default_value = 0.0, .min = 0.0,
        .description = "way points' airspeed; 0: the flight computer's own"});
    PlannerOptions o;
    o.min_turn_radius_m = ctx.param<double>("min_turn_radius_m", {.unit = "m", .default_value = o.min_turn_radius_m, .min = 1.0,
        .description = "R_min: V^2 / (g tan(bank limit)); eq. (36)'s virtual obstacle radius"});
    o.safety_margin_m = ctx.param<double>("safety_margin_m", {.unit = "m", .default_value = o.safety_margin_m, .min = 0.0,
        .description = "guaranteed clearance beyond each obstacle's radius"});
    o.field_inflation = ctx.param<double>("field_inflation", {.default_value = o.field_inflation, .min = 0.0, .max = 2.0});
    o.images.levels = static_cast<int>(ctx.param<std::int64_t>("image_levels", {.default_value = o.images.levels, .min = 0.0, .max = 6.0,
        .description = "circle-theorem image levels for several obstacles (README.md, Leak)"}));
    o.output_dt_s = ctx.param<double>("output_dt_s", {.unit = "s", .default_value = o.output_dt_s, .min = 0.01, .max = 1.0});
    o.capture_radius_m = ctx.param<double>("capture_radius_m", {.unit = "m", .default_value = o.capture_radius_m, .min = 0.1});
    o.require_flyable = ctx.param<bool>("require_flyable", {.default_value = o.require_flyable});
    o.pursuit_virtual_obstacle = ctx.param<bool>("pursuit_virtual_obstacle", {.default_value = o.pursuit_virtual_obstacle,
        .description = "eq. (36): a circle of radius R_min beside the UAV"});
    o.circulation_ratios = ctx.param<std::vector<double>>("circulation_ratios", {.default_value = o.circulation_ratios,
        .description = "per obstacle; options = 20 lead-ins x these (100 by default)"});
    o.turn_hysteresis = ctx.param<double>("turn_hysteresis", {.default_value = o.turn_hysteresis, .min = 0.0,
        .description = "added to the cost of options whose first turn goes the other way than the last plan's (0: off)"});
    o.waypoint_tolerance_m = ctx.param<double>("waypoint_tolerance_m", {.unit = "m", .default_value = o.waypoint_tolerance_m, .min = 0.1});
    run_through_m_ = ctx.param<double>("run_through_m", {.unit = "m", .default_value = 300.0, .min = 0.0,
        .description = "a way point this far beyond the goal, on the last leg's line: the flight computer flies "
                       "through the goal instead of starting its end-of-plan loiter there (its acceptance radius before it)"});
    pass_radius_m_ = ctx.param<double>("pass_radius_m", {.unit = "m", .default_value = 15.0, .min = 0.0,
        .description = "guide: a way point closer than this, or passed along its leg, is done"});
    terminal_range_m_ = ctx.param<double>("terminal_range_m", {.unit = "m", .default_value = 400.0, .min = 0.0,
        .description = "pursuit: inside this range of the target the guide task aims the leg at the intercept point "
                       "every cycle, from the UAV's ground velocity and the newest track (0: off)"});
    terminal_max_angle_rad_ = std::numbers::pi / 180.0 * ctx.param<double>("terminal_max_angle_deg", {.unit = "deg", .default_value = 60.0,
        .min = 1.0, .max = 180.0, .description = "terminal guidance only while the intercept point is within this angle of the ground course"});
    try {
      planner_.emplace(o);
    } catch (const std::invalid_argument& e) {
      ctx.config_error("planner", "options the planner accepts", e.what());
    }
    ctx.periodic("plan", this, &SppComponent::plan, {.default_rate_hz = 1.0, .description = "one planning cycle"});
    ctx.periodic("guide", this, &SppComponent::guide, {.default_rate_hz = 10.0, .description = "the plan's way points, the active one advanced"});
  }

 private:
  std::optional<UavState> uav() {
    if (!state_.fresh()) return std::nullopt;
    const msg::VehicleState& s = *state_.latest();
    UavState u;
    u.position_ne_m = Vec2(s.x_m(), s.y_m());
    u.altitude_m = s.h_m();
    // Over ground: the GPS velocity; without it the air-relative heading and speed.
    u.heading_rad = s.psi_rad();
    u.speed_mps = s.airspeed_mps();
    if (sensors_.bound() && sensors_.fresh()) {
      const auto& v = sensors_.latest()->gps_velocity_mps();
      const double speed = std::hypot(v[0], v[1]);
      if (std::isfinite(speed) && speed > 1.0) {
        u.heading_rad = std::atan2(v[1], v[0]);
        u.speed_mps = speed;
      }
    }
    return u;
  }

  void plan(const Tick& tick) {
    if (!planner_) return;
    const auto u = uav();
    if (!u) {
      // Before the first state (the first tick) there is nothing to say.
      if (state_.latest() != nullptr) {
        stale_.increment();
        ctx_.report_anomaly("spp: no fresh vehicle state: the last plan stands");
      }
      return;
    }
    Goal goal = Goal::point(goal_ne_);
    if (pursuit_) {
      if (!target_.bound() || target_.latest() == nullptr) return;  // no track yet
      if (!target_.fresh()) {
        stale_.increment();
        ctx_.report_anomaly("spp: no fresh target estimate: the last plan stands");
        return;
      }
      const msg::TargetEstimate& t = *target_.latest();
      goal = Goal::target(Vec2(t.position_m()[0], t.position_m()[1]), Vec2(t.velocity_mps()[0], t.velocity_mps()[1]),
                          to_seconds(t.header().stamp_ns()));
    }
    std::vector<Obstacle> obstacles;
    if (obstacles_.bound()) {
      if (const msg::Obstacles* o = obstacles_.latest()) {
        for (const auto& m : o->obstacles()) {
          Obstacle ob;
          ob.id = m.id();
          ob.center_ne_m = Vec2(m.center_m()[0], m.center_m()[1]);
          ob.velocity_ne_mps = Vec2(m.velocity_mps()[0], m.velocity_mps()[1]);
          ob.radius_m = m.radius_m();
          ob.t_ref_s = to_seconds(o->header().stamp_ns());
          obstacles.push_back(ob);
        }
      }
    }
    obstacles_now_ = obstacles;
    PlanResult r = planner_->plan(*u, goal, obstacles, tick.time_s());
    plans_.increment();
    publish_options(r);
    if (!r.ok()) {
      no_path_.increment();
      ctx_.report_anomaly("spp: " + std::string(to_string(r.status)) + ": " + r.reason + " (the last plan stands)");
      return;
    }
    altitude_now_ = u->altitude_m;
    publish_path(r, tick);
    // Fly through the goal: extend the last leg (the path's own guard does not cover this run-
    // out; the next cycle, within 1 / plan rate, replans from wherever the UAV is).
    if (run_through_m_ > 0.0 && r.waypoints.size() >= 2) {
      const Waypoint& a = r.waypoints[r.waypoints.size() - 2];
      const Waypoint& b = r.waypoints.back();
      const Vec2 d = b.position_ne_m - a.position_ne_m;
      if (d.norm() > 1e-6) {
        Waypoint c = b;
        c.position_ne_m = b.position_ne_m + d.normalized() * run_through_m_;
        c.t_s = b.t_s + run_through_m_ / std::max(b.speed_mps, 1.0);
        r.waypoints.push_back(c);
      }
    }
    plan_ = std::move(r);
    current_ = plan_->waypoints.size() > 1 ? 1 : 0;
    if (!terminal(*u, tick)) publish_waypoints();
  }

  void guide(const Tick& tick) {
    const auto u = uav();
    if (!u) return;
    if (terminal(*u, tick)) return;
    if (!plan_ || plan_->waypoints.size() < 2) return;
    const auto& w = plan_->waypoints;
    // Advance past every way point the UAV has reached or passed along its leg.
    bool moved = false;
    while (current_ + 1 < w.size()) {
      const Vec2 a = w[current_ - 1].position_ne_m, b = w[current_].position_ne_m;
      const Vec2 ab = b - a;
      const double len2 = ab.squaredNorm();
      const double along = len2 > 0.0 ? (u->position_ne_m - a).dot(ab) / len2 : 1.0;
      if ((u->position_ne_m - b).norm() < pass_radius_m_ || along >= 1.0) {
        ++current_;
        moved = true;
      } else {
        break;
      }
    }
    if (moved) publish_waypoints();
  }

  /// Terminal guidance (pursuit, final approach): the last legs of the streamline path are a
  /// straight line to the sink, which the 1 Hz plan placed from a track and a ground speed up
  /// to a second old. Inside terminal_range_m_ this re-aims that line every cycle: the sink of
  /// eq. (36) is recomputed as the intercept point of the newest track with the UAV's present
  /// ground speed (predict_intercept: straight lines, constant speeds), and the way points
  /// become [UAV, intercept, intercept + run_through_m_ along the line]. The flight computer's
  /// ground-course loop then flies the line through the point where the target will be, so a
  /// speed change (gusts), a track update or the wind's crab show up within one cycle instead of
  /// one plan. Only while the intercept is ahead (within terminal_max_angle_rad_ of the ground
  /// course), outside the R_min circle the UAV would turn on towards it (inside, a direct leg
  /// would circle it: eq. (36)'s case, left to the planner), and the straight legs clear every
  /// obstacle's guard circle; otherwise the plan's own way points stand. Returns true when it
  /// published (or, just after it stops, suppressed the stale plan's way points: the flight
  /// computer keeps the run-through leg until the next plan).
  bool terminal(const UavState& u, const Tick& tick) {
    const bool was = terminal_active_;
    terminal_active_ = false;
    // No track yet is not stale (plan() says the same); a stale one counts in the health.
    if (!pursuit_ || terminal_range_m_ <= 0.0 || !target_.bound() || target_.latest() == nullptr || !target_.fresh())
      return stop_terminal(was);
    const msg::TargetEstimate& t = *target_.latest();
    const Vec2 v(t.velocity_mps()[0], t.velocity_mps()[1]);
    const Vec2 p = Vec2(t.position_m()[0], t.position_m()[1]) + v * (tick.time_s() - to_seconds(t.header().stamp_ns()));
    if ((p - u.position_ne_m).norm() > terminal_range_m_) return stop_terminal(was);
    const Intercept in = predict_intercept(u.position_ne_m, u.speed_mps, p, v, 60.0);
    const Vec2 d = in.point_ne_m - u.position_ne_m;
    const double dist = d.norm();
    if (!in.solved || dist < 1e-3) return stop_terminal(was);
    const Vec2 course(std::cos(u.heading_rad), std::sin(u.heading_rad));
    if (d.dot(course) < dist * std::cos(terminal_max_angle_rad_)) return stop_terminal(was);
    // Reachable: outside the circle of radius R_min the UAV turns on towards it (inside it, a
    // direct leg would circle it: eq. 36's case, the planner's). `side`: the unit normal to the
    // course on the intercept's side (north-east: (-e, n) is 90 deg to the right).
    const double r_min = planner_->options().min_turn_radius_m;
    const Vec2 side = Vec2(-course.y(), course.x()) * (course.x() * d.y() - course.y() * d.x() >= 0.0 ? 1.0 : -1.0);
    if ((in.point_ne_m - (u.position_ne_m + r_min * side)).norm() < r_min) return stop_terminal(was);
    const Vec2 run = in.point_ne_m + d / dist * std::max(run_through_m_, 1.0);
    const double t0 = tick.time_s(), t1 = t0 + in.time_to_go_s, t2 = t1 + std::max(run_through_m_, 1.0) / std::max(u.speed_mps, 1.0);
    const std::array<Vec2, 3> pts{u.position_ne_m, in.point_ne_m, run};
    const std::array<double, 3> ts{t0, t1, t2};
    if (!obstacles_now_.empty() &&
        !check_path(pts, ts, obstacles_now_, planner_->options().safety_margin_m).clear)
      return stop_terminal(was);
    terminal_.clear();
    for (std::size_t i = 0; i < pts.size(); ++i) terminal_.push_back(Waypoint{pts[i], ts[i], u.speed_mps});
    terminal_active_ = true;
    publish_list(terminal_, 1);
    return true;
  }

  bool stop_terminal(bool was) {
    if (!was) return false;
    plan_.reset();  // planned before the pass: the next plan replaces it
    return true;
  }

  void publish_path(const PlanResult& r, const Tick& tick) {
    if (!path_.bound()) return;
    msg::Path p;
    p.dt_s(planner_->options().output_dt_s);
    const std::size_t n = std::min<std::size_t>(r.trajectory.size(), 512);  // the IDL bound
    p.points().reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      const TrajectoryPoint& t = r.trajectory[i];
      msg::PathPoint q;
      q.t_s(t.t_s - tick.time_s());
      q.position_m({t.position_ne_m.x(), t.position_ne_m.y(), waypoint_altitude()});
      q.speed_mps(t.speed_mps);
      q.heading_rad(t.heading_rad);
      p.points().push_back(q);
    }
    path_.publish(p);
  }

  double waypoint_altitude() const { return std::isfinite(altitude_m_) ? altitude_m_ : altitude_now_; }

  void publish_waypoints() {
    if (plan_) publish_list(plan_->waypoints, current_);
  }

  void publish_list(const std::vector<Waypoint>& list, std::size_t current) {
    if (!waypoints_.bound() || list.empty()) return;
    msg::Waypoints m;
    const std::size_t n = std::min<std::size_t>(list.size(), 64);
    for (std::size_t i = 0; i < n; ++i) {
      msg::Waypoint w;
      w.position_m({list[i].position_ne_m.x(), list[i].position_ne_m.y(), waypoint_altitude()});
      w.airspeed_mps(airspeed_mps_);
      w.kind(msg::kWaypointFlyBy);
      m.waypoints().push_back(w);
    }
    m.current(static_cast<std::uint16_t>(std::min(current, n - 1)));
    waypoints_.publish(m);
  }

  void publish_options(const PlanResult& r) {
    if (!options_out_.bound()) return;
    msg::PathOptions m;
    m.best(static_cast<std::int16_t>(r.best));
    m.sink_m({r.sink_ne_m.x(), r.sink_ne_m.y()});
    const std::size_t n = std::min<std::size_t>(r.options.size(), 128);
    for (std::size_t i = 0; i < n; ++i) {
      const PathOption& o = r.options[i];
      msg::PathOption q;
      q.status(option_code(o.status));
      q.circulation_ratio(o.circulation_ratio);
      q.length_m(o.length_m);
      q.max_curvature_1pm(o.max_curvature_1pm);
      q.min_clearance_m(o.min_clearance_m);
      q.cost(o.cost);
      const std::size_t k = o.points.size();
      const std::size_t keep = std::min<std::size_t>(k, 32);
      for (std::size_t j = 0; j < keep; ++j) {
        const std::size_t idx = keep > 1 ? j * (k - 1) / (keep - 1) : 0;
        q.north_east_m().push_back(o.points[idx].x());
        q.north_east_m().push_back(o.points[idx].y());
      }
      m.options().push_back(std::move(q));
    }
    options_out_.publish(m);
  }

  ComponentContext ctx_;
  Input<msg::VehicleState> state_;
  Input<msg::SensorReport> sensors_;
  Input<msg::TargetEstimate> target_;
  Input<msg::Obstacles> obstacles_;
  Output<msg::Path> path_;
  Output<msg::Waypoints> waypoints_;
  Output<msg::PathOptions> options_out_;
  Counter plans_, no_path_, stale_;
  std::optional<Planner> planner_;
  std::optional<PlanResult> plan_;
  std::vector<Obstacle> obstacles_now_;  // the last plan's obstacles (the terminal legs' guard)
  std::vector<Waypoint> terminal_;
  bool terminal_active_ = false;
  double terminal_range_m_ = 400.0, terminal_max_angle_rad_ = 1.0471975511965976;
  std::size_t current_ = 0;
  bool pursuit_ = false;
  Vec2 goal_ne_ = Vec2::Zero();
  double altitude_m_ = 0.0, altitude_now_ = 0.0, airspeed_mps_ = 0.0, pass_radius_m_ = 15.0, run_through_m_ = 300.0;
};

}  // namespace
}  // namespace ocp::spp

OCP_REGISTER_COMPONENT("ocp.spp.Spp", ocp::spp::SppComponent,
                       "streamline path planner (eqs. 26-31, 36): reference trajectory and way points to a goal or a target");
