// The NMPC controller's cycle (controller.hpp).
#include "controller.hpp"

#include "sim/aircraft/trim.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace ocp::nmpc {

namespace {

constexpr double kGravity = 9.80665;

double wrap_pi(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

}  // namespace

NmpcOptions solver_options(const ControllerParams& p) {
  using namespace aircraft;
  NmpcOptions o;
  o.horizon = p.horizon;
  o.q = Vec::Zero(kNumStates);
  o.q(kX) = o.q(kY) = p.q_position;
  o.q(kH) = p.q_altitude;
  o.q(kV) = p.q_airspeed;
  o.q(kPhi) = o.q(kTheta) = p.q_attitude;
  o.q(kPsi) = p.q_heading;
  o.q(kP) = o.q(kQ) = o.q(kR) = p.q_rates;
  o.q_final = p.terminal_weight * o.q;
  o.r = Vec::Constant(kNumInputs, p.r_surfaces);
  o.r(kThrust) = p.r_thrust;
  o.u_min = Vec(kNumInputs);
  o.u_max = Vec(kNumInputs);
  o.u_min << 0.0, -p.elevator_limit_rad, -p.aileron_limit_rad, -p.rudder_limit_rad, 0.0;
  o.u_max << p.thrust_max_n, p.elevator_limit_rad, p.aileron_limit_rad, p.rudder_limit_rad, 0.0;
  o.du_max = Vec(kNumInputs);
  const double inf = std::numeric_limits<double>::infinity();
  const double surface = std::isfinite(p.surface_rate_radps) ? p.surface_rate_radps * p.step_s : inf;
  o.du_max << (std::isfinite(p.thrust_rate_n_per_s) ? p.thrust_rate_n_per_s * p.step_s : inf), surface, surface, surface, inf;
  o.state_bounds = {{kPhi, -p.bank_max_rad, p.bank_max_rad},
                    {kAlpha, p.alpha_min_rad, p.alpha_max_rad},
                    {kV, p.airspeed_min_mps, p.airspeed_max_mps}};
  o.north_index = kX;
  o.east_index = kY;
  o.contraction = p.contraction;
  o.alpha = p.alpha;
  o.contraction_floor = p.contraction_floor;
  o.input_scale = Vec(kNumInputs);
  o.input_scale << 5.0, 0.1, 0.1, 0.1, 0.1;
  for (const double b : p.move_blocks) o.move_blocks.push_back(static_cast<int>(b));
  o.feasibility_tol = p.feasibility_tol;
  o.max_time_s = p.max_time_s;
  o.max_evaluations = p.max_evaluations;
  o.xtol_rel = p.tolerance;
  o.ftol_rel = p.tolerance;
  return o;
}

namespace {

aircraft::TrimResult trim_for(const aircraft::AircraftParams& params, const ControllerParams& p) {
  aircraft::TrimRequest req;
  req.airspeed_mps = p.airspeed_mps;
  req.altitude_m = std::isfinite(p.altitude_m) ? p.altitude_m : 100.0;
  const aircraft::TrimResult t = aircraft::trim(params, req);
  if (!t.converged()) throw std::invalid_argument("airspeed_mps: the model has no level trim at " + std::to_string(p.airspeed_mps) + " m/s");
  return t;
}

}  // namespace

NmpcController::NmpcController(const ControllerParams& params, aircraft::AircraftParams model_params)
    : p_(params),
      model_(model_params, params.step_s, params.substeps,
             Eigen::Vector3d(params.wind_ned_mps[0], params.wind_ned_mps[1], params.wind_ned_mps[2])),
      solver_(model_, solver_options(params)),
      trim_(trim_for(model_params, params)) {
  // The solver holds inputs with u_min = u_max fixed: the model need not differentiate them.
  std::vector<int> fixed;
  for (int j = 0; j < aircraft::kNumInputs; ++j)
    if (solver_.options().u_min(j) == solver_.options().u_max(j)) fixed.push_back(j);
  model_.set_fixed_inputs(fixed);
}

std::vector<Vec> NmpcController::reference(const aircraft::StateVector<double>& x0, const std::vector<PathSample>& path) const {
  using namespace aircraft;
  const int N = p_.horizon;
  const double h = p_.step_s;
  const Eigen::Vector2d p0(x0(kX), x0(kY));
  // The path as a polyline with its arc length; no usable path: the present course.
  std::vector<Eigen::Vector2d> pts;
  std::vector<double> alt;
  double speed = p_.airspeed_mps;
  for (const PathSample& s : path) {
    const Eigen::Vector2d q = s.position_neu_m.head<2>();
    if (!q.allFinite() || !std::isfinite(s.position_neu_m.z())) continue;
    if (!pts.empty() && (q - pts.back()).norm() < 1e-6) continue;
    pts.push_back(q);
    alt.push_back(s.position_neu_m.z());
  }
  if (pts.size() < 2) {
    pts = {p0, p0 + 1000.0 * Eigen::Vector2d(std::cos(x0(kPsi)), std::sin(x0(kPsi)))};
    alt = {x0(kH), x0(kH)};
  } else {
    // The path's speed where the aircraft is (over ground); the airspeed if it gives none.
    double best = std::numeric_limits<double>::infinity();
    for (const PathSample& s : path)
      if ((s.position_neu_m.head<2>() - p0).norm() < best && s.speed_mps > 1.0) {
        best = (s.position_neu_m.head<2>() - p0).norm();
        speed = s.speed_mps;
      }
  }
  std::vector<double> arc(pts.size(), 0.0);
  for (std::size_t i = 1; i < pts.size(); ++i) arc[i] = arc[i - 1] + (pts[i] - pts[i - 1]).norm();
  // The nearest point on the polyline.
  double s0 = 0.0, nearest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const Eigen::Vector2d d = pts[i + 1] - pts[i];
    const double len2 = d.squaredNorm();
    const double t = std::clamp((p0 - pts[i]).dot(d) / len2, 0.0, 1.0);
    const double dist = (pts[i] + t * d - p0).norm();
    if (dist < nearest) {
      nearest = dist;
      s0 = arc[i] + t * std::sqrt(len2);
    }
  }
  auto at = [&](double s, Eigen::Vector2d* pos, double* up, double* course) {
    std::size_t i = 0;
    while (i + 2 < pts.size() && arc[i + 1] < s) ++i;
    const Eigen::Vector2d d = pts[i + 1] - pts[i];
    const double len = arc[i + 1] - arc[i];
    const double t = (s - arc[i]) / len;  // > 1 beyond the end: along the last segment
    *pos = pts[i] + t * d;
    *up = alt[i] + std::clamp(t, 0.0, 1.0) * (alt[i + 1] - alt[i]);
    *course = std::atan2(d.y(), d.x());
  };
  std::vector<Eigen::Vector2d> pos(static_cast<std::size_t>(N) + 1);
  std::vector<double> up(pos.size()), course(pos.size());
  for (int k = 0; k <= N; ++k) at(s0 + speed * h * k, &pos[static_cast<std::size_t>(k)], &up[static_cast<std::size_t>(k)], &course[static_cast<std::size_t>(k)]);
  // Course and turn rate from the chords between the samples (exact on a circle).
  std::vector<double> chord(static_cast<std::size_t>(N));
  for (int k = 0; k < N; ++k) {
    const Eigen::Vector2d d = pos[static_cast<std::size_t>(k) + 1] - pos[static_cast<std::size_t>(k)];
    chord[static_cast<std::size_t>(k)] = d.norm() > 1e-9 ? std::atan2(d.y(), d.x()) : course[static_cast<std::size_t>(k)];
  }
  std::vector<Vec> ref(pos.size());
  double psi = x0(kPsi);
  for (int k = 0; k <= N; ++k) {
    const auto K = static_cast<std::size_t>(k);
    const std::size_t before = k == 0 ? 0 : K - 1, after = k == N ? K - 1 : K;
    // Over up to four chords: a polyline's corners do not fall evenly between the samples.
    const int lo = std::max(0, k - 2), hi = std::min(N - 1, k + 1);
    const double rate = hi > lo ? wrap_pi(chord[static_cast<std::size_t>(hi)] - chord[static_cast<std::size_t>(lo)]) / (h * (hi - lo)) : 0.0;
    const double chi = chord[before] + 0.5 * wrap_pi(chord[after] - chord[before]);
    Vec x = trim_.state;
    x(kPhi) = std::clamp(std::atan(speed * rate / kGravity), -p_.bank_max_rad, p_.bank_max_rad);
    psi += wrap_pi(chi - psi);  // unwrapped near the aircraft's heading
    x(kPsi) = psi;
    x(kX) = pos[K].x();
    x(kY) = pos[K].y();
    x(kH) = std::isfinite(p_.altitude_m) ? p_.altitude_m : up[K];
    ref[K] = x;
  }
  return ref;
}

bool NmpcController::previous_plan_clears(const std::vector<Obstacle>& obstacles, double t_s) const {
  const int N = p_.horizon;
  const double h = p_.step_s;
  if (!last_feasible_ || !(t_s - last_feasible_t_s_ + h <= N * h)) return false;
  // Its positions from now on against the obstacles of this cycle (one may have appeared).
  const auto from = static_cast<std::size_t>(std::clamp(static_cast<int>(std::floor((t_s - last_feasible_t_s_) / h + 1e-9)), 0, N - 1)) + 1;
  for (const Obstacle& ob : obstacles)
    for (std::size_t k = from; k < last_feasible_->x.size(); ++k)
      if (std::hypot(last_feasible_->x[k](aircraft::kX) - ob.north_m, last_feasible_->x[k](aircraft::kY) - ob.east_m) < ob.radius_m) return false;
  return true;
}

aircraft::InputVector<double> NmpcController::wings_level(const aircraft::StateVector<double>& x) const {
  using namespace aircraft;
  InputVector<double> u = trim_.input;
  const double phi = std::isfinite(x(kPhi)) ? x(kPhi) : 0.0, p = std::isfinite(x(kP)) ? x(kP) : 0.0;
  u(kAileron) = std::clamp(-p_.fallback_roll_kp * phi - p_.fallback_roll_rate_kd_s * p, -p_.aileron_limit_rad, p_.aileron_limit_rad);
  u(kRudder) = 0.0;
  u(kFlap) = 0.0;
  return u;
}

CycleOutput NmpcController::cycle(const CycleInput& in) {
  using namespace aircraft;
  CycleOutput out;
  const int N = p_.horizon;
  const double h = p_.step_s;
  const NmpcOptions& o = solver_.options();
  // The reference, the obstacles enlarged by the set's support and half the span.
  out.no_path = true;  // no usable x0: no reference at all
  out.no_set = in.set_sqrt_shape.rows() != kNumStates || in.set_sqrt_shape.cols() != kNumStates || !in.set_sqrt_shape.allFinite();
  bool x0_ok = in.x0.allFinite();
  Vec x0 = in.x0;
  if (x0_ok && std::isfinite(in.x0_time_s) && in.x0_time_s < in.t_s) {
    const Vec u = in.u_applied && in.u_applied->allFinite() ? Vec(*in.u_applied) : Vec(trim_.input);
    x0 = model_.advance(x0, u, in.t_s - in.x0_time_s);
    x0_ok = x0.allFinite();
  }
  Reference ref;
  std::vector<Obstacle> obstacles;
  if (x0_ok) {
    // The original track while no obstacle is ahead within the horizon's reach.
    const std::vector<PathSample>* path = &in.path;
    std::vector<PathSample> line;
    if (std::isfinite(p_.track_heading_rad)) {
      const Eigen::Vector2d dir(std::cos(p_.track_heading_rad), std::sin(p_.track_heading_rad));
      const double reach = 1.5 * p_.airspeed_mps * h * N;
      bool ahead = false;
      for (const ObstacleCircle& c : in.obstacles) {
        const Eigen::Vector2d rel(c.north_m - x0(kX), c.east_m - x0(kY));
        const double along = rel.dot(dir);
        ahead = ahead || (along > -(c.radius_m + p_.half_span_m + 20.0) && rel.norm() < reach + c.radius_m);
      }
      if (!ahead || in.path.size() < 2) {
        const Eigen::Vector2d o(p_.track_north_m, p_.track_east_m);
        const Eigen::Vector2d p0(x0(kX), x0(kY));
        const Eigen::Vector2d a = o + (p0 - o).dot(dir) * dir;  // the foot of the aircraft on the line
        const double up = std::isfinite(p_.altitude_m) ? p_.altitude_m : x0(kH);
        // Along the line at the ground speed the reference airspeed gives in the model's wind.
        const Eigen::Vector2d w(p_.wind_ned_mps[0], p_.wind_ned_mps[1]);
        const double cross = w.dot(Eigen::Vector2d(-dir.y(), dir.x()));
        const double ground = std::max(5.0, std::sqrt(std::max(0.0, p_.airspeed_mps * p_.airspeed_mps - cross * cross)) + w.dot(dir));
        line = {{in.t_s, Eigen::Vector3d(a.x(), a.y(), up), ground},
                {in.t_s + 100.0, Eigen::Vector3d(a.x() + 2500.0 * dir.x(), a.y() + 2500.0 * dir.y(), up), ground}};
        path = &line;
        out.on_track = true;
      }
    }
    out.no_path = path->size() < 2;
    out.reference_x = reference(x0, *path);
    ref.x = out.reference_x;
    ref.u.assign(static_cast<std::size_t>(N), trim_.input);
    for (const ObstacleCircle& c : in.obstacles) {
      if (!std::isfinite(c.north_m) || !std::isfinite(c.east_m) || !std::isfinite(c.radius_m) || c.radius_m < 0.0) continue;
      double support = 0.0;
      if (!out.no_set) {
        Eigen::Vector2d d(c.north_m - x0(kX), c.east_m - x0(kY));
        d = d.norm() > 1e-9 ? Eigen::Vector2d(d / d.norm()) : Eigen::Vector2d(1.0, 0.0);
        if (in.position_box_half_width_m.allFinite()) {
          support = d.cwiseAbs().dot(in.position_box_half_width_m);  // the box's support along d
        } else {
          // The support of the position ellipse {M w : |w| <= 1}, M the set's position rows, along d.
          support = (in.set_sqrt_shape.row(kX) * d.x() + in.set_sqrt_shape.row(kY) * d.y()).norm();
        }
      }
      const double margin = support + p_.half_span_m + p_.extra_margin_m;
      out.obstacle_margin_m = std::max(out.obstacle_margin_m, margin);
      obstacles.push_back({c.north_m, c.east_m, c.radius_m + margin});
    }
  }
  // The warm start: the last plan at this time (held inputs: the step covering t + k h).
  std::vector<Vec> warm;
  if (last_ && !last_->u.empty()) {
    for (int k = 0; k < N; ++k) {
      const double tau = in.t_s + k * h - last_t_s_;
      const int idx = std::clamp(static_cast<int>(std::floor(tau / h + 1e-9)), 0, N - 1);
      warm.push_back(last_->u[static_cast<std::size_t>(idx)]);
    }
  }
  // The rate bound's u_{-1}: the input in force, or (way points: the flight computer flies)
  // the previous command.
  Vec applied;
  if (in.u_previous && in.u_previous->allFinite()) applied = *in.u_previous;
  else if (in.u_applied && in.u_applied->allFinite()) applied = *in.u_applied;
  Plan plan;
  if (x0_ok) plan = solver_.solve(x0, ref, obstacles, applied, warm);
  if (plan.feasible) {
    // Diagnostics of the plan: contraction ratio, active rows, predicted clearance.
    const Vec c = solver_.constraints(solver_.decision(plan.u), nullptr);
    for (int i = 0; i < c.size(); ++i) out.active_constraints += c(i) > -1e-6 ? 1 : 0;
    const Vec& W = o.contraction_weights;
    const Vec e0 = plan.x.front() - ref.x.front(), eN = plan.x.back() - ref.x.back();
    out.contraction_ratio = std::sqrt(eN.dot(W.cwiseProduct(eN)) / std::max(e0.dot(W.cwiseProduct(e0)), o.contraction_floor * o.contraction_floor));
    for (const Obstacle& ob : obstacles)
      for (std::size_t k = 1; k < plan.x.size(); ++k)
        out.min_clearance_m = std::min(out.min_clearance_m, std::hypot(plan.x[k](kX) - ob.north_m, plan.x[k](kY) - ob.east_m) - ob.radius_m);
    out.command = plan.u.front();
    last_feasible_ = plan;
    last_feasible_t_s_ = in.t_s;
  } else if (previous_plan_clears(obstacles, in.t_s) && x0_ok) {
    const int idx = std::clamp(static_cast<int>(std::floor((in.t_s - last_feasible_t_s_) / h + 1e-9)), 0, N - 1);
    out.command = last_feasible_->u[static_cast<std::size_t>(idx)];
    out.fallback = CycleOutput::Fallback::kPreviousPlan;
  } else if (x0_ok && plan.u.size() == static_cast<std::size_t>(N) && plan.x.size() == static_cast<std::size_t>(N) + 1 &&
             std::isfinite(plan.max_violation)) {
    // The previous plan is stale or runs into an obstacle that appeared since: this solve's
    // least violating plan is the best effort (a pop-up obstacle nearer than the aircraft can
    // turn away from).
    out.command = plan.u.front();
    out.fallback = CycleOutput::Fallback::kLeastViolation;
  } else {
    out.command = wings_level(x0);
    out.fallback = CycleOutput::Fallback::kWingsLevel;
  }
  if (!out.command.allFinite()) {
    out.command = wings_level(x0);
    out.fallback = CycleOutput::Fallback::kWingsLevel;
  }
  for (int j = 0; j < kNumInputs; ++j) out.command(j) = std::clamp(out.command(j), o.u_min(j), o.u_max(j));
  // Way points: the plan's predicted positions (the fallback plan's when it flies).
  const Plan* shown = plan.feasible || out.fallback == CycleOutput::Fallback::kLeastViolation
                          ? &plan
                          : (out.fallback == CycleOutput::Fallback::kPreviousPlan ? &*last_feasible_ : nullptr);
  if (shown != nullptr && x0_ok) {
    out.waypoints_neu_m.push_back(Eigen::Vector3d(x0(kX), x0(kY), x0(kH)));
    for (int k = p_.waypoint_stride; k <= N; k += p_.waypoint_stride) {
      const Vec& x = shown->x[static_cast<std::size_t>(k)];
      out.waypoints_neu_m.push_back(Eigen::Vector3d(x(kX), x(kY), x(kH)));
    }
  }
  if (!plan.u.empty()) {
    last_ = plan;
    last_t_s_ = in.t_s;
  }
  out.plan = std::move(plan);
  return out;
}

}  // namespace ocp::nmpc
