#include "flight_computer.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <numbers>

namespace ocp::fc {

namespace ac = ocp::aircraft;

namespace {

constexpr double kHalfPi = 0.5 * std::numbers::pi;

bool finite(double v) { return std::isfinite(v); }

double clamp_flag(double v, double lo, double hi, bool* flag) {
  if (v > hi) {
    *flag = true;
    return hi;
  }
  if (v < lo) {
    *flag = true;
    return lo;
  }
  return v;
}

// What a visit() passes besides the name and the member, in ocp::FieldSpec's order (the fields
// FlightComputerParams::visit uses); this file's own visitor reads none of them.
struct FieldSpecStub {
  std::string unit;
  std::optional<double> min;
  std::optional<double> max;
  std::string description;
};

[[noreturn]] void bad_param(const char* key, double value, const char* expected) {
  std::ostringstream msg;
  msg << "flight computer parameter '" << key << "' = " << value << ": expected " << expected;
  throw std::invalid_argument(msg.str());
}

}  // namespace

// ----- parameters ----------------------------------------------------------------------------

void validate_flight_computer_params(const FlightComputerParams& p) {
  struct FiniteCheck {
    void operator()(const std::string& key, const double& v, const FieldSpecStub& = {}) const {
      if (!finite(v)) bad_param(key.c_str(), v, "a finite value");
    }
    void operator()(const std::string&, const int&, const FieldSpecStub& = {}) const {}
  } finite_check;
  const_cast<FlightComputerParams&>(p).visit(finite_check);
  auto positive = [](const char* key, double v) {
    if (!(v > 0.0)) bad_param(key, v, "> 0");
  };
  auto non_negative = [](const char* key, double v) {
    if (!(v >= 0.0)) bad_param(key, v, ">= 0");
  };
#define OCP_FC_POS(name) positive(#name, p.name)
#define OCP_FC_NONNEG(name) non_negative(#name, p.name)
  if (!(p.thrust_max_n > p.thrust_min_n)) bad_param("thrust_max_n", p.thrust_max_n, "> thrust_min_n");
  OCP_FC_POS(elevator_limit_rad);
  OCP_FC_POS(aileron_limit_rad);
  OCP_FC_POS(rudder_limit_rad);
  if (!(p.flap_max_rad > p.flap_min_rad)) bad_param("flap_max_rad", p.flap_max_rad, "> flap_min_rad");
  if (p.flap_command_rad < p.flap_min_rad || p.flap_command_rad > p.flap_max_rad) {
    bad_param("flap_command_rad", p.flap_command_rad, "within [flap_min_rad, flap_max_rad]");
  }
  OCP_FC_POS(trim_airspeed_mps);
  if (p.trim_thrust_n < p.thrust_min_n || p.trim_thrust_n > p.thrust_max_n) {
    bad_param("trim_thrust_n", p.trim_thrust_n, "within [thrust_min_n, thrust_max_n]");
  }
  if (std::fabs(p.trim_elevator_rad) > p.elevator_limit_rad) {
    bad_param("trim_elevator_rad", p.trim_elevator_rad, "within +-elevator_limit_rad");
  }
  if (!(p.trim_alpha_rad > p.zero_lift_alpha_rad)) {
    bad_param("trim_alpha_rad", p.trim_alpha_rad, "> zero_lift_alpha_rad (positive lift at trim)");
  }
  OCP_FC_NONNEG(elevator_per_alpha);
  OCP_FC_POS(mass_kg);
  OCP_FC_POS(gravity_mps2);
  OCP_FC_POS(airspeed_min_mps);
  if (!(p.airspeed_max_mps > p.airspeed_min_mps)) {
    bad_param("airspeed_max_mps", p.airspeed_max_mps, "> airspeed_min_mps");
  }
  if (p.cruise_airspeed_mps < p.airspeed_min_mps || p.cruise_airspeed_mps > p.airspeed_max_mps) {
    bad_param("cruise_airspeed_mps", p.cruise_airspeed_mps, "within [airspeed_min_mps, airspeed_max_mps]");
  }
  OCP_FC_NONNEG(airspeed_kp_n_per_mps);
  OCP_FC_NONNEG(airspeed_ki_n_per_m);
  OCP_FC_POS(altitude_kp_per_s);
  OCP_FC_POS(climb_rate_max_mps);
  OCP_FC_POS(descent_rate_max_mps);
  OCP_FC_NONNEG(climb_kp_rad_per_mps);
  OCP_FC_NONNEG(climb_ki_rad_per_m);
  if (!(p.pitch_min_rad < 0.0 && p.pitch_min_rad > -1.4)) {
    bad_param("pitch_min_rad", p.pitch_min_rad, "in (-1.4, 0)");
  }
  if (!(p.pitch_max_rad > 0.0 && p.pitch_max_rad < 1.4)) {
    bad_param("pitch_max_rad", p.pitch_max_rad, "in (0, 1.4)");
  }
  OCP_FC_POS(pitch_kp);
  OCP_FC_NONNEG(pitch_ki_per_s);
  OCP_FC_NONNEG(pitch_rate_kd_s);
  if (!(p.bank_max_rad > 0.0 && p.bank_max_rad < 1.4)) {
    bad_param("bank_max_rad", p.bank_max_rad, "in (0, 1.4)");
  }
  OCP_FC_POS(course_kp);
  OCP_FC_POS(roll_kp);
  OCP_FC_NONNEG(roll_rate_kd_s);
  OCP_FC_NONNEG(aileron_rudder_gain);
  OCP_FC_NONNEG(sideslip_kp);
  OCP_FC_NONNEG(yaw_rate_kd_s);
  OCP_FC_POS(yaw_washout_tau_s);
  if (!(p.path_approach_angle_rad > 0.0 && p.path_approach_angle_rad <= kHalfPi + 1e-9)) {
    bad_param("path_approach_angle_rad", p.path_approach_angle_rad, "in (0, pi/2]");
  }
  OCP_FC_POS(path_gain_per_m);
  OCP_FC_POS(orbit_gain);
  OCP_FC_POS(acceptance_radius_m);
  if (p.turn_anticipation != 0 && p.turn_anticipation != 1) {
    bad_param("turn_anticipation", p.turn_anticipation, "0 or 1");
  }
  if (!(p.fillet_bank_rad > 0.0 && p.fillet_bank_rad < 1.4)) {
    bad_param("fillet_bank_rad", p.fillet_bank_rad, "in (0, 1.4)");
  }
  if (!(p.fillet_max_leg_fraction > 0.0 && p.fillet_max_leg_fraction <= 1.0)) {
    bad_param("fillet_max_leg_fraction", p.fillet_max_leg_fraction, "in (0, 1]");
  }
  if (!(p.fillet_max_turn_rad > 0.0 && p.fillet_max_turn_rad < std::numbers::pi)) {
    bad_param("fillet_max_turn_rad", p.fillet_max_turn_rad, "in (0, pi)");
  }
  OCP_FC_POS(loiter_radius_m);
  if (p.loiter_direction != 1 && p.loiter_direction != -1) {
    bad_param("loiter_direction", p.loiter_direction, "+1 or -1");
  }
  OCP_FC_NONNEG(external_rebase_distance_m);
  OCP_FC_POS(passthrough_timeout_s);
  OCP_FC_POS(max_dt_s);
  OCP_FC_POS(min_valid_airspeed_mps);
#undef OCP_FC_POS
#undef OCP_FC_NONNEG
}

// ----- small pieces --------------------------------------------------------------------------

const char* to_string(Mode mode) {
  switch (mode) {
    case Mode::kHold: return "hold";
    case Mode::kWaypoints: return "waypoints";
    case Mode::kOrbit: return "orbit";
    case Mode::kBox: return "box";
    case Mode::kBowTie: return "bow_tie";
    case Mode::kExternal: return "external";
    case Mode::kPassThrough: return "passthrough";
  }
  return "unknown";
}

InputVector SurfaceCommands::as_vector() const {
  InputVector u;
  u(ac::kThrust) = thrust_n;
  u(ac::kElevator) = elevator_rad;
  u(ac::kAileron) = aileron_rad;
  u(ac::kRudder) = rudder_rad;
  u(ac::kFlap) = flap_rad;
  return u;
}

SurfaceCommands SurfaceCommands::from_vector(const InputVector& u) {
  return SurfaceCommands{u(ac::kThrust), u(ac::kElevator), u(ac::kAileron), u(ac::kRudder),
                         u(ac::kFlap)};
}

double wrap_pi(double a) {
  if (!finite(a)) return a;
  a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
  if (a < 0.0) a += 2.0 * std::numbers::pi;
  return a - std::numbers::pi;
}

std::vector<Waypoint> make_box_waypoints(const BoxCommand& b) {
  const double cn = std::cos(b.heading_rad), sn = std::sin(b.heading_rad);
  // Forward = (cn, sn), right = (-sn, cn) in (north, east).
  auto corner = [&](double fwd, double right) {
    Waypoint w;
    w.north_m = b.center_north_m + fwd * cn - right * sn;
    w.east_m = b.center_east_m + fwd * sn + right * cn;
    w.altitude_m = b.altitude_m;
    w.airspeed_mps = b.airspeed_mps;
    return w;
  };
  const double l = 0.5 * b.length_m, h = 0.5 * b.width_m;
  if (b.direction >= 0) return {corner(l, -h), corner(l, h), corner(-l, h), corner(-l, -h)};
  return {corner(l, h), corner(l, -h), corner(-l, -h), corner(-l, h)};
}

std::vector<Waypoint> make_bow_tie_waypoints(const BowTieCommand& b) {
  const double cn = std::cos(b.heading_rad), sn = std::sin(b.heading_rad);
  auto corner = [&](double fwd, double right, double altitude_m) {
    Waypoint w;
    w.north_m = b.center_north_m + fwd * cn - right * sn;
    w.east_m = b.center_east_m + fwd * sn + right * cn;
    w.altitude_m = altitude_m;
    w.airspeed_mps = b.airspeed_mps;
    return w;
  };
  const double l = 0.5 * b.length_m, h = 0.5 * b.width_m;
  return {corner(l, -h, b.altitude_a_m), corner(-l, h, b.altitude_a_m),
          corner(-l, -h, b.altitude_b_m), corner(l, h, b.altitude_b_m)};
}

GuidanceOutput follow_line(double north_m, double east_m, double origin_north_m,
                           double origin_east_m, double path_course_rad, double approach_angle_rad,
                           double gain_per_m) {
  const double c = std::cos(path_course_rad), s = std::sin(path_course_rad);
  const double dn = north_m - origin_north_m, de = east_m - origin_east_m;
  GuidanceOutput out;
  out.cross_track_error_m = -s * dn + c * de;
  out.along_track_m = c * dn + s * de;
  out.course_command_rad =
      path_course_rad - approach_angle_rad * (2.0 / std::numbers::pi) * std::atan(gain_per_m * out.cross_track_error_m);
  return out;
}

GuidanceOutput follow_circle(double north_m, double east_m, double center_north_m,
                             double center_east_m, double radius_m, int direction, double gain,
                             double ground_speed_mps, double gravity_mps2) {
  const double dn = north_m - center_north_m, de = east_m - center_east_m;
  const double d = std::hypot(dn, de);
  const double lambda = direction >= 0 ? 1.0 : -1.0;
  const double bearing = std::atan2(de, dn);
  GuidanceOutput out;
  out.cross_track_error_m = d - radius_m;
  out.along_track_m = 0.0;
  out.course_command_rad =
      bearing + lambda * (kHalfPi + std::atan(gain * (d - radius_m) / radius_m));
  const double fade = std::max(0.0, 1.0 - std::fabs(d - radius_m) / (0.5 * radius_m));
  out.bank_feedforward_rad =
      fade * lambda * std::atan(ground_speed_mps * ground_speed_mps / (gravity_mps2 * radius_m));
  return out;
}

// ----- the flight computer -------------------------------------------------------------------

FlightComputer::FlightComputer(const FlightComputerParams& params)
    : params_((validate_flight_computer_params(params), params)) {
  status_.mode = mode_;
  status_.resume_mode = resume_mode_;
}

SurfaceCommands FlightComputer::trim_command() const {
  return SurfaceCommands{params_.trim_thrust_n, params_.trim_elevator_rad, 0.0, 0.0,
                         params_.flap_command_rad};
}

bool FlightComputer::reject() {
  ++status_.rejected_commands;
  return false;
}

double FlightComputer::airspeed_or_cruise(double airspeed_mps) const {
  const double v = airspeed_mps > 0.0 ? airspeed_mps : params_.cruise_airspeed_mps;
  return std::clamp(v, params_.airspeed_min_mps, params_.airspeed_max_mps);
}

void FlightComputer::enter_mode(Mode mode) {
  if (mode_ == Mode::kPassThrough) reset_inner_loops();  // the loops were open meanwhile
  mode_ = mode;
  resume_mode_ = mode;
  plan_complete_ = false;
  needs_entry_ = true;
}

bool FlightComputer::command_hold() {
  enter_mode(Mode::kHold);
  plan_.clear();
  active_ = -1;
  return true;
}

namespace {
bool waypoint_ok(const Waypoint& w) {
  return finite(w.north_m) && finite(w.east_m) && finite(w.altitude_m) && finite(w.airspeed_mps);
}
}  // namespace

void FlightComputer::start_plan(std::vector<Waypoint> waypoints, bool loop, Mode mode) {
  enter_mode(mode);
  plan_ = std::move(waypoints);
  plan_loop_ = loop;
  active_ = 0;
}

bool FlightComputer::command_waypoints(const WaypointPlan& plan) {
  if (plan.waypoints.empty()) return reject();
  for (const Waypoint& w : plan.waypoints) {
    if (!waypoint_ok(w)) return reject();
  }
  start_plan(plan.waypoints, plan.loop, Mode::kWaypoints);
  return true;
}

bool FlightComputer::command_orbit(const OrbitCommand& o) {
  if (!finite(o.center_north_m) || !finite(o.center_east_m) || !finite(o.altitude_m) ||
      !finite(o.airspeed_mps) || !(o.radius_m > 0.0) || !finite(o.radius_m) ||
      (o.direction != 1 && o.direction != -1)) {
    return reject();
  }
  enter_mode(Mode::kOrbit);
  plan_.clear();
  active_ = -1;
  set_loiter(o.center_north_m, o.center_east_m, o.altitude_m, o.airspeed_mps);
  path_.radius_m = o.radius_m;
  path_.direction = o.direction;
  needs_entry_ = false;
  return true;
}

bool FlightComputer::command_box(const BoxCommand& b) {
  if (!finite(b.center_north_m) || !finite(b.center_east_m) || !finite(b.heading_rad) ||
      !finite(b.altitude_m) || !finite(b.airspeed_mps) || !(b.length_m > 0.0) ||
      !(b.width_m > 0.0) || !finite(b.length_m) || !finite(b.width_m) ||
      (b.direction != 1 && b.direction != -1)) {
    return reject();
  }
  start_plan(make_box_waypoints(b), true, Mode::kBox);
  return true;
}

bool FlightComputer::command_bow_tie(const BowTieCommand& b) {
  if (!finite(b.center_north_m) || !finite(b.center_east_m) || !finite(b.heading_rad) ||
      !finite(b.altitude_a_m) || !finite(b.altitude_b_m) || !finite(b.airspeed_mps) ||
      !(b.length_m > 0.0) || !(b.width_m > 0.0) || !finite(b.length_m) || !finite(b.width_m)) {
    return reject();
  }
  start_plan(make_bow_tie_waypoints(b), true, Mode::kBowTie);
  return true;
}

bool FlightComputer::command_external(const ExternalTarget& target, double t_s) {
  if (!finite(target.north_m) || !finite(target.east_m) || !finite(target.altitude_m) ||
      !finite(target.airspeed_mps) || !finite(t_s) ||
      (target.has_start && (!finite(target.start_north_m) || !finite(target.start_east_m))) ||
      (target.has_next && (!finite(target.next_north_m) || !finite(target.next_east_m)))) {
    return reject();
  }
  const bool entering = mode_ != Mode::kExternal;
  // The segment the aircraft has flown past by itself (has_next), re-sent by a payload whose
  // sequencing is a period behind: keep the leg it is on (altitude and airspeed still follow).
  if (!entering && external_advanced_ && target.has_start == external_passed_.has_start &&
      target.north_m == external_passed_.north_m && target.east_m == external_passed_.east_m &&
      target.start_north_m == external_passed_.start_north_m &&
      target.start_east_m == external_passed_.start_east_m) {
    external_stamp_s_ = t_s;
    path_.altitude_m = target.altitude_m;
    path_.airspeed_mps = airspeed_or_cruise(target.airspeed_mps);
    return true;
  }
  const bool moved = std::hypot(target.north_m - external_.north_m,
                                target.east_m - external_.east_m) >
                     params_.external_rebase_distance_m;
  const bool segment_changed =
      target.has_start != external_.has_start ||
      (target.has_start && (target.start_north_m != external_.start_north_m ||
                            target.start_east_m != external_.start_east_m ||
                            target.north_m != external_.north_m || target.east_m != external_.east_m));
  if (entering) {
    enter_mode(Mode::kExternal);
    plan_.clear();
  }
  active_ = 0;
  const bool new_path = entering || segment_changed || moved;
  if (new_path) external_advanced_ = false;
  external_ = target;
  external_stamp_s_ = t_s;
  if (new_path) {
    plan_complete_ = false;
    const double seg = std::hypot(target.north_m - target.start_north_m,
                                  target.east_m - target.start_east_m);
    if (target.has_start && seg > 1e-6) {
      set_line(target.start_north_m, target.start_east_m, target.north_m, target.east_m);
      external_moved_ = false;
      needs_entry_ = false;
    } else {
      external_moved_ = true;  // the line starts where the aircraft is at the next step
    }
  }
  // Altitude and airspeed follow the latest target even when the line is kept.
  path_.altitude_m = target.altitude_m;
  path_.airspeed_mps = airspeed_or_cruise(target.airspeed_mps);
  return true;
}

bool FlightComputer::command_passthrough(const SurfaceCommands& c, double t_s) {
  if (!finite(c.thrust_n) || !finite(c.elevator_rad) || !finite(c.aileron_rad) ||
      !finite(c.rudder_rad) || !finite(c.flap_rad) || !finite(t_s)) {
    return reject();
  }
  if (mode_ != Mode::kPassThrough) {
    resume_mode_ = mode_;
    mode_ = Mode::kPassThrough;
  }
  passthrough_ = c;
  passthrough_stamp_s_ = t_s;
  return true;
}

void FlightComputer::set_line(double from_north_m, double from_east_m, double to_north_m,
                              double to_east_m) {
  const double dn = to_north_m - from_north_m, de = to_east_m - from_east_m;
  path_.kind = PathKind::kLine;
  path_.origin_north_m = from_north_m;
  path_.origin_east_m = from_east_m;
  path_.length_m = std::hypot(dn, de);
  if (path_.length_m > 1e-6) path_.course_rad = std::atan2(de, dn);  // else keep the previous course
}

void FlightComputer::set_leg(int target_index, double from_north_m, double from_east_m) {
  const Waypoint& w = plan_[static_cast<std::size_t>(target_index)];
  active_ = target_index;
  set_line(from_north_m, from_east_m, w.north_m, w.east_m);
  path_.altitude_m = w.altitude_m;
  path_.airspeed_mps = airspeed_or_cruise(w.airspeed_mps);
}

void FlightComputer::set_loiter(double north_m, double east_m, double altitude_m,
                                double airspeed_mps) {
  path_.kind = PathKind::kCircle;
  path_.origin_north_m = north_m;
  path_.origin_east_m = east_m;
  path_.radius_m = params_.loiter_radius_m;
  path_.direction = params_.loiter_direction;
  path_.altitude_m = altitude_m;
  path_.airspeed_mps = airspeed_or_cruise(airspeed_mps);
}

double FlightComputer::switching_radius(int target_index, double ground_speed_mps) const {
  double r = params_.acceptance_radius_m;
  const int n = static_cast<int>(plan_.size());
  const bool has_next = target_index + 1 < n || plan_loop_;
  if (params_.turn_anticipation == 0 || !has_next || n < 2) return r;
  const Waypoint& w = plan_[static_cast<std::size_t>(target_index)];
  const Waypoint& next = plan_[static_cast<std::size_t>((target_index + 1) % n)];
  const double out_len = std::hypot(next.north_m - w.north_m, next.east_m - w.east_m);
  if (out_len < 1e-6 || path_.length_m < 1e-6) return r;
  const double out_course = std::atan2(next.east_m - w.east_m, next.north_m - w.north_m);
  const double turn = std::fabs(wrap_pi(out_course - path_.course_rad));
  // Fillet of radius R tangent to both legs: it starts R tan(turn/2) before the corner. That
  // grows without bound as the turn approaches a reversal; past fillet_max_turn_rad the
  // aircraft turns at the lead of that angle and overshoots the corner instead.
  const double radius =
      ground_speed_mps * ground_speed_mps / (params_.gravity_mps2 * std::tan(params_.fillet_bank_rad));
  double lead = radius * std::tan(0.5 * std::min(turn, params_.fillet_max_turn_rad));
  lead = std::min(lead, params_.fillet_max_leg_fraction * std::min(out_len, path_.length_m));
  return std::max(r, lead);
}

void FlightComputer::update_guidance(const Kinematics& k) {
  // Entry: capture what the mode needs from the aircraft's current state.
  if (needs_entry_) {
    needs_entry_ = false;
    switch (mode_) {
      case Mode::kHold:
        path_.kind = PathKind::kCourse;
        path_.course_rad = k.course_rad;
        path_.altitude_m = k.altitude_m;
        path_.airspeed_mps = airspeed_or_cruise(0.0);
        break;
      case Mode::kWaypoints:
      case Mode::kBox:
      case Mode::kBowTie:
        set_leg(0, k.north_m, k.east_m);
        break;
      default:
        break;
    }
  }
  if (mode_ == Mode::kExternal && external_moved_) {
    external_moved_ = false;
    set_line(k.north_m, k.east_m, external_.north_m, external_.east_m);
  }

  // Leg switching: inside the switching radius, or past the bisector of the two legs (past the
  // perpendicular when there is no next leg).
  const bool plan_mode = mode_ == Mode::kWaypoints || mode_ == Mode::kBox || mode_ == Mode::kBowTie;
  if ((plan_mode || mode_ == Mode::kExternal) && path_.kind == PathKind::kLine && !plan_complete_) {
    const int n = static_cast<int>(plan_.size());
    double wn, we;
    bool has_next = false;
    double next_n = 0.0, next_e = 0.0;
    if (plan_mode) {
      const Waypoint& w = plan_[static_cast<std::size_t>(active_)];
      wn = w.north_m;
      we = w.east_m;
      has_next = active_ + 1 < n || plan_loop_;
      if (has_next) {
        const Waypoint& nx = plan_[static_cast<std::size_t>((active_ + 1) % n)];
        next_n = nx.north_m;
        next_e = nx.east_m;
      }
    } else {
      wn = external_.north_m;
      we = external_.east_m;
      has_next = external_.has_next;
      next_n = external_.next_north_m;
      next_e = external_.next_east_m;
    }
    const double radius = plan_mode ? switching_radius(active_, k.ground_speed_mps)
                                    : params_.acceptance_radius_m;
    const double qn = std::cos(path_.course_rad), qe = std::sin(path_.course_rad);
    double nn = qn, ne = qe;
    if (has_next) {
      const double on = next_n - wn, oe = next_e - we;
      const double ol = std::hypot(on, oe);
      if (ol > 1e-6) {
        const double bn = qn + on / ol, be = qe + oe / ol;
        const double bl = std::hypot(bn, be);
        if (bl > 1e-6) {
          nn = bn / bl;
          ne = be / bl;
        }
      }
    }
    const double rn = k.north_m - wn, re = k.east_m - we;
    const bool inside = std::hypot(rn, re) <= radius;
    const bool passed = rn * nn + re * ne >= 0.0;
    if (inside || passed) {
      ++status_.waypoint_switches;
      if (has_next && plan_mode) {
        set_leg((active_ + 1) % n, wn, we);
      } else if (has_next) {
        // The payload's route goes on: the leg to its next way point, as a segment.
        external_passed_ = external_;
        external_advanced_ = true;
        external_ = ExternalTarget{next_n, next_e, external_.altitude_m, external_.airspeed_mps,
                                   true, wn, we};  // a segment, no next
        set_line(wn, we, next_n, next_e);
      } else {
        plan_complete_ = true;
        const double alt = plan_mode ? plan_[static_cast<std::size_t>(active_)].altitude_m
                                     : external_.altitude_m;
        const double spd = plan_mode ? plan_[static_cast<std::size_t>(active_)].airspeed_mps
                                     : external_.airspeed_mps;
        set_loiter(wn, we, alt, spd);
      }
    }
  }
}

void FlightComputer::reset_inner_loops() {
  thrust_integral_n_ = 0.0;
  climb_integral_rad_ = 0.0;
  pitch_integral_rad_ = 0.0;
  inner_initialised_ = false;
}

SurfaceCommands FlightComputer::clamp(const SurfaceCommands& c, SaturationFlags* f) const {
  const FlightComputerParams& p = params_;
  SurfaceCommands out;
  out.thrust_n = clamp_flag(c.thrust_n, p.thrust_min_n, p.thrust_max_n, &f->thrust);
  out.elevator_rad = clamp_flag(c.elevator_rad, -p.elevator_limit_rad, p.elevator_limit_rad, &f->elevator);
  out.aileron_rad = clamp_flag(c.aileron_rad, -p.aileron_limit_rad, p.aileron_limit_rad, &f->aileron);
  out.rudder_rad = clamp_flag(c.rudder_rad, -p.rudder_limit_rad, p.rudder_limit_rad, &f->rudder);
  out.flap_rad = clamp_flag(c.flap_rad, p.flap_min_rad, p.flap_max_rad, &f->flap);
  return out;
}

SurfaceCommands FlightComputer::control(const NavState& x, const Kinematics& k, double dt) {
  const FlightComputerParams& p = params_;
  FlightComputerStatus& s = status_;
  const double v = x(ac::kV);
  const double phi = x(ac::kPhi);
  const double theta = x(ac::kTheta);
  if (!inner_initialised_) {
    yaw_washout_state_radps_ = x(ac::kR);  // the washed-out rate starts at zero
    inner_initialised_ = true;
  }

  // ---- Lateral guidance: path -> course command (+ bank feed-forward on circles).
  GuidanceOutput g;
  switch (path_.kind) {
    case PathKind::kLine:
      g = follow_line(k.north_m, k.east_m, path_.origin_north_m, path_.origin_east_m,
                      path_.course_rad, p.path_approach_angle_rad, p.path_gain_per_m);
      break;
    case PathKind::kCircle:
      g = follow_circle(k.north_m, k.east_m, path_.origin_north_m, path_.origin_east_m,
                        path_.radius_m, path_.direction, p.orbit_gain, k.ground_speed_mps,
                        p.gravity_mps2);
      break;
    case PathKind::kCourse:
    case PathKind::kNone:
      g.course_command_rad = path_.course_rad;
      break;
  }
  s.cross_track_error_m = g.cross_track_error_m;
  s.along_track_m = g.along_track_m;
  s.course_command_rad = wrap_pi(g.course_command_rad);
  s.course_error_rad = wrap_pi(g.course_command_rad - k.course_rad);

  // ---- Course -> bank -> aileron.
  s.bank_command_rad = clamp_flag(p.course_kp * s.course_error_rad + g.bank_feedforward_rad,
                                  -p.bank_max_rad, p.bank_max_rad, &s.saturated.bank);
  const double aileron = p.roll_kp * (s.bank_command_rad - phi) - p.roll_rate_kd_s * x(ac::kP);

  // ---- Rudder: interconnect + sideslip + washed-out yaw rate (a steady turn's r passes).
  const double r_hp = x(ac::kR) - yaw_washout_state_radps_;
  yaw_washout_state_radps_ += (1.0 - std::exp(-dt / p.yaw_washout_tau_s)) * r_hp;
  const double aileron_used = std::clamp(aileron, -p.aileron_limit_rad, p.aileron_limit_rad);
  const double rudder = p.aileron_rudder_gain * aileron_used + p.sideslip_kp * x(ac::kBeta) -
                        p.yaw_rate_kd_s * r_hp;

  // ---- Altitude -> climb rate.
  s.altitude_command_m = path_.altitude_m;
  s.altitude_error_m = path_.altitude_m - k.altitude_m;
  s.climb_rate_command_mps = clamp_flag(p.altitude_kp_per_s * s.altitude_error_m,
                                        -p.descent_rate_max_mps, p.climb_rate_max_mps,
                                        &s.saturated.climb_rate);
  s.climb_rate_error_mps = s.climb_rate_command_mps - k.climb_rate_mps;

  // ---- Feed-forward: flight-path angle, and the angle of attack a level turn at this airspeed
  // needs (lift ~ (alpha - alpha_0) V^2 must carry the load factor 1/cos(phi)); the pitch
  // attitude of that flight is gamma + alpha cos(phi).
  const double v_safe = std::max(v, p.min_valid_airspeed_mps);
  const double gamma_c = std::asin(std::clamp(s.climb_rate_command_mps / v_safe, -0.5, 0.5));
  const double cos_phi = std::max(std::cos(phi), 0.5);  // load factor at most 2 for the FF
  const double speed_ratio2 = (p.trim_airspeed_mps / v_safe) * (p.trim_airspeed_mps / v_safe);
  const double alpha_ff = p.zero_lift_alpha_rad +
                          (p.trim_alpha_rad - p.zero_lift_alpha_rad) * speed_ratio2 / cos_phi;
  const double theta_ff = gamma_c + alpha_ff * cos_phi;

  // ---- Climb rate -> pitch command (PI, conditional integration).
  const double theta_unclamped =
      theta_ff + p.climb_kp_rad_per_mps * s.climb_rate_error_mps + climb_integral_rad_;
  bool pitch_sat = false;
  s.pitch_command_rad = clamp_flag(theta_unclamped, p.pitch_min_rad, p.pitch_max_rad, &pitch_sat);
  s.saturated.pitch = pitch_sat;
  if (!(theta_unclamped > p.pitch_max_rad && s.climb_rate_error_mps > 0.0) &&
      !(theta_unclamped < p.pitch_min_rad && s.climb_rate_error_mps < 0.0)) {
    climb_integral_rad_ += p.climb_ki_rad_per_m * s.climb_rate_error_mps * dt;
  }

  // ---- Pitch -> elevator. The damping acts on q minus the pitch rate of the coordinated turn
  // at this bank (q = Omega sin(phi) cos(theta), Omega = g tan(phi) / V), so that it does not
  // fight the turn.
  const double turn_rate = p.gravity_mps2 * std::tan(std::clamp(phi, -1.2, 1.2)) / v_safe;
  const double q_turn = turn_rate * std::sin(phi) * std::cos(theta);
  const double pitch_error = s.pitch_command_rad - theta;
  const double elevator_unclamped = p.trim_elevator_rad +
                                    p.elevator_per_alpha * (alpha_ff - p.trim_alpha_rad) +
                                    p.pitch_kp * pitch_error + pitch_integral_rad_ -
                                    p.pitch_rate_kd_s * (x(ac::kQ) - q_turn);
  if (!(elevator_unclamped > p.elevator_limit_rad && pitch_error > 0.0) &&
      !(elevator_unclamped < -p.elevator_limit_rad && pitch_error < 0.0)) {
    pitch_integral_rad_ += p.pitch_ki_per_s * pitch_error * dt;
  }

  // ---- Airspeed -> thrust (PI + trim + climb feed-forward m g sin(gamma), conditional
  // integration).
  s.airspeed_command_mps = path_.airspeed_mps;
  s.airspeed_error_mps = path_.airspeed_mps - v;
  const double thrust_unclamped = p.trim_thrust_n + p.mass_kg * p.gravity_mps2 * std::sin(gamma_c) +
                                  p.airspeed_kp_n_per_mps * s.airspeed_error_mps + thrust_integral_n_;
  if (!(thrust_unclamped > p.thrust_max_n && s.airspeed_error_mps > 0.0) &&
      !(thrust_unclamped < p.thrust_min_n && s.airspeed_error_mps < 0.0)) {
    thrust_integral_n_ += p.airspeed_ki_n_per_m * s.airspeed_error_mps * dt;
    const double span = p.thrust_max_n - p.thrust_min_n;
    thrust_integral_n_ = std::clamp(thrust_integral_n_, -span, span);
  }

  return SurfaceCommands{thrust_unclamped, elevator_unclamped, aileron, rudder, p.flap_command_rad};
}

StepResult FlightComputer::step(const NavState& nav, double t_s, double dt_s,
                                const std::optional<Eigen::Vector3d>& ground_velocity_ned_mps) {
  FlightComputerStatus& s = status_;
  // Per-step fields start fresh; counters and mode bookkeeping carry over.
  s.saturated = SaturationFlags{};
  s.nav_valid = false;
  s.time_valid = false;
  s.dt_clamped = false;
  s.holding_last_command = false;
  s.ground_velocity_used = false;
  s.passthrough_timed_out = false;
  ++s.steps;

  s.time_valid = finite(t_s) && finite(dt_s) && dt_s > 0.0;
  double dt = dt_s;
  if (s.time_valid && dt > params_.max_dt_s) {
    dt = params_.max_dt_s;
    s.dt_clamped = true;
  }
  bool nav_ok = nav.allFinite();
  if (nav_ok) {
    nav_ok = nav(ac::kV) >= params_.min_valid_airspeed_mps && std::fabs(nav(ac::kTheta)) < 1.5 &&
             std::fabs(nav(ac::kBeta)) < 1.5 && std::fabs(nav(ac::kAlpha)) < 1.5;
  }
  s.nav_valid = nav_ok;

  auto finish = [&](const SurfaceCommands& c) {
    s.mode = mode_;
    s.resume_mode = resume_mode_;
    s.active_waypoint = active_;
    s.waypoint_count = static_cast<int>(plan_.size());
    s.plan_complete = plan_complete_;
    s.loitering = mode_ != Mode::kPassThrough && path_.kind == PathKind::kCircle;
    return StepResult{c, s};
  };
  auto hold = [&]() {
    s.holding_last_command = true;
    ++s.invalid_input_steps;
    return finish(have_last_good_ ? last_good_ : clamp(trim_command(), &s.saturated));
  };

  // Pass-through needs no navigation: forward (clamped) until the commands go stale.
  if (mode_ == Mode::kPassThrough) {
    if (!s.time_valid) {
      // Without a usable clock the staleness cannot be judged: keep forwarding the latest.
      ++s.invalid_input_steps;
      last_good_ = clamp(passthrough_, &s.saturated);
      have_last_good_ = true;
      return finish(last_good_);
    }
    if (t_s - passthrough_stamp_s_ <= params_.passthrough_timeout_s) {
      last_good_ = clamp(passthrough_, &s.saturated);
      have_last_good_ = true;
      return finish(last_good_);
    }
    // Timed out: back to the mode flown before (its guidance state was left untouched).
    s.passthrough_timed_out = true;
    ++s.passthrough_timeouts;
    mode_ = resume_mode_;
    reset_inner_loops();
    if (mode_ == Mode::kHold) needs_entry_ = true;
  }

  if (!nav_ok || !s.time_valid) return hold();

  // Kinematics: ground velocity when given (and usable), else the air-relative velocity.
  Kinematics k{};
  k.north_m = nav(ac::kX);
  k.east_m = nav(ac::kY);
  k.altitude_m = nav(ac::kH);
  Eigen::Vector3d vel = ac::ground_velocity_ned(nav, Eigen::Vector3d::Zero().eval());
  if (ground_velocity_ned_mps && ground_velocity_ned_mps->allFinite() &&
      std::hypot((*ground_velocity_ned_mps)(0), (*ground_velocity_ned_mps)(1)) > 0.5) {
    vel = *ground_velocity_ned_mps;
    s.ground_velocity_used = true;
  }
  k.ground_speed_mps = std::hypot(vel(0), vel(1));
  k.course_rad = k.ground_speed_mps > 1e-6 ? std::atan2(vel(1), vel(0)) : nav(ac::kPsi);
  k.climb_rate_mps = -vel(2);

  update_guidance(k);
  const SurfaceCommands raw = control(nav, k, dt);
  const SurfaceCommands out = clamp(raw, &s.saturated);
  if (!out.as_vector().allFinite()) return hold();  // cannot happen with validated inputs
  last_good_ = out;
  have_last_good_ = true;
  return finish(out);
}

WaypointPlan FlightPlanConfig::plan() const {
  WaypointPlan p;
  p.loop = loop;
  for (const WaypointRow& w : waypoints)
    p.waypoints.push_back(Waypoint{w.north_m, w.east_m, w.altitude_m.value_or(altitude_m),
                                   w.airspeed_mps.value_or(airspeed_mps)});
  return p;
}

bool FlightPlanConfig::apply(FlightComputer& fc) const {
  switch (mode) {
    case Kind::kWaypoints: return fc.command_waypoints(plan());
    case Kind::kOrbit:
      return fc.command_orbit({center_north_m, center_east_m, radius_m, altitude_m, airspeed_mps, direction});
    case Kind::kBox:
      return fc.command_box({center_north_m, center_east_m, length_m, width_m, heading_rad, altitude_m,
                             airspeed_mps, direction >= 0 ? 1 : -1});
    case Kind::kBowTie:
      return fc.command_bow_tie({center_north_m, center_east_m, length_m, width_m, heading_rad,
                                 altitude_m, altitude_b_m, airspeed_mps});
    case Kind::kHold:
    case Kind::kExternal:
    case Kind::kPassThrough: return true;
  }
  return true;
}

}  // namespace ocp::fc
