// The NMPC controller around the solver (nmpc.hpp): what one 20 Hz cycle of the paper's robust
// NMPC does (DOI 10.2514/1.29719, sections "Robust Nonlinear Model Predictive Control",
// "Integration with the SR-ESMF" and eq. 31), middleware-free (std, Eigen, NLopt through the
// solver). The component ocp.ctl.Nmpc (nmpc_component.cpp) turns messages into these inputs.
//
// One cycle at time t:
//  - x_0: the SR-ESMF set's centre (or a state estimate when no set is given);
//  - the reference x_pla,k of eq. 31: the SPP's path, followed from the point nearest the
//    aircraft at the path's speed (path following rather than a clock: an aircraft that lags
//    the planner's timing is not pulled forward), k = 0..N every step_s; altitude, airspeed,
//    the trim's alpha and theta, and the bank the path's turn rate needs (tan phi = V chi_dot / g);
//  - obstacles (the paper's integration 3): each cylinder's radius enlarged by the support of
//    the set's horizontal position bound in the direction of the obstacle (the SR-ESMF's
//    position box when the set has one, else its ellipse) and half the wing span;
//  - the solve, warm-started from the previous plan moved to t (held inputs: the step that
//    covers t + k step_s);
//  - the command: the plan's first input (surfaces) or its predicted positions as way points;
//    no feasible plan: the fallback (the last feasible plan at t while it covers t + step_s
//    and clears this cycle's obstacles; else this solve's least violating plan; wings level at
//    the trim thrust and elevator when there is none), flagged.
#pragma once

#include "aircraft_nmpc_model.hpp"
#include "nmpc.hpp"

#include "sim/aircraft/trim.hpp"

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace ocp::nmpc {

/// The controller's parameters (the component's, read with ctx.params).
struct ControllerParams {
  enum class Output { kSurfaces, kWaypoints };
  static constexpr double kDeg = 0.017453292519943295;

  // Horizon and step (README.md, "Horizon and step": 20 x 0.4 s = 8 s, 200 m at 25 m/s).
  int horizon = 20;
  double step_s = 0.4;
  int substeps = 2;
  std::vector<double> move_blocks{1, 1, 2, 2, 2, 4, 4, 4};
  // Q (diagonal), R, Q_F = terminal_weight Q.
  double q_position = 0.01, q_altitude = 0.01, q_airspeed = 0.1, q_attitude = 1.0, q_heading = 0.0, q_rates = 0.0;
  double terminal_weight = 10.0;
  double r_thrust = 1e-3, r_surfaces = 1.0;
  // Inputs: the actuators' limits (sim/actuators defaults); optional rate bounds per second.
  double thrust_max_n = 30.0;
  double elevator_limit_rad = 0.35, aileron_limit_rad = 0.35, rudder_limit_rad = 0.35;
  double thrust_rate_n_per_s = 25.0;
  double surface_rate_radps = 1.0;  ///< inf: no rate bound (the paper's choice)
  // State constraints (eq. 20).
  double bank_max_rad = 0.8;
  double alpha_min_rad = -0.2, alpha_max_rad = 0.3;
  double airspeed_min_mps = 18.0, airspeed_max_mps = 35.0;
  // Contraction (eq. 25).
  bool contraction = true;
  double alpha = 0.9;
  double contraction_floor = 5.0;
  // Budget and tolerances. The evaluation cap is the budget that keeps lockstep runs
  // bit-identical; max_time_s is a wall-clock guard (a solve it cuts off depends on the machine).
  double max_time_s = 0.5;
  int max_evaluations = 10;
  double tolerance = 1e-4;
  double feasibility_tol = 1e-6;
  // Collision avoidance (integration 3).
  double half_span_m = 1.52;  ///< Table 1: 3.04 m span
  double extra_margin_m = 0.0;
  /// Of the sets received in this window, the one with the smallest horizontal position
  /// ellipse is used (README.md, "Which set").
  double set_window_s = 0.3;
  /// Sets with a position box: the obstacles are enlarged by the largest box half-widths of
  /// this window (the box shrinks at each GPS fix and grows between: the plan keeps the whole
  /// box clear over the cycle, not only at its smallest).
  double box_envelope_s = 1.0;
  // The prediction model.
  std::array<double, 3> wind_ned_mps{0.0, 0.0, 0.0};
  // Reference.
  double airspeed_mps = 25.0;
  double altitude_m = std::numeric_limits<double>::quiet_NaN();  ///< NaN: the path's
  /// The original track (a line through a point at a heading; NaN heading: none): while no
  /// obstacle is ahead within the horizon's reach, the reference is this line instead of the
  /// planner's path, so the aircraft returns to it after the avoidance.
  double track_north_m = 0.0, track_east_m = 0.0;
  double track_heading_rad = std::numeric_limits<double>::quiet_NaN();
  // Output.
  Output output = Output::kSurfaces;
  int waypoint_stride = 2;  ///< way points every this many plan steps
  /// Model adaptation (the failure variant): the Table 2 derivatives (C_l_delta_a, ...) the
  /// model takes from the SR-SPF's estimate, each only while its 1-sigma is below
  /// adapt_max_relative_sigma of its value.
  std::vector<std::string> adapt_derivatives;
  double adapt_max_relative_sigma = 0.2;
  // Fallback: wings-level roll law.
  double fallback_roll_kp = 0.45, fallback_roll_rate_kd_s = 0.03;

  template <class V>
  void visit(V& v) {
    v("horizon", horizon, {.min = 1.0, .max = 200.0, .description = "N, plan steps"});
    v("step_s", step_s, {.unit = "s", .min = 0.01, .max = 5.0, .description = "the plan's step; a multiple of the task period"});
    v("substeps", substeps, {.min = 1.0, .max = 20.0, .description = "RK4 steps per plan step in the prediction model"});
    v("move_blocks", move_blocks, {.description = "the inputs held over blocks of these many steps, summing to horizon"});
    v("q_position", q_position, {.unit = "1/m^2", .min = 0.0});
    v("q_altitude", q_altitude, {.unit = "1/m^2", .min = 0.0});
    v("q_airspeed", q_airspeed, {.unit = "s^2/m^2", .min = 0.0});
    v("q_attitude", q_attitude, {.unit = "1/rad^2", .min = 0.0, .description = "roll and pitch"});
    v("q_heading", q_heading, {.unit = "1/rad^2", .min = 0.0});
    v("q_rates", q_rates, {.unit = "s^2/rad^2", .min = 0.0, .description = "p, q, r"});
    v("terminal_weight", terminal_weight, {.min = 0.0, .description = "Q_F = this x Q"});
    v("r_thrust", r_thrust, {.unit = "1/N^2", .min = 0.0});
    v("r_surfaces", r_surfaces, {.unit = "1/rad^2", .min = 0.0});
    v("thrust_max_n", thrust_max_n, {.unit = "N", .min = 0.1, .max = 1000.0});
    v("elevator_limit_rad", elevator_limit_rad, {.unit = "rad", .min = 0.01, .max = 1.0});
    v("aileron_limit_rad", aileron_limit_rad, {.unit = "rad", .min = 0.01, .max = 1.0});
    v("rudder_limit_rad", rudder_limit_rad, {.unit = "rad", .min = 0.01, .max = 1.0});
    v("thrust_rate_n_per_s", thrust_rate_n_per_s, {.unit = "N/s", .min = 0.01, .allow_infinite = true});
    v("surface_rate_radps", surface_rate_radps, {.unit = "rad/s", .min = 0.01, .description = "input-rate bound (inf: none)", .allow_infinite = true});
    v("bank_max_deg", bank_max_rad, {.unit = "deg", .min = 5.0, .max = 85.0, .scale = kDeg});
    v("alpha_min_rad", alpha_min_rad, {.unit = "rad", .min = -1.0, .max = 1.0});
    v("alpha_max_rad", alpha_max_rad, {.unit = "rad", .min = -1.0, .max = 1.0});
    v("airspeed_min_mps", airspeed_min_mps, {.unit = "m/s", .min = 1.0, .max = 100.0});
    v("airspeed_max_mps", airspeed_max_mps, {.unit = "m/s", .min = 1.0, .max = 100.0});
    v("contraction", contraction, {.description = "the contractive constraint of eq. (25)"});
    v("alpha", alpha, {.min = 0.0, .description = "eq. (25): ||e_N|| <= alpha ||e_0||, 0 <= alpha < 1"});
    v("contraction_floor", contraction_floor, {.min = 1e-6, .description = "the terminal ball's radius in the weighted norm"});
    v("max_time_s", max_time_s, {.unit = "s", .min = 1e-4, .max = 10.0, .description = "per solve"});
    v("max_evaluations", max_evaluations, {.min = 1.0, .max = 100000.0, .description = "per solve"});
    v("tolerance", tolerance, {.min = 1e-14, .max = 0.1, .description = "NLopt's xtol_rel and ftol_rel"});
    v("feasibility_tol", feasibility_tol, {.min = 1e-12, .max = 0.1, .description = "the largest violation of a plan called feasible"});
    v("half_span_m", half_span_m, {.unit = "m", .min = 0.0, .max = 100.0});
    v("extra_margin_m", extra_margin_m, {.unit = "m", .min = 0.0, .max = 1000.0});
    v("set_window_s", set_window_s, {.unit = "s", .min = 0.0, .max = 5.0, .description = "sets without a position box: the one with the smallest horizontal position ellipse of this window is used, its centre advanced to now"});
    v("box_envelope_s", box_envelope_s, {.unit = "s", .min = 0.0, .max = 10.0, .description = "sets with a position box: the obstacles are enlarged by the largest box half-widths of this window"});
    v("wind_ned_mps", wind_ned_mps, {.unit = "m/s", .description = "the prediction model's steady wind"});
    v("airspeed_mps", airspeed_mps, {.unit = "m/s", .min = 5.0, .max = 100.0, .description = "the reference airspeed"});
    v("altitude_m", altitude_m, {.unit = "m", .description = "the reference altitude; NaN: the path's"});
    v("track.north_m", track_north_m, {.unit = "m"});
    v("track.east_m", track_east_m, {.unit = "m"});
    v("track.heading_deg", track_heading_rad, {.unit = "deg", .description = "the original track's heading; NaN: none (the planner's path always)", .scale = kDeg});
    v("output", output, {.description = "surfaces: the first input to the flight computer's pass-through; waypoints: the predicted positions", .choices = {"surfaces", "waypoints"}});
    v("waypoint_stride", waypoint_stride, {.min = 1.0, .max = 100.0});
    v("adapt_derivatives", adapt_derivatives, {.description = "Table 2 names (C_l_delta_a, C_n_delta_a, ...) the model takes from the `derivatives` estimate; empty: no adaptation"});
    v("adapt_max_relative_sigma", adapt_max_relative_sigma, {.min = 0.0, .max = 10.0, .description = "an estimate is taken only while its 1-sigma is below this fraction of its value"});
    v("fallback_roll_kp", fallback_roll_kp, {.min = 0.0, .max = 10.0});
    v("fallback_roll_rate_kd_s", fallback_roll_rate_kd_s, {.unit = "s", .min = 0.0, .max = 10.0});
  }
  template <class E>
  void check(E& error) const {
    if (!(alpha < 1.0)) error("alpha", "0 <= alpha < 1 (eq. 25)", std::to_string(alpha));
    if (alpha_min_rad >= alpha_max_rad) error("alpha_min_rad", "below alpha_max_rad", std::to_string(alpha_min_rad));
    if (airspeed_min_mps >= airspeed_max_mps) error("airspeed_min_mps", "below airspeed_max_mps", std::to_string(airspeed_min_mps));
    double sum = 0.0;
    for (const double b : move_blocks) {
      if (b < 1.0 || b != std::floor(b)) error("move_blocks", "whole numbers >= 1", std::to_string(b));
      sum += b;
    }
    if (!move_blocks.empty() && sum != horizon) error("move_blocks", "blocks summing to horizon " + std::to_string(horizon), std::to_string(sum));
  }
};

/// The solver's options from the parameters (throws std::invalid_argument via validate()).
NmpcOptions solver_options(const ControllerParams& p);

/// A point of the planner's path (eq. 30), absolute time.
struct PathSample {
  double t_s = 0.0;
  Eigen::Vector3d position_neu_m = Eigen::Vector3d::Zero();  ///< north, east, up
  double speed_mps = 0.0;
};

/// An obstacle cylinder (north, east, radius) at the solve time.
struct ObstacleCircle {
  double north_m = 0.0, east_m = 0.0, radius_m = 0.0;
};

struct CycleInput {
  double t_s = 0.0;
  aircraft::StateVector<double> x0 = aircraft::StateVector<double>::Zero();
  double x0_time_s = std::numeric_limits<double>::quiet_NaN();  ///< the time x0 holds at (NaN: t_s); advanced to t_s
  /// The set's square root shape (12 x 12; empty: no set, obstacles enlarged by the span only).
  Eigen::MatrixXd set_sqrt_shape;
  /// The SR-ESMF's horizontal position box (north, east half-widths about x0's position, which
  /// is then the box's centre); NaN: the obstacles are enlarged by the ellipse's support.
  Eigen::Vector2d position_box_half_width_m = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::vector<PathSample> path;          ///< empty: a straight line along the present course
  std::vector<ObstacleCircle> obstacles;
  std::optional<aircraft::InputVector<double>> u_applied;  ///< the input in force (x0's advance; the rate bound)
  /// The rate bound's u_{-1} when it is not the input in force (way points: the previous command).
  std::optional<aircraft::InputVector<double>> u_previous;
};

struct CycleOutput {
  Plan plan;                          ///< this cycle's solve (or the fallback's when none ran)
  aircraft::InputVector<double> command = aircraft::InputVector<double>::Zero();
  std::vector<Eigen::Vector3d> waypoints_neu_m;   ///< output kWaypoints: the plan's positions
  enum class Fallback { kNone, kPreviousPlan, kWingsLevel, kLeastViolation } fallback = Fallback::kNone;
  bool no_set = false, no_path = false;
  bool on_track = false;              ///< the reference was the original track, not the path
  double contraction_ratio = std::numeric_limits<double>::quiet_NaN();
  int active_constraints = 0;
  double min_clearance_m = std::numeric_limits<double>::infinity();
  double obstacle_margin_m = 0.0;     ///< the largest enlargement this cycle
  std::vector<Vec> reference_x;       ///< x_pla,k used (for plots and tests)
};

class NmpcController {
 public:
  /// Throws std::invalid_argument (the solver's validation, the model's).
  explicit NmpcController(const ControllerParams& params, aircraft::AircraftParams model_params = {});

  CycleOutput cycle(const CycleInput& in);

  /// The model adapts (the failure variant: the SR-SPF's derivative estimates).
  AircraftNmpcModel& model() { return model_; }
  const ControllerParams& params() const { return p_; }
  const aircraft::TrimResult& trim() const { return trim_; }

  /// The reference x_pla,0..N from a path, followed from the point nearest `x0` (pure; for tests).
  std::vector<Vec> reference(const aircraft::StateVector<double>& x0, const std::vector<PathSample>& path) const;

 private:
  aircraft::InputVector<double> wings_level(const aircraft::StateVector<double>& x) const;
  /// The last feasible plan still covers the next step and its positions from now on clear
  /// this cycle's (enlarged) obstacles.
  bool previous_plan_clears(const std::vector<Obstacle>& obstacles, double t_s) const;

  ControllerParams p_;
  AircraftNmpcModel model_;
  NmpcSolver solver_;
  aircraft::TrimResult trim_;
  // The last feasible plan and when it started.
  std::optional<Plan> last_feasible_;
  double last_feasible_t_s_ = 0.0;
  std::optional<Plan> last_;
  double last_t_s_ = 0.0;
};

}  // namespace ocp::nmpc
