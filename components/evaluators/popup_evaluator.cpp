// The pop-up missions' measures (popup_evaluator.hpp).
#include "popup_evaluator.hpp"

#include <algorithm>
#include <cmath>

namespace ocp::eval {

namespace {

using aircraft::kPsi;
using aircraft::kX;
using aircraft::kY;

void take_min(double& m, double v) { m = std::isnan(m) ? v : std::min(m, v); }
void take_max(double& m, double v) { m = std::isnan(m) ? v : std::max(m, v); }

}  // namespace

std::vector<std::pair<std::string, double>> PopupMeasures::list() const {
  const auto d = [](std::int64_t v) { return static_cast<double>(v); };
  return {{"obstacle_seen", obstacle_seen ? 1.0 : 0.0},
          {"popup_s", popup_s},
          {"min_clearance_m", min_clearance_m},
          {"min_box_clearance_m", min_box_clearance_m},
          {"min_ellipse_clearance_m", min_ellipse_clearance_m},
          {"max_offset_m", max_offset_m},
          {"recovery_s", recovery_s},
          {"peak_aileron_rad", peak_aileron_rad},
          {"peak_aileron_of_limit", peak_aileron_of_limit},
          {"sets", d(sets)},
          {"sets_holding", d(sets_holding)},
          {"sets_flagged", d(sets_flagged)},
          {"unflagged", d(unflagged)},
          {"unflagged_holding", d(unflagged_holding)},
          {"boxes", d(boxes)},
          {"boxes_holding", d(boxes_holding)},
          {"max_box_half_width_m", max_box_half_width_m},
          {"nmpc_status", d(nmpc_status)},
          {"nmpc_feasible", d(nmpc_feasible)},
          {"nmpc_fallbacks", d(nmpc_fallbacks)},
          {"nmpc_budget_hits", d(nmpc_budget_hits)},
          {"nmpc_contraction_violations", d(nmpc_contraction_violations)}};
}

PopupEvaluator::PopupEvaluator(PopupEvaluatorParams params) : p_(params) {}

void PopupEvaluator::add_obstacles(TimeNs stamp, std::vector<Cylinder> obstacles) {
  if (obstacles.empty() && obstacle_lists_.empty()) return;
  if (!m_.obstacle_seen) {
    m_.obstacle_seen = true;
    popup_ns_ = stamp;
    m_.popup_s = to_seconds(stamp);
  }
  obstacle_lists_.emplace_back(stamp, std::move(obstacles));
  // Lists older than the newest one at or before the truth kept for the sets are not needed.
  const TimeNs keep_from = truth_.empty() ? stamp : truth_.front().first;
  while (obstacle_lists_.size() > 1 && obstacle_lists_[1].first <= keep_from)
    obstacle_lists_.erase(obstacle_lists_.begin());
}

std::vector<Cylinder> PopupEvaluator::obstacles_at(TimeNs t) const {
  const std::pair<TimeNs, std::vector<Cylinder>>* last = nullptr;
  for (const auto& l : obstacle_lists_) {
    if (l.first > t) break;
    last = &l;
  }
  if (last == nullptr) return {};
  std::vector<Cylinder> out = last->second;
  const double dt = to_seconds(t - last->first);
  if (dt != 0.0)
    for (Cylinder& c : out) {
      c.north_m += c.v_north_mps * dt;
      c.east_m += c.v_east_mps * dt;
    }
  return out;
}

void PopupEvaluator::add_truth(TimeNs stamp, const AircraftState& x) {
  truth_.emplace_back(stamp, x);
  while (truth_.size() > 2 && truth_.back().first - truth_.front().first > 10 * kNsPerS) truth_.erase(truth_.begin());
  if (!m_.obstacle_seen || stamp < popup_ns_) return;
  const double t = to_seconds(stamp);
  const std::vector<Cylinder> obstacles = obstacles_at(stamp);
  for (const Cylinder& o : obstacles)
    take_min(m_.min_clearance_m, std::hypot(x(kX) - o.north_m, x(kY) - o.east_m) - o.radius_m - p_.half_span_m);
  const double ch = std::cos(p_.track_heading_rad), sh = std::sin(p_.track_heading_rad);
  const double dn = x(kX) - p_.track_north_m, de = x(kY) - p_.track_east_m;
  const double offset = std::abs(-dn * sh + de * ch);
  take_max(m_.max_offset_m, offset);
  const double along = dn * ch + de * sh;
  bool past_all = !obstacles.empty();
  for (const Cylinder& o : obstacles)
    past_all = past_all && along > (o.north_m - p_.track_north_m) * ch + (o.east_m - p_.track_east_m) * sh;
  passed_ = passed_ || past_all;
  // The course over ground (in wind the heading crabs), from the position a baseline before.
  if (course_from_.empty() || t - course_from_.back().first >= p_.course_baseline_s - 1e-9) {
    course_from_.emplace_back(t, Eigen::Vector2d(x(kX), x(kY)));
    if (course_from_.size() > 2) course_from_.erase(course_from_.begin());
  }
  double course = 0.0;
  if (course_from_.size() >= 2) {
    const Eigen::Vector2d d = course_from_.back().second - course_from_[course_from_.size() - 2].second;
    course = std::remainder(std::atan2(d.y(), d.x()) - p_.track_heading_rad, 2.0 * std::numbers::pi);
  }
  const bool on_track = passed_ && offset < p_.track_tolerance_m && std::abs(course) < p_.course_tolerance_rad;
  if (!on_track) {
    good_since_s_ = -1.0;
  } else if (good_since_s_ < 0.0) {
    good_since_s_ = t;
  } else if (t - good_since_s_ >= p_.recovery_hold_s && std::isnan(m_.recovery_s)) {
    m_.recovery_s = good_since_s_ - m_.popup_s;
  }
}

void PopupEvaluator::add_set(TimeNs state_time, std::uint32_t status, bool invalid, const AircraftState& center,
                             const AircraftSqrtShape& sqrt_shape, const Eigen::Vector2d& box_center,
                             const Eigen::Vector2d& box_half_width) {
  ++m_.sets;
  if (status != 0) ++m_.sets_flagged;
  if (invalid) return;
  // The truth at the set's state time (both are sample times of the simulator's steps).
  const auto it = std::lower_bound(truth_.begin(), truth_.end(), state_time - 1000,
                                   [](const auto& a, TimeNs t) { return a.first < t; });
  if (it == truth_.end() || std::llabs(it->first - state_time) > 1000) return;
  AircraftState e = it->second - center;
  e(kPsi) = std::remainder(e(kPsi), 2.0 * std::numbers::pi);
  const double level = sqrt_shape.triangularView<Eigen::Lower>().solve(e).squaredNorm();
  const bool holds = level <= 1.0 + p_.containment_slack;
  m_.sets_holding += holds;
  const bool after_popup = m_.obstacle_seen && state_time >= popup_ns_;
  if (box_center.allFinite() && box_half_width.allFinite()) {
    ++m_.boxes;
    const Eigen::Vector2d pos(it->second(kX), it->second(kY));
    m_.boxes_holding += ((pos - box_center).cwiseAbs().array() <= box_half_width.array()).all();
    take_max(m_.max_box_half_width_m, box_half_width.maxCoeff());
    if (after_popup)
      for (const Cylinder& o : obstacles_at(state_time)) {
        // The box's point nearest the obstacle axis.
        const Eigen::Vector2d axis(o.north_m, o.east_m);
        const Eigen::Vector2d nearest = axis.cwiseMax(box_center - box_half_width).cwiseMin(box_center + box_half_width);
        take_min(m_.min_box_clearance_m, (axis - nearest).norm() - o.radius_m - p_.half_span_m);
      }
  }
  if (status == 0) {
    ++m_.unflagged;
    m_.unflagged_holding += holds;
  }
  if (after_popup)
    for (const Cylinder& o : obstacles_at(state_time)) {
      Eigen::Vector2d d(o.north_m - center(kX), o.east_m - center(kY));
      const double dist = d.norm();
      d /= dist;
      const double support = (sqrt_shape.row(kX) * d.x() + sqrt_shape.row(kY) * d.y()).norm();
      take_min(m_.min_ellipse_clearance_m, dist - support - o.radius_m - p_.half_span_m);
    }
}

void PopupEvaluator::add_aileron_command(TimeNs stamp, double aileron_rad) {
  if (!m_.obstacle_seen || stamp < popup_ns_) return;
  take_max(m_.peak_aileron_rad, std::abs(aileron_rad));
  m_.peak_aileron_of_limit = m_.peak_aileron_rad / p_.aileron_limit_rad;
}

void PopupEvaluator::add_nmpc_status(bool feasible, bool fallback, bool budget, bool contraction_met) {
  ++m_.nmpc_status;
  m_.nmpc_feasible += feasible;
  m_.nmpc_fallbacks += fallback;
  m_.nmpc_budget_hits += budget;
  m_.nmpc_contraction_violations += feasible && !contraction_met;
}

}  // namespace ocp::eval
