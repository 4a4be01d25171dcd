// The pursuit mission's measures (the paper, DOI 10.2514/1.29719, experiment 3, "Target
// Tracking and Pursuit Using SR-SPF and SPP"), computed online: one pass per encounter (each
// stretch of the flight inside `encounter_radius_m` of the target counts once, at its closest
// approach of the relative motion, refined linearly within the steps on either side); at each
// pass, the track's error (the estimate published last before the pass, predicted to it),
// its own 1-sigma claim sqrt(trace P_pos) and the guidance's share; over the run, the track's
// RMS position error and its position NEES against the truth at the same stamps.
// Middleware-free: the component ocp.eval.Pursuit (evaluators_component.cpp) feeds it.
#pragma once

#include "popup_evaluator.hpp"  // TimeNs, to_seconds

#include <Eigen/Dense>

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace ocp::eval {

struct PursuitEvaluatorParams {
  double encounter_radius_m = 150.0;

  template <class V>
  void visit(V& v) {
    v("encounter_radius_m", encounter_radius_m, {.unit = "m", .min = 1.0, .description = "a pass: each stretch of the flight inside this range of the target counts once, at its closest approach"});
  }
};

struct PursuitPass {
  double t_s = 0.0;
  double miss_m = 0.0;            // the closest approach
  double track_error_m = PopupMeasures::kNaN;   // |estimate - truth| at the pass
  double sigma_radial_m = PopupMeasures::kNaN;  // sqrt(trace P_pos) of that estimate
  double aim_error_m = PopupMeasures::kNaN;     // |UAV - estimate| at the pass
};

struct PursuitMeasures {
  std::vector<PursuitPass> passes;
  std::int64_t track_samples = 0;       // estimates with a truth sample at their stamp
  double rms_track_error_m = PopupMeasures::kNaN;
  double nees_mean = PopupMeasures::kNaN;  // 2-D position NEES (2 when consistent)
  /// passes, max_miss_m, rms_track_error_m, nees_mean, track_samples, then per pass k = 1, 2, ...:
  /// pass<k>_t_s, pass<k>_miss_m, pass<k>_track_error_m, pass<k>_sigma_radial_m, pass<k>_aim_error_m.
  std::vector<std::pair<std::string, double>> list() const;
};

class PursuitEvaluator {
 public:
  explicit PursuitEvaluator(PursuitEvaluatorParams params);

  // Feed in stamp order per kind; the target before the UAV and the track of the same stamp.
  void add_target(TimeNs stamp, const Eigen::Vector2d& position, const Eigen::Vector2d& velocity);
  void add_uav(TimeNs stamp, const Eigen::Vector2d& position);
  void add_track(TimeNs stamp, const Eigen::Vector2d& position, const Eigen::Vector2d& velocity,
                 const Eigen::Matrix2d& position_covariance);
  /// The end of the run: an encounter still open counts if its closest approach came before
  /// the last sample.
  void finish();

  const PursuitMeasures& measures() const { return m_; }

 private:
  struct Track {
    Eigen::Vector2d p, v;
    Eigen::Matrix2d P;
  };
  struct Rel {
    TimeNs t;
    Eigen::Vector2d d;  // UAV - target
  };
  bool target_at(TimeNs t, Eigen::Vector2d* p) const;
  void close_encounter();
  void trim(TimeNs now);

  PursuitEvaluatorParams p_;
  PursuitMeasures m_;
  std::map<TimeNs, std::pair<Eigen::Vector2d, Eigen::Vector2d>> target_;  // recent truth
  std::map<TimeNs, Track> track_;                                         // recent estimates
  double error_sq_sum_ = 0.0, nees_sum_ = 0.0;
  // The encounter in progress: the sample before it, its samples, and the one after.
  bool have_prev_ = false;
  Rel prev_{};
  std::vector<Rel> inside_;
};

}  // namespace ocp::eval
