// What the component ocp.spp.Spp does between plans, middleware-free: the way-point list it
// hands the flight computer (the plan's, run through the goal), how the active way point
// advances as the UAV flies, and terminal guidance in pursuit (README.md, "Terminal
// guidance"). The component's parameters (SppParams) are here too.
#pragma once

#include "guard.hpp"
#include "planner.hpp"
#include "pursuit.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <vector>

namespace ocp::spp {

/// ocp.spp.Spp's parameters.
struct SppParams {
  enum class Mode { kGoal, kPursuit };
  static constexpr double kDeg = std::numbers::pi / 180.0;
  Mode mode = Mode::kGoal;
  Vec2 goal_ne_m = Vec2::Zero();
  double altitude_m = std::numeric_limits<double>::quiet_NaN();  ///< NaN: the UAV's at plan time
  double airspeed_mps = 0.0;         ///< way points' airspeed; 0: the flight computer's own
  PlannerOptions planner;
  double run_through_m = 300.0;
  double pass_radius_m = 15.0;
  double terminal_range_m = 400.0;
  double terminal_max_angle_rad = kDeg * 60.0;
  double terminal_aim_gain = 2.0;
  double go_around_turn_radii = 3.5;
  double wind_time_constant_s = 10.0;

  template <class V>
  void visit(V& v) {
    v("mode", mode, {.description = "goal: a fixed point; pursuit: the target estimate", .choices = {"goal", "pursuit"}});
    v("goal.north_m", goal_ne_m.x(), {.unit = "m"});
    v("goal.east_m", goal_ne_m.y(), {.unit = "m"});
    v("altitude_m", altitude_m, {.unit = "m", .description = "way points' altitude; NaN: the UAV's at plan time"});
    v("airspeed_mps", airspeed_mps, {.unit = "m/s", .min = 0.0, .description = "way points' airspeed; 0: the flight computer's own"});
    PlannerOptions& o = planner;
    v("min_turn_radius_m", o.min_turn_radius_m, {.unit = "m", .min = 1.0, .description = "R_min: V^2 / (g tan(bank limit)); eq. (36)'s virtual obstacle radius"});
    v("safety_margin_m", o.safety_margin_m, {.unit = "m", .min = 0.0, .description = "guaranteed clearance beyond each obstacle's radius"});
    v("field_inflation", o.field_inflation, {.min = 0.0, .max = 2.0});
    v("image_levels", o.images.levels, {.min = 0.0, .max = 6.0, .description = "circle-theorem image levels for several obstacles (README.md, Leak)"});
    v("output_dt_s", o.output_dt_s, {.unit = "s", .min = 0.01, .max = 1.0});
    v("capture_radius_m", o.capture_radius_m, {.unit = "m", .min = 0.1});
    v("require_flyable", o.require_flyable);
    v("pursuit_virtual_obstacle", o.pursuit_virtual_obstacle, {.description = "eq. (36): a circle of radius R_min beside the UAV"});
    v("circulation_ratios", o.circulation_ratios, {.description = "per obstacle; options = 20 lead-ins x these (100 by default)"});
    v("turn_hysteresis", o.turn_hysteresis, {.min = 0.0, .description = "added to the cost of options whose first turn goes the other way than the last plan's (0: off)"});
    v("integration_step_m", o.integration_step_m, {.unit = "m", .min = 0.1, .max = 1000.0, .description = "the options' RK4 step (halved where they turn)"});
    v("integration_max_step_m", o.integration_max_step_m, {.unit = "m", .min = 0.1, .max = 1000.0,
                                                           .description = "above integration_step_m: where a step turns less than an eighth of max_turn_rad the next may double, up to this "
                                                                          "(a long plan's far field costs fewer steps)"});
    v("waypoint_tolerance_m", o.waypoint_tolerance_m, {.unit = "m", .min = 0.1});
    v("run_through_m", run_through_m, {.unit = "m", .min = 0.0, .description = "a way point this far beyond the goal, on the last leg's line: the flight computer flies "
                                                                             "through the goal instead of starting its end-of-plan loiter there (its acceptance radius before it)"});
    v("pass_radius_m", pass_radius_m, {.unit = "m", .min = 0.0, .description = "guide: a way point closer than this, or passed along its leg, is done"});
    v("terminal_range_m", terminal_range_m, {.unit = "m", .min = 0.0, .description = "pursuit: inside this range of the target the guide task aims the leg at the intercept point "
                                                                                   "every cycle, from the UAV's ground velocity and the newest track (0: off)"});
    v("terminal_max_angle_deg", terminal_max_angle_rad, {.unit = "deg", .min = 1.0, .max = 180.0, .description = "terminal guidance only while the intercept point is within this angle of the ground course", .scale = kDeg});
    v("terminal_aim_gain", terminal_aim_gain, {.min = 0.5, .max = 5.0, .description = "terminal guidance aims at the intercept with its offset from the ground course line "
                                                                                   "scaled by this (1: at the intercept; > 1: as proportional navigation with N > 1)"});
    v("go_around_turn_radii", go_around_turn_radii, {.min = 0.0, .max = 50.0, .description = "pursuit: with the target behind and nearer than this many ground turn radii, fly away from it "
                                                                                          "until that far, then turn back (README.md, \"Go-around\"; 0: off)"});
    v("wind_time_constant_s", wind_time_constant_s, {.unit = "s", .min = 0.1, .max = 600.0, .description = "pursuit: the wind estimate's low-pass (ground velocity minus air velocity)"});
  }
};

/// The UAV as the planner sees it: over ground (the GPS velocity when it is known and above
/// 1 m/s), else the air-relative heading and airspeed.
UavState uav_over_ground(const Vec2& position_ne_m, double altitude_m, double heading_rad,
                         double airspeed_mps, std::optional<Vec2> gps_velocity_ne_mps);

/// Extends the last leg by `run_through_m` beyond the goal (a way point on its line, reached at
/// the last one's speed), so the flight computer flies through the goal instead of starting its
/// end-of-plan loiter there. Nothing for fewer than two way points or a degenerate last leg.
void run_through(std::vector<Waypoint>& waypoints, double run_through_m);

/// The active way point after the UAV at `position_ne_m` passed every way point it reached
/// (within pass_radius_m) or passed along its leg; `current` >= 1 indexes the leg's end.
std::size_t advance_waypoint(std::span<const Waypoint> waypoints, std::size_t current,
                             const Vec2& position_ne_m, double pass_radius_m);

/// The wind the UAV flies in, from what the payload sees: the GPS ground velocity minus the air
/// velocity (airspeed along the heading; the sideslip is left out), low-passed with time
/// constant tau_s against turbulence. Zero until the first update with a ground velocity.
class WindEstimate {
 public:
  explicit WindEstimate(double tau_s) : tau_s_(tau_s) {}
  void update(double dt_s, const Vec2& ground_velocity_ne_mps, double heading_rad, double airspeed_mps);
  const Vec2& wind_ne_mps() const { return wind_; }

 private:
  double tau_s_;
  Vec2 wind_ = Vec2::Zero();
  bool started_ = false;
};

/// The largest radius over ground of a turn flown at the air-relative radius R_min: a circle in
/// the air mass drifts with the wind, and where the ground speed is V + |w| its curvature over
/// ground is (V / (V + |w|))^2 of the air-relative one: R_min ((V + |w|) / V)^2.
double ground_turn_radius_m(double min_turn_radius_m, double airspeed_mps, double wind_speed_mps);

/// Pursuit's go-around (README.md, "Go-around"). After a pass, or an approach that cannot end in
/// one (the target behind the UAV and near: inside the turn circles a turn towards it only
/// circles it), the UAV opens the distance sideways: it keeps pace with the target along the
/// target's course and flies away from the target's track with the rest of its ground speed,
/// on the side it is on, until the target is `range_m` away; then the pursuit resumes, as a
/// crossing approach with room to turn in. (Flying straight away from the target would, behind
/// a target moving away, end in another slow tail chase.) Armed again only once the target has
/// been ahead (within `ahead_angle_rad` of the ground course), so the turn back is not taken
/// for another pass.
class GoAround {
 public:
  /// From the UAV (position, ground course and speed) and the target's position and velocity
  /// now; true while the UAV should fly the go-around.
  bool update(const UavState& uav, const Vec2& target_ne_m, const Vec2& target_velocity_ne_mps, double range_m,
              double ahead_angle_rad);
  bool active() const { return active_; }
  int count() const { return count_; }
  /// The go-around's ground course now (valid while active()).
  Vec2 direction(const UavState& uav, const Vec2& target_velocity_ne_mps) const;

 private:
  bool active_ = false;
  bool armed_ = true;
  int count_ = 0;
  double side_ = 1.0;  // +1: the UAV to the right of the target's course (seen along it)
};

/// The go-around's way points: [UAV, UAV + length_m along `direction`].
std::vector<Waypoint> go_around_waypoints(const UavState& uav, const Vec2& direction, double length_m, double now_s);

/// Terminal guidance's geometry and limits.
struct TerminalOptions {
  double range_m = 400.0;           ///< the target within this range; 0: off
  double max_angle_rad = std::numbers::pi / 3.0;  ///< the intercept within this of the ground course
  double run_through_m = 300.0;
  double min_turn_radius_m = 110.0;
  double safety_margin_m = 5.0;
  double max_time_to_go_s = 60.0;
  double aim_gain = 1.0;  ///< the intercept's offset from the ground course line, scaled
};

/// Terminal guidance (pursuit, final approach): the last legs of the streamline path are a
/// straight line to the sink, which the 1 Hz plan placed from a track and a ground speed up to a
/// second old. Inside range_m this re-aims that line every cycle: the sink of eq. (36) is
/// recomputed as the intercept point of the newest track with the UAV's present ground speed
/// (predict_intercept: straight lines, constant speeds), and the way points become
/// [UAV, intercept, intercept + run_through_m along the line]. Only while the intercept is
/// ahead (within max_angle_rad of the ground course), outside the R_min circle the UAV would
/// turn on towards it (inside, a direct leg would circle it: eq. (36)'s case, left to the
/// planner), and the straight legs clear every obstacle's guard circle; nullopt otherwise.
/// `target_ne_m` is the track at `now_s`.
std::optional<std::vector<Waypoint>> terminal_waypoints(const UavState& uav, const Vec2& target_ne_m,
                                                        const Vec2& target_velocity_ne_mps, double now_s,
                                                        std::span<const Obstacle> obstacles,
                                                        const TerminalOptions& options);

}  // namespace ocp::spp
