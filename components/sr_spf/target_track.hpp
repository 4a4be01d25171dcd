// The pursuit target's track as the component ocp.sr_spf.TargetTracker keeps it, middleware-free:
// the SR-SPF tracker (target_tracker.hpp) stepped at each measurement's own time, in order, with
// the measurement's origin from the payload's navigation (NavigationOrigin) or as the message
// gives it; the track predicted to any later time for publication.
#pragma once

#include "target_tracker.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <optional>

namespace ocp::spf {

inline constexpr double kDegToRad = 0.017453292519943295;  // pi / 180

/// ocp.sr_spf.TargetTracker's parameters.
struct TargetTrackParams {
  enum class Origin { kNavigation, kMeasurement };
  TargetTrackerParams tracker;
  Origin origin = Origin::kNavigation;
  double origin_sigma_m = 1.5;              ///< a GPS fix's horizontal error, 1 sigma per axis
  double origin_velocity_sigma_mps = 0.1;   ///< the GPS velocity's, used to extrapolate a fix
  double origin_accel_sigma_mps2 = 3.0;     ///< the acceleration the extrapolation misses
  std::uint32_t target_id = 1;

  template <class V>
  void visit(V& v) {
    v("sigma_f", tracker.sigma_f, {.min = 1e-3, .description = "sigma-point scaling of eq. (5)"});
    v("accel_sigma_mps2", tracker.accel_sigma_mps2, {.unit = "m/s^2", .min = 0.0, .description = "the target's white acceleration, 1 sigma per axis"});
    v("initial_velocity_sigma_mps", tracker.initial_velocity_sigma_mps, {.unit = "m/s", .min = 1e-3});
    v("sigma_range_m", tracker.sigma_range_m, {.unit = "m", .min = 1e-6});
    v("sigma_bearing_deg", tracker.sigma_bearing_rad, {.unit = "deg", .min = 1e-6, .scale = kDegToRad});
    v("origin", origin, {.description = "where the range and bearing are measured from: navigation, the payload's GPS fix on `sensors` "
                                        "extrapolated to the measurement's time with the GPS velocity; measurement, the message's "
                                        "uav_position_m (the simulator's truth: an exact origin)",
                         .choices = {"navigation", "measurement"}});
    v("origin_sigma_m", origin_sigma_m, {.unit = "m", .min = 0.0, .description = "1-sigma horizontal error of a GPS fix, per axis (sim/sensors' default)"});
    v("origin_velocity_sigma_mps", origin_velocity_sigma_mps, {.unit = "m/s", .min = 0.0, .description = "1-sigma error of the GPS velocity used to extrapolate a fix, per axis"});
    v("origin_accel_sigma_mps2", origin_accel_sigma_mps2, {.unit = "m/s^2", .min = 0.0, .description = "the UAV's acceleration the straight-line extrapolation misses, 1-sigma per axis (a 30 deg bank turn: 5.7)"});
    v("origin_states", tracker.origin_states, {.description = "estimate each fix's error (2 more states, target_tracker.hpp); false: treat it as white noise"});
    v("target_id", target_id, {.max = 4.0e9});
  }
};

/// The measurement origin from the payload's navigation: the newest GPS fix valid at or before a
/// measurement's time, extrapolated to it with the fix's velocity. The fix's error is one draw
/// per fix (origin_fix_covariance, with the fix's time as its id); the extrapolation's
/// (velocity error tau, missed acceleration tau^2 / 2) is white.
class NavigationOrigin {
 public:
  NavigationOrigin(double fix_sigma_m, double velocity_sigma_mps, double accel_sigma_mps2)
      : fix_sigma_m_(fix_sigma_m), velocity_sigma_mps_(velocity_sigma_mps), accel_sigma_mps2_(accel_sigma_mps2) {}

  /// A fix (its time of validity; each once: a fix not newer than the last is left out, as are
  /// non-finite ones). The last kHistory are kept.
  void add_fix(std::int64_t stamp_ns, const Eigen::Vector2d& position_ne_m, const Eigen::Vector2d& velocity_ne_mps);
  /// Sets m's origin and its covariances for a measurement taken at `at_ns`; false without a fix
  /// at or before it.
  bool place(std::int64_t at_ns, TargetMeasurement& m) const;

  static constexpr std::size_t kHistory = 16;  // 4 s at 4 Hz: the measurements lag by < 0.2 s

 private:
  struct Fix {
    std::int64_t stamp_ns = 0;
    Eigen::Vector2d position_ne_m, velocity_ne_mps;
  };
  double fix_sigma_m_, velocity_sigma_mps_, accel_sigma_mps2_;
  std::deque<Fix> fixes_;
};

class TargetTrack {
 public:
  enum class Outcome { kStepped, kNonFinite, kOutOfOrder, kNoOrigin };

  /// Throws std::invalid_argument for tracker parameters it rejects.
  explicit TargetTrack(const TargetTrackParams& params);

  void add_fix(std::int64_t stamp_ns, const Eigen::Vector2d& position_ne_m, const Eigen::Vector2d& velocity_ne_mps) {
    origin_.add_fix(stamp_ns, position_ne_m, velocity_ne_mps);
  }
  /// One measurement at its own time `at_ns` (its origin `uav_position_ne_m` replaced by the
  /// navigation origin when configured). `report` gets the tracker's step report when stepped.
  Outcome add_measurement(std::int64_t at_ns, TargetMeasurement m, StepReport* report);

  bool initialized() const { return tracker_.initialized(); }
  /// The track predicted to `now_ns` (a copy; the track itself stays at its last measurement).
  TargetTracker at(std::int64_t now_ns) const;
  std::int64_t time_ns() const { return time_ns_; }
  bool uses_navigation() const { return navigation_; }

 private:
  TargetTracker tracker_;
  NavigationOrigin origin_;
  bool navigation_;
  std::int64_t time_ns_ = 0;  // the track's time: its last measurement's
};

}  // namespace ocp::spf
