// The pop-up obstacle missions' measures (the paper, DOI 10.2514/1.29719, experiments 4 and 5,
// "Pop-Up Obstacle Avoidance Using NMPC + SR-ESMF + SPP"), computed online from what the run
// publishes: the true aircraft's clearance from every obstacle cylinder (radius + half span) at
// every simulated step from the pop-up on; the SR-ESMF's sets against the truth at their state
// times (containment, flags) and the clearance of each set's position box and ellipse; the peak
// aileron command against its limit; the largest offset from the original track and the time
// from the pop-up until the track is recovered; the NMPC's status counts. Middleware-free: the
// component ocp.eval.Popup (evaluators_component.cpp) feeds it.
#pragma once

#include "sim/aircraft/aircraft_model.hpp"

#include <Eigen/Dense>

#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace ocp::eval {

using TimeNs = std::int64_t;  // nanoseconds, as the messages' stamps
constexpr TimeNs kNsPerS = 1'000'000'000;
constexpr double to_seconds(TimeNs t) { return static_cast<double>(t) * 1e-9; }

using AircraftState = Eigen::Matrix<double, aircraft::kNumStates, 1>;
using AircraftSqrtShape = Eigen::Matrix<double, aircraft::kNumStates, aircraft::kNumStates>;

/// A cylinder obstacle as the ground station publishes it (moving at a constant velocity).
struct Cylinder {
  double north_m = 0.0, east_m = 0.0;
  double v_north_mps = 0.0, v_east_mps = 0.0;
  double radius_m = 0.0;
};

struct PopupEvaluatorParams {
  double half_span_m = 1.52;            // Table 1: 3.04 m span
  double aileron_limit_rad = 0.35;      // the actuator's limit the peak is reported against
  double track_north_m = 0.0;           // the original track: a point on it and its heading
  double track_east_m = 0.0;
  double track_heading_rad = 0.0;
  double track_tolerance_m = 5.0;       // recovered: within this of the track line,
  double course_tolerance_rad = 10.0 * std::numbers::pi / 180.0;  // the course over ground within this,
  double recovery_hold_s = 5.0;         // for this long, past the obstacle
  double course_baseline_s = 0.1;       // the course from positions this far apart
  double containment_slack = 1e-9;      // a set holds x when (x - c)^T (L L^T)^-1 (x - c) <= 1 + slack

  template <class V>
  void visit(V& v) {
    v("half_span_m", half_span_m, {.unit = "m", .min = 0.0, .description = "added to each obstacle's radius"});
    v("aileron_limit_deg", aileron_limit_rad, {.unit = "deg", .min = 1e-6, .description = "the peak aileron command is reported as a fraction of it", .scale = std::numbers::pi / 180.0});
    v("track.north_m", track_north_m, {.unit = "m", .description = "a point on the original track"});
    v("track.east_m", track_east_m, {.unit = "m"});
    v("track.heading_deg", track_heading_rad, {.unit = "deg", .description = "the original track's heading", .scale = std::numbers::pi / 180.0});
    v("recovery.track_tolerance_m", track_tolerance_m, {.unit = "m", .min = 0.0, .description = "recovered: within this of the track"});
    v("recovery.course_tolerance_deg", course_tolerance_rad, {.unit = "deg", .min = 0.0, .description = "and the course over ground within this of its heading", .scale = std::numbers::pi / 180.0});
    v("recovery.hold_s", recovery_hold_s, {.unit = "s", .min = 0.0, .description = "for this long, past the obstacles"});
  }
};

/// The measures so far. NaN where nothing was measured yet (no pop-up, no set after it).
struct PopupMeasures {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  bool obstacle_seen = false;
  double popup_s = kNaN;                 // the first obstacle's appearance
  double min_clearance_m = kNaN;         // truth, every step from the pop-up
  double max_offset_m = kNaN;            // truth's largest distance from the track, from the pop-up
  double recovery_s = kNaN;              // from the pop-up until the track was held (NaN: not yet)
  double peak_aileron_rad = kNaN;        // |aileron command| from the pop-up
  double peak_aileron_of_limit = kNaN;   // the same, over the limit
  std::int64_t sets = 0, sets_holding = 0, sets_flagged = 0, unflagged = 0, unflagged_holding = 0;
  std::int64_t boxes = 0, boxes_holding = 0;
  double max_box_half_width_m = kNaN;
  double min_box_clearance_m = kNaN;     // each position box's nearest point, from the pop-up
  double min_ellipse_clearance_m = kNaN; // each set's position ellipse, from the pop-up
  std::int64_t nmpc_status = 0, nmpc_feasible = 0, nmpc_fallbacks = 0, nmpc_budget_hits = 0;
  std::int64_t nmpc_contraction_violations = 0;  // feasible plans that miss eq. (25)

  /// Every measure by name, in a fixed order (the topic's and the summary file's).
  std::vector<std::pair<std::string, double>> list() const;
};

class PopupEvaluator {
 public:
  explicit PopupEvaluator(PopupEvaluatorParams params);

  // Feed in stamp order per kind; obstacles before the truth of the same stamp.
  void add_obstacles(TimeNs stamp, std::vector<Cylinder> obstacles);
  void add_truth(TimeNs stamp, const AircraftState& x);
  /// One SR-ESMF set: status bits as msg::EllipsoidalSet's; invalid sets count as flagged only.
  void add_set(TimeNs state_time, std::uint32_t status, bool invalid, const AircraftState& center,
               const AircraftSqrtShape& sqrt_shape, const Eigen::Vector2d& box_center,
               const Eigen::Vector2d& box_half_width);
  void add_aileron_command(TimeNs stamp, double aileron_rad);
  void add_nmpc_status(bool feasible, bool fallback, bool budget, bool contraction_met);

  const PopupMeasures& measures() const { return m_; }

 private:
  /// The obstacles at time t (the last list stamped at or before t), moved to t.
  std::vector<Cylinder> obstacles_at(TimeNs t) const;

  PopupEvaluatorParams p_;
  PopupMeasures m_;
  std::vector<std::pair<TimeNs, std::vector<Cylinder>>> obstacle_lists_;  // non-empty lists only when changed
  std::vector<std::pair<TimeNs, AircraftState>> truth_;                   // recent truth, for the sets
  TimeNs popup_ns_ = 0;
  bool passed_ = false;
  double good_since_s_ = -1.0;
  std::vector<std::pair<double, Eigen::Vector2d>> course_from_;
};

}  // namespace ocp::eval
