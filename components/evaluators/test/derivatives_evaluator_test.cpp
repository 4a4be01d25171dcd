// Oracle tests of the derivatives evaluator: estimates placed at known distances from the truth,
// in sigmas of a covariance given by its packed square root.
#include "components/evaluators/derivatives_evaluator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace ocp::eval {
namespace {

constexpr int kN = spf::kAeroNumStates;

/// An estimate whose derivative i lies z_i sigmas from the truth, sigma_i = 0.1 |truth_i| + 0.01,
/// with the covariance's square root dense below the diagonal (row norms give sigma_i).
void estimate_at(DerivativesEvaluator& ev, const spf::Derivatives& truth, const std::vector<double>& z) {
  std::vector<double> mean(kN, 0.0), packed(static_cast<std::size_t>(kN * (kN + 1) / 2), 0.0);
  for (int r = 0; r < kN; ++r) {
    double sigma = 1.0;
    if (r >= spf::kNumAircraftStates) {
      const int i = r - spf::kNumAircraftStates;
      sigma = 0.1 * std::abs(truth(i)) + 0.01;
      mean[static_cast<std::size_t>(r)] = truth(i) + z[static_cast<std::size_t>(i)] * sigma;
    }
    // The row: 0.6 sigma on the column before the diagonal, 0.8 sigma on it: norm sigma.
    const std::size_t start = static_cast<std::size_t>(r * (r + 1) / 2);
    if (r > 0) packed[start + static_cast<std::size_t>(r) - 1] = 0.6 * sigma;
    packed[start + static_cast<std::size_t>(r)] = (r > 0 ? 0.8 : 1.0) * sigma;
  }
  ev.add_estimate(300.0, mean, packed);
}

TEST(DerivativesEvaluator, CountsTheTruthInsideTwoSigmaAndTheNormalizedErrors) {
  const spf::Derivatives truth = spf::table2_defaults();
  DerivativesEvaluator ev({});
  std::vector<double> z(spf::kNumDerivatives, 0.5);
  z[0] = 2.5;   // C_D_alpha outside
  z[3] = -3.0;  // outside
  const auto& keys = spf::table2_keys();
  const auto flap = static_cast<std::size_t>(std::find(keys.begin(), keys.end(), "C_L_delta_f") - keys.begin());
  z[flap] = 10.0;  // never excited: outside, but not in the aggregates
  estimate_at(ev, truth, z);
  std::map<std::string, double> m;
  for (const auto& [k, v] : ev.list()) m[k] = v;
  EXPECT_EQ(m.at("derivatives"), 22.0);
  EXPECT_EQ(m.at("inside_2sigma"), 19.0);
  EXPECT_EQ(m.at("inside_2sigma_excited"), 19.0);
  double sum = 2.5 * 2.5 + 9.0 + 19 * 0.25;
  EXPECT_NEAR(m.at("rms_normalized_error"), std::sqrt(sum / 21.0), 1e-9);
  EXPECT_NEAR(m.at("max_abs_normalized_error"), 3.0, 1e-9);
  EXPECT_NEAR(m.at(keys[3] + "_normalized_error"), -3.0, 1e-9);
  EXPECT_NEAR(m.at(keys[0] + "_two_sigma"), 2.0 * (0.1 * std::abs(truth(0)) + 0.01), 1e-12);
  EXPECT_EQ(m.at(keys[0] + "_truth"), truth(0));
  EXPECT_DOUBLE_EQ(m.at("estimate_time_s"), 300.0);
  const std::string t = ev.table();
  EXPECT_NE(t.find("| " + keys[3] + " |"), std::string::npos) << t;
  EXPECT_NE(t.find("| **no** | -3.00 |"), std::string::npos) << t;
}

TEST(DerivativesEvaluator, AnotherTruthIsJudgedAgainstItsOwnValues) {
  DerivativesEvaluatorParams p;
  p.truth = spf::table2_defaults() * 1.5;
  DerivativesEvaluator ev(p);
  estimate_at(ev, spf::table2_defaults(), std::vector<double>(spf::kNumDerivatives, 0.0));  // at the old truth
  std::map<std::string, double> m;
  for (const auto& [k, v] : ev.list()) m[k] = v;
  // Each estimate 0.5 |old| from the new truth, 2 sigma = 0.2 |old| + 0.02: inside only where
  // |old| <= 0.02 / 0.3.
  int expected = 0;
  for (int i = 0; i < spf::kNumDerivatives; ++i) expected += std::abs(spf::table2_defaults()(i)) <= 0.02 / 0.3;
  EXPECT_EQ(m.at("inside_2sigma"), expected);
  EXPECT_LT(expected, 8);
}

TEST(DerivativesEvaluator, WithoutAnEstimateNothingIsMeasuredAndAWrongSizeIsIgnored) {
  DerivativesEvaluator ev({});
  ev.add_estimate(1.0, std::vector<double>(12, 0.0), std::vector<double>(78, 1.0));  // the 12 states only
  ev.add_estimate(1.0, std::vector<double>(37, 0.0), std::vector<double>(78, 1.0));  // a covariance of another size
  std::map<std::string, double> m;
  for (const auto& [k, v] : ev.list()) m[k] = v;
  EXPECT_EQ(m.at("derivatives"), 0.0);
  EXPECT_TRUE(std::isnan(m.at("inside_2sigma")));
}

}  // namespace
}  // namespace ocp::eval
