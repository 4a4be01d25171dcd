// The failure estimation's measures (the paper, DOI 10.2514/1.29719, experiment 2, "Aircraft
// Model Estimation During Failure"): how soon one estimated derivative settles at its failed
// value. The clock starts at the first activity of the failed channel after the failure (an
// estimator can learn nothing of an aileron that does not move): the relative error a settling
// time after it, and the share of the estimates after that inside the band. Middleware-free:
// the component ocp.eval.Settling (evaluators_component.cpp) feeds it.
#pragma once

#include "popup_evaluator.hpp"  // TimeNs, to_seconds

#include <string>
#include <utility>
#include <vector>

namespace ocp::eval {

struct SettlingEvaluatorParams {
  std::string derivative = "C_l_delta_a";  // which of Table 2's derivatives
  std::string channel = "aileron";         // the failed channel: aileron, elevator or rudder
  double failure_at_s = 152.0;        // when the failure happened
  double expected = 0.2055;           // the failed value (a 50 % loss of C_l_delta_a = 0.411: 0.2055)
  double band = 0.10;                 // within this fraction of |expected|
  double settle_s = 3.0;              // judged this long after the first activity
  double activity_rad = 0.05;         // the channel's command at least this large: activity

  template <class V>
  void visit(V& v) {
    v("derivative", derivative, {.description = "the estimated derivative that must settle (Table 2's name)"});
    v("channel", channel, {.description = "the failed channel, whose first command after the failure starts the clock", .choices = {"aileron", "elevator", "rudder"}});
    v("failure_at_s", failure_at_s, {.unit = "s", .min = 0.0, .description = "when the failure happened"});
    v("expected", expected, {.description = "the derivative's true value after the failure (default: half of Table 2's C_l_delta_a)"});
    v("band", band, {.min = 0.0, .max = 1.0, .description = "the band: within this fraction of |expected|"});
    v("settle_s", settle_s, {.unit = "s", .min = 0.0, .description = "judged this long after the first activity"});
    v("activity_deg", activity_rad, {.unit = "deg", .min = 0.0, .description = "a command at least this large is activity of the channel", .scale = 3.14159265358979323846 / 180.0});
  }
};

class SettlingEvaluator {
 public:
  explicit SettlingEvaluator(SettlingEvaluatorParams params);
  // Feed in stamp order per kind; the commands before the estimates of the same time.
  void add_command(TimeNs stamp, double channel_rad);
  void add_estimate(TimeNs stamp, double value);

  /// activity_s, settle_at_s, error_at_settle, in_band_at_settle, estimates_after, fraction_in_band,
  /// value_end, expected.
  std::vector<std::pair<std::string, double>> list() const;

 private:
  SettlingEvaluatorParams p_;
  double activity_s_ = -1.0;
  double error_at_settle_ = -1.0;
  long long after_ = 0, in_band_ = 0;
  double value_end_ = 0.0;
  bool have_value_ = false;
};

}  // namespace ocp::eval
