// The aerodynamic model estimation's measures (the paper, DOI 10.2514/1.29719, experiment 1,
// "Aircraft Model Estimation Using SR-SPF", Table 2): the SR-SPF's estimate of the 22
// derivatives against the truth the simulator flies: each estimate, its 2-sigma bound and its
// normalized error (estimate - truth) / sigma, how many hold the truth inside 2 sigma, and the
// RMS and largest normalized error over the derivatives the flight excites. Middleware-free:
// the component ocp.eval.Derivatives (evaluators_component.cpp) feeds it.
#pragma once

#include "components/sr_spf/aero_model.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

namespace ocp::eval {

struct DerivativesEvaluatorParams {
  spf::Derivatives truth = spf::table2_defaults();  // the simulator's (its defaults: Table 2)
  std::vector<std::string> not_excited = {"C_L_delta_f"};  // left out of the aggregates (the flap never moves)

  template <class V>
  void visit(V& v) {
    for (int i = 0; i < spf::kNumDerivatives; ++i)
      v("truth." + spf::table2_keys()[static_cast<std::size_t>(i)], truth(i),
        {.unit = "1/rad", .description = "the value the simulator flies (its default: Table 2's)"});
    v("not_excited", not_excited, {.description = "derivatives the flight does not excite: reported, left out of the aggregates"});
  }
  /// Every name in not_excited is one of Table 2's.
  template <class E>
  void check(E& error) const {
    for (const auto& k : not_excited)
      if (std::find(spf::table2_keys().begin(), spf::table2_keys().end(), k) == spf::table2_keys().end())
        error("not_excited", "names of Table 2's derivatives", "'" + k + "'");
  }
};

class DerivativesEvaluator {
 public:
  explicit DerivativesEvaluator(DerivativesEvaluatorParams params);

  /// An estimate of the 12 states and the 22 derivatives (and any states after them, such as
  /// the wind): its mean and the lower-triangular square root of its covariance, packed row by
  /// row (msg::StateEstimate's layout). Another size is ignored.
  void add_estimate(double t_s, const std::vector<double>& mean, const std::vector<double>& sqrt_covariance_packed);

  /// derivatives, inside_2sigma, inside_2sigma_excited, rms_normalized_error, max_abs_normalized_error,
  /// estimate_time_s, then per derivative <key>, <key>_two_sigma, <key>_truth, <key>_normalized_error.
  std::vector<std::pair<std::string, double>> list() const;
  /// The table: derivative | estimate | 2 sigma | truth | inside 2 sigma | normalized error.
  std::string table() const;

 private:
  DerivativesEvaluatorParams p_;
  bool have_ = false;
  double t_s_ = 0.0;
  spf::Derivatives estimate_ = spf::Derivatives::Zero(), sigma_ = spf::Derivatives::Zero();
};

}  // namespace ocp::eval
