// ocp.spp.Spp: the streamline path planner (planner.hpp) as a component (README.md).
//
// Task `plan` (1 Hz in pursuit, up to 20 Hz when guiding the NMPC): one planning cycle from the
// newest vehicle state, the goal (a fixed point) or the target estimate (pursuit, eq. 36), and
// the ground station's obstacles; publishes the reference trajectory x_pla,k (eq. 30, for eq. 31)
// on `path`, the options it considered on `options`. Task `guide` (10 Hz): the plan's way points
// for the flight computer's external mode, the active one advanced as the UAV passes them; in
// pursuit, inside `terminal_range_m` of the target, the leg re-aimed every cycle at the
// intercept point (README.md, "Terminal guidance").
#include "guidance.hpp"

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
        stale_(ctx.counter("stale_inputs")),
        go_arounds_(ctx.counter("go_arounds")) {
    ctx.params("", params_);
    wind_ = WindEstimate(params_.wind_time_constant_s);
    try {
      planner_.emplace(params_.planner);
      const PlannerOptions& o = planner_->options();
      terminal_options_ = TerminalOptions{params_.terminal_range_m, params_.terminal_max_angle_rad,
                                          params_.run_through_m, o.min_turn_radius_m, o.safety_margin_m, 60.0};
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
    std::optional<Vec2> ground_velocity;
    if (sensors_.bound() && sensors_.fresh()) {
      const auto& v = sensors_.latest()->gps_velocity_mps();
      ground_velocity = Vec2(v[0], v[1]);
    }
    return uav_over_ground(Vec2(s.x_m(), s.y_m()), s.h_m(), s.psi_rad(), s.airspeed_mps(), ground_velocity);
  }

  /// The wind estimate (guide rate) from the newest state and GPS velocity.
  void update_wind(const Tick& tick) {
    if (!state_.fresh() || !sensors_.bound() || !sensors_.fresh()) return;
    const msg::VehicleState& s = *state_.latest();
    const auto& v = sensors_.latest()->gps_velocity_mps();
    wind_.update(tick.period_s(), Vec2(v[0], v[1]), s.psi_rad(), s.airspeed_mps());
    airspeed_now_ = s.airspeed_mps();
  }

  /// The largest turn radius over ground in the present wind (guidance.hpp).
  double ground_turn_radius() const {
    return ground_turn_radius_m(planner_->options().min_turn_radius_m, airspeed_now_, wind_.wind_ne_mps().norm());
  }

  /// The target's track predicted to now, when there is a fresh one.
  std::optional<std::pair<Vec2, Vec2>> track_now(const Tick& tick) {
    if (!target_.bound() || target_.latest() == nullptr || !target_.fresh()) return std::nullopt;
    const msg::TargetEstimate& t = *target_.latest();
    const Vec2 v(t.velocity_mps()[0], t.velocity_mps()[1]);
    return std::pair{Vec2(t.position_m()[0], t.position_m()[1]) + v * (tick.time_s() - to_seconds(t.header().stamp_ns())), v};
  }

  /// Pursuit's go-around (guidance.hpp): true while it flies the UAV away from the target.
  bool go_around(const UavState& u, const Tick& tick) {
    if (!pursuit() || !(params_.go_around_turn_radii > 0.0)) return false;
    const auto track = track_now(tick);
    if (!track) return go_around_.active();
    const double range = params_.go_around_turn_radii * ground_turn_radius();
    const bool was = go_around_.active();
    if (!go_around_.update(u, track->first, track->second, range, params_.terminal_max_angle_rad)) {
      if (was) plan_.reset();  // planned before the go-around: the next plan replaces it
      return false;
    }
    if (!was) {
      go_arounds_.increment();
      terminal_active_ = false;
    }
    publish_list(go_around_waypoints(u, go_around_.direction(u, track->second), range, tick.time_s()), 1);
    return true;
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
    Goal goal = Goal::point(params_.goal_ne_m);
    if (go_around_.active()) return;  // the guide task flies the go-around
    if (pursuit()) {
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
    // Fly through the goal (the path's own guard does not cover this run-out; the next cycle,
    // within 1 / plan rate, replans from wherever the UAV is).
    run_through(r.waypoints, params_.run_through_m);
    plan_ = std::move(r);
    current_ = plan_->waypoints.size() > 1 ? 1 : 0;
    if (!terminal(*u, tick)) publish_waypoints();
  }

  void guide(const Tick& tick) {
    update_wind(tick);
    const auto u = uav();
    if (!u) return;
    if (go_around(*u, tick)) return;
    if (terminal(*u, tick)) return;
    if (!plan_ || plan_->waypoints.size() < 2) return;
    const std::size_t next = advance_waypoint(plan_->waypoints, current_, u->position_ne_m, params_.pass_radius_m);
    const bool moved = next != current_;
    current_ = next;
    if (moved) publish_waypoints();
  }

  /// Terminal guidance (guidance.hpp) while it applies. Returns true when it published (or,
  /// just after it stops, suppressed the stale plan's way points: the flight computer keeps the
  /// run-through leg until the next plan).
  bool terminal(const UavState& u, const Tick& tick) {
    const bool was = terminal_active_;
    terminal_active_ = false;
    // No track yet is not stale (plan() says the same); a stale one counts in the health.
    if (!pursuit() || params_.terminal_range_m <= 0.0 || !target_.bound() || target_.latest() == nullptr || !target_.fresh())
      return stop_terminal(was);
    const auto [p, v] = *track_now(tick);
    TerminalOptions o = terminal_options_;
    o.min_turn_radius_m = ground_turn_radius();
    o.aim_gain = params_.terminal_aim_gain;
    const auto legs = terminal_waypoints(u, p, v, tick.time_s(), obstacles_now_, o);
    if (!legs) return stop_terminal(was);
    terminal_ = *legs;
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

  double waypoint_altitude() const { return std::isfinite(params_.altitude_m) ? params_.altitude_m : altitude_now_; }
  bool pursuit() const { return params_.mode == SppParams::Mode::kPursuit; }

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
      w.airspeed_mps(params_.airspeed_mps);
      w.kind(msg::kWaypointFlyBy);
      m.waypoints().push_back(w);
    }
    m.current(static_cast<std::uint16_t>(std::min(current, n - 1)));
    // Every list is decided from the newest state (the plan, the guide's advance, terminal
    // guidance, the go-around): its stamp is the list's basis.
    if (const msg::VehicleState* s = state_.latest()) m.basis_stamp_ns(s->header().stamp_ns());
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
  Counter plans_, no_path_, stale_, go_arounds_;
  std::optional<Planner> planner_;
  std::optional<PlanResult> plan_;
  std::vector<Obstacle> obstacles_now_;  // the last plan's obstacles (the terminal legs' guard)
  SppParams params_;
  TerminalOptions terminal_options_;
  std::vector<Waypoint> terminal_;
  bool terminal_active_ = false;
  std::size_t current_ = 0;
  double altitude_now_ = 0.0;
  WindEstimate wind_{10.0};
  double airspeed_now_ = 0.0;
  GoAround go_around_;
};

}  // namespace
}  // namespace ocp::spp

OCP_REGISTER_COMPONENT("ocp.spp.Spp", ocp::spp::SppComponent,
                       "streamline path planner (eqs. 26-31, 36): reference trajectory and way points to a goal or a target");
