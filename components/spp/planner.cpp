// The SPP planning cycle (planner.hpp): field circles, options, guard, score, outputs.
#include "planner.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace ocp::spp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();


double cross(const Vec2& a, const Vec2& b) { return a(0) * b(1) - a(1) * b(0); }

double heading_of(const Vec2& d) { return std::atan2(d(1), d(0)); }

bool finite(const Vec2& v) { return std::isfinite(v(0)) && std::isfinite(v(1)); }

/// Turn angle from direction a to direction b, > 0 turning right (clockwise seen from above).
double turn_angle(const Vec2& a, const Vec2& b) { return std::atan2(cross(a, b), a.dot(b)); }

[[noreturn]] void bad(const std::string& field, double value, const std::string& expected) {
  std::ostringstream s;
  s << "PlannerOptions." << field << " = " << value << ": expected " << expected;
  throw std::invalid_argument(s.str());
}

void positive(const std::string& field, double v) {
  if (!(std::isfinite(v) && v > 0.0)) bad(field, v, "a finite value > 0");
}
void non_negative(const std::string& field, double v) {
  if (!(std::isfinite(v) && v >= 0.0)) bad(field, v, "a finite value >= 0");
}

/// Segment-by-segment guard with the option's bookkeeping.
struct GuardState {
  std::span<const Obstacle> obstacles;
  double margin_m = 0.0;
  Intrusion intrusion;
  std::size_t segments = 0;
  bool operator()(const Vec2& a, double ta, const Vec2& b, double tb) {
    return check_segment(obstacles, margin_m, a, ta, b, tb, segments++, intrusion);
  }
};

}  // namespace

std::vector<LeadIn> default_lead_ins() {
  using K = LeadIn::Kind;
  std::vector<LeadIn> v;
  v.push_back({K::kNone, 0.0, 1.0, 0.0});
  v.push_back({K::kStraight, 0.0, 1.0, 60.0});
  for (double f : {1.0, 1.3, 1.7, 2.5, 4.0}) {
    v.push_back({K::kTangent, 2.0 * std::numbers::pi, f, 0.0});
    v.push_back({K::kTangent, -2.0 * std::numbers::pi, f, 0.0});
  }
  for (double f : {1.0, 1.5, 2.5, 4.0}) {
    v.push_back({K::kTangent, 2.0 * std::numbers::pi, f, 60.0});
    v.push_back({K::kTangent, -2.0 * std::numbers::pi, f, 60.0});
  }
  return v;
}

double max_discrete_curvature(std::span<const Vec2> points, double initial_heading_rad,
                              double jump_length_m) {
  double kmax = 0.0;
  Vec2 prev(std::cos(initial_heading_rad), std::sin(initial_heading_rad));
  double prev_norm = 1.0;
  double prev_len = 0.0;
  for (std::size_t k = 0; k + 1 < points.size(); ++k) {
    const Vec2 d = points[k + 1] - points[k];
    const double l = d.norm();
    if (!(l > 1e-9)) continue;
    const double lm = prev_len > 0.0 ? 0.5 * (prev_len + l) : jump_length_m;
    // The turn angle a satisfies s <= a <= s pi / 2 for s = |sin a| when cos a > 0: the atan2 is
    // only needed when the bound could beat the current maximum (the result is the same).
    const double sn = std::fabs(cross(prev, d)) / (prev_norm * l);
    if (prev.dot(d) <= 0.0 || 0.5 * std::numbers::pi * sn > kmax * lm) {
      kmax = std::max(kmax, std::fabs(turn_angle(prev, d)) / lm);
    }
    prev = d;
    prev_norm = l;
    prev_len = l;
  }
  return kmax;
}

void validate(const PlannerOptions& o) {
  positive("min_turn_radius_m", o.min_turn_radius_m);
  positive("output_dt_s", o.output_dt_s);
  positive("integration_step_m", o.integration_step_m);
  positive("integration_max_step_m", o.integration_max_step_m);
  positive("strength_c", o.strength_c);
  if (!(o.turn_hysteresis >= 0.0 && std::isfinite(o.turn_hysteresis))) {
    bad("turn_hysteresis", o.turn_hysteresis, "a finite value >= 0");
  }
  if (!(o.turn_sign_angle_rad > 0.0 && o.turn_sign_angle_rad < std::numbers::pi)) {
    bad("turn_sign_angle_rad", o.turn_sign_angle_rad, "an angle in (0, pi)");
  }
  if (o.circulation_ratios.empty()) bad("circulation_ratios.size()", 0, "at least one value");
  for (std::size_t i = 0; i < o.circulation_ratios.size(); ++i) {
    if (!std::isfinite(o.circulation_ratios[i])) {
      bad("circulation_ratios[" + std::to_string(i) + "]", o.circulation_ratios[i], "finite");
    }
  }
  if (o.lead_ins.empty()) bad("lead_ins.size()", 0, "at least one lead-in");
  for (std::size_t i = 0; i < o.lead_ins.size(); ++i) {
    const LeadIn& l = o.lead_ins[i];
    const std::string f = "lead_ins[" + std::to_string(i) + "]";
    if (!std::isfinite(l.turn_rad)) bad(f + ".turn_rad", l.turn_rad, "finite");
    if (!(std::isfinite(l.radius_factor) && l.radius_factor >= 1.0)) {
      bad(f + ".radius_factor", l.radius_factor, "a finite value >= 1 (arcs at >= R_min)");
    }
    non_negative(f + ".straight_m", l.straight_m);
    if (l.kind == LeadIn::Kind::kTangent && l.turn_rad == 0.0) {
      bad(f + ".turn_rad", l.turn_rad, "a non-zero search range for a kTangent lead-in");
    }
  }
  if (o.images.levels < 1 || o.images.levels > 12) bad("images.levels", o.images.levels, "1 .. 12");
  non_negative("images.prune_weight", o.images.prune_weight);
  non_negative("safety_margin_m", o.safety_margin_m);
  non_negative("field_inflation", o.field_inflation);
  non_negative("merge_gap_fraction", o.merge_gap_fraction);
  if (o.max_repairs < 0 || o.max_repairs > 5) bad("max_repairs", o.max_repairs, "0 .. 5");
  positive("capture_radius_m", o.capture_radius_m);
  if (!(std::isfinite(o.max_length_factor) && o.max_length_factor >= 1.0)) {
    bad("max_length_factor", o.max_length_factor, "a finite value >= 1");
  }
  if (!(o.max_turn_rad > 0.0 && o.max_turn_rad < std::numbers::pi)) bad("max_turn_rad", o.max_turn_rad, "in (0, pi)");
  if (o.max_halvings < 0 || o.max_halvings > 20) bad("max_halvings", o.max_halvings, "0 .. 20");
  non_negative("curvature_weight", o.curvature_weight);
  non_negative("clearance_weight", o.clearance_weight);
  non_negative("desired_clearance_m", o.desired_clearance_m);
  non_negative("flyable_tolerance", o.flyable_tolerance);
  positive("waypoint_tolerance_m", o.waypoint_tolerance_m);
  if (o.max_waypoints < 2) bad("max_waypoints", static_cast<double>(o.max_waypoints), ">= 2");
  non_negative("waypoint_time_slack_s", o.waypoint_time_slack_s);
  non_negative("virtual_obstacle_gap", o.virtual_obstacle_gap);
  non_negative("moving_time_quantum_s", o.moving_time_quantum_s);
  if (o.pursuit_refinements < 0 || o.pursuit_refinements > 10) {
    bad("pursuit_refinements", o.pursuit_refinements, "0 .. 10");
  }
  positive("max_time_to_go_s", o.max_time_to_go_s);
}

const char* to_string(OptionStatus status) {
  switch (status) {
    case OptionStatus::kAccepted: return "accepted";
    case OptionStatus::kEntersObstacle: return "enters an obstacle";
    case OptionStatus::kNoSink: return "does not reach the sink";
    case OptionStatus::kStagnation: return "stagnates";
  }
  return "?";
}

const char* to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk: return "ok";
    case PlanStatus::kNoPath: return "no path";
    case PlanStatus::kInvalidInput: return "invalid input";
  }
  return "?";
}

Planner::Planner(PlannerOptions options) : options_(std::move(options)) { validate(options_); }

PlanResult Planner::plan(const UavState& uav, const Goal& goal, std::span<const Obstacle> obstacles,
                         double t_now_s) {
  PlanResult r;
  r.t_plan_s = t_now_s;
  r.altitude_m = uav.altitude_m;
  auto invalid = [&](const std::string& why) {
    r.status = PlanStatus::kInvalidInput;
    r.reason = why;
    return r;
  };
  if (!std::isfinite(t_now_s)) return invalid("t_now is not finite");
  if (!finite(uav.position_ne_m) || !std::isfinite(uav.heading_rad) ||
      !std::isfinite(uav.altitude_m)) {
    return invalid("the UAV state is not finite");
  }
  if (!(std::isfinite(uav.speed_mps) && uav.speed_mps > 0.0)) {
    return invalid("the UAV speed is not > 0 (" + std::to_string(uav.speed_mps) + " m/s)");
  }
  if (!finite(goal.position_ne_m) || !finite(goal.velocity_ne_mps) || !std::isfinite(goal.t_ref_s)) {
    return invalid("the goal is not finite");
  }
  for (const Obstacle& o : obstacles) {
    if (!finite(o.center_ne_m) || !finite(o.velocity_ne_mps) || !std::isfinite(o.t_ref_s) ||
        !(std::isfinite(o.radius_m) && o.radius_m >= 0.0)) {
      return invalid("obstacle " + std::to_string(o.id) + " is not finite or has a negative radius");
    }
  }
  const double margin = options_.safety_margin_m;
  // The UAV must be outside every guard circle now (no returned path may start inside one).
  for (const Obstacle& o : obstacles) {
    const double d = (uav.position_ne_m - o.center_at(t_now_s)).norm();
    if (d < o.radius_m + margin) {
      std::ostringstream s;
      s << "the UAV is inside obstacle " << o.id << "'s guard circle (" << d << " m from its centre, "
        << "guard radius " << o.radius_m + margin << " m)";
      r.status = PlanStatus::kNoPath;
      r.reason = s.str();
      return r;
    }
  }

  // The sink (step 1).
  Vec2 sink = goal.position_ne_m;
  Vec2 target_now = Vec2::Zero();
  const bool pursuit = goal.kind == GoalKind::kTarget;
  if (pursuit) {
    target_now = goal.position_ne_m + goal.velocity_ne_mps * (t_now_s - goal.t_ref_s);
    const Intercept ic = predict_intercept(uav.position_ne_m, uav.speed_mps, target_now,
                                           goal.velocity_ne_mps, options_.max_time_to_go_s);
    sink = ic.point_ne_m;
    r.time_to_go_s = ic.time_to_go_s;
    r.intercept_solved = ic.solved;
  }

  for (int refinement = 0;; ++refinement) {
    r.sink_ne_m = sink;
    // A sink inside a fixed obstacle's guard circle cannot be reached by an accepted path.
    for (const Obstacle& o : obstacles) {
      if (o.moving()) continue;
      const double d = (sink - o.center_ne_m).norm();
      if (d < o.radius_m + margin) {
        std::ostringstream s;
        s << "the goal" << (pursuit ? " (the target's predicted position)" : "")
          << " is inside obstacle " << o.id << "'s guard circle (" << d << " m from its centre)";
        r.status = PlanStatus::kNoPath;
        r.reason = s.str();
        r.options.clear();
        r.best = -1;
        return r;
      }
    }
    FieldCircle virtual_circle;
    const FieldCircle* vc = nullptr;
    r.has_virtual_obstacle = false;
    if (pursuit && options_.pursuit_virtual_obstacle &&
        (sink - uav.position_ne_m).norm() > options_.capture_radius_m) {
      virtual_circle = turn_radius_obstacle(uav.position_ne_m, uav.heading_rad, sink,
                                            options_.min_turn_radius_m,
                                            options_.virtual_obstacle_gap * options_.min_turn_radius_m);
      // Only when the sink is outside it (else its images would lie in the flow).
      if ((sink - virtual_circle.center_ne_m).norm() > virtual_circle.radius_m) {
        vc = &virtual_circle;
        r.has_virtual_obstacle = true;
        r.virtual_obstacle = virtual_circle;
      }
    }
    for (int repair = 0; repair <= options_.max_repairs; ++repair) {
      plan_round(uav, sink, obstacles, t_now_s, vc, repair, r);
      r.repairs = repair;
      if (r.accepted > 0 || r.rejected_obstacle == 0) break;
    }
    if (!pursuit || r.best < 0 || refinement >= options_.pursuit_refinements) break;
    // Pursuit: the rendezvous is when the best path ends; predict the target there and re-plan.
    const double duration = r.options[static_cast<std::size_t>(r.best)].t_s.back() - t_now_s;
    if (std::fabs(duration - r.time_to_go_s) < options_.output_dt_s) break;
    r.time_to_go_s = std::min(duration, options_.max_time_to_go_s);
    sink = target_now + goal.velocity_ne_mps * r.time_to_go_s;
  }

  if (r.best < 0) {
    std::ostringstream s;
    s << "no acceptable option: " << r.options.size() << " options, " << r.rejected_obstacle
      << " entered an obstacle";
    if (r.rejected_obstacle > 0) {
      for (const PathOption& o : r.options) {
        if (o.status == OptionStatus::kEntersObstacle) {
          s << " (first: obstacle " << o.obstacle_id << " at t = " << o.violation_t_s << " s)";
          break;
        }
      }
    }
    s << ", " << r.rejected_no_sink << " did not reach the sink, " << r.rejected_stagnation
      << " stagnated";
    if (options_.require_flyable && r.accepted > 0) s << ", " << r.accepted << " accepted but none flyable";
    s << "; repair rounds: " << r.repairs;
    r.status = PlanStatus::kNoPath;
    r.reason = s.str();
    return r;
  }

  // The guarantee, checked once more on exactly what is returned, independently of how it was
  // built (a failure here would be a bug: no path rather than a bad one).
  const Intrusion final_check = check_path(fine_points_, fine_t_, obstacles, margin);
  if (!final_check.clear) {
    r.status = PlanStatus::kNoPath;
    r.reason = "internal: the best option failed the final guard check (not returned)";
    r.best = -1;
    return r;
  }
  // Trajectory: every output sample, heading by central differences, signed discrete curvature.
  const std::size_t n = fine_points_.size();
  r.trajectory.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    TrajectoryPoint& tp = r.trajectory[k];
    tp.t_s = fine_t_[k];
    tp.position_ne_m = fine_points_[k];
    tp.speed_mps = uav.speed_mps;
    Vec2 d;
    if (n == 1) {
      d = Vec2(std::cos(uav.heading_rad), std::sin(uav.heading_rad));
    } else if (k == 0) {
      d = fine_points_[1] - fine_points_[0];
    } else if (k + 1 == n) {
      d = fine_points_[k] - fine_points_[k - 1];
    } else {
      d = fine_points_[k + 1] - fine_points_[k - 1];
    }
    tp.heading_rad = d.squaredNorm() > 0.0 ? heading_of(d) : uav.heading_rad;
    if (k > 0 && k + 1 < n) {
      const Vec2 a = fine_points_[k] - fine_points_[k - 1];
      const Vec2 b = fine_points_[k + 1] - fine_points_[k];
      const double l = 0.5 * (a.norm() + b.norm());
      tp.curvature_1pm = l > 0.0 ? turn_angle(a, b) / l : 0.0;
    }
  }
  r.waypoints = decimate_to_waypoints(r.trajectory, obstacles, margin, options_.waypoint_tolerance_m,
                                      options_.waypoint_time_slack_s);
  if (r.waypoints.size() > options_.max_waypoints) {
    r.waypoints.resize(options_.max_waypoints);
    r.waypoints_truncated = true;
  }
  r.status = PlanStatus::kOk;
  r.reason.clear();
  return r;
}

namespace {

/// A lead-in's geometry: straight_m along the heading, then arc_m at signed curvature kappa.
/// prepare() caches the start's trigonometry: at() costs one sincos.
struct LeadInGeometry {
  Vec2 start = Vec2::Zero();
  double chi = 0.0;
  double straight_m = 0.0;
  double kappa = 0.0;
  double arc_m = 0.0;
  // prepare():
  double sin0 = 0.0;
  double cos0 = 1.0;
  Vec2 arc0 = Vec2::Zero();  // where the arc starts

  void prepare() {
    sin0 = std::sin(chi);
    cos0 = std::cos(chi);
    arc0 = start + straight_m * Vec2(cos0, sin0);
  }
  double length() const { return straight_m + arc_m; }
  /// Point, heading and unit tangent at arc length s.
  void at(double s, Vec2& q, double& chi_s, Vec2& tangent) const {
    if (s <= straight_m || kappa == 0.0) {
      q = start + s * Vec2(cos0, sin0);
      chi_s = chi;
      tangent = Vec2(cos0, sin0);
      return;
    }
    chi_s = chi + kappa * (s - straight_m);
    const double sn = std::sin(chi_s);
    const double cs = std::cos(chi_s);
    // d/ds (sin chi_s - sin chi, cos chi - cos chi_s) / kappa = (cos chi_s, sin chi_s).
    q = arc0 + Vec2(sn - sin0, cos0 - cs) / kappa;
    tangent = Vec2(cs, sn);
  }
  void at(double s, Vec2& q, double& chi_s) const {
    Vec2 t;
    at(s, q, chi_s, t);
  }
};

/// Samples s = step, 2 step, ... < length, then length (appends; the start is not repeated).
template <class Emit>
bool sample_lead_in(const LeadInGeometry& g, double step, Emit&& emit) {
  const double len = g.length();
  if (!(len > 0.0)) return true;
  Vec2 q;
  double chi;
  for (double s = step; s < len - 1e-9; s += step) {
    g.at(s, q, chi);
    if (!emit(q, chi, s)) return false;
  }
  g.at(len, q, chi);
  return emit(q, chi, len);
}

}  // namespace

void Planner::plan_round(const UavState& uav, const Vec2& sink, std::span<const Obstacle> obstacles,
                         double t_now_s, const FieldCircle* virtual_circle, int repair,
                         PlanResult& r) {
  const PlannerOptions& o = options_;
  const double V = uav.speed_mps;
  const double h_out = V * o.output_dt_s;  // output sample spacing
  const double H = std::max(o.integration_step_m, h_out);
  const double margin = o.safety_margin_m;
  const double rmin = o.min_turn_radius_m;
  const Vec2 start = uav.position_ne_m;

  // Step 2: field circles. Inflate; clamp to 95 % of the UAV's and the sink's distance (a circle
  // around either would put an image in the flow or the start inside the field; a start on the
  // circle would run along it into the rear stagnation point); merge overlaps.
  // Repair round r: inflation x 2^r, plus 0.1 r (so that a zero inflation grows too).
  const double inflation = o.field_inflation * std::pow(2.0, repair) + 0.1 * repair;
  circles_.clear();
  for (const Obstacle& ob : obstacles) {
    const Vec2 c0 = ob.center_at(t_now_s);
    const double guard = ob.radius_m + margin;
    const double limit = 0.95 * std::min((start - c0).norm(), (sink - c0).norm());
    const double rf = std::min(guard * (1.0 + inflation), limit);
    if (!(rf > 0.0)) continue;
    MovingCircle mc;
    mc.center_ne_m = c0;
    mc.velocity_ne_mps = ob.velocity_ne_mps;
    mc.radius_m = rf;
    mc.t_ref_s = t_now_s;
    circles_.push_back(mc);
  }
  if (o.merge_overlapping) {
    bool merged = true;
    while (merged) {
      merged = false;
      for (std::size_t i = 0; i < circles_.size() && !merged; ++i) {
        for (std::size_t j = i + 1; j < circles_.size() && !merged; ++j) {
          const MovingCircle& a = circles_[i];
          const MovingCircle& b = circles_[j];
          if (a.velocity_ne_mps != b.velocity_ne_mps) continue;  // fixed, or moving together
          const Vec2 ab = b.center_ne_m - a.center_ne_m;
          const double d = ab.norm();
          if (d >= a.radius_m + b.radius_m + o.merge_gap_fraction * std::min(a.radius_m, b.radius_m)) {
            continue;
          }
          MovingCircle m = a;
          if (d + b.radius_m <= a.radius_m) {
            m = a;
          } else if (d + a.radius_m <= b.radius_m) {
            m = b;
          } else {
            m.radius_m = 0.5 * (d + a.radius_m + b.radius_m);
            m.center_ne_m = a.center_ne_m + (m.radius_m - a.radius_m) / d * ab;
          }
          // Not when the enclosing circle would swallow the UAV or the sink.
          if ((start - m.center_ne_m).norm() <= m.radius_m ||
              (sink - m.center_ne_m).norm() <= m.radius_m) {
            continue;
          }
          circles_[i] = m;
          circles_.erase(circles_.begin() + static_cast<std::ptrdiff_t>(j));
          merged = true;
        }
      }
    }
  }
  r.field_circles.clear();
  for (const MovingCircle& c : circles_) r.field_circles.push_back({c.center_ne_m, c.radius_m});
  const std::size_t real_circles = circles_.size();

  ImageOptions images = o.images;
  images.levels = std::min(12, images.levels + repair);
  StreamlineOptions so;
  so.step_m = H;
  so.capture_radius_m = std::max(o.capture_radius_m, h_out);
  so.max_length_m = o.max_length_factor * (sink - start).norm() + 2.0 * std::numbers::pi * rmin;
  so.max_turn_rad = o.max_turn_rad;
  so.max_step_m = o.integration_max_step_m;
  so.max_halvings = o.max_halvings;
  const double direct = std::max((sink - start).norm(), 1e-9);

  r.options.clear();
  r.best = -1;
  r.accepted = r.rejected_obstacle = r.rejected_no_sink = r.rejected_stagnation = 0;

  auto count = [&r](const PathOption& opt) {
    switch (opt.status) {
      case OptionStatus::kAccepted: ++r.accepted; break;
      case OptionStatus::kEntersObstacle: ++r.rejected_obstacle; break;
      case OptionStatus::kNoSink: ++r.rejected_no_sink; break;
      case OptionStatus::kStagnation: ++r.rejected_stagnation; break;
    }
  };
  // Without any circle the field is the sink's alone, whatever the circulation (the planner's
  // vortex sits at a circle's centre, README.md "C is a pure scale"): the options of the first
  // circulation are those of every other one, copied instead of integrated again.
  bool have_circle_free = false;
  std::size_t circle_free_begin = 0, circle_free_end = 0;
  for (double gamma : o.circulation_ratios) {
    for (int with_virtual = 0; with_virtual <= (virtual_circle != nullptr ? 1 : 0); ++with_virtual) {
      // The field of this circulation, with (eq. 36) or without the virtual circle.
      circles_.resize(real_circles);
      if (with_virtual) {
        MovingCircle vcm;
        vcm.center_ne_m = virtual_circle->center_ne_m;
        vcm.radius_m = virtual_circle->radius_m;
        vcm.t_ref_s = t_now_s;
        circles_.push_back(vcm);
      }
      if (circles_.empty() && have_circle_free) {
        r.options.reserve(r.options.size() + (circle_free_end - circle_free_begin));
        for (std::size_t i = circle_free_begin; i < circle_free_end; ++i) {
          r.options.push_back(r.options[i]);
          r.options.back().circulation_ratio = gamma;
          count(r.options.back());
        }
        continue;
      }
      const std::size_t round_begin = r.options.size();
      field_.reset(sink, o.strength_c, gamma, circles_, images, o.moving_time_quantum_s);

      for (const LeadIn& lead : o.lead_ins) {
        // Eq. (36)'s circle goes with the options that start at the UAV (the paper's pursuit);
        // the others turn flyably by their lead-in.
        const bool none = lead.kind == LeadIn::Kind::kNone;
        if (virtual_circle != nullptr && none != (with_virtual == 1)) continue;

        // Lead-in (step 3).
        LeadInGeometry geo;
        geo.start = start;
        geo.chi = uav.heading_rad;
        if (lead.kind != LeadIn::Kind::kNone) geo.straight_m = lead.straight_m;
        const double rho = lead.radius_factor * rmin;
        const double sign = lead.turn_rad > 0.0 ? 1.0 : -1.0;
        geo.prepare();
        if (lead.kind == LeadIn::Kind::kArc) {
          geo.kappa = sign / rho;
          geo.arc_m = std::fabs(lead.turn_rad) * rho;
        } else if (lead.kind == LeadIn::Kind::kTangent) {
          // First turn theta in (0, |turn_rad|] at which the arc's heading equals the stream
          // direction at the arc's point (at that point's time): with g = chi(theta) - stream
          // heading, sin g = d x t and cos g = d . t (t the arc's unit tangent, d the stream's),
          // so a root is a sign change of d x t where d . t > 0 (no atan2 in the search);
          // sampled every 5 deg, refined by the Illinois method.
          geo.kappa = sign / rho;
          auto g = [&](double theta, bool& okg, double& cosg) {
            Vec2 q;
            Vec2 t;
            double chi;
            geo.at(geo.straight_m + theta * rho, q, chi, t);
            Vec2 d;
            okg = stream_direction(field_.at(t_now_s + (geo.straight_m + theta * rho) / V), q, d);
            if (!okg) return 0.0;
            cosg = d.dot(t);
            return cross(d, t);  // sin g
          };
          const double range = std::fabs(lead.turn_rad);
          const double dth = std::min(5.0 * std::numbers::pi / 180.0, range);
          bool okg = true;
          double c0 = 1.0;
          double th0 = 0.0;
          double g0 = g(0.0, okg, c0);
          double found = -1.0;
          double closest = 0.0;  // fallback: the sampled turn closest to tangent (max cos g)
          double closest_c = okg ? c0 : -kInf;
          for (double th1 = dth; okg && th1 <= range + 1e-12; th1 += dth) {
            double c1 = 1.0;
            const double g1 = g(th1, okg, c1);
            if (!okg) break;
            if (c1 > closest_c) {
              closest_c = c1;
              closest = th1;
            }
            if ((g0 <= 0.0) != (g1 <= 0.0) && c0 > 0.0 && c1 > 0.0) {
              // Illinois (regula falsi with halving of the stale end): a few evaluations to
              // 1e-7 rad, where bisection needs ~24.
              double lo = th0, glo = g0, hi = th1, ghi = g1;
              int side = 0;
              double x = 0.5 * (lo + hi);
              for (int it = 0; it < 30 && okg && hi - lo > 1e-7; ++it) {
                x = (glo != ghi) ? (lo * ghi - hi * glo) / (ghi - glo) : 0.5 * (lo + hi);
                if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
                double cx = 1.0;
                const double gx = g(x, okg, cx);
                if (gx == 0.0) break;
                if ((gx < 0.0) == (glo < 0.0)) {
                  lo = x;
                  glo = gx;
                  if (side == -1) ghi *= 0.5;
                  side = -1;
                } else {
                  hi = x;
                  ghi = gx;
                  if (side == 1) glo *= 0.5;
                  side = 1;
                }
              }
              found = x;
              break;
            }
            th0 = th1;
            g0 = g1;
            c0 = c1;
          }
          // No sign change in range (e.g. already tangent at theta = 0 turning the other way):
          // the closest sampled turn; its junction jump is scored like any other.
          if (found < 0.0) found = closest;
          geo.arc_m = found * rho;
        }

        r.options.emplace_back();
        PathOption& opt = r.options.back();
        opt.lead_in = lead;
        opt.circulation_ratio = gamma;
        opt.virtual_obstacle = with_virtual == 1;
        opt.lead_in_m = geo.length();
        opt.lead_in_curvature_1pm = geo.arc_m > 0.0 ? geo.kappa : 0.0;
        opt.points.push_back(start);
        opt.directions.emplace_back(std::cos(uav.heading_rad), std::sin(uav.heading_rad));
        opt.t_s.push_back(t_now_s);

        GuardState guard{obstacles, margin, Intrusion{}, 0};
        const bool lead_clear = sample_lead_in(geo, H, [&](const Vec2& q, double chi, double s) {
          const double tq = t_now_s + s / V;
          const bool ok = guard(opt.points.back(), opt.t_s.back(), q, tq);
          opt.points.push_back(q);
          opt.directions.emplace_back(std::cos(chi), std::sin(chi));
          opt.t_s.push_back(tq);
          return ok;
        });
        opt.lead_in_points = opt.points.size();
        bool blocked = !lead_clear;
        if (!blocked) {
          integrate_streamline(field_, opt.points.back(), opt.t_s.back(), V, so, guard, streamline_);
          const std::size_t m = streamline_.points.size();
          for (std::size_t k = 1; k < m; ++k) {
            opt.points.push_back(streamline_.points[k]);
            opt.directions.push_back(streamline_.directions[k]);
            opt.t_s.push_back(streamline_.t_at(k));
          }
          // The junction's tangent is the streamline's (for resampling); the arc's heading there
          // enters the curvature measure below as `incoming`.
          if (m > 0) opt.directions[opt.lead_in_points - 1] = streamline_.directions[0];
          switch (streamline_.end) {
            case StreamlineEnd::kAborted: blocked = true; break;
            case StreamlineEnd::kMaxLength: opt.status = OptionStatus::kNoSink; break;
            case StreamlineEnd::kReachedSink: opt.status = OptionStatus::kAccepted; break;
            default: opt.status = OptionStatus::kStagnation; break;
          }
        }
        if (blocked) {
          opt.status = OptionStatus::kEntersObstacle;
          const Intrusion& in = guard.intrusion;
          opt.obstacle_id = obstacles[static_cast<std::size_t>(in.obstacle)].id;
          // Segments are counted from the UAV: segment k starts at points[k] (a lead-in keeps its
          // offending segment, the integrator does not append it).
          opt.violation_t_s = opt.t_s[std::min(in.segment, opt.t_s.size() - 1)];
        }
        opt.min_clearance_m = guard.intrusion.clearance_m;

        // Score (step 5): length, curvature, clearance. Heading jumps (at the UAV without a
        // lead-in, at the junction after a fixed arc) count over one output sample spacing.
        double len = 0.0;
        for (std::size_t k = 0; k + 1 < opt.points.size(); ++k) {
          len += (opt.points[k + 1] - opt.points[k]).norm();
        }
        double kmax = std::fabs(opt.lead_in_curvature_1pm);
        const std::size_t j = opt.lead_in_points - 1;  // the junction (0 without a lead-in)
        Vec2 incoming;
        double chi_in;
        geo.at(geo.length(), incoming, chi_in);
        if (opt.points.size() > j + 1) {
          kmax = std::max(kmax, std::fabs(turn_angle(Vec2(std::cos(chi_in), std::sin(chi_in)),
                                                     opt.directions[j])) / h_out);
          // From the junction's tangent: the first chord deviates from it by kappa l / 2.
          const double l1 = (opt.points[j + 1] - opt.points[j]).norm();
          kmax = std::max(kmax, max_discrete_curvature(
                                    std::span<const Vec2>(opt.points).subspan(j),
                                    heading_of(opt.directions[j]), std::max(0.5 * l1, 1e-9)));
        }
        opt.length_m = len;
        opt.max_curvature_1pm = kmax;
        opt.flyable = kmax * rmin <= 1.0 + o.flyable_tolerance;
        const double clearance_term =
            (o.desired_clearance_m > 0.0 && std::isfinite(opt.min_clearance_m))
                ? std::max(0.0, 1.0 - opt.min_clearance_m / o.desired_clearance_m)
                : 0.0;
        opt.cost = len / direct + o.curvature_weight * std::max(0.0, kmax * rmin - 1.0) +
                   o.clearance_weight * clearance_term;
        count(opt);
      }
      if (circles_.empty()) {
        have_circle_free = true;
        circle_free_begin = round_begin;
        circle_free_end = r.options.size();
      }
    }
  }
  circles_.resize(real_circles);
  select_best(uav, obstacles, r);
}

namespace {

/// The sign of an option's first turn: the first tangent more than `angle` off the UAV's
/// heading (+1 right, -1 left); 0 when it never turns that far.
int first_turn_sign(const PathOption& opt, double heading_rad, double angle) {
  for (const Vec2& d : opt.directions) {
    const double off = std::remainder(std::atan2(d.y(), d.x()) - heading_rad, 2.0 * std::numbers::pi);
    if (std::abs(off) > angle) return off > 0.0 ? 1 : -1;
  }
  return 0;
}

}  // namespace

void Planner::select_best(const UavState& uav, std::span<const Obstacle> obstacles, PlanResult& r) {
  const PlannerOptions& o = options_;
  const double V = uav.speed_mps;
  const double h_out = V * o.output_dt_s;
  std::vector<int> order;
  std::vector<double> ranked(r.options.size(), 0.0);
  for (std::size_t i = 0; i < r.options.size(); ++i) {
    const PathOption& opt = r.options[i];
    if (opt.status != OptionStatus::kAccepted) continue;
    if (o.require_flyable && !opt.flyable) continue;
    order.push_back(static_cast<int>(i));
    // The hysteresis ranks the options; each option's own cost is left as scored.
    const int sign = first_turn_sign(opt, uav.heading_rad, o.turn_sign_angle_rad);
    ranked[i] = opt.cost + (last_turn_sign_ != 0 && sign == -last_turn_sign_ ? o.turn_hysteresis : 0.0);
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return ranked[static_cast<std::size_t>(a)] < ranked[static_cast<std::size_t>(b)];
  });
  r.best = -1;
  for (int idx : order) {
    PathOption& opt = r.options[static_cast<std::size_t>(idx)];
    // The output: the lead-in at the output spacing (exact arc points), then the streamline's
    // nodes resampled by Hermite interpolation so that samples fall on t_now + k dt.
    fine_points_.clear();
    fine_t_.clear();
    fine_points_.push_back(opt.points[0]);
    fine_t_.push_back(opt.t_s[0]);
    const double t0 = opt.t_s[0];
    LeadInGeometry geo;
    geo.start = opt.points[0];
    geo.chi = uav.heading_rad;
    geo.straight_m = opt.lead_in.kind == LeadIn::Kind::kNone ? 0.0 : opt.lead_in.straight_m;
    geo.kappa = opt.lead_in_curvature_1pm;
    geo.arc_m = opt.lead_in_m - geo.straight_m;
    geo.prepare();
    sample_lead_in(geo, h_out, [&](const Vec2& q, double, double s) {
      fine_points_.push_back(q);
      fine_t_.push_back(t0 + s / V);
      return true;
    });
    const std::size_t j = opt.lead_in_points - 1;
    resample_line_.points.assign(opt.points.begin() + static_cast<std::ptrdiff_t>(j), opt.points.end());
    resample_line_.directions.assign(opt.directions.begin() + static_cast<std::ptrdiff_t>(j),
                                     opt.directions.end());
    resample_line_.s_m.clear();
    for (std::size_t k = j; k < opt.t_s.size(); ++k) {
      resample_line_.s_m.push_back((opt.t_s[k] - opt.t_s[j]) * V);
    }
    resample_line_.t0_s = opt.t_s[j];
    resample_line_.speed_mps = V;
    resample_line_.end = StreamlineEnd::kReachedSink;
    const double rem = opt.lead_in_m - std::floor(opt.lead_in_m / h_out + 1e-9) * h_out;
    const double first = rem > 1e-9 ? h_out - rem : h_out;
    resample_streamline(resample_line_, first, h_out, fine_points_, fine_t_);

    const Intrusion in = check_path(fine_points_, fine_t_, obstacles, o.safety_margin_m);
    if (!in.clear) {
      // The resampled curve bulged into a guard circle between the option's nodes.
      opt.status = OptionStatus::kEntersObstacle;
      opt.rejected_when_resampled = true;
      opt.obstacle_id = obstacles[static_cast<std::size_t>(in.obstacle)].id;
      opt.violation_t_s = fine_t_[in.segment];
      --r.accepted;
      ++r.rejected_obstacle;
      continue;
    }
    // The returned trajectory's own metrics.
    opt.min_clearance_m = in.clearance_m;
    double len = 0.0;
    for (std::size_t k = 0; k + 1 < fine_points_.size(); ++k) {
      len += (fine_points_[k + 1] - fine_points_[k]).norm();
    }
    opt.length_m = len;
    opt.max_curvature_1pm = max_discrete_curvature(fine_points_, uav.heading_rad, h_out);
    opt.flyable = opt.max_curvature_1pm * o.min_turn_radius_m <= 1.0 + o.flyable_tolerance;
    r.best = idx;
    if (const int sign = first_turn_sign(opt, uav.heading_rad, o.turn_sign_angle_rad); sign != 0) {
      last_turn_sign_ = sign;
    }
    return;
  }
}

namespace {

/// Decides the tolerance test of a leg a-b (every sample between within tol of the segment) for
/// most b in O(1) instead of O(b - a), so that the greedy decimation is linear on a straight
/// trajectory instead of quadratic. The samples are added one by one; for each sample q at
/// distance r > t from a, the directions of b for which q lies within t of the line a-b form a
/// wedge of half-angle asin(t / r) around the direction of q (a sleeve, as in the cone
/// intersection method of polyline simplification). Two such intersections are kept, for
/// t = tol (1 - eps) and t = tol (1 + eps):
///  - b's direction inside the inner one (and no sample farther from a than b) proves every
///    sample within tol of the segment: the projection falls inside it, the distance to the
///    line is at most r sin(asin(t / r));
///  - outside the outer one proves a sample farther than tol from the segment;
///  - anything else (within eps of a wedge's edge, a non-finite sample, coordinates so large
///    that eps is not safely above their rounding) is left to the exact test.
/// eps is far above the rounding error of the angles and distances, so a decision taken here
/// is the one the exact test takes: the way points are the same, bit for bit.
class LegSleeve {
 public:
  LegSleeve(const Vec2& a, double tol)
      : a_(a), inner_(tol * (1.0 - kEps)), outer_(tol * (1.0 + kEps)), tol_(tol) {}

  void add(const Vec2& q) {
    const Vec2 d = q - a_;
    const double r = d.norm();
    if (!std::isfinite(r)) {
      unsure_ = true;
      return;
    }
    max_r_ = std::max(max_r_, r);
    inner_.add(d, r);
    outer_.add(d, r);
  }

  /// +1: every sample added is within tol of the segment a-b; -1: one is not; 0: undecided.
  int decide(const Vec2& b) const {
    if (unsure_ || !(tol_ > 0.0) || !std::isfinite(tol_)) return 0;
    const Vec2 d = b - a_;
    const double len = d.norm();
    if (!std::isfinite(len)) return 0;
    // The rounding of the differences, angles and distances (a few ulp of the coordinates'
    // magnitude) must stay far below the margin tol * eps.
    const double magnitude = 1.0 + a_.cwiseAbs().maxCoeff() + std::max(max_r_, len);
    if (!(magnitude * 1e4 * std::numeric_limits<double>::epsilon() < tol_ * kEps)) return 0;
    if (outer_.any && !outer_.contains(d)) return -1;
    if (!inner_.any) return 1;  // every sample within tol (1 - eps) of a
    if (max_r_ <= len && inner_.contains(d)) return 1;
    return 0;
  }

 private:
  static constexpr double kEps = 1e-7;

  struct Wedge {
    explicit Wedge(double tol) : t(tol) {}
    double t;
    bool any = false;  // a sample farther than t from a was added
    Vec2 ref = Vec2::Zero();  // unit direction of the first such sample; angles relative to it
    double lo = 0.0, hi = 0.0;

    double angle_of(const Vec2& d) const {
      return std::atan2(ref.x() * d.y() - ref.y() * d.x(), ref.dot(d));
    }
    void add(const Vec2& d, double r) {
      if (r <= t) return;  // within t of a: every segment from a passes it
      const double w = std::asin(t / r);
      if (!any) {
        any = true;
        ref = d / r;
        lo = -w;
        hi = w;
        return;
      }
      // Every wedge has a half-angle below pi/2 and the first one is centred at 0, so inside
      // (-pi/2, pi/2) these intervals of the line are the wedges on the circle.
      const double phi = angle_of(d);
      lo = std::max(lo, phi - w);
      hi = std::min(hi, phi + w);
    }
    bool contains(const Vec2& d) const {
      const double theta = angle_of(d);
      return lo <= theta && theta <= hi;
    }
  };

  Vec2 a_;
  Wedge inner_, outer_;
  double tol_;
  bool unsure_ = false;
  double max_r_ = 0.0;
};

}  // namespace

std::vector<Waypoint> decimate_to_waypoints(std::span<const TrajectoryPoint> tr,
                                            std::span<const Obstacle> obstacles, double margin_m,
                                            double tolerance_m, double time_slack_s) {
  std::vector<Waypoint> out;
  if (tr.empty()) return out;
  auto wp = [&](std::size_t k) {
    return Waypoint{tr[k].position_ne_m, tr[k].t_s, tr[k].speed_mps};
  };
  auto within_tolerance = [&](std::size_t a, std::size_t b) {
    const Vec2& pa = tr[a].position_ne_m;
    const Vec2& pb = tr[b].position_ne_m;
    for (std::size_t k = a + 1; k < b; ++k) {
      if (detail::point_segment_distance(tr[k].position_ne_m, pa, pb) > tolerance_m) return false;
    }
    return true;
  };
  auto clears_obstacles = [&](std::size_t a, std::size_t b) {
    const Vec2& pa = tr[a].position_ne_m;
    const Vec2& pb = tr[b].position_ne_m;
    for (const Obstacle& o : obstacles) {
      const Vec2 c0 = o.center_at(tr[a].t_s - (o.moving() ? time_slack_s : 0.0));
      const Vec2 c1 = o.center_at(tr[b].t_s + (o.moving() ? time_slack_s : 0.0));
      if (!(segment_segment_distance(pa, pb, c0, c1) >= o.radius_m + margin_m)) return false;
    }
    return true;
  };
  out.push_back(wp(0));
  std::size_t a = 0;
  while (a + 1 < tr.size()) {
    std::size_t best = a + 1;  // one segment: covered by the trajectory's own guard
    LegSleeve sleeve(tr[a].position_ne_m, tolerance_m);
    for (std::size_t b = a + 2; b < tr.size(); ++b) {
      sleeve.add(tr[b - 1].position_ne_m);
      const int decided = sleeve.decide(tr[b].position_ne_m);
      const bool close = decided > 0 || (decided == 0 && within_tolerance(a, b));
      if (!close || !clears_obstacles(a, b)) break;
      best = b;
    }
    out.push_back(wp(best));
    a = best;
  }
  return out;
}

}  // namespace ocp::spp
