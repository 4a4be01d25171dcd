// Flight computer core: the SeaScan's SE555 autopilot analog. It "provides inner loop control by
// receiving data from aircraft sensors and sending commands to control surfaces"; the flight
// path comes from preprogrammed or in-flight commands: way points, orbits, box and bow-tie
// patterns, a payload's way-point stream, or the payload's own surface commands passed through.
// Middleware-free (std, Eigen, and the shared state/input definitions of sim/aircraft); the DDS
// adapter that feeds it lives elsewhere.
//
// Inputs, every step (FlightComputer::step):
//   nav   the autopilot's navigation solution as the 12-state vector of paper eq. (32),
//         x = [V alpha q theta p phi r psi beta x y h] (ocp::aircraft::StateIndex order);
//   vg    optional ground velocity NED [m/s] (north, east, down). Given, it supplies the ground
//         course, ground speed and climb rate (what path following needs in wind). Absent, they
//         come from the air-relative velocity of the nav state (exact in calm air);
//   t_s, dt_s  time and step length [s] (the controller is designed for 50-100 Hz).
// Inputs, any time (mode commands; each returns false and changes nothing when invalid):
//   command_hold / command_waypoints / command_orbit / command_box / command_bow_tie,
//   command_external (a target way point or line segment, up to 20 Hz; the latest wins),
//   command_passthrough (a payload controller's surface commands, with their receive time).
// Outputs, every step: the five commands of paper eq. (33), u = [T delta_e delta_a delta_r
// delta_f] (ocp::aircraft::InputIndex order and signs: positive elevator pitches the nose up,
// positive aileron rolls right wing down, positive rudder yaws the nose right), clamped to the
// limits, and a FlightComputerStatus.
//
// Loops (README.md has the gains and how they were chosen from the linearised model):
//   airspeed -> thrust         PI + trim and climb feed-forward, conditional-integration AW
//   altitude -> climb rate     P, limited to [-descent_rate_max, climb_rate_max]
//   climb rate -> pitch angle  PI + flight-path-angle and angle-of-attack feed-forward
//   pitch angle -> elevator    P on theta with q damping (+ optional I) + trim feed-forward
//   path -> course             vector field on lines (Beard & McLain) and circles
//   course -> bank             P, limited to bank_max, + circle feed-forward
//   bank -> aileron            P on phi with p damping
//   rudder                     aileron-rudder interconnect + sideslip feedback + washed-out
//                              yaw-rate damper (turn coordination without opposing steady turns)
//
// Errors: parameters are checked at construction (std::invalid_argument naming the key, the value
// and what was expected). step() never throws: a non-finite or implausible nav state, time or
// step holds the last good commands (trim before the first) and says so in the status.
#pragma once

#include "sim/aircraft/aircraft_model.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <iterator>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp::fc {

using NavState = ocp::aircraft::StateVector<double>;   // paper eq. (32)
using InputVector = ocp::aircraft::InputVector<double>;  // paper eq. (33)

// ---------------------------------------------------------------------------------------------
// Parameters. Every field is a plain double or int with its unit in the name, listed with its
// unit by visit() (a descriptor sets any of them by key). Defaults are tuned for
// the project's SeaScan model (sim/aircraft) at its 25 m/s trim; README.md has the table.
// ---------------------------------------------------------------------------------------------
struct FlightComputerParams {
  // Command limits.
  double thrust_min_n = 0.0;
  double thrust_max_n = 30.0;
  double elevator_limit_rad = 0.436332313;  // +-25 deg
  double aileron_limit_rad = 0.436332313;   // +-25 deg
  double rudder_limit_rad = 0.436332313;    // +-25 deg
  double flap_min_rad = 0.0;                // the model's flap terms assume delta_f >= 0
  double flap_max_rad = 0.436332313;        // 25 deg
  double flap_command_rad = 0.0;            // flap held by the autopilot modes

  // The autopilot's own trim model (feed-forward): the 25 m/s level trim of sim/aircraft.
  double trim_airspeed_mps = 25.0;
  double trim_thrust_n = 10.759;
  double trim_elevator_rad = 0.004914;
  double trim_alpha_rad = 0.064514;
  double zero_lift_alpha_rad = -0.030303;  // -C_L0 / C_L_alpha
  double elevator_per_alpha = 0.9619;      // -C_m_alpha / C_m_delta_e: trim elevator slope
  double mass_kg = 13.2;                   // for the climb thrust feed-forward m g sin(gamma)
  double gravity_mps2 = 9.80665;

  // Airspeed -> thrust.
  double cruise_airspeed_mps = 25.0;  // used when a command gives airspeed <= 0
  double airspeed_min_mps = 20.0;     // commands are clamped to [min, max]
  double airspeed_max_mps = 35.0;
  double airspeed_kp_n_per_mps = 12.0;
  double airspeed_ki_n_per_m = 3.0;   // N per (m/s * s)

  // Altitude -> climb rate -> pitch -> elevator.
  double altitude_kp_per_s = 0.4;       // climb-rate command per metre of altitude error
  double climb_rate_max_mps = 2.0;
  double descent_rate_max_mps = 1.5;    // below the ~2.1 m/s the aircraft sinks at zero thrust
  double climb_kp_rad_per_mps = 0.05;   // pitch command per m/s of climb-rate error
  double climb_ki_rad_per_m = 0.03;
  double pitch_min_rad = -0.174532925;  // -10 deg
  double pitch_max_rad = 0.261799388;   // +15 deg
  double pitch_kp = 2.0;                // elevator per pitch error [rad/rad]
  double pitch_ki_per_s = 0.0;          // elevator integral of the pitch error [rad/(rad s)]
  double pitch_rate_kd_s = 0.3;         // elevator per pitch rate [rad/(rad/s)]

  // Course -> bank -> aileron; rudder.
  double bank_max_rad = 0.523598776;  // 30 deg
  double course_kp = 2.0;             // bank per course error [rad/rad]
  double roll_kp = 0.45;              // aileron per bank error [rad/rad]
  double roll_rate_kd_s = 0.03;       // aileron per roll rate [rad/(rad/s)]
  double aileron_rudder_gain = 0.5;   // rudder per aileron: cancels C_n_delta_a (adverse yaw)
  double sideslip_kp = 0.5;           // rudder per sideslip [rad/rad]
  double yaw_rate_kd_s = 0.5;         // rudder per washed-out yaw rate [rad/(rad/s)]
  double yaw_washout_tau_s = 1.0;     // high-pass time constant of the yaw damper

  // Guidance.
  double path_approach_angle_rad = 1.047197551;  // chi_inf of the line vector field, 60 deg
  double path_gain_per_m = 0.018;                // k_path of the line vector field
  double orbit_gain = 2.0;                       // k_orbit of the circle vector field [-]
  double acceptance_radius_m = 30.0;             // minimum way-point switching radius
  int turn_anticipation = 1;                     // 1: switch a fillet's lead distance early
  double fillet_bank_rad = 0.436332313;          // bank assumed for the lead distance, 25 deg
  double fillet_max_leg_fraction = 0.45;         // lead at most this fraction of either leg
  double fillet_max_turn_rad = 2.094395102;      // sharper turns get this turn's lead, 120 deg
  double loiter_radius_m = 150.0;                // orbit at the end of a plan / at a target
  int loiter_direction = 1;                      // +1 clockwise (right turns), -1 counter
  double external_rebase_distance_m = 1.0;       // a direct-to point moving less keeps its line

  // Input supervision.
  double passthrough_timeout_s = 0.5;   // pass-through falls back after this without commands
  double max_dt_s = 0.2;                // longer steps are integrated as max_dt_s (and flagged)
  double min_valid_airspeed_mps = 3.0;  // nav states below are rejected as implausible

  /// Every parameter by its field name (the component's `autopilot.<name>`). The ranges give
  /// each sign error its location; validate_flight_computer_params() checks the rest.
  template <class V>
  void visit(V& v) {
    v("thrust_min_n", thrust_min_n, {.unit = "N", .description = "thrust command lower limit"});
    v("thrust_max_n", thrust_max_n, {.unit = "N", .description = "thrust command upper limit"});
    v("elevator_limit_rad", elevator_limit_rad, {.unit = "rad", .min = 0.0, .description = "elevator command limit (symmetric)"});
    v("aileron_limit_rad", aileron_limit_rad, {.unit = "rad", .min = 0.0, .description = "aileron command limit (symmetric)"});
    v("rudder_limit_rad", rudder_limit_rad, {.unit = "rad", .min = 0.0, .description = "rudder command limit (symmetric)"});
    v("flap_min_rad", flap_min_rad, {.unit = "rad", .description = "flap command lower limit"});
    v("flap_max_rad", flap_max_rad, {.unit = "rad", .description = "flap command upper limit"});
    v("flap_command_rad", flap_command_rad, {.unit = "rad", .description = "flap held in the autopilot modes"});
    v("trim_airspeed_mps", trim_airspeed_mps, {.unit = "m/s", .min = 0.0, .description = "airspeed of the feed-forward trim"});
    v("trim_thrust_n", trim_thrust_n, {.unit = "N", .description = "trim thrust (feed-forward)"});
    v("trim_elevator_rad", trim_elevator_rad, {.unit = "rad", .description = "trim elevator (feed-forward)"});
    v("trim_alpha_rad", trim_alpha_rad, {.unit = "rad", .description = "trim angle of attack (= trim pitch in level flight)"});
    v("zero_lift_alpha_rad", zero_lift_alpha_rad, {.unit = "rad", .description = "zero-lift angle of attack, -C_L0/C_L_alpha"});
    v("elevator_per_alpha", elevator_per_alpha, {.unit = "rad/rad", .min = 0.0, .description = "trim elevator slope, -C_m_alpha/C_m_delta_e"});
    v("mass_kg", mass_kg, {.unit = "kg", .min = 0.0, .description = "mass for the climb thrust feed-forward"});
    v("gravity_mps2", gravity_mps2, {.unit = "m/s^2", .min = 0.0, .description = "gravity"});
    v("cruise_airspeed_mps", cruise_airspeed_mps, {.unit = "m/s", .description = "airspeed when a command gives none"});
    v("airspeed_min_mps", airspeed_min_mps, {.unit = "m/s", .min = 0.0, .description = "airspeed command lower limit"});
    v("airspeed_max_mps", airspeed_max_mps, {.unit = "m/s", .description = "airspeed command upper limit"});
    v("airspeed_kp_n_per_mps", airspeed_kp_n_per_mps, {.unit = "N/(m/s)", .min = 0.0, .description = "thrust per airspeed error"});
    v("airspeed_ki_n_per_m", airspeed_ki_n_per_m, {.unit = "N/m", .min = 0.0, .description = "thrust per integrated airspeed error"});
    v("altitude_kp_per_s", altitude_kp_per_s, {.unit = "1/s", .min = 0.0, .description = "climb-rate command per altitude error"});
    v("climb_rate_max_mps", climb_rate_max_mps, {.unit = "m/s", .min = 0.0, .description = "climb-rate command limit"});
    v("descent_rate_max_mps", descent_rate_max_mps, {.unit = "m/s", .min = 0.0, .description = "descent-rate command limit"});
    v("climb_kp_rad_per_mps", climb_kp_rad_per_mps, {.unit = "rad/(m/s)", .min = 0.0, .description = "pitch command per climb-rate error"});
    v("climb_ki_rad_per_m", climb_ki_rad_per_m, {.unit = "rad/m", .min = 0.0, .description = "pitch command per integrated climb-rate error"});
    v("pitch_min_rad", pitch_min_rad, {.unit = "rad", .description = "pitch command lower limit"});
    v("pitch_max_rad", pitch_max_rad, {.unit = "rad", .description = "pitch command upper limit"});
    v("pitch_kp", pitch_kp, {.unit = "rad/rad", .min = 0.0, .description = "elevator per pitch error"});
    v("pitch_ki_per_s", pitch_ki_per_s, {.unit = "1/s", .min = 0.0, .description = "elevator per integrated pitch error"});
    v("pitch_rate_kd_s", pitch_rate_kd_s, {.unit = "s", .min = 0.0, .description = "elevator per pitch rate (q damping)"});
    v("bank_max_rad", bank_max_rad, {.unit = "rad", .description = "bank command limit"});
    v("course_kp", course_kp, {.unit = "rad/rad", .min = 0.0, .description = "bank command per course error"});
    v("roll_kp", roll_kp, {.unit = "rad/rad", .min = 0.0, .description = "aileron per bank error"});
    v("roll_rate_kd_s", roll_rate_kd_s, {.unit = "s", .min = 0.0, .description = "aileron per roll rate (p damping)"});
    v("aileron_rudder_gain", aileron_rudder_gain, {.unit = "rad/rad", .min = 0.0, .description = "rudder per aileron (adverse-yaw interconnect)"});
    v("sideslip_kp", sideslip_kp, {.unit = "rad/rad", .min = 0.0, .description = "rudder per sideslip"});
    v("yaw_rate_kd_s", yaw_rate_kd_s, {.unit = "s", .min = 0.0, .description = "rudder per washed-out yaw rate (yaw damper)"});
    v("yaw_washout_tau_s", yaw_washout_tau_s, {.unit = "s", .min = 0.0, .description = "yaw-damper washout time constant"});
    v("path_approach_angle_rad", path_approach_angle_rad, {.unit = "rad", .description = "line vector field chi_inf"});
    v("path_gain_per_m", path_gain_per_m, {.unit = "1/m", .min = 0.0, .description = "line vector field k_path"});
    v("orbit_gain", orbit_gain, {.unit = "-", .min = 0.0, .description = "circle vector field k_orbit"});
    v("acceptance_radius_m", acceptance_radius_m, {.unit = "m", .min = 0.0, .description = "minimum way-point switching radius"});
    v("turn_anticipation", turn_anticipation, {.unit = "0/1", .description = "switch early by the fillet lead distance"});
    v("fillet_bank_rad", fillet_bank_rad, {.unit = "rad", .description = "bank assumed for the fillet lead distance"});
    v("fillet_max_leg_fraction", fillet_max_leg_fraction, {.unit = "-", .description = "lead distance at most this fraction of a leg"});
    v("fillet_max_turn_rad", fillet_max_turn_rad, {.unit = "rad", .description = "turns sharper than this get this turn's lead"});
    v("loiter_radius_m", loiter_radius_m, {.unit = "m", .min = 0.0, .description = "orbit radius at the end of a plan or at a target"});
    v("loiter_direction", loiter_direction, {.unit = "+1/-1", .description = "loiter direction, +1 clockwise"});
    v("external_rebase_distance_m", external_rebase_distance_m, {.unit = "m", .min = 0.0, .description = "a direct-to target moving less keeps its line"});
    v("passthrough_timeout_s", passthrough_timeout_s, {.unit = "s", .min = 0.0, .description = "pass-through falls back after this silence"});
    v("max_dt_s", max_dt_s, {.unit = "s", .min = 0.0, .description = "longest step integrated (longer ones are clamped)"});
    v("min_valid_airspeed_mps", min_valid_airspeed_mps, {.unit = "m/s", .min = 0.0, .description = "nav states with a lower airspeed are rejected"});
  }
};

/// Throws std::invalid_argument naming the key, its value and what was expected when a value is
/// not finite, has the wrong sign, or limits are inconsistent.
void validate_flight_computer_params(const FlightComputerParams& params);

// ---------------------------------------------------------------------------------------------
// Commands.
// ---------------------------------------------------------------------------------------------
enum class Mode : std::uint8_t {
  kHold = 0,         // hold the course and altitude captured on entry, cruise airspeed
  kWaypoints = 1,    // fly-by way-point list
  kOrbit = 2,        // circle
  kBox = 3,          // rectangle pattern (a looped way-point list)
  kBowTie = 4,       // figure-eight of two crossing legs (a looped way-point list)
  kExternal = 5,     // a payload's way-point / segment stream
  kPassThrough = 6,  // a payload's surface commands, clamped
};
const char* to_string(Mode mode);

/// A way point in the local earth frame (north, east, altitude up).
struct Waypoint {
  double north_m = 0.0;
  double east_m = 0.0;
  double altitude_m = 100.0;
  double airspeed_mps = 0.0;  // <= 0: cruise_airspeed_mps
};

/// Fly-by list. The leg into waypoints[i] flies at waypoints[i]'s altitude and airspeed; the
/// first leg starts at the aircraft's position at the first step after the command. At the end:
/// loop = true continues with waypoints[0]; loop = false orbits the last way point
/// (loiter_radius_m, loiter_direction) and reports plan_complete.
struct WaypointPlan {
  std::vector<Waypoint> waypoints;
  bool loop = false;
};

struct OrbitCommand {
  double center_north_m = 0.0;
  double center_east_m = 0.0;
  double radius_m = 150.0;
  double altitude_m = 100.0;
  double airspeed_mps = 0.0;  // <= 0: cruise
  int direction = 1;          // +1 clockwise seen from above (right turns), -1 counter-clockwise
};

/// Rectangle of `length_m` along `heading_rad` and `width_m` across, centred on the centre.
/// Corners, in order: front-left, front-right, back-right, back-left for direction +1 (clockwise),
/// front-right, front-left, back-left, back-right for -1. Looped.
struct BoxCommand {
  double center_north_m = 0.0;
  double center_east_m = 0.0;
  double length_m = 800.0;
  double width_m = 400.0;
  double heading_rad = 0.0;  // direction of the length axis, from north, positive east
  double altitude_m = 100.0;
  double airspeed_mps = 0.0;
  int direction = 1;
};

/// Bow tie: two diagonal legs crossing at the centre, joined by the two short ends, flown as a
/// figure eight (two right turns, then two left turns). Way points, looped:
///   0 front-left  (altitude_a_m)  leg 3 -> 0: front end, changing to altitude_a_m
///   1 back-right  (altitude_a_m)  leg 0 -> 1: first diagonal at altitude_a_m
///   2 back-left   (altitude_b_m)  leg 1 -> 2: back end, changing to altitude_b_m
///   3 front-right (altitude_b_m)  leg 2 -> 3: second diagonal at altitude_b_m
/// so the two diagonals cross at different altitudes when altitude_a_m != altitude_b_m.
struct BowTieCommand {
  double center_north_m = 0.0;
  double center_east_m = 0.0;
  double length_m = 800.0;  // front to back, along heading_rad
  double width_m = 400.0;   // left to right
  double heading_rad = 0.0;
  double altitude_a_m = 100.0;
  double altitude_b_m = 150.0;
  double airspeed_mps = 0.0;
};

/// A target from a payload's stream. has_start = true: follow the segment start -> target.
/// has_start = false: fly direct to the target, on the line from where the aircraft was when the
/// target last moved by more than external_rebase_distance_m. Past the target (within the
/// switching radius or beyond the perpendicular through it) the aircraft orbits it
/// (loiter_radius_m) until a new target arrives. has_next = true: the payload's route goes on to
/// (next_north_m, next_east_m); the target is then a fly-by way point (switched within the
/// acceptance radius or past the bisector of the two legs, as in kWaypoints) and the aircraft
/// turns onto the leg target -> next itself instead of orbiting the target. A payload that then
/// re-sends the segment it has just passed (its own sequencing lags by up to a period) does not
/// turn the aircraft back; the segment target -> next (has_start) continues the same line.
struct ExternalTarget {
  double north_m = 0.0;
  double east_m = 0.0;
  double altitude_m = 100.0;
  double airspeed_mps = 0.0;
  bool has_start = false;
  double start_north_m = 0.0;
  double start_east_m = 0.0;
  bool has_next = false;
  double next_north_m = 0.0;
  double next_east_m = 0.0;
};

/// The five commands of paper eq. (33), named as in idl/vehicle.idl's ControlSurfaces, with the
/// model's signs (see the header comment).
struct SurfaceCommands {
  double thrust_n = 0.0;
  double elevator_rad = 0.0;
  double aileron_rad = 0.0;
  double rudder_rad = 0.0;
  double flap_rad = 0.0;
  InputVector as_vector() const;
  static SurfaceCommands from_vector(const InputVector& u);
};

// ---------------------------------------------------------------------------------------------
// Status, one per step.
// ---------------------------------------------------------------------------------------------
struct SaturationFlags {
  bool thrust = false;      // thrust command clamped
  bool elevator = false;
  bool aileron = false;
  bool rudder = false;
  bool flap = false;
  bool bank = false;        // bank command limited to bank_max_rad
  bool pitch = false;       // pitch command limited to [pitch_min_rad, pitch_max_rad]
  bool climb_rate = false;  // climb-rate command limited
  bool any_surface() const { return thrust || elevator || aileron || rudder || flap; }
};

struct FlightComputerStatus {
  Mode mode = Mode::kHold;
  Mode resume_mode = Mode::kHold;  // the mode pass-through falls back to
  int active_waypoint = -1;        // index of the target way point (-1: none)
  int waypoint_count = 0;
  bool plan_complete = false;      // a non-looped list (or an external target) was reached
  bool loitering = false;          // following a circle (orbit, end of plan, reached target)

  // Errors: command minus measurement, except cross-track.
  double cross_track_error_m = 0.0;  // lines: > 0 right of the path; circles: > 0 outside
  double along_track_m = 0.0;        // lines: distance from the leg start along the leg
  double course_error_rad = 0.0;
  double altitude_error_m = 0.0;
  double airspeed_error_mps = 0.0;
  double climb_rate_error_mps = 0.0;

  // Commands of the outer loops.
  double course_command_rad = 0.0;
  double bank_command_rad = 0.0;
  double pitch_command_rad = 0.0;
  double climb_rate_command_mps = 0.0;
  double altitude_command_m = 0.0;
  double airspeed_command_mps = 0.0;
  SaturationFlags saturated;

  // Input supervision (this step).
  bool nav_valid = false;            // the nav state was finite and plausible
  bool time_valid = false;           // t and dt were finite and dt > 0
  bool dt_clamped = false;           // dt > max_dt_s was integrated as max_dt_s
  bool holding_last_command = false; // output = last good command (or trim) because of bad input
  bool ground_velocity_used = false;
  bool passthrough_timed_out = false;  // the pass-through timed out at this step

  // Counters since construction.
  std::uint64_t steps = 0;
  std::uint64_t invalid_input_steps = 0;
  std::uint64_t rejected_commands = 0;
  std::uint64_t passthrough_timeouts = 0;
  std::uint64_t waypoint_switches = 0;
};

struct StepResult {
  SurfaceCommands command;
  FlightComputerStatus status;
};

// ---------------------------------------------------------------------------------------------
// Pure pieces (also used by the tests as oracles).
// ---------------------------------------------------------------------------------------------

/// Wraps an angle to [-pi, pi).
double wrap_pi(double angle_rad);

/// Way points of the patterns (see BoxCommand and BowTieCommand for the order).
std::vector<Waypoint> make_box_waypoints(const BoxCommand& box);
std::vector<Waypoint> make_bow_tie_waypoints(const BowTieCommand& bow_tie);

struct GuidanceOutput {
  double course_command_rad = 0.0;
  double cross_track_error_m = 0.0;
  double along_track_m = 0.0;
  double bank_feedforward_rad = 0.0;
};

/// Line vector field (Beard & McLain, Small Unmanned Aircraft, ch. 10): the line through
/// (origin_n, origin_e) with course chi_q; e = cross-track, > 0 right of the line;
/// chi_c = chi_q - chi_inf (2/pi) atan(k e).
GuidanceOutput follow_line(double north_m, double east_m, double origin_north_m,
                           double origin_east_m, double path_course_rad, double approach_angle_rad,
                           double gain_per_m);

/// Circle vector field: chi_c = gamma + lambda (pi/2 + atan(k (d - rho) / rho)), gamma the
/// bearing from the centre, lambda = +1 clockwise. The bank feed-forward lambda
/// atan(Vg^2 / (g rho)) (the steady bank of a circle flown at ground speed Vg) fades out linearly
/// between |d - rho| = 0 and rho/2.
GuidanceOutput follow_circle(double north_m, double east_m, double center_north_m,
                             double center_east_m, double radius_m, int direction, double gain,
                             double ground_speed_mps, double gravity_mps2);

// ---------------------------------------------------------------------------------------------
// The flight computer.
// ---------------------------------------------------------------------------------------------
class FlightComputer {
 public:
  /// Throws std::invalid_argument (validate_flight_computer_params) for bad parameters.
  explicit FlightComputer(const FlightComputerParams& params = FlightComputerParams{});

  // Mode commands. Each returns false, counts a rejected command and keeps the current mode when
  // the command is invalid (non-finite value, empty list, radius or size <= 0, direction not
  // +-1). A new mode command also ends a pass-through.
  bool command_hold();
  bool command_waypoints(const WaypointPlan& plan);
  bool command_orbit(const OrbitCommand& orbit);
  bool command_box(const BoxCommand& box);
  bool command_bow_tie(const BowTieCommand& bow_tie);
  /// Enters (or stays in) external mode with this target; t_s is its receive time (kept for the
  /// adapter's freshness checks; the autopilot keeps tracking the latest target however old).
  bool command_external(const ExternalTarget& target, double t_s);
  /// Enters (or stays in) pass-through with these commands, received at t_s (the clock of
  /// step()'s t_s). Without a new one for passthrough_timeout_s, step() falls back to the mode
  /// that was active before the pass-through started. Non-finite commands are rejected.
  bool command_passthrough(const SurfaceCommands& command, double t_s);

  /// One control step. Never throws.
  StepResult step(const NavState& nav, double t_s, double dt_s,
                  const std::optional<Eigen::Vector3d>& ground_velocity_ned_mps = std::nullopt);

  const FlightComputerStatus& status() const { return status_; }
  const FlightComputerParams& params() const { return params_; }
  Mode mode() const { return mode_; }
  /// The commands the autopilot falls back to before its first good step: the trim.
  SurfaceCommands trim_command() const;

 private:
  enum class PathKind : std::uint8_t { kNone, kLine, kCircle, kCourse };
  struct PathTarget {
    PathKind kind = PathKind::kNone;
    double origin_north_m = 0.0;  // lines: start; circles: centre
    double origin_east_m = 0.0;
    double course_rad = 0.0;      // lines and course hold
    double length_m = 0.0;        // lines
    double radius_m = 0.0;        // circles
    int direction = 1;            // circles
    double altitude_m = 0.0;
    double airspeed_mps = 0.0;
  };
  struct Kinematics {
    double north_m, east_m, altitude_m;
    double course_rad, ground_speed_mps, climb_rate_mps;
  };

  void enter_mode(Mode mode);
  bool reject();
  double airspeed_or_cruise(double airspeed_mps) const;
  void start_plan(std::vector<Waypoint> waypoints, bool loop, Mode mode);
  void update_guidance(const Kinematics& k);
  // A line from (from) to (to): the course kept when they coincide.
  void set_line(double from_north_m, double from_east_m, double to_north_m, double to_east_m);
  void set_leg(int target_index, double from_north_m, double from_east_m);
  void set_loiter(double north_m, double east_m, double altitude_m, double airspeed_mps);
  double switching_radius(int target_index, double ground_speed_mps) const;
  SurfaceCommands control(const NavState& nav, const Kinematics& k, double dt_s);
  void reset_inner_loops();
  SurfaceCommands clamp(const SurfaceCommands& c, SaturationFlags* flags) const;

  FlightComputerParams params_;

  // Mode and guidance state.
  Mode mode_ = Mode::kHold;
  Mode resume_mode_ = Mode::kHold;
  bool needs_entry_ = true;         // capture position / course / altitude at the next step
  std::vector<Waypoint> plan_;
  bool plan_loop_ = false;
  int active_ = -1;
  bool plan_complete_ = false;
  PathTarget path_;
  PathTarget resume_path_;          // guidance target to resume after a pass-through
  ExternalTarget external_;
  bool external_moved_ = false;     // a direct-to target moved: rebase its line at the next step
  bool external_advanced_ = false;  // flew past an external target onto its next leg ...
  ExternalTarget external_passed_;  // ... whose segment this was (a late re-send is stale)
  double external_stamp_s_ = 0.0;

  // Pass-through.
  SurfaceCommands passthrough_;
  double passthrough_stamp_s_ = 0.0;

  // Inner-loop state.
  double thrust_integral_n_ = 0.0;
  double climb_integral_rad_ = 0.0;
  double pitch_integral_rad_ = 0.0;
  double yaw_washout_state_radps_ = 0.0;
  bool inner_initialised_ = false;

  // Output and status.
  SurfaceCommands last_good_;
  bool have_last_good_ = false;
  FlightComputerStatus status_;
};

/// The initial mode and its pattern as a descriptor gives them (the component's mode,
/// altitude_m, airspeed_mps, pattern.*, loop and waypoints).
struct FlightPlanConfig {
  enum class Kind { kHold, kWaypoints, kOrbit, kBox, kBowTie, kExternal, kPassThrough };
  static constexpr const char* kModeNames[] = {"hold", "waypoints", "orbit", "box", "bow_tie", "external", "passthrough"};
  /// A way point of the list; altitude and airspeed default to the plan's.
  struct WaypointRow {
    double north_m = 0.0;
    double east_m = 0.0;
    std::optional<double> altitude_m;
    std::optional<double> airspeed_mps;
    template <class V>
    void visit(V& v) {
      v("north_m", north_m, {.unit = "m", .required = true});
      v("east_m", east_m, {.unit = "m", .required = true});
      v("altitude_m", altitude_m, {.unit = "m", .description = "unset: the plan's altitude_m"});
      v("airspeed_mps", airspeed_mps, {.unit = "m/s", .description = "unset: the plan's airspeed_mps"});
    }
  };
  Kind mode = Kind::kHold;
  double altitude_m = 100.0;       ///< orbit, box, bow-tie (first diagonal) and external altitude
  double airspeed_mps = 0.0;       ///< <= 0: cruise
  double center_north_m = 0.0;     ///< pattern geometry (box, bow-tie, orbit)
  double center_east_m = 0.0;
  double length_m = 800.0;
  double width_m = 400.0;
  double heading_rad = 0.0;
  double altitude_b_m = 150.0;     ///< bow-tie: the second diagonal's altitude
  double radius_m = 150.0;         ///< orbit
  int direction = 1;               ///< +1 clockwise, -1 counter-clockwise
  bool loop = false;               ///< way points: start again after the last
  std::vector<WaypointRow> waypoints;

  template <class V>
  void visit(V& v) {
    constexpr double kDeg = std::numbers::pi / 180.0;
    v("mode", mode, {.description = "initial mode", .choices = {std::begin(kModeNames), std::end(kModeNames)}});
    v("altitude_m", altitude_m, {.unit = "m", .description = "orbit, box, bow-tie (first diagonal) and external altitude"});
    v("airspeed_mps", airspeed_mps, {.unit = "m/s", .description = "commanded airspeed; <= 0: cruise"});
    v("pattern.center_north_m", center_north_m, {.unit = "m"});
    v("pattern.center_east_m", center_east_m, {.unit = "m"});
    v("pattern.length_m", length_m, {.unit = "m", .min = 1.0});
    v("pattern.width_m", width_m, {.unit = "m", .min = 1.0});
    v("pattern.heading_deg", heading_rad, {.unit = "deg", .scale = kDeg});
    v("pattern.altitude_b_m", altitude_b_m, {.unit = "m", .description = "bow_tie: second diagonal's altitude (first: altitude_m)"});
    v("pattern.radius_m", radius_m, {.unit = "m", .min = 1.0, .description = "orbit radius"});
    v("pattern.direction", direction, {.min = -1.0, .max = 1.0, .description = "+1 clockwise, -1 counter-clockwise"});
    v("loop", loop, {.description = "waypoints: start again after the last"});
    v("waypoints", waypoints, {.description = "way-point list: {north_m, east_m, altitude_m, airspeed_mps}"});
  }
  template <class E>
  void check(E& error) const {
    if (mode == Kind::kWaypoints && waypoints.empty())
      error("waypoints", "a way-point list for mode waypoints", "nothing");
  }

  /// The way-point plan of the list (rows without altitude or airspeed get the plan's).
  WaypointPlan plan() const;
  /// Commands the plan's initial mode; false when the flight computer rejects it.
  bool apply(FlightComputer& fc) const;
};

}  // namespace ocp::fc
