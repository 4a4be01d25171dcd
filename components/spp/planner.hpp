// The Streamline Path Planner (SPP) of the paper (DOI 10.2514/1.29719, section
// "Streamline Path Planning", eqs. (26)-(31), and eq. (36) for pursuit): the middleware-free core
// a component calls once per planning cycle,
//
//     Planner planner(options);
//     PlanResult r = planner.plan(uav_state, goal_or_target, obstacles, t_now);
//
// Inputs: the UAV's state (position, direction of travel, speed, altitude), a goal (a fixed point,
// or a target's position and velocity estimate: pursuit), circular obstacles (possibly moving at
// constant velocity), the plan time. Outputs (PlanResult): the best path as a time-indexed
// reference trajectory x_pla,k (eq. 30; what the NMPC tracks in eq. 31), the same path decimated
// to way points (for the flight computer), every option considered (for plots), and a status with
// a reason when there is no path. No threads, no clock: the caller's t_now is the plan's time.
//
// One cycle:
//   1. the sink: the goal, or (pursuit) the target's constant-velocity position at the predicted
//      time to go (pursuit.hpp), refined from the planned path's duration;
//   2. the field circles: each obstacle inflated to its guard radius (radius + safety margin),
//      then by field_inflation, overlapping fixed ones merged (the superposition leaks for close
//      pairs, README.md "Leak"); plus, in pursuit, eq. (36)'s virtual circle beside the UAV;
//   3. the options (default 100): every lead-in x every circulation ratio (streamline.hpp). A
//      lead-in is a flyable arc at the minimum turn radius from the UAV's state (none, fixed
//      turns, or the turn after which the arc is tangent to the streamline: no heading jump at
//      the junction); from its end the streamline is integrated (eq. 30, RK4) to the sink;
//   4. the guard (guard.hpp): a segment of an option that comes closer to an obstacle than its
//      guard radius at the same time rejects the option (it is kept, marked, for plots);
//   5. the score of each accepted option (length, curvature against 1/R_min, clearance); the
//      least cost is returned (require_flyable: among the flyable ones), resampled to the output
//      rate and checked again; with none accepted, a repair round with more image levels and a
//      larger inflation, then "no path" with the reason.
//
// The guarantee (README.md): a returned trajectory, taken as the polyline through its samples
// flown at constant velocity between them, never comes closer than radius + safety_margin_m to
// any obstacle's centre at the same time, under the obstacles' constant-velocity model. The
// way-point legs are checked against each obstacle's swept centre over the leg's time window
// widened by waypoint_time_slack_s.
#pragma once

#include "guard.hpp"
#include "pursuit.hpp"
#include "streamline.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace ocp::spp {

/// The UAV at plan time. Planning is in the ground frame: with wind, pass the ground velocity's
/// direction and magnitude.
struct UavState {
  Vec2 position_ne_m = Vec2::Zero();  // (north, east) [m]
  double heading_rad = 0.0;           // direction of travel over ground, from north, + east
  double speed_mps = 25.0;            // ground speed; the path is flown at this speed (eq. 30)
  double altitude_m = 0.0;            // up; the plan keeps it (planar planning)
};

enum class GoalKind : std::uint8_t {
  kPoint,   // a fixed way point: the sink of eq. (27)
  kTarget   // a moving target: sink at its predicted position, eq. (36)'s virtual obstacle
};

struct Goal {
  GoalKind kind = GoalKind::kPoint;
  Vec2 position_ne_m = Vec2::Zero();    // at t_ref_s (kTarget) [m]
  Vec2 velocity_ne_mps = Vec2::Zero();  // kTarget: the estimate's velocity [m/s]
  double t_ref_s = 0.0;                 // kTarget: the estimate's time [s]

  static Goal point(const Vec2& p) { return Goal{GoalKind::kPoint, p, Vec2::Zero(), 0.0}; }
  static Goal target(const Vec2& p, const Vec2& v, double t_ref_s) {
    return Goal{GoalKind::kTarget, p, v, t_ref_s};
  }
};

/// How an option leaves the UAV before its streamline starts: straight_m straight ahead, then an
/// arc at radius_factor R_min (both flyable by construction), then the streamline (eq. 30).
struct LeadIn {
  enum class Kind : std::uint8_t {
    kNone,      // the streamline starts at the UAV (eq. 30 as written)
    kStraight,  // straight_m straight ahead only
    kArc,       // straight_m, then an arc of turn_rad (signed, > 0 right)
    kTangent,   // straight_m, then the arc (direction sign(turn_rad)) up to the first turn in
                // (0, |turn_rad|] at which its heading equals the stream direction there: no
                // heading jump at the junction; none found: the sampled turn (every 2.5 deg)
                // closest to tangent (so every cycle has all its options)
  };
  Kind kind = Kind::kNone;
  double turn_rad = 0.0;
  double radius_factor = 1.0;
  double straight_m = 0.0;
};

/// The default 20: none; 60 m straight; tangent right/left at 1, 1.3, 1.7, 2.5 and 4 R_min, and
/// after 60 m straight at 1, 1.5, 2.5 and 4 R_min (searched up to 2 pi).
std::vector<LeadIn> default_lead_ins();

struct PlannerOptions {
  // --- vehicle
  double min_turn_radius_m = 110.0;  // 25 m/s at the flight computer's 30 deg bank limit:
                                     // V^2 / (g tan 30 deg) = 110 m
  double output_dt_s = 0.1;          // trajectory sample period (the returned x_pla,k)
  double integration_step_m = 10.0;  // RK4 step of the options (halved where they turn fast);
                                     // the best is resampled to output_dt_s and re-checked
  // --- field, eqs. (27)-(29)
  double strength_c = 1.0;           // C; a pure scale of eq. (27) (same streamlines for any C)
  std::vector<double> circulation_ratios = {0.0, -0.3, 0.3, -0.65, 0.65};  // FlowField::build
  std::vector<LeadIn> lead_ins = default_lead_ins();  // options = lead_ins x circulation_ratios
  ImageOptions images{};             // levels 2, prune weight 1e-3 (README.md, "Leak")
  // --- safety (the guarantee is about radius + safety_margin_m)
  double safety_margin_m = 5.0;      // guard radius = obstacle radius + this
  double field_inflation = 0.15;     // field radius = guard radius (1 + this), clamped below the
                                     // UAV's and the goal's distance from the centre
  bool merge_overlapping = true;     // fixed field circles closer than merge_gap_fraction x the
  double merge_gap_fraction = 0.25;  // smaller radius (or overlapping) -> their enclosing circle
                                     // (close pairs leak most: README.md, "Leak")
  int max_repairs = 1;               // rounds r = 1, 2, ..: images.levels + r, inflation x 2^r
                                     // + 0.1 r, when no option was accepted and some entered an
                                     // obstacle
  // --- termination
  double capture_radius_m = 5.0;     // streamline ends within this of the sink (>= V dt used)
  double max_length_factor = 4.0;    // give up beyond factor x distance + 2 pi R_min
  double moving_time_quantum_s = 0.2;  // moving obstacles' field snapshots per 0.2 s
                                       // (MovingField; the guard uses exact positions)
  double max_turn_rad = 0.2;         // RK4 sub-steps while a step turns more than this
  double integration_max_step_m = 10.0;  // > integration_step_m: longer RK4 steps (doubling up
                                          // to this) where an option is nearly straight
  int max_halvings = 8;
  // --- scoring: cost = L / L_direct + w_k max(0, kappa_max R_min - 1)
  //                    + w_c max(0, 1 - clearance / desired_clearance_m); the least cost wins
  double curvature_weight = 5.0;     // 10 % over 1/R_min costs as much as 50 % more length
  double clearance_weight = 0.2;
  double desired_clearance_m = 20.0;
  double flyable_tolerance = 0.02;   // flyable: kappa_max R_min <= 1 + this
  // Turn-direction hysteresis: an option whose first turn (the first heading change beyond
  // turn_sign_angle_rad) goes the other way than the last returned plan's costs this much more.
  // Keeps successive plans from alternating between a left and a right turn of nearly equal
  // cost (a target dead astern after a pass). 0: off.
  double turn_hysteresis = 0.05;
  double turn_sign_angle_rad = 0.1745;  // 10 deg
  bool require_flyable = false;      // true: no flyable option -> no path
  // --- way points
  double waypoint_tolerance_m = 5.0; // max distance of the path's samples from the legs
  std::size_t max_waypoints = 64;    // the Waypoints message's bound; the first ones are kept
  double waypoint_time_slack_s = 1.0;  // legs vs moving obstacles: window widened by this
  // --- pursuit, eq. (36)
  bool pursuit_virtual_obstacle = true;  // eq. (36) circle in the field of kNone options
  double virtual_obstacle_gap = 0.1;     // x R_min between the UAV and that circle
  int pursuit_refinements = 2;           // re-plans with time to go = the best path's duration
  double max_time_to_go_s = 300.0;
};

/// Throws std::invalid_argument naming the field, its value and what was expected
/// ("PlannerOptions.min_turn_radius_m = -1: expected a finite value > 0").
void validate(const PlannerOptions& options);

enum class OptionStatus : std::uint8_t {
  kAccepted,        // reached the sink without entering any guard circle
  kEntersObstacle,  // a segment comes closer than an obstacle's guard radius (rejected)
  kNoSink,          // did not reach the sink within the maximum length (rejected)
  kStagnation,      // stagnation point or non-finite velocity (rejected)
};
const char* to_string(OptionStatus status);

/// One path option (kept for plots, accepted or not), at integration resolution: the lead-in
/// every integration_step_m, then the streamline's RK4 nodes. The best option's metrics are
/// recomputed on the returned (resampled) trajectory.
struct PathOption {
  LeadIn lead_in;
  double circulation_ratio = 0.0;
  bool virtual_obstacle = false;      // eq. (36)'s circle was in this option's field
  double lead_in_m = 0.0;             // straight + arc length actually flown before the streamline
  double lead_in_curvature_1pm = 0.0; // of the arc part (signed, > 0 right)
  std::vector<Vec2> points;           // lead-in, then streamline; up to the rejection if rejected
  std::vector<Vec2> directions;       // unit tangent at each point
  std::vector<double> t_s;
  std::size_t lead_in_points = 1;     // points[0 .. lead_in_points) are the lead-in (incl. start
                                      // and the junction)
  OptionStatus status = OptionStatus::kNoSink;
  bool rejected_when_resampled = false;  // kEntersObstacle found on the output-rate samples
  std::uint32_t obstacle_id = 0;      // kEntersObstacle: which
  double violation_t_s = 0.0;         // kEntersObstacle: start time of the offending segment
  double length_m = 0.0;
  double max_curvature_1pm = 0.0;     // max |discrete curvature|; heading jumps (at the UAV and
                                      // at the junction) count as jump / (V output_dt_s)
  double min_clearance_m = 0.0;       // min (distance - guard radius) over the path
  bool flyable = false;               // max_curvature_1pm R_min <= 1 + flyable_tolerance
  double cost = 0.0;
};

/// One sample of x_pla,k (eq. 30), for tracking with eq. (31).
struct TrajectoryPoint {
  double t_s = 0.0;               // absolute (t_now + k dt; the lead-in junction and the sink
                                  // can fall between grid times)
  Vec2 position_ne_m = Vec2::Zero();
  double heading_rad = 0.0;       // path tangent (central difference), from north, + east
  double speed_mps = 0.0;
  double curvature_1pm = 0.0;     // signed, > 0 turning right
};

struct Waypoint {
  Vec2 position_ne_m = Vec2::Zero();
  double t_s = 0.0;               // planned time of passage
  double speed_mps = 0.0;
};

enum class PlanStatus : std::uint8_t { kOk, kNoPath, kInvalidInput };
const char* to_string(PlanStatus status);

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPath;
  std::string reason;                       // empty when kOk
  double t_plan_s = 0.0;
  double altitude_m = 0.0;                  // every point's altitude (planar planning)
  std::vector<TrajectoryPoint> trajectory;  // the best option, every sample
  std::vector<Waypoint> waypoints;          // decimated (the first is the UAV's position)
  bool waypoints_truncated = false;         // more than max_waypoints were needed
  std::vector<PathOption> options;          // all, last planning round (for plots)
  int best = -1;                            // index into options
  Vec2 sink_ne_m = Vec2::Zero();
  double time_to_go_s = 0.0;                // pursuit: the predicted rendezvous time - t_now
  bool intercept_solved = true;             // pursuit: predict_intercept's `solved`
  bool has_virtual_obstacle = false;
  FieldCircle virtual_obstacle;             // eq. (36)'s circle (pursuit)
  std::vector<FieldCircle> field_circles;   // the obstacles' field circles at t_plan_s
  int repairs = 0;                          // repair rounds used
  int accepted = 0;                         // options accepted in the last round
  int rejected_obstacle = 0;
  int rejected_no_sink = 0;
  int rejected_stagnation = 0;

  bool ok() const { return status == PlanStatus::kOk; }
};

class Planner {
 public:
  /// Validates the options (throws std::invalid_argument naming the bad field).
  explicit Planner(PlannerOptions options = {});

  /// One planning cycle. Never throws on bad inputs: non-finite values, speed <= 0 give
  /// kInvalidInput; the UAV or goal inside a guard circle, or no acceptable option, give kNoPath;
  /// `reason` says which.
  PlanResult plan(const UavState& uav, const Goal& goal, std::span<const Obstacle> obstacles,
                  double t_now_s);

  const PlannerOptions& options() const { return options_; }
  /// The last returned plan's first turn: +1 right, -1 left, 0 none yet (turn_hysteresis).
  int last_turn_sign() const { return last_turn_sign_; }

 private:
  void plan_round(const UavState& uav, const Vec2& sink, std::span<const Obstacle> obstacles,
                  double t_now_s, const FieldCircle* virtual_circle, int repair,
                  PlanResult& result);
  /// The best accepted option whose output-rate samples pass the guard: into result.best and
  /// fine_points_ / fine_t_ (those that fail are marked rejected_when_resampled).
  void select_best(const UavState& uav, std::span<const Obstacle> obstacles, PlanResult& result);

  PlannerOptions options_;
  int last_turn_sign_ = 0;  // of the last returned plan's first turn: +1 right, -1 left, 0 none
  MovingField field_;
  std::vector<MovingCircle> circles_;
  Streamline streamline_;
  Streamline resample_line_;
  std::vector<Vec2> fine_points_;
  std::vector<double> fine_t_;
};

/// The discrete curvature measure of the planner (a pure function, for tests): max over the
/// polyline of |turn angle| / mean adjacent segment length, where the turn at points[0] is from
/// the direction `initial_heading_rad` and counts over jump_length_m (the output sample spacing).
double max_discrete_curvature(std::span<const Vec2> points, double initial_heading_rad,
                              double jump_length_m);

/// Decimates a trajectory to way points (a pure function, for tests): greedy, each leg as long as
/// every sample in between stays within tolerance_m of it and the leg clears every obstacle's
/// swept centre over [t_a - slack, t_b + slack] by radius + margin; a leg of one segment is
/// always allowed (the trajectory's own guard covers it).
std::vector<Waypoint> decimate_to_waypoints(std::span<const TrajectoryPoint> trajectory,
                                            std::span<const Obstacle> obstacles, double margin_m,
                                            double tolerance_m, double time_slack_s);

}  // namespace ocp::spp
