// The aerodynamic model estimation's measures (derivatives_evaluator.hpp).
#include "derivatives_evaluator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace ocp::eval {

DerivativesEvaluator::DerivativesEvaluator(DerivativesEvaluatorParams params) : p_(std::move(params)) {}

void DerivativesEvaluator::add_estimate(double t_s, const std::vector<double>& mean,
                                        const std::vector<double>& sqrt_covariance_packed) {
  // 34 states, or more after them (the wind states of a filter that estimates the wind).
  const std::size_t n = mean.size();
  if (n < static_cast<std::size_t>(spf::kAeroNumStates) || sqrt_covariance_packed.size() != n * (n + 1) / 2) return;
  for (int i = 0; i < spf::kNumDerivatives; ++i) {
    const std::size_t row = static_cast<std::size_t>(spf::derivative_state(i));
    // Row `row` of S packed row by row starts at row (row + 1) / 2; P_ii = |S row i|^2.
    double p = 0.0;
    for (std::size_t j = 0; j <= row; ++j) p += sqrt_covariance_packed[row * (row + 1) / 2 + j] * sqrt_covariance_packed[row * (row + 1) / 2 + j];
    estimate_(i) = mean[row];
    sigma_(i) = std::sqrt(p);
  }
  have_ = true;
  t_s_ = t_s;
}

std::vector<std::pair<std::string, double>> DerivativesEvaluator::list() const {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const auto& keys = spf::table2_keys();
  int inside = 0, inside_excited = 0, excited = 0;
  double sum_sq = 0.0, max_abs = have_ ? 0.0 : kNaN;
  std::vector<std::pair<std::string, double>> per;
  for (int i = 0; i < spf::kNumDerivatives; ++i) {
    const std::string& k = keys[static_cast<std::size_t>(i)];
    const double err = estimate_(i) - p_.truth(i);
    const double z = have_ ? err / sigma_(i) : kNaN;
    const bool in = have_ && std::abs(err) <= 2.0 * sigma_(i);
    const bool is_excited = std::find(p_.not_excited.begin(), p_.not_excited.end(), k) == p_.not_excited.end();
    inside += in;
    if (is_excited) {
      ++excited;
      inside_excited += in;
      sum_sq += z * z;
      if (have_) max_abs = std::max(max_abs, std::abs(z));
    }
    per.emplace_back(k, have_ ? estimate_(i) : kNaN);
    per.emplace_back(k + "_two_sigma", have_ ? 2.0 * sigma_(i) : kNaN);
    per.emplace_back(k + "_truth", p_.truth(i));
    per.emplace_back(k + "_normalized_error", z);
  }
  std::vector<std::pair<std::string, double>> l = {
      {"derivatives", have_ ? static_cast<double>(spf::kNumDerivatives) : 0.0},
      {"inside_2sigma", have_ ? static_cast<double>(inside) : kNaN},
      {"inside_2sigma_excited", have_ ? static_cast<double>(inside_excited) : kNaN},
      {"rms_normalized_error", have_ && excited > 0 ? std::sqrt(sum_sq / static_cast<double>(excited)) : kNaN},
      {"max_abs_normalized_error", max_abs},
      {"estimate_time_s", have_ ? t_s_ : kNaN}};
  l.insert(l.end(), per.begin(), per.end());
  return l;
}

std::string DerivativesEvaluator::table() const {
  std::string out = "| derivative | estimate | 2 sigma | truth | inside 2 sigma | normalized error |\n|---|---|---|---|---|---|\n";
  if (!have_) return out;
  char line[200];
  for (int i = 0; i < spf::kNumDerivatives; ++i) {
    const double err = estimate_(i) - p_.truth(i);
    std::snprintf(line, sizeof line, "| %s | %.4f | %.4f | %.4f | %s | %+.2f |\n", spf::table2_keys()[static_cast<std::size_t>(i)].c_str(),
                  estimate_(i), 2.0 * sigma_(i), p_.truth(i), std::abs(err) <= 2.0 * sigma_(i) ? "yes" : "**no**", err / sigma_(i));
    out += line;
  }
  return out;
}

}  // namespace ocp::eval
