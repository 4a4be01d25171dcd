// Tests of the flight computer core: parameters, the pure guidance and pattern pieces against
// their analytic values, the linearised closed loop with the default gains, way-point switching
// rules, and closed-loop flights with the real SeaScan model (ocp::aircraft::rk4_step at 100 Hz,
// perfect navigation = the true state): bow tie with altitude changes (calm and 12 m/s wind),
// orbit, way-point list, external stream, pass-through, bad input.
//
// The measured numbers are printed ("[measured] ...") and copied into README.md.
#include "flight_computer.hpp"
#include "excitation.hpp"

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/trim.hpp"

#include <gtest/gtest.h>

#include <optional>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>
#include <numbers>

namespace ocp::fc {
namespace {

namespace ac = ocp::aircraft;
using State = ac::StateVector<double>;
using Input = ac::InputVector<double>;
using Vec3 = Eigen::Vector3d;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

State trim_state(double altitude_m, double heading_rad = 0.0) {
  ac::TrimRequest req;
  req.altitude_m = altitude_m;
  req.heading_rad = heading_rad;
  const ac::TrimResult tr = ac::trim(ac::AircraftParams{}, req);
  EXPECT_TRUE(tr.converged());
  return tr.state;
}

// ----- closed-loop harness -------------------------------------------------------------------

// Truth model at 100 Hz (RK4), flight computer every `control_divider` model steps, perfect
// navigation (the true state), ground velocity given to the flight computer when
// `give_ground_velocity`.
struct ClosedLoop {
  ac::AircraftParams aircraft;
  State x;
  Vec3 wind = Vec3::Zero();
  FlightComputer fc;
  double t_s = 0.0;
  double model_dt_s = 0.01;
  int control_divider = 1;
  bool give_ground_velocity = true;
  long model_steps = 0;
  Input u;
  StepResult last;

  explicit ClosedLoop(const State& x0, const FlightComputerParams& p = FlightComputerParams{})
      : x(x0), fc(p) {
    u = fc.trim_command().as_vector();
  }

  // Runs for duration_s; `observe` sees every control step.
  void run(double duration_s, const std::function<void(const ClosedLoop&)>& observe = {},
           const std::function<void(ClosedLoop&)>& before_step = {}) {
    const long n = std::lround(duration_s / model_dt_s);
    for (long i = 0; i < n; ++i) {
      if (model_steps % control_divider == 0) {
        if (before_step) before_step(*this);
        std::optional<Vec3> vg;
        if (give_ground_velocity) vg = ac::ground_velocity_ned(x, wind);
        last = fc.step(x, t_s, model_dt_s * control_divider, vg);
        u = last.command.as_vector();
        if (observe) observe(*this);
      }
      x = ac::rk4_step(x, u, wind, aircraft, model_dt_s);
      t_s += model_dt_s;
      ++model_steps;
    }
  }
};

struct Rms {
  double sum2 = 0.0;
  double max_abs = 0.0;
  long n = 0;
  void add(double v) {
    sum2 += v * v;
    max_abs = std::max(max_abs, std::fabs(v));
    ++n;
  }
  double rms() const { return n ? std::sqrt(sum2 / static_cast<double>(n)) : 0.0; }
};

double distance_to_segment(double pn, double pe, const Waypoint& a, const Waypoint& b) {
  const double dn = b.north_m - a.north_m, de = b.east_m - a.east_m;
  const double len2 = dn * dn + de * de;
  double s = len2 > 0 ? ((pn - a.north_m) * dn + (pe - a.east_m) * de) / len2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  return std::hypot(pn - (a.north_m + s * dn), pe - (a.east_m + s * de));
}

// ----- parameters ----------------------------------------------------------------------------

// What a visit() passes: the parts of ocp::FieldSpec this test looks at.
struct FieldSpecView {
  std::string unit;
  std::optional<double> min;
  std::optional<double> max;
  std::string description;
};

// Lists every field visit() names, with its unit and default.
struct FieldList {
  std::map<std::string, double> defaults;
  std::map<std::string, std::string> units;
  template <class T>
  void operator()(const std::string& key, T& member, const FieldSpecView& spec = {}) {
    defaults[key] = static_cast<double>(member);
    units[key] = spec.unit;
  }
};

TEST(FlightComputerParams, DefaultsAreValidAndVisitListsEveryFieldWithAUnit) {
  EXPECT_NO_THROW(validate_flight_computer_params(FlightComputerParams{}));
  FlightComputerParams p;
  FieldList list;
  p.visit(list);
  EXPECT_EQ(list.defaults.size(), 53u);
  EXPECT_EQ(list.defaults.at("bank_max_rad"), p.bank_max_rad);
  EXPECT_EQ(list.defaults.at("loiter_direction"), 1.0);
  for (const auto& [key, unit] : list.units) EXPECT_FALSE(unit.empty()) << key;
}

TEST(FlightComputerParams, BadValuesThrowNamingTheKey) {
  auto message = [](const std::map<std::string, double>& m) {
    FlightComputerParams p;
    struct Set {
      const std::map<std::string, double>& m;
      void operator()(const std::string& key, double& member, const FieldSpecView& = {}) const {
        if (m.count(key)) member = m.at(key);
      }
      void operator()(const std::string& key, int& member, const FieldSpecView& = {}) const {
        if (m.count(key)) member = static_cast<int>(m.at(key));
      }
    } set{m};
    p.visit(set);
    try {
      validate_flight_computer_params(p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(message({{"pitch_kp", -1.0}}).find("pitch_kp"), std::string::npos);
  EXPECT_NE(message({{"pitch_kp", kNaN}}).find("finite"), std::string::npos);
  EXPECT_NE(message({{"loiter_direction", 2}}).find("+1 or -1"), std::string::npos);
  EXPECT_NE(message({{"thrust_max_n", -1.0}}).find("thrust_max_n"), std::string::npos);
  FlightComputerParams p;
  p.airspeed_min_mps = 30.0;
  EXPECT_THROW(FlightComputer{p}, std::invalid_argument);
}

// ----- pure pieces against analytic values ---------------------------------------------------

TEST(Guidance, LineVectorFieldPointsAlongTheLineOnItAndAtChiInfFarAway) {
  const double chi_inf = 60 * kDeg, k = 0.02, course = 30 * kDeg;
  // On the line, 100 m along it.
  GuidanceOutput g = follow_line(100 * std::cos(course), 100 * std::sin(course), 0, 0, course,
                                 chi_inf, k);
  EXPECT_NEAR(g.cross_track_error_m, 0.0, 1e-9);
  EXPECT_NEAR(g.along_track_m, 100.0, 1e-9);
  EXPECT_NEAR(g.course_command_rad, course, 1e-12);
  // 50 m right of the line: e = +50, chi_c = chi_q - chi_inf (2/pi) atan(k e).
  const double rn = -std::sin(course), re = std::cos(course);
  g = follow_line(50 * rn, 50 * re, 0, 0, course, chi_inf, k);
  EXPECT_NEAR(g.cross_track_error_m, 50.0, 1e-9);
  EXPECT_NEAR(g.course_command_rad, course - chi_inf * (2 / std::numbers::pi) * std::atan(k * 50), 1e-12);
  // Far left: the command approaches chi_q + chi_inf.
  g = follow_line(-1e6 * rn, -1e6 * re, 0, 0, course, chi_inf, k);
  EXPECT_NEAR(g.course_command_rad, course + chi_inf, 1e-4);
}

TEST(Guidance, CircleVectorFieldIsTangentOnTheCircleAndPointsInwardFarAway) {
  // Clockwise circle of 150 m around the origin; aircraft due north of the centre, on the
  // circle: the tangent course is east (+90 deg); counter-clockwise: west.
  GuidanceOutput g = follow_circle(150, 0, 0, 0, 150, +1, 2.0, 25.0, 9.80665);
  EXPECT_NEAR(g.cross_track_error_m, 0.0, 1e-12);
  EXPECT_NEAR(wrap_pi(g.course_command_rad), 90 * kDeg, 1e-12);
  EXPECT_NEAR(g.bank_feedforward_rad, std::atan(25.0 * 25.0 / (9.80665 * 150)), 1e-12);
  g = follow_circle(150, 0, 0, 0, 150, -1, 2.0, 25.0, 9.80665);
  EXPECT_NEAR(wrap_pi(g.course_command_rad), -90 * kDeg, 1e-12);
  EXPECT_LT(g.bank_feedforward_rad, 0.0);
  // Far outside, due east of the centre: the command points back at the centre (west).
  g = follow_circle(0, 1e7, 0, 0, 150, +1, 2.0, 25.0, 9.80665);
  EXPECT_NEAR(wrap_pi(g.course_command_rad), -90 * kDeg, 1e-4);
  EXPECT_EQ(g.bank_feedforward_rad, 0.0);  // faded out
}

TEST(Guidance, WrapPiMapsIntoMinusPiToPi) {
  EXPECT_NEAR(wrap_pi(3 * std::numbers::pi / 2), -std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(wrap_pi(-3 * std::numbers::pi / 2), std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(wrap_pi(0.3 + 20 * std::numbers::pi), 0.3, 1e-9);
  EXPECT_TRUE(std::isnan(wrap_pi(kNaN)));
}

TEST(Patterns, BowTieDiagonalsCrossAtTheCentreAtTwoAltitudes) {
  BowTieCommand b;
  b.center_north_m = 500;
  b.center_east_m = -100;
  b.length_m = 800;
  b.width_m = 400;
  b.heading_rad = 30 * kDeg;
  b.altitude_a_m = 100;
  b.altitude_b_m = 150;
  const auto w = make_bow_tie_waypoints(b);
  ASSERT_EQ(w.size(), 4u);
  // Diagonals 0 -> 1 and 2 -> 3 both pass through the centre (midpoints).
  EXPECT_NEAR(0.5 * (w[0].north_m + w[1].north_m), 500, 1e-9);
  EXPECT_NEAR(0.5 * (w[0].east_m + w[1].east_m), -100, 1e-9);
  EXPECT_NEAR(0.5 * (w[2].north_m + w[3].north_m), 500, 1e-9);
  EXPECT_NEAR(0.5 * (w[2].east_m + w[3].east_m), -100, 1e-9);
  EXPECT_NEAR(std::hypot(w[1].north_m - w[0].north_m, w[1].east_m - w[0].east_m),
              std::hypot(800.0, 400.0), 1e-9);
  // Ends: 1 -> 2 and 3 -> 0 are the width, across the heading.
  EXPECT_NEAR(std::hypot(w[2].north_m - w[1].north_m, w[2].east_m - w[1].east_m), 400, 1e-9);
  EXPECT_NEAR(std::cos(b.heading_rad) * (w[2].north_m - w[1].north_m) +
                  std::sin(b.heading_rad) * (w[2].east_m - w[1].east_m),
              0.0, 1e-9);
  EXPECT_EQ(w[1].altitude_m, 100);
  EXPECT_EQ(w[3].altitude_m, 150);
  // Figure eight: the turns at 1 and 2 go one way, at 3 and 0 the other.
  auto turn = [&](int i) {
    const auto& a = w[(i + 3) % 4];
    const auto& c = w[i];
    const auto& d = w[(i + 1) % 4];
    return (c.north_m - a.north_m) * (d.east_m - c.east_m) -
           (c.east_m - a.east_m) * (d.north_m - c.north_m);
  };
  EXPECT_GT(turn(1) * turn(2), 0.0);
  EXPECT_GT(turn(3) * turn(0), 0.0);
  EXPECT_LT(turn(1) * turn(3), 0.0);
}

TEST(Patterns, BoxCornersAreALengthByWidthRectangleInTheCommandedDirection) {
  BoxCommand b;
  b.length_m = 800;
  b.width_m = 400;
  const auto cw = make_box_waypoints(b);
  ASSERT_EQ(cw.size(), 4u);
  EXPECT_NEAR(cw[0].north_m, 400, 1e-9);
  EXPECT_NEAR(cw[0].east_m, -200, 1e-9);
  EXPECT_NEAR(cw[1].east_m, 200, 1e-9);  // front-left -> front-right: a right turn follows
  EXPECT_NEAR(cw[2].north_m, -400, 1e-9);
  b.direction = -1;
  const auto ccw = make_box_waypoints(b);
  EXPECT_NEAR(ccw[0].east_m, 200, 1e-9);
  EXPECT_NEAR(ccw[1].east_m, -200, 1e-9);
}

// ----- linearised closed loop ----------------------------------------------------------------

// The control law of FlightComputer::control() linearised by hand about the 25 m/s level trim,
// following a line due north through the origin at the trim altitude (it mirrors the code; the
// README's gain table is printed from here). Closed-loop state: the 12 model states and the
// controller's 4 (thrust, climb and pitch integrals, yaw washout). All modes but the neutral
// north position must be stable.
TEST(LinearisedLoops, DefaultGainsStabiliseEveryModeAtTrim) {
  const FlightComputerParams p;
  const State x0 = trim_state(0.0);
  const ac::TrimResult tr = ac::trim(ac::AircraftParams{}, ac::TrimRequest{});
  const ac::Linearization lin = ac::linearize(ac::AircraftParams{}, tr.state, tr.input);
  constexpr int n = 16;
  constexpr int kZv = 12, kZc = 13, kZth = 14, kXw = 15;
  using Row = Eigen::Matrix<double, 1, n>;
  auto unit = [](int i) {
    Row r = Row::Zero();
    r(i) = 1.0;
    return r;
  };
  auto plant_row = [&](int i) {
    Row r = Row::Zero();
    r.head<12>() = lin.a.row(i);
    return r;
  };
  const double v = x0(ac::kV);
  // Kinematics (climb rate and course of the air-relative velocity, exact linearisations).
  const Row hdot = plant_row(ac::kH);
  const Row course = plant_row(ac::kY) / v;
  // Longitudinal.
  const Row hdot_c = -p.altitude_kp_per_s * unit(ac::kH);
  const Row e_hd = hdot_c - hdot;
  const Row gamma_c = hdot_c / v;
  const Row alpha_ff = -2.0 * (p.trim_alpha_rad - p.zero_lift_alpha_rad) / p.trim_airspeed_mps *
                       unit(ac::kV);
  const Row theta_c = gamma_c + alpha_ff + p.climb_kp_rad_per_mps * e_hd + unit(kZc);
  const Row e_th = theta_c - unit(ac::kTheta);
  const Row elevator = p.elevator_per_alpha * alpha_ff + p.pitch_kp * e_th + unit(kZth) -
                       p.pitch_rate_kd_s * unit(ac::kQ);
  const Row thrust = p.mass_kg * p.gravity_mps2 * gamma_c -
                     p.airspeed_kp_n_per_mps * unit(ac::kV) + unit(kZv);
  // Lateral: line due north through the origin, e = east position.
  const Row course_c = -p.path_approach_angle_rad * (2.0 / std::numbers::pi) * p.path_gain_per_m * unit(ac::kY);
  const Row bank_c = p.course_kp * (course_c - course);
  const Row aileron = p.roll_kp * (bank_c - unit(ac::kPhi)) - p.roll_rate_kd_s * unit(ac::kP);
  const Row r_hp = unit(ac::kR) - unit(kXw);
  const Row rudder =
      p.aileron_rudder_gain * aileron + p.sideslip_kp * unit(ac::kBeta) - p.yaw_rate_kd_s * r_hp;

  Eigen::Matrix<double, n, n> a = Eigen::Matrix<double, n, n>::Zero();
  for (int i = 0; i < 12; ++i) {
    a.row(i) = plant_row(i) + lin.b(i, ac::kThrust) * thrust + lin.b(i, ac::kElevator) * elevator +
               lin.b(i, ac::kAileron) * aileron + lin.b(i, ac::kRudder) * rudder;
  }
  a.row(kZv) = -p.airspeed_ki_n_per_m * unit(ac::kV);
  a.row(kZc) = p.climb_ki_rad_per_m * e_hd;
  a.row(kZth) = p.pitch_ki_per_s * e_th;
  a.row(kXw) = r_hp / p.yaw_washout_tau_s;

  const Eigen::EigenSolver<Eigen::Matrix<double, n, n>> es(a);
  int neutral = 0;
  std::printf("[measured] closed-loop eigenvalues at trim (re, im, wn, zeta, subsystem):\n");
  for (int i = 0; i < n; ++i) {
    const auto l = es.eigenvalues()(i);
    if (std::abs(l) < 1e-6) {
      ++neutral;
      continue;
    }
    if (l.imag() >= 0) {
      // At a wings-level trim the two subsystems decouple: each mode lives in one of them.
      const auto vec = es.eigenvectors().col(i);
      double lateral = 0.0;
      for (int j : {int(ac::kP), int(ac::kPhi), int(ac::kR), int(ac::kPsi), int(ac::kBeta),
                    int(ac::kY), kXw}) {
        lateral += std::norm(vec(j));
      }
      std::printf("[measured]   %9.4f %9.4f  %7.3f  %5.3f  %s\n", l.real(), l.imag(), std::abs(l),
                  -l.real() / std::abs(l), lateral > 0.5 * vec.squaredNorm() ? "lateral" : "longitudinal");
    }
    EXPECT_LT(l.real(), -0.05) << l;
    if (std::fabs(l.imag()) > 1e-9) {
      EXPECT_GT(-l.real() / std::abs(l), 0.5) << l;
    }
  }
  // North position along the line; the pitch integral too when its gain is zero.
  EXPECT_EQ(neutral, p.pitch_ki_per_s == 0.0 ? 2 : 1);
}

// ----- switching rules (no simulation: nav states placed by hand) ----------------------------

State nav_at(double north_m, double east_m, double altitude_m, double heading_rad) {
  State x = trim_state(altitude_m, heading_rad);
  x(ac::kX) = north_m;
  x(ac::kY) = east_m;
  return x;
}

TEST(Switching, PassingTheBisectorSwitchesWhenTheAcceptanceCircleIsMissed) {
  FlightComputerParams p;
  p.acceptance_radius_m = 10.0;
  p.turn_anticipation = 0;
  FlightComputer fc(p);
  ASSERT_TRUE(fc.command_waypoints({{{1000, 0, 100, 0}, {1000, 1000, 100, 0}}, false}));
  fc.step(nav_at(0, 0, 100, 0), 0.0, 0.01);  // first leg from here to way point 0
  EXPECT_EQ(fc.status().active_waypoint, 0);
  // 100 m right of the leg end: bisector normal (1, 1)/sqrt2 through (1000, 0).
  fc.step(nav_at(900, 50, 100, 0), 0.01, 0.01);  // (-100, 50) . n < 0
  EXPECT_EQ(fc.status().active_waypoint, 0);
  fc.step(nav_at(960, 100, 100, 0), 0.02, 0.01);  // (-40, 100) . n > 0, 108 m from the point
  EXPECT_EQ(fc.status().active_waypoint, 1);
  EXPECT_EQ(fc.status().waypoint_switches, 1u);
}

TEST(Switching, TurnAnticipationSwitchesAtTheFilletLeadDistance) {
  const FlightComputerParams p;
  // 90 deg turn at 25 m/s ground speed: R = V^2 / (g tan 25 deg), lead = R tan 45 deg = R.
  const double lead = 25.0 * 25.0 / (p.gravity_mps2 * std::tan(p.fillet_bank_rad));
  FlightComputer fc(p);
  ASSERT_TRUE(fc.command_waypoints({{{1000, 0, 100, 0}, {1000, 1000, 100, 0}}, false}));
  fc.step(nav_at(0, 0, 100, 0), 0.0, 0.01);
  fc.step(nav_at(1000 - lead - 2.0, 0, 100, 0), 0.01, 0.01);
  EXPECT_EQ(fc.status().active_waypoint, 0);
  fc.step(nav_at(1000 - lead + 2.0, 0, 100, 0), 0.02, 0.01);
  EXPECT_EQ(fc.status().active_waypoint, 1);
}

TEST(External, TheMostRecentTargetWins) {
  FlightComputer fc;
  ASSERT_TRUE(fc.command_external({1000, 0, 100, 0, false, 0, 0}, 0.0));
  ASSERT_TRUE(fc.command_external({0, 1000, 120, 0, false, 0, 0}, 0.01));
  const StepResult r = fc.step(nav_at(0, 0, 100, 0), 0.02, 0.01);
  EXPECT_EQ(r.status.mode, Mode::kExternal);
  EXPECT_NEAR(r.status.course_command_rad, 90 * kDeg, 1e-9);  // direct to (0, 1000): east
  EXPECT_EQ(r.status.altitude_command_m, 120);
}

TEST(Commands, InvalidCommandsAreRejectedAndLeaveTheModeUnchanged) {
  FlightComputer fc;
  ASSERT_TRUE(fc.command_orbit({0, 0, 150, 100, 0, 1}));
  EXPECT_FALSE(fc.command_waypoints({}));
  EXPECT_FALSE(fc.command_waypoints({{{kNaN, 0, 100, 0}}, false}));
  EXPECT_FALSE(fc.command_orbit({0, 0, -5, 100, 0, 1}));
  EXPECT_FALSE(fc.command_orbit({0, 0, 150, 100, 0, 0}));
  EXPECT_FALSE(fc.command_box({0, 0, 0, 400, 0, 100, 0, 1}));
  EXPECT_FALSE(fc.command_bow_tie({0, 0, 800, 400, kNaN, 100, 150, 0}));
  EXPECT_FALSE(fc.command_external({kNaN, 0, 100, 0, false, 0, 0}, 0.0));
  EXPECT_FALSE(fc.command_passthrough({kNaN, 0, 0, 0, 0}, 0.0));
  EXPECT_EQ(fc.mode(), Mode::kOrbit);
  EXPECT_EQ(fc.status().rejected_commands, 8u);
}

// ----- bad input -----------------------------------------------------------------------------

TEST(BadInput, NonFiniteNavHoldsTheLastGoodCommandAndNeverThrows) {
  FlightComputer fc;
  State bad = trim_state(100);
  bad(ac::kPhi) = kNaN;
  // Before any good step: trim.
  StepResult r;
  EXPECT_NO_THROW(r = fc.step(bad, 0.0, 0.01));
  EXPECT_TRUE(r.status.holding_last_command);
  EXPECT_FALSE(r.status.nav_valid);
  EXPECT_EQ(r.command.thrust_n, fc.trim_command().thrust_n);
  EXPECT_EQ(r.command.elevator_rad, fc.trim_command().elevator_rad);

  State good = trim_state(100);
  good(ac::kPhi) = 0.2;  // something that makes the commands differ from trim
  good(ac::kH) = 90;
  const StepResult g = fc.step(good, 0.01, 0.01);
  EXPECT_TRUE(g.status.nav_valid);
  EXPECT_FALSE(g.status.holding_last_command);

  const double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < ac::kNumStates; ++i) {
    State b = good;
    b(i) = (i % 2) ? inf : kNaN;
    EXPECT_NO_THROW(r = fc.step(b, 0.02 + 0.01 * i, 0.01));
    EXPECT_TRUE(r.status.holding_last_command) << i;
    EXPECT_EQ(r.command.as_vector(), g.command.as_vector()) << i;
  }
  // Implausible values, a bad time or step are held the same way.
  State slow = good;
  slow(ac::kV) = 0.0;
  EXPECT_TRUE(fc.step(slow, 1.0, 0.01).status.holding_last_command);
  EXPECT_TRUE(fc.step(good, kNaN, 0.01).status.holding_last_command);
  EXPECT_TRUE(fc.step(good, 1.0, -0.01).status.holding_last_command);
  EXPECT_TRUE(fc.step(good, 1.0, inf).status.holding_last_command);
  EXPECT_EQ(fc.status().invalid_input_steps, 1u + 12u + 4u);
  // A non-finite ground velocity is ignored, not fatal.
  r = fc.step(good, 1.0, 0.01, Vec3(kNaN, 0, 0));
  EXPECT_FALSE(r.status.holding_last_command);
  EXPECT_FALSE(r.status.ground_velocity_used);
  // A long step is clamped.
  r = fc.step(good, 2.0, 5.0);
  EXPECT_TRUE(r.status.dt_clamped);
  EXPECT_FALSE(r.status.holding_last_command);
}

TEST(BadInput, ANavDropoutInFlightIsRiddenThroughOnHeldCommands) {
  ClosedLoop sim(trim_state(100));
  ASSERT_TRUE(sim.fc.command_orbit({0, 300, 150, 100, 0, 1}));
  sim.run(90.0);
  // 0.5 s of NaN navigation (50 control steps) while the model keeps flying on held commands.
  const Input before = sim.u;
  State nan_state = sim.x;
  nan_state.setConstant(kNaN);
  for (int i = 0; i < 50; ++i) {
    const StepResult r = sim.fc.step(nan_state, sim.t_s, 0.01);
    EXPECT_TRUE(r.status.holding_last_command);
    EXPECT_EQ(r.command.as_vector(), before);
    sim.x = ac::rk4_step(sim.x, r.command.as_vector(), sim.wind, sim.aircraft, 0.01);
    sim.t_s += 0.01;
  }
  long held = 0;
  Rms radius;
  sim.run(60.0, [&](const ClosedLoop& s) { held += s.last.status.holding_last_command; });
  sim.run(30.0, [&](const ClosedLoop& s) { radius.add(s.last.status.cross_track_error_m); });
  std::printf("[measured] orbit after a 0.5 s nav dropout: radius error rms %.2f m, max %.2f m\n",
              radius.rms(), radius.max_abs);
  EXPECT_LT(radius.max_abs, 5.0);
  EXPECT_EQ(held, 0);
}

// ----- closed loop ---------------------------------------------------------------------------

struct BowTieResult {
  Rms cross_track_diagonals;     // after capture, see below
  Rms cross_track_from_tangent;  // diagonals from the fillet's tangent point (180 m) on
  double entry_max_cross_track_m = 0.0;  // first diagonal (the pattern entry)
  double entry_capture_along_m = -1.0;   // along-track where it came within 5 m for good
  double max_distance_from_pattern_m = 0.0;
  double max_airspeed_error_mps = 0.0;
  double max_altitude_error_at_leg_end_m = 0.0;
  double min_altitude_m = 1e9, max_altitude_m = -1e9;
  double max_bank_deg = 0.0;
  double max_thrust_n = 0.0, min_thrust_n = 1e9;
  int switches = 0;
  int laps = 0;
  bool any_surface_saturated = false;
};

// Bow tie, length 800 m, width 400 m (diagonals 894 m), heading north, centre 500 m north of the
// start, altitudes 100 m (first diagonal) and 150 m (second diagonal), 25 m/s, 300 s.
//
// Cross-track after capture: on the two diagonals (the crossing legs), from 280 m past the
// corner to the switch before the next corner. 280 m = the fillet's lead (180 m: the
// 117 deg turn's R tan(58 deg) capped at 0.45 x the 400 m end leg) + 100 m (4 s) to settle.
// The end legs are mostly turn (two 117 deg fillets on 400 m) and are not measured. The first
// diagonal is the pattern entry (the plan starts at way point 0 whatever the aircraft's
// heading: here a 166 deg turn from the start leg onto it) and is reported separately.
BowTieResult fly_bow_tie(const Vec3& wind, int control_divider) {
  ClosedLoop sim(trim_state(100));
  sim.wind = wind;
  sim.control_divider = control_divider;
  BowTieCommand b;
  b.center_north_m = 500;
  b.length_m = 800;
  b.width_m = 400;
  b.altitude_a_m = 100;
  b.altitude_b_m = 150;
  b.airspeed_mps = 25;
  EXPECT_TRUE(sim.fc.command_bow_tie(b));
  const auto wp = make_bow_tie_waypoints(b);
  BowTieResult out;
  int prev_active = -1;
  double prev_alt_cmd = 0.0;
  sim.run(300.0, [&](const ClosedLoop& s) {
    const FlightComputerStatus& st = s.last.status;
    const double h = s.x(ac::kH);
    out.max_airspeed_error_mps = std::max(out.max_airspeed_error_mps, std::fabs(25.0 - s.x(ac::kV)));
    out.min_altitude_m = std::min(out.min_altitude_m, h);
    out.max_altitude_m = std::max(out.max_altitude_m, h);
    out.max_bank_deg = std::max(out.max_bank_deg, std::fabs(s.x(ac::kPhi)) / kDeg);
    out.max_thrust_n = std::max(out.max_thrust_n, s.last.command.thrust_n);
    out.min_thrust_n = std::min(out.min_thrust_n, s.last.command.thrust_n);
    out.any_surface_saturated |= st.saturated.elevator || st.saturated.aileron || st.saturated.rudder;
    double d = 1e9;
    for (int i = 0; i < 4; ++i) {
      d = std::min(d, distance_to_segment(s.x(ac::kX), s.x(ac::kY), wp[i], wp[(i + 1) % 4]));
    }
    if (out.switches >= 2) out.max_distance_from_pattern_m = std::max(out.max_distance_from_pattern_m, d);
    if (prev_active != -1 && st.active_waypoint != prev_active) {
      ++out.switches;
      if (st.active_waypoint == 1) ++out.laps;
      // A diagonal just ended (its target was 1 or 3): its altitude must have been reached.
      if ((prev_active == 1 || prev_active == 3) && out.switches > 1) {
        out.max_altitude_error_at_leg_end_m =
            std::max(out.max_altitude_error_at_leg_end_m, std::fabs(prev_alt_cmd - h));
      }
    }
    prev_active = st.active_waypoint;
    prev_alt_cmd = st.altitude_command_m;
    const bool diagonal = st.active_waypoint == 1 || st.active_waypoint == 3;
    if (diagonal && out.switches == 1) {  // the entry
      out.entry_max_cross_track_m =
          std::max(out.entry_max_cross_track_m, std::fabs(st.cross_track_error_m));
      if (std::fabs(st.cross_track_error_m) > 5.0) out.entry_capture_along_m = -1.0;
      if (std::fabs(st.cross_track_error_m) <= 5.0 && out.entry_capture_along_m < 0) {
        out.entry_capture_along_m = st.along_track_m;
      }
    }
    if (diagonal && out.switches >= 2) {
      if (st.along_track_m >= 180.0) out.cross_track_from_tangent.add(st.cross_track_error_m);
      if (st.along_track_m >= 280.0) out.cross_track_diagonals.add(st.cross_track_error_m);
    }
  });
  return out;
}

void print(const char* name, const BowTieResult& r) {
  std::printf(
      "[measured] %s: %d switches, %d laps; entry diagonal max |e| %.1f m, within 5 m from "
      "%.0f m along; diagonal cross-track after capture rms %.2f m, max "
      "%.2f m (%ld samples); from the fillet tangent point (180 m) rms %.2f m, max %.2f m; "
      "max distance from the "
      "pattern %.1f m; max |V - 25| %.3f m/s; altitude %.1f..%.1f m, max error at a diagonal's "
      "end %.2f m; max bank %.1f deg; thrust %.1f..%.1f N; surface saturation %s\n",
      name, r.switches, r.laps, r.entry_max_cross_track_m, r.entry_capture_along_m,
      r.cross_track_diagonals.rms(), r.cross_track_diagonals.max_abs,
      r.cross_track_diagonals.n, r.cross_track_from_tangent.rms(),
      r.cross_track_from_tangent.max_abs, r.max_distance_from_pattern_m, r.max_airspeed_error_mps,
      r.min_altitude_m, r.max_altitude_m, r.max_altitude_error_at_leg_end_m, r.max_bank_deg,
      r.min_thrust_n, r.max_thrust_n, r.any_surface_saturated ? "yes" : "no");
}

TEST(ClosedLoop, BowTieInCalmAirTracksTheLegsAndHoldsAirspeed) {
  const BowTieResult r = fly_bow_tie(Vec3::Zero(), 1);
  print("bow tie, calm, 100 Hz", r);
  EXPECT_GE(r.laps, 2);
  EXPECT_GT(r.cross_track_diagonals.n, 1000);
  EXPECT_LT(r.cross_track_diagonals.rms(), 10.0);
  EXPECT_LT(r.max_airspeed_error_mps, 1.5);
  EXPECT_LT(r.max_altitude_error_at_leg_end_m, 5.0);
  EXPECT_LT(r.min_altitude_m, 101.0);
  EXPECT_GT(r.max_altitude_m, 149.0);
  EXPECT_LT(r.max_altitude_m, 155.0);
  EXPECT_GT(r.min_altitude_m, 95.0);
}

TEST(ClosedLoop, BowTieAt50HzMeetsTheSameBounds) {
  const BowTieResult r = fly_bow_tie(Vec3::Zero(), 2);
  print("bow tie, calm, 50 Hz", r);
  EXPECT_GE(r.laps, 2);
  EXPECT_LT(r.cross_track_diagonals.rms(), 10.0);
  EXPECT_LT(r.max_airspeed_error_mps, 1.5);
  EXPECT_LT(r.max_altitude_error_at_leg_end_m, 5.0);
}

TEST(ClosedLoop, BowTieInA12MpsWindCompletesWithoutDiverging) {
  // Wind towards the north-east (from the south-west), 12 m/s: crosswind on both diagonals,
  // head and tail wind on the turns.
  const Vec3 wind(12.0 * std::cos(45 * kDeg), 12.0 * std::sin(45 * kDeg), 0.0);
  const BowTieResult r = fly_bow_tie(wind, 1);
  print("bow tie, 12 m/s wind from the south-west, 100 Hz", r);
  EXPECT_GE(r.laps, 1);
  EXPECT_GE(r.switches, 5);
  EXPECT_LT(r.max_distance_from_pattern_m, 100.0);
  EXPECT_LT(r.max_airspeed_error_mps, 5.0);
}

TEST(ClosedLoop, OrbitConvergesToTheCommandedRadiusAndAltitude) {
  for (int divider : {1, 2}) {
    ClosedLoop sim(trim_state(100));
    sim.control_divider = divider;
    ASSERT_TRUE(sim.fc.command_orbit({0, 400, 150, 130, 25, 1}));  // 400 m east, clockwise
    sim.run(120.0);
    Rms radius, altitude, airspeed;
    sim.run(60.0, [&](const ClosedLoop& s) {
      radius.add(std::hypot(s.x(ac::kX) - 0.0, s.x(ac::kY) - 400.0) - 150.0);
      altitude.add(s.x(ac::kH) - 130.0);
      airspeed.add(s.x(ac::kV) - 25.0);
      EXPECT_TRUE(s.last.status.loitering);
    });
    std::printf("[measured] orbit r = 150 m at %d Hz: radius error rms %.2f m, max %.2f m; altitude "
                "error max %.2f m; airspeed error max %.3f m/s\n",
                100 / divider, radius.rms(), radius.max_abs, altitude.max_abs, airspeed.max_abs);
    EXPECT_LT(radius.max_abs, 3.0);
    EXPECT_LT(altitude.max_abs, 2.0);
    EXPECT_LT(airspeed.max_abs, 1.0);
  }
}

TEST(ClosedLoop, WaypointListCompletesInOrderThenLoitersAtTheLast) {
  ClosedLoop sim(trim_state(100));
  WaypointPlan plan;
  plan.waypoints = {{700, 0, 120, 0}, {700, 700, 120, 0}, {0, 700, 100, 22}, {0, 0, 100, 0}};
  ASSERT_TRUE(sim.fc.command_waypoints(plan));
  std::vector<int> sequence;
  std::vector<double> closest(4, 1e9);
  double t_complete = -1.0;
  sim.run(200.0, [&](const ClosedLoop& s) {
    const auto& st = s.last.status;
    if (sequence.empty() || sequence.back() != st.active_waypoint) sequence.push_back(st.active_waypoint);
    if (!st.plan_complete) {
      const auto& w = plan.waypoints[static_cast<std::size_t>(st.active_waypoint)];
      closest[static_cast<std::size_t>(st.active_waypoint)] = std::min(
          closest[static_cast<std::size_t>(st.active_waypoint)],
          std::hypot(s.x(ac::kX) - w.north_m, s.x(ac::kY) - w.east_m));
    } else if (t_complete < 0) {
      t_complete = s.t_s;
    }
  });
  EXPECT_EQ(sequence, (std::vector<int>{0, 1, 2, 3}));
  ASSERT_GT(t_complete, 0.0);
  EXPECT_TRUE(sim.last.status.plan_complete);
  EXPECT_TRUE(sim.last.status.loitering);
  std::printf("[measured] way-point list: complete at %.1f s; closest approach %.1f %.1f %.1f %.1f m\n",
              t_complete, closest[0], closest[1], closest[2], closest[3]);
  for (int i = 0; i < 3; ++i) EXPECT_LT(closest[static_cast<std::size_t>(i)], 150.0) << i;  // fly-by
  EXPECT_LT(closest[3], sim.fc.params().acceptance_radius_m + 1.0);  // the last: no next leg
  // Loiter at the last way point.
  sim.run(60.0);
  Rms radius;
  sim.run(30.0, [&](const ClosedLoop& s) {
    radius.add(std::hypot(s.x(ac::kX), s.x(ac::kY)) - sim.fc.params().loiter_radius_m);
  });
  EXPECT_LT(radius.max_abs, 3.0);
  EXPECT_NEAR(sim.x(ac::kH), 100.0, 2.0);
}

TEST(ClosedLoop, LoopedWaypointListWrapsAround) {
  ClosedLoop sim(trim_state(100));
  WaypointPlan plan;
  plan.waypoints = {{600, 0, 100, 0}, {600, 600, 100, 0}, {0, 600, 100, 0}, {0, 0, 100, 0}};
  plan.loop = true;
  ASSERT_TRUE(sim.fc.command_waypoints(plan));
  int wraps = 0, prev = 0;
  sim.run(250.0, [&](const ClosedLoop& s) {
    if (prev == 3 && s.last.status.active_waypoint == 0) ++wraps;
    prev = s.last.status.active_waypoint;
    EXPECT_FALSE(s.last.status.plan_complete);
  });
  EXPECT_GE(wraps, 2);
}

TEST(ClosedLoop, ExternalSegmentStreamAt20HzIsFollowed) {
  ClosedLoop sim(trim_state(100));
  // A payload planner sends a segment every 50 ms: first north along east = 100 m at 120 m,
  // then, from t = 50 s, east along north = 1400 m at 110 m.
  auto segment_at = [](double t) {
    if (t < 50.0) return ExternalTarget{3000, 100, 120, 25, true, 0, 100};
    return ExternalTarget{1400, 3000, 110, 25, true, 1400, 0};
  };
  double next_send = 0.0;
  Rms first, second;
  double max_altitude_error_first = 0, max_altitude_error_second = 0;
  sim.run(
      100.0,
      [&](const ClosedLoop& s) {
        const auto& st = s.last.status;
        EXPECT_EQ(st.mode, Mode::kExternal);
        if (s.t_s > 30.0 && s.t_s < 50.0) {
          first.add(s.x(ac::kY) - 100.0);
          max_altitude_error_first = std::max(max_altitude_error_first, std::fabs(s.x(ac::kH) - 120));
          EXPECT_NEAR(st.cross_track_error_m, s.x(ac::kY) - 100.0, 1e-6);  // right of north = east
        }
        if (s.t_s > 85.0) {
          second.add(s.x(ac::kX) - 1400.0);
          max_altitude_error_second = std::max(max_altitude_error_second, std::fabs(s.x(ac::kH) - 110));
        }
      },
      [&](ClosedLoop& s) {
        if (s.t_s + 1e-9 >= next_send) {
          EXPECT_TRUE(s.fc.command_external(segment_at(s.t_s), s.t_s));
          next_send += 0.05;
        }
      });
  std::printf("[measured] external stream: segment 1 cross-track (30-50 s) max %.2f m, segment 2 "
              "(85-100 s) max %.2f m; altitude errors max %.2f / %.2f m\n",
              first.max_abs, second.max_abs, max_altitude_error_first, max_altitude_error_second);
  EXPECT_LT(first.max_abs, 3.0);
  EXPECT_LT(second.max_abs, 3.0);
  EXPECT_LT(max_altitude_error_first, 2.0);
  EXPECT_LT(max_altitude_error_second, 2.0);
}

// A payload's route through the external stream: W0 -> W1 -> W2 with a 45 deg turn at W1, the
// segment sent at 10 Hz with its next way point, and the payload's own sequencing a second late
// (it keeps sending W0 -> W1 until 1 s after the aircraft's perpendicular through W1). With the
// next way point the aircraft flies by W1 onto the next leg and the late re-sends do not turn
// it back; without it (has_next = false, the stream before) it reaches W1's acceptance radius,
// orbits W1 and banks away from the route until the payload catches up.
TEST(ClosedLoop, ExternalRouteFliesByItsWayPointsDespiteALatePayload) {
  const double w1n = 800, w1e = 0, w2n = 800 + 600 * std::cos(std::numbers::pi / 4), w2e = 600 * std::sin(std::numbers::pi / 4);
  for (const bool with_next : {true, false}) {
    ClosedLoop sim(trim_state(100));
    double passed_w1_at = -1.0, next_send = 0.0, max_off_route = 0.0;
    bool loitered = false;
    sim.run(
        60.0,
        [&](const ClosedLoop& s) {
          const double n = s.x(ac::kX), e = s.x(ac::kY);
          if (passed_w1_at < 0 && n >= w1n) passed_w1_at = s.t_s;
          if (passed_w1_at < 0 || s.t_s < passed_w1_at + 15.0) loitered |= s.last.status.loitering;
          // Distance from the route (the two legs), while the aircraft is on it.
          if (s.t_s > 5.0 && s.t_s < 50.0) {
            const double d1 = distance_to_segment(n, e, Waypoint{0, 0, 100, 25}, Waypoint{w1n, w1e, 100, 25});
            const double d2 = distance_to_segment(n, e, Waypoint{w1n, w1e, 100, 25}, Waypoint{w2n, w2e, 100, 25});
            max_off_route = std::max(max_off_route, std::min(d1, d2));
          }
        },
        [&](ClosedLoop& s) {
          if (s.t_s + 1e-9 < next_send) return;
          next_send += 0.1;
          const bool payload_switched = passed_w1_at >= 0 && s.t_s > passed_w1_at + 1.0;
          ExternalTarget t = payload_switched ? ExternalTarget{w2n, w2e, 100, 25, true, w1n, w1e}
                                              : ExternalTarget{w1n, w1e, 100, 25, true, 0, 0};
          if (!payload_switched && with_next) {
            t.has_next = true;
            t.next_north_m = w2n;
            t.next_east_m = w2e;
          }
          EXPECT_TRUE(s.fc.command_external(t, s.t_s));
        });
    std::printf("[measured] external route, %s the next way point: max distance from the route %.1f m; "
                "loitered before the payload caught up: %s\n",
                with_next ? "with" : "without", max_off_route, loitered ? "yes" : "no");
    if (with_next) {
      EXPECT_FALSE(loitered);
      EXPECT_LT(max_off_route, 30.0);  // the fly-by of a 45 deg turn at the 30 m acceptance radius
    } else {
      EXPECT_TRUE(loitered);  // the behaviour the next way point removes
      EXPECT_GT(max_off_route, 40.0);
    }
  }
}

TEST(ClosedLoop, ExternalDirectToPointReachesItThenLoiters) {
  ClosedLoop sim(trim_state(100));
  ASSERT_TRUE(sim.fc.command_external({500, 800, 100, 0, false, 0, 0}, 0.0));
  double closest = 1e9;
  sim.run(80.0, [&](const ClosedLoop& s) {
    if (!s.last.status.plan_complete) closest = std::min(closest, std::hypot(s.x(ac::kX) - 500, s.x(ac::kY) - 800));
    // Re-sending the same point (a 20 Hz stream of an unchanged target) keeps the line.
    EXPECT_TRUE(sim.fc.command_external({500, 800, 100, 0, false, 0, 0}, s.t_s));
  });
  EXPECT_TRUE(sim.last.status.plan_complete);
  EXPECT_TRUE(sim.last.status.loitering);
  EXPECT_LT(closest, sim.fc.params().acceptance_radius_m + 1.0);
}

TEST(ClosedLoop, AirspeedStepsSettleWithoutWindupOvershoot) {
  // A long leg north at 30 m/s, then the next at 22 m/s: the thrust saturates at 30 N on the
  // way up and near 0 N on the way down; conditional integration keeps the overshoot small.
  ClosedLoop sim(trim_state(100));
  ASSERT_TRUE(sim.fc.command_waypoints({{{5000, 0, 100, 30}, {5000, 3000, 100, 22}}, false}));
  double max_v = 0, t_settle_up = -1;
  bool saturated_up = false;
  sim.run(40.0, [&](const ClosedLoop& s) {
    max_v = std::max(max_v, s.x(ac::kV));
    saturated_up |= s.last.status.saturated.thrust;
    if (std::fabs(s.x(ac::kV) - 30.0) > 0.3) t_settle_up = -1;
    else if (t_settle_up < 0) t_settle_up = s.t_s;
  });
  ASSERT_EQ(sim.last.status.active_waypoint, 0);
  EXPECT_TRUE(saturated_up);
  std::printf("[measured] airspeed step 25 -> 30 m/s: overshoot %.2f m/s, within 0.3 m/s from "
              "%.1f s\n", max_v - 30.0, t_settle_up);
  EXPECT_LT(max_v - 30.0, 0.6);
  EXPECT_GT(t_settle_up, 0.0);
  EXPECT_LT(t_settle_up, 20.0);
  EXPECT_NEAR(sim.x(ac::kH), 100.0, 3.0);
}

TEST(PassThrough, ForwardsClampsAndFallsBackToTheModeBeforeAfterTheTimeout) {
  ClosedLoop sim(trim_state(100));
  ASSERT_TRUE(sim.fc.command_orbit({0, 300, 150, 100, 0, 1}));
  sim.run(60.0);
  const FlightComputerParams& p = sim.fc.params();

  // Within the limits: forwarded exactly.
  const SurfaceCommands inside{12.0, 0.02, -0.03, 0.01, 0.05};
  ASSERT_TRUE(sim.fc.command_passthrough(inside, sim.t_s));
  StepResult r = sim.fc.step(sim.x, sim.t_s, 0.01);
  EXPECT_EQ(r.status.mode, Mode::kPassThrough);
  EXPECT_EQ(r.status.resume_mode, Mode::kOrbit);
  EXPECT_EQ(r.command.as_vector(), inside.as_vector());
  EXPECT_FALSE(r.status.saturated.any_surface());

  // Beyond them: clamped and flagged.
  ASSERT_TRUE(sim.fc.command_passthrough({50.0, 0.6, -0.7, 0.01, -0.1}, sim.t_s));
  r = sim.fc.step(sim.x, sim.t_s, 0.01);
  EXPECT_EQ(r.command.thrust_n, p.thrust_max_n);
  EXPECT_EQ(r.command.elevator_rad, p.elevator_limit_rad);
  EXPECT_EQ(r.command.aileron_rad, -p.aileron_limit_rad);
  EXPECT_EQ(r.command.rudder_rad, 0.01);
  EXPECT_EQ(r.command.flap_rad, p.flap_min_rad);
  EXPECT_TRUE(r.status.saturated.thrust && r.status.saturated.elevator &&
              r.status.saturated.aileron && r.status.saturated.flap);
  EXPECT_FALSE(r.status.saturated.rudder);
  // Pass-through needs no navigation.
  State nan_state = sim.x;
  nan_state.setConstant(kNaN);
  r = sim.fc.step(nan_state, sim.t_s, 0.01);
  EXPECT_EQ(r.command.thrust_n, p.thrust_max_n);
  EXPECT_FALSE(r.status.holding_last_command);

  // Fly 1 s on a stream of moderate pass-through commands (a payload controller), then silence.
  const SurfaceCommands payload{14.0, 0.0, 0.03, 0.0, 0.0};
  double next_send = sim.t_s;
  const double stream_end = sim.t_s + 1.0;
  double last_sent = sim.t_s;
  bool timed_out = false;
  double t_fallback = -1;
  sim.run(
      3.0,
      [&](const ClosedLoop& s) {
        const auto& st = s.last.status;
        if (!timed_out && st.passthrough_timed_out) {
          timed_out = true;
          t_fallback = s.t_s;
        }
        if (!timed_out) {
          EXPECT_EQ(st.mode, Mode::kPassThrough);
          EXPECT_EQ(s.last.command.as_vector(), payload.as_vector());
        } else {
          EXPECT_EQ(st.mode, Mode::kOrbit);
        }
      },
      [&](ClosedLoop& s) {
        if (s.t_s < stream_end && s.t_s + 1e-9 >= next_send) {
          s.fc.command_passthrough(payload, s.t_s);
          last_sent = s.t_s;
          next_send += 0.05;
        }
      });
  ASSERT_TRUE(timed_out);
  EXPECT_NEAR(t_fallback - last_sent, p.passthrough_timeout_s, 0.011);
  EXPECT_EQ(sim.fc.status().passthrough_timeouts, 1u);
  // The orbit resumes.
  sim.run(60.0);
  Rms radius;
  sim.run(20.0, [&](const ClosedLoop& s) {
    radius.add(std::hypot(s.x(ac::kX), s.x(ac::kY) - 300) - 150);
  });
  std::printf("[measured] pass-through: fell back %.3f s after the last command; orbit radius "
              "error 60 s later max %.2f m\n",
              t_fallback - last_sent, radius.max_abs);
  EXPECT_LT(radius.max_abs, 3.0);
  EXPECT_NEAR(sim.x(ac::kH), 100.0, 2.0);
}

TEST(PassThrough, BeforeAnyModeFallsBackToHold) {
  FlightComputer fc;
  const State x = trim_state(100);
  ASSERT_TRUE(fc.command_passthrough({11.0, 0.0, 0.0, 0.0, 0.0}, 0.0));
  EXPECT_EQ(fc.step(x, 0.1, 0.01).status.mode, Mode::kPassThrough);
  const StepResult r = fc.step(x, 1.0, 0.01);
  EXPECT_TRUE(r.status.passthrough_timed_out);
  EXPECT_EQ(r.status.mode, Mode::kHold);
  EXPECT_NEAR(r.status.altitude_command_m, 100.0, 1e-9);
}

TEST(ClosedLoop, HoldKeepsCourseAltitudeAndAirspeedFromTrim) {
  ClosedLoop sim(trim_state(100, 30 * kDeg));
  Rms course, altitude;
  sim.run(60.0, [&](const ClosedLoop& s) {
    course.add(s.last.status.course_error_rad / kDeg);
    altitude.add(s.x(ac::kH) - 100);
    EXPECT_EQ(s.last.status.mode, Mode::kHold);
  });
  EXPECT_LT(course.max_abs, 0.1);
  EXPECT_LT(altitude.max_abs, 0.1);
}

TEST(Excitation, DoubletsTakeTurnsAndIntegrateToZero) {
  ExcitationParams p;
  p.start_s = 10.0;
  p.spacing_s = 5.0;
  p.pulse_s = 0.5;
  p.elevator_rad = 0.03;
  p.aileron_rad = 0.02;
  p.rudder_rad = 0.01;
  EXPECT_EQ(excitation_at(p, 9.99)[0], 0.0);
  EXPECT_EQ(excitation_at(p, 10.2)[0], 0.03);
  EXPECT_EQ(excitation_at(p, 10.7)[0], -0.03);
  EXPECT_EQ(excitation_at(p, 11.2)[0], 0.0);
  EXPECT_EQ(excitation_at(p, 15.1)[1], 0.02);   // aileron next
  EXPECT_EQ(excitation_at(p, 15.1)[0], 0.0);
  EXPECT_EQ(excitation_at(p, 20.6)[2], -0.01);  // then rudder
  EXPECT_EQ(excitation_at(p, 25.1)[0], 0.03);   // the cycle repeats
  // Each doublet has zero mean: sum over a full cycle at 100 Hz.
  std::array<double, 3> sum{};
  for (int k = 0; k < 1500; ++k) {
    const auto e = excitation_at(p, 10.0 + 0.005 + k * 0.01);
    for (int i = 0; i < 3; ++i) sum[static_cast<std::size_t>(i)] += e[static_cast<std::size_t>(i)];
  }
  for (double v : sum) EXPECT_NEAR(v, 0.0, 1e-12);
  ExcitationParams off;
  EXPECT_FALSE(off.enabled());
  EXPECT_EQ(excitation_at(off, 50.0)[1], 0.0);
}

}  // namespace
}  // namespace ocp::fc
