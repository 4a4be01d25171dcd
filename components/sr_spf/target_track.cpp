#include "target_track.hpp"

#include <cmath>

namespace ocp::spf {
namespace {
double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }
}  // namespace

void NavigationOrigin::add_fix(std::int64_t stamp_ns, const Eigen::Vector2d& position_ne_m,
                               const Eigen::Vector2d& velocity_ne_mps) {
  if (!fixes_.empty() && stamp_ns <= fixes_.back().stamp_ns) return;  // the same fix again
  if (!position_ne_m.allFinite() || !velocity_ne_mps.allFinite()) return;
  fixes_.push_back(Fix{stamp_ns, position_ne_m, velocity_ne_mps});
  if (fixes_.size() > kHistory) fixes_.pop_front();
}

bool NavigationOrigin::place(std::int64_t at, TargetMeasurement& m) const {
  const Fix* fix = nullptr;
  for (auto it = fixes_.rbegin(); it != fixes_.rend(); ++it)
    if (it->stamp_ns <= at) {
      fix = &*it;
      break;
    }
  if (fix == nullptr) return false;
  const double tau = seconds(at - fix->stamp_ns);
  m.uav_position_ne_m = fix->position_ne_m + tau * fix->velocity_ne_mps;
  m.origin_fix_covariance_m2 = fix_sigma_m_ * fix_sigma_m_ * Eigen::Matrix2d::Identity();
  const double sv = velocity_sigma_mps_ * tau, sa = 0.5 * accel_sigma_mps2_ * tau * tau;
  m.origin_white_covariance_m2 = (sv * sv + sa * sa) * Eigen::Matrix2d::Identity();
  m.origin_fix_id = fix->stamp_ns;
  return true;
}

TargetTrack::TargetTrack(const TargetTrackParams& params)
    : tracker_(params.tracker),
      origin_(params.origin_sigma_m, params.origin_velocity_sigma_mps, params.origin_accel_sigma_mps2),
      navigation_(params.origin == TargetTrackParams::Origin::kNavigation) {}

TargetTrack::Outcome TargetTrack::add_measurement(std::int64_t at, TargetMeasurement m, StepReport* report) {
  if (!std::isfinite(m.range_m) || !std::isfinite(m.bearing_rad)) return Outcome::kNonFinite;
  if (tracker_.initialized() && at < time_ns_) return Outcome::kOutOfOrder;
  if (navigation_ && !origin_.place(at, m)) return Outcome::kNoOrigin;
  const double dt = tracker_.initialized() ? seconds(at - time_ns_) : 0.0;
  *report = tracker_.step(dt, m);
  time_ns_ = at;
  return Outcome::kStepped;
}

TargetTracker TargetTrack::at(std::int64_t now_ns) const {
  TargetTracker now = tracker_;
  if (now_ns > time_ns_) now.step(seconds(now_ns - time_ns_), std::nullopt);
  return now;
}

}  // namespace ocp::spf
