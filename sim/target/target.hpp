// The simulated pursuit target and its range-bearing sensor (paper, "Pursuit of a Moving Target
// Using SR-SPF + SPP").
//
// TargetTrajectory: a point moving in the horizontal plane at piecewise-constant velocity, at a
// constant altitude. It starts at start_time_s from initial_position/velocity; "move target"
// commands (TargetCommand: a new velocity, a new position, or both, at a time) start new
// segments. Positions are evaluated in closed form, p(t) = p_i + v_i (t - t_i) on segment i, so
// propagation is exact (no integration error, no accumulated time).
//
// RangeBearingSensor: z = h(target, uav) (target_model.hpp: horizontal range, bearing from north)
// plus noise, on the integer schedule and delay line of sim/sensors (sensor_schedule.hpp), with
// the noise model of sim/sensors (noise.hpp): Gaussian (default sigma_R = 1 m, sigma_theta =
// 1 deg, the paper's values) or bounded inside a stated ellipsoid. The bearing is wrapped to
// (-pi, pi] after the noise is added; the range is not clipped at 0 (the noise stays unbiased and
// inside its bound).
//
//   input   per simulation step: t, the target's state, the UAV's (north, east)
//   output  RangeBearingMeasurement: valid when a new measurement was taken in this step
#pragma once

#include "sim/sensors/noise.hpp"
#include "sim/sensors/sensor_schedule.hpp"
#include "sim/target/target_model.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>
#include <numbers>

namespace ocp::sim {

/// A "move target" command: from time_s on, the target moves from `position_ne_m` (when
/// set_position; otherwise from where it is) with `velocity_ne_mps` (when set_velocity; otherwise
/// with the velocity it had).
struct TargetCommand {
  double time_s = 0.0;
  bool set_position = false;
  Eigen::Vector2d position_ne_m = Eigen::Vector2d::Zero();    // north, east [m]
  bool set_velocity = false;
  Eigen::Vector2d velocity_ne_mps = Eigen::Vector2d::Zero();  // north, east [m/s]

  static TargetCommand velocity(double time_s, const Eigen::Vector2d& velocity_ne_mps);
  static TargetCommand position(double time_s, const Eigen::Vector2d& position_ne_m);
};

struct TargetParams {
  Eigen::Vector2d initial_position_ne_m = Eigen::Vector2d::Zero();           // [m]
  Eigen::Vector2d initial_velocity_ne_mps = Eigen::Vector2d(15.0, 0.0);      // paper: 15 m/s
  double altitude_m = 0.0;     // constant, up; not used by the (horizontal) measurements
  double start_time_s = 0.0;   // time of the initial position
  std::vector<TargetCommand> commands;  // time_s >= start_time_s, non-decreasing
};

/// Throws std::invalid_argument naming the field ("TargetParams.commands[2].time_s = 4: expected
/// >= the previous command's time 5") for non-finite values or out-of-order commands.
void validate_target_params(const TargetParams& params);

class TargetTrajectory {
 public:
  /// Validates (throws std::invalid_argument naming the field).
  explicit TargetTrajectory(const TargetParams& params);

  /// [north, east, v_north, v_east] at t_s. Before start_time_s the initial segment is
  /// extrapolated backwards; at a command's time the command has taken effect.
  TargetState<double> state_at(double t_s) const;
  /// (north, east, altitude) at t_s [m].
  Eigen::Vector3d position_neu_at(double t_s) const;

  /// A run-time move-target command (e.g. uplinked from the ground station). Returns false and
  /// changes nothing when its time is earlier than the latest segment's start or a value it sets
  /// is not finite. A command at exactly the latest segment's start amends that segment.
  bool command(const TargetCommand& c);

  double altitude_m() const { return altitude_m_; }
  /// Number of constant-velocity segments (1 + accepted commands at distinct times).
  std::size_t segment_count() const { return segments_.size(); }

 private:
  struct Segment {
    double start_s;
    Eigen::Vector2d position_ne_m;    // at start_s
    Eigen::Vector2d velocity_ne_mps;
  };
  const Segment& segment_at(double t_s) const;

  std::vector<Segment> segments_;  // start_s increasing
  double altitude_m_;
};

struct RangeBearingSensorParams {
  bool enabled = true;
  double rate_hz = 10.0;   // the paper's tracking SR-SPF ran at 10 Hz; must divide 1/dt
  double latency_s = 0.0;  // quantised to the step
  // (range [m], bearing [rad]); paper: sigma_R = 1 m, sigma_theta = 1 deg.
  NoiseParams<2> noise = white_noise<2>(Eigen::Vector2d(1.0, std::numbers::pi / 180.0));

  SensorTiming timing() const { return SensorTiming{enabled, rate_hz, latency_s}; }
};

/// Throws std::invalid_argument naming the field ("RangeBearingSensorParams.rate_hz = 3: ...").
void validate_range_bearing_params(const RangeBearingSensorParams& params, double dt_s);

struct RangeBearingMeasurement {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  bool valid = false;        // a new measurement in this step (otherwise the previous is held)
  double time_s = kNaN;      // time of validity: the truth's time (report time - latency)
  double range_m = kNaN;     // horizontal range, noisy
  double bearing_rad = kNaN;  // from north, positive east, (-pi, pi], noisy
};

class RangeBearingSensor {
 public:
  /// Validates (throws std::invalid_argument naming the field). The noise uses the stream
  /// SensorStream::kTargetRangeBearing of `seed`.
  RangeBearingSensor(const RangeBearingSensorParams& params, double dt_s, std::uint64_t seed);

  /// One simulation step (call once per step, in order; the schedule counts calls).
  RangeBearingMeasurement step(double t_s, const TargetState<double>& target,
                               const Eigen::Vector2d& uav_position_ne_m);

  const RangeBearingSensorParams& params() const { return params_; }
  const SampleSchedule& schedule() const { return schedule_; }
  std::int64_t ticks() const { return tick_; }
  /// Bounded mode: E of {e : e^T E^-1 e <= 1} holding every (range, wrapped bearing) error,
  /// bias included; zero in Gaussian mode.
  const Eigen::Matrix2d& error_bound() const { return noise_.error_bound(); }

 private:
  RangeBearingSensorParams params_;  // validated first: the members below are built from it
  SampleSchedule schedule_;
  DelayLine<Eigen::Vector2d> truth_;
  DelayLine<double> truth_time_;
  NoiseGenerator<2> noise_;
  RangeBearingMeasurement last_;
  std::int64_t tick_ = 0;
};

/// A move of the target as a descriptor writes it: a new position and/or velocity at at_s.
struct TargetMoveRow {
  static constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();
  double at_s = 0.0;
  double north_m = kUnset, east_m = kUnset, v_north_mps = kUnset, v_east_mps = kUnset;

  template <class V>
  void visit(V& v) {
    v("at_s", at_s, {.unit = "s", .min = 0.0, .required = true});
    v("north_m", north_m, {.unit = "m"});
    v("east_m", east_m, {.unit = "m"});
    v("v_north_mps", v_north_mps, {.unit = "m/s"});
    v("v_east_mps", v_east_mps, {.unit = "m/s"});
  }
  template <class E>
  void check(E& error) const {
    if ((std::isnan(north_m) || std::isnan(east_m)) && !(std::isnan(north_m) && std::isnan(east_m)))
      error("north_m", "north_m and east_m together", "only one of them");
    else if ((std::isnan(v_north_mps) || std::isnan(v_east_mps)) && !(std::isnan(v_north_mps) && std::isnan(v_east_mps)))
      error("v_north_mps", "v_north_mps and v_east_mps together", "only one of them");
  }
  TargetCommand command() const;
};

/// The target and its sensor as a descriptor configures them (the component ocp.target.Target).
struct TargetConfig {
  std::uint32_t id = 1;
  double north_m = 0.0;
  double east_m = 0.0;
  double speed_mps = 15.0;          ///< the paper: 15 m/s
  double course_deg = 0.0;          ///< from north, positive east
  double altitude_m = 0.0;
  std::vector<TargetMoveRow> moves;
  double latency_s = 0.0;
  double sigma_range_m = 1.0;
  double sigma_bearing_deg = 1.0;
  bool bounded = false;
  /// An event-based end of the mission: after this many passes of the UAV (encounters: the
  /// horizontal UAV-target distance below pass_range_m and back above it) and stop_delay_s
  /// more, the target asks the run to stop. 0: never.
  int stop_after_passes = 0;
  double pass_range_m = 150.0;
  double stop_delay_s = 2.0;

  template <class V>
  void visit(V& v) {
    v("id", id, {.max = 4.0e9});
    v("initial.north_m", north_m, {.unit = "m"});
    v("initial.east_m", east_m, {.unit = "m"});
    v("initial.speed_mps", speed_mps, {.unit = "m/s", .min = 0.0, .description = "the paper: 15 m/s"});
    v("initial.course_deg", course_deg, {.unit = "deg", .description = "from north, positive east"});
    v("altitude_m", altitude_m, {.unit = "m"});
    v("moves", moves, {.description = "{at_s, north_m, east_m, v_north_mps, v_east_mps}: a new position and/or velocity"});
    v("latency_s", latency_s, {.unit = "s", .min = 0.0, .max = 10.0});
    v("sigma_range_m", sigma_range_m, {.unit = "m", .min = 0.0});
    v("sigma_bearing_deg", sigma_bearing_deg, {.unit = "deg", .min = 0.0});
    v("bounded", bounded, {.description = "noise uniform in the ellipsoid 4 diag(sigma^2)"});
    v("stop_after_passes", stop_after_passes, {.min = 0.0, .max = 1000.0, .description = "ask the run to stop this many passes of the UAV after the start (and stop_delay_s); 0: never"});
    v("pass_range_m", pass_range_m, {.unit = "m", .min = 1.0, .description = "a pass: the UAV inside this horizontal distance of the target, and out again"});
    v("stop_delay_s", stop_delay_s, {.unit = "s", .min = 0.0, .max = 3600.0, .description = "after the last counted pass (the UAV out of pass_range_m), before the stop"});
  }
  template <class E>
  void check(E& error) const {
    for (std::size_t i = 1; i < moves.size(); ++i)
      if (moves[i].at_s < moves[i - 1].at_s) {
        error("moves", "moves in time order", "moves[" + std::to_string(i) + "] at " + std::to_string(moves[i].at_s) +
                                                  " s before moves[" + std::to_string(i - 1) + "]");
        return;
      }
  }

  TargetParams trajectory() const;
  /// The sensor, one measurement per step of `rate_hz`.
  RangeBearingSensorParams sensor(double rate_hz) const;
};

}  // namespace ocp::sim
