// The pursuit mission's measures (pursuit_evaluator.hpp).
#include "pursuit_evaluator.hpp"

#include <algorithm>
#include <cmath>

namespace ocp::eval {

std::vector<std::pair<std::string, double>> PursuitMeasures::list() const {
  double max_miss = PopupMeasures::kNaN;
  for (const auto& p : passes) max_miss = std::isnan(max_miss) ? p.miss_m : std::max(max_miss, p.miss_m);
  std::vector<std::pair<std::string, double>> l = {{"passes", static_cast<double>(passes.size())},
                                                   {"max_miss_m", max_miss},
                                                   {"rms_track_error_m", rms_track_error_m},
                                                   {"nees_mean", nees_mean},
                                                   {"track_samples", static_cast<double>(track_samples)}};
  for (std::size_t k = 0; k < passes.size(); ++k) {
    const std::string n = "pass" + std::to_string(k + 1) + "_";
    l.emplace_back(n + "t_s", passes[k].t_s);
    l.emplace_back(n + "miss_m", passes[k].miss_m);
    l.emplace_back(n + "track_error_m", passes[k].track_error_m);
    l.emplace_back(n + "sigma_radial_m", passes[k].sigma_radial_m);
    l.emplace_back(n + "aim_error_m", passes[k].aim_error_m);
  }
  return l;
}

PursuitEvaluator::PursuitEvaluator(PursuitEvaluatorParams params) : p_(params) {}

void PursuitEvaluator::add_target(TimeNs stamp, const Eigen::Vector2d& position, const Eigen::Vector2d& velocity) {
  target_[stamp] = {position, velocity};
}

bool PursuitEvaluator::target_at(TimeNs t, Eigen::Vector2d* p) const {
  auto it = target_.upper_bound(t);
  if (it == target_.begin()) return false;
  --it;
  // Between its samples the target moves at its sampled velocity.
  *p = it->second.first + it->second.second * to_seconds(t - it->first);
  return true;
}

void PursuitEvaluator::add_track(TimeNs stamp, const Eigen::Vector2d& position, const Eigen::Vector2d& velocity,
                                 const Eigen::Matrix2d& position_covariance) {
  track_[stamp] = {position, velocity, position_covariance};
  const auto it = target_.find(stamp);
  if (it == target_.end()) return;
  const Eigen::Vector2d err = position - it->second.first;
  error_sq_sum_ += err.squaredNorm();
  nees_sum_ += err.dot(position_covariance.ldlt().solve(err));
  ++m_.track_samples;
  m_.rms_track_error_m = std::sqrt(error_sq_sum_ / static_cast<double>(m_.track_samples));
  m_.nees_mean = nees_sum_ / static_cast<double>(m_.track_samples);
}

void PursuitEvaluator::add_uav(TimeNs stamp, const Eigen::Vector2d& position) {
  Eigen::Vector2d q;
  if (!target_at(stamp, &q)) return;
  const Rel r{stamp, position - q};
  if (r.d.norm() < p_.encounter_radius_m) {
    inside_.push_back(r);
  } else {
    if (!inside_.empty()) {
      inside_.push_back(r);  // the sample after: the closest approach may lie just before it
      close_encounter();
    }
    prev_ = r;
    have_prev_ = true;
  }
  trim(stamp);
}

void PursuitEvaluator::finish() {
  if (!inside_.empty()) close_encounter();
}

void PursuitEvaluator::close_encounter() {
  // inside_: the encounter's samples, and the one after it when the encounter ended.
  const bool ended = inside_.back().d.norm() >= p_.encounter_radius_m;
  const std::size_t n_inside = inside_.size() - (ended ? 1 : 0);
  std::vector<Rel> rel;
  if (have_prev_) rel.push_back(prev_);
  const std::size_t offset = rel.size();
  rel.insert(rel.end(), inside_.begin(), inside_.end());
  inside_.clear();
  std::size_t best_i = offset;
  for (std::size_t i = offset; i < offset + n_inside; ++i)
    if (rel[i].d.norm() < rel[best_i].d.norm()) best_i = i;
  // A minimum at the first or the last sample of the run is not a pass.
  if (best_i < 1 || best_i + 1 >= rel.size()) return;
  const std::size_t i = best_i;
  double best = rel[i].d.norm();
  TimeNs best_t = rel[i].t;
  Eigen::Vector2d best_rel = rel[i].d;
  for (const std::size_t k : {i - 1, i}) {
    const Eigen::Vector2d a = rel[k].d, d = rel[k + 1].d - a;
    const double s = std::clamp(d.squaredNorm() > 0.0 ? -a.dot(d) / d.squaredNorm() : 0.0, 0.0, 1.0);
    if ((a + s * d).norm() < best) {
      best = (a + s * d).norm();
      best_rel = a + s * d;
      best_t = rel[k].t + static_cast<TimeNs>(std::llround(s * static_cast<double>(rel[k + 1].t - rel[k].t)));
    }
  }
  PursuitPass p;
  p.t_s = to_seconds(best_t);
  p.miss_m = best;
  auto it = track_.upper_bound(best_t);
  Eigen::Vector2d truth;
  if (it != track_.begin() && target_at(best_t, &truth)) {
    --it;
    const Track& e = it->second;
    const Eigen::Vector2d est = e.p + e.v * to_seconds(best_t - it->first);
    p.sigma_radial_m = std::sqrt(e.P.trace());
    p.track_error_m = (est - truth).norm();
    p.aim_error_m = (truth + best_rel - est).norm();
  }
  m_.passes.push_back(p);
}

void PursuitEvaluator::trim(TimeNs now) {
  // What a pass still open may need: the truth and the estimates since the encounter began
  // (an encounter lasts seconds); a minute is kept.
  constexpr TimeNs kKeep = 60 * kNsPerS;
  const TimeNs from = std::min(now - kKeep, inside_.empty() ? now : inside_.front().t - kKeep);
  while (target_.size() > 2 && std::next(target_.begin())->first < from) target_.erase(target_.begin());
  while (track_.size() > 2 && std::next(track_.begin())->first < from) track_.erase(track_.begin());
}

}  // namespace ocp::eval
