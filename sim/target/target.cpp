#include "sim/target/target.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ocp::sim {

namespace {

[[noreturn]] void fail(const std::string& field, const std::string& value,
                       const std::string& expected) {
  throw std::invalid_argument(field + " = " + value + ": expected " + expected);
}

std::string show(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

std::string show(const Eigen::Vector2d& v) {
  std::ostringstream s;
  s.precision(17);
  s << "[" << v(0) << ", " << v(1) << "]";
  return s.str();
}

bool command_is_finite(const TargetCommand& c) {
  return std::isfinite(c.time_s) && (!c.set_position || c.position_ne_m.allFinite()) &&
         (!c.set_velocity || c.velocity_ne_mps.allFinite());
}

const RangeBearingSensorParams& validated(const RangeBearingSensorParams& p, double dt_s) {
  validate_range_bearing_params(p, dt_s);
  return p;
}

}  // namespace

TargetCommand TargetCommand::velocity(double time_s, const Eigen::Vector2d& velocity_ne_mps) {
  TargetCommand c;
  c.time_s = time_s;
  c.set_velocity = true;
  c.velocity_ne_mps = velocity_ne_mps;
  return c;
}

TargetCommand TargetCommand::position(double time_s, const Eigen::Vector2d& position_ne_m) {
  TargetCommand c;
  c.time_s = time_s;
  c.set_position = true;
  c.position_ne_m = position_ne_m;
  return c;
}

void validate_target_params(const TargetParams& p) {
  const std::string k = "TargetParams.";
  if (!p.initial_position_ne_m.allFinite()) {
    fail(k + "initial_position_ne_m", show(p.initial_position_ne_m), "finite values");
  }
  if (!p.initial_velocity_ne_mps.allFinite()) {
    fail(k + "initial_velocity_ne_mps", show(p.initial_velocity_ne_mps), "finite values");
  }
  if (!std::isfinite(p.altitude_m)) fail(k + "altitude_m", show(p.altitude_m), "a finite value");
  if (!std::isfinite(p.start_time_s)) {
    fail(k + "start_time_s", show(p.start_time_s), "a finite value");
  }
  double previous = p.start_time_s;
  for (std::size_t i = 0; i < p.commands.size(); ++i) {
    const TargetCommand& c = p.commands[i];
    const std::string name = k + "commands[" + std::to_string(i) + "].";
    if (!std::isfinite(c.time_s) || c.time_s < previous) {
      fail(name + "time_s", show(c.time_s),
           i == 0 ? ">= start_time_s " + show(p.start_time_s)
                  : ">= the previous command's time " + show(previous));
    }
    if (c.set_position && !c.position_ne_m.allFinite()) {
      fail(name + "position_ne_m", show(c.position_ne_m), "finite values");
    }
    if (c.set_velocity && !c.velocity_ne_mps.allFinite()) {
      fail(name + "velocity_ne_mps", show(c.velocity_ne_mps), "finite values");
    }
    previous = c.time_s;
  }
}

TargetTrajectory::TargetTrajectory(const TargetParams& params) : altitude_m_(params.altitude_m) {
  validate_target_params(params);
  segments_.push_back(
      Segment{params.start_time_s, params.initial_position_ne_m, params.initial_velocity_ne_mps});
  for (const TargetCommand& c : params.commands) command(c);  // validated: always accepted
}

const TargetTrajectory::Segment& TargetTrajectory::segment_at(double t_s) const {
  // The last segment starting at or before t_s (the first one before the start).
  const auto after = std::upper_bound(
      segments_.begin(), segments_.end(), t_s,
      [](double t, const Segment& s) { return t < s.start_s; });
  return after == segments_.begin() ? segments_.front() : *(after - 1);
}

TargetState<double> TargetTrajectory::state_at(double t_s) const {
  const Segment& s = segment_at(t_s);
  TargetState<double> x;
  x.head<2>() = s.position_ne_m + s.velocity_ne_mps * (t_s - s.start_s);
  x.tail<2>() = s.velocity_ne_mps;
  return x;
}

Eigen::Vector3d TargetTrajectory::position_neu_at(double t_s) const {
  const TargetState<double> x = state_at(t_s);
  return Eigen::Vector3d(x(kTargetNorth), x(kTargetEast), altitude_m_);
}

bool TargetTrajectory::command(const TargetCommand& c) {
  Segment& last = segments_.back();
  if (!command_is_finite(c) || c.time_s < last.start_s) return false;
  if (c.time_s == last.start_s) {  // amend the segment that starts now
    if (c.set_position) last.position_ne_m = c.position_ne_m;
    if (c.set_velocity) last.velocity_ne_mps = c.velocity_ne_mps;
    return true;
  }
  Segment next{c.time_s, last.position_ne_m + last.velocity_ne_mps * (c.time_s - last.start_s),
               last.velocity_ne_mps};
  if (c.set_position) next.position_ne_m = c.position_ne_m;
  if (c.set_velocity) next.velocity_ne_mps = c.velocity_ne_mps;
  segments_.push_back(next);
  return true;
}

void validate_range_bearing_params(const RangeBearingSensorParams& p, double dt_s) {
  static_cast<void>(SampleSchedule(p.timing(), dt_s, "RangeBearingSensorParams"));
  validate_noise_params(p.noise, "RangeBearingSensorParams.noise");
}

RangeBearingSensor::RangeBearingSensor(const RangeBearingSensorParams& params, double dt_s,
                                       std::uint64_t seed)
    : params_(validated(params, dt_s)),
      schedule_(params_.timing(), dt_s, "RangeBearingSensorParams"),
      truth_(schedule_.latency_ticks()),
      truth_time_(schedule_.latency_ticks()),
      noise_(params_.noise, static_cast<double>(schedule_.period_ticks()) * dt_s, seed,
             static_cast<std::uint64_t>(SensorStream::kTargetRangeBearing)) {}

RangeBearingMeasurement RangeBearingSensor::step(double t_s, const TargetState<double>& target,
                                                 const Eigen::Vector2d& uav_position_ne_m) {
  const std::int64_t tick = tick_++;
  last_.valid = false;
  if (!schedule_.enabled()) return last_;
  truth_.push(range_bearing(target, uav_position_ne_m));
  truth_time_.push(t_s);
  if (!schedule_.reports_at(tick)) return last_;
  const Eigen::Vector2d z = truth_.delayed(schedule_.latency_ticks()) + noise_.draw();
  last_.valid = true;
  last_.time_s = truth_time_.delayed(schedule_.latency_ticks());
  last_.range_m = z(kRange);
  last_.bearing_rad = wrap_angle(z(kBearing));
  return last_;
}

TargetCommand TargetMoveRow::command() const {
  TargetCommand c;
  c.time_s = at_s;
  c.set_position = !std::isnan(north_m) || !std::isnan(east_m);
  c.set_velocity = !std::isnan(v_north_mps) || !std::isnan(v_east_mps);
  c.position_ne_m = {north_m, east_m};
  c.velocity_ne_mps = {v_north_mps, v_east_mps};
  return c;
}

TargetParams TargetConfig::trajectory() const {
  TargetParams p;
  p.initial_position_ne_m = {north_m, east_m};
  const double course = course_deg * std::numbers::pi / 180.0;
  p.initial_velocity_ne_mps = {speed_mps * std::cos(course), speed_mps * std::sin(course)};
  p.altitude_m = altitude_m;
  for (const TargetMoveRow& m : moves) p.commands.push_back(m.command());
  return p;
}

RangeBearingSensorParams TargetConfig::sensor(double rate_hz) const {
  RangeBearingSensorParams s;
  s.rate_hz = rate_hz;
  s.latency_s = latency_s;
  s.noise.sigma = {sigma_range_m, sigma_bearing_deg * std::numbers::pi / 180.0};
  s.noise.bounded = bounded;
  return s;
}

}  // namespace ocp::sim
