// Tests of the two-step method (two_step.hpp): the coefficient-driven dynamics and sensor
// models against the eq. (35) ones, the 18-state f / h, and the least-squares fit: exact
// recovery, standard errors against the Monte Carlo spread, intercepts, rank deficiency (an
// unexcited rudder, collinear controls), bad samples.
#include "components/sr_spf/two_step.hpp"

#include "components/sr_spf/aero_model.hpp"
#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

namespace ocp::spf {
namespace {

using aircraft::AircraftParams;
using State12 = aircraft::StateVector<double>;
using Input = aircraft::InputVector<double>;
using Vec3 = aircraft::Vector3<double>;
using namespace ocp::aircraft;  // StateIndex, InputIndex

struct Point {
  State12 x;
  Input u;
  Vec3 wind;
  Vec3 wind_rate;
};

Point random_point(std::mt19937& rng) {
  auto uni = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  Point pt;
  pt.x << uni(18.0, 35.0), uni(-0.1, 0.2), uni(-0.5, 0.5), uni(-0.5, 0.5), uni(-1.0, 1.0),
      uni(-0.8, 0.8), uni(-0.5, 0.5), uni(-3.0, 3.0), uni(-0.15, 0.15), uni(-500.0, 500.0),
      uni(-500.0, 500.0), uni(50.0, 2000.0);
  pt.u << uni(0.0, 30.0), uni(-0.2, 0.2), uni(-0.2, 0.2), uni(-0.2, 0.2), uni(0.0, 0.2);
  for (int i = 0; i < 3; ++i) {
    pt.wind(i) = uni(-10.0, 10.0);
    pt.wind_rate(i) = uni(-2.0, 2.0);
  }
  return pt;
}

// A "truth" away from the defaults (so a fit that returned `known` would fail), with the drag
// polar switched on so its known term is exercised.
AircraftParams perturbed_truth(std::mt19937& rng) {
  AircraftParams p;
  std::uniform_real_distribution<double> factor(0.7, 1.3);
  const auto members = derivative_members<double>();
  for (int i = 0; i < kNumDerivatives; ++i) p.aero.*members[i] *= factor(rng);
  p.aero.c_drag_k = 0.03;
  p.aero.c_lift_0 = 0.12;
  p.aero.c_drag_0 = 0.031;
  p.aero.c_pitch_0 = 0.05;
  return p;
}

std::vector<TwoStepSample> samples_from(const AircraftParams& truth, int n, std::mt19937& rng) {
  std::vector<TwoStepSample> out;
  for (int k = 0; k < n; ++k) {
    const Point pt = random_point(rng);
    out.push_back(TwoStepSample{pt.x, pt.u, coefficients_at(truth, pt.x, pt.u), std::nullopt});
  }
  return out;
}

Vec coeff_state(const State12& x, const CoefficientArray& c) {
  Vec out(kCoeffNumStates);
  out.head<12>() = x;
  for (int i = 0; i < kNumCoefficients; ++i) out(12 + i) = c[i];
  return out;
}

// ---------------------------------------------------------------------------------------------
// sim/aircraft's coefficient-driven forms

TEST(CoefficientDynamics, EqualDynamicsWhenTheCoefficientsComeFromEq35) {
  std::mt19937 rng(31);
  AircraftParams p;
  p.aero.c_drag_k = 0.03;
  p.thrust_incidence_rad = 0.04;
  p.thrust_offset_z_m = 0.02;
  for (int k = 0; k < 500; ++k) {
    const Point pt = random_point(rng);
    const AeroCoefficientValues<double> c = aero_coefficients(pt.x, pt.u, p);
    const State12 a = dynamics_from_coefficients(pt.x, pt.u, c, pt.wind, pt.wind_rate, p);
    const State12 b = dynamics(pt.x, pt.u, pt.wind, pt.wind_rate, p);
    for (int i = 0; i < 12; ++i) EXPECT_NEAR(a(i), b(i), 1e-12 * (1.0 + std::abs(b(i)))) << i;
    const State12 a_steady = dynamics_from_coefficients(pt.x, pt.u, c, pt.wind, p);
    const State12 b_steady = dynamics(pt.x, pt.u, pt.wind, p);
    EXPECT_EQ(a_steady, b_steady);
    const Vec3 fa = specific_force_from_coefficients(pt.x, pt.u, c, p);
    const Vec3 fb = specific_force_body(pt.x, pt.u, p);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(fa(i), fb(i), 1e-12 * (1.0 + std::abs(fb(i))));
    const ForcesAndMoments<double> fm = forces_and_moments(pt.x, pt.u, p);
    EXPECT_EQ(fm.coefficients.c_lift, c.c_lift);
    EXPECT_EQ(fm.coefficients.c_yaw, c.c_yaw);
  }
}

TEST(CoefficientDynamics, CoefficientsGivenOverrideTheParametersDerivatives) {
  // The coefficient forms ignore params.aero: any derivative values give the same result.
  std::mt19937 rng(32);
  const Point pt = random_point(rng);
  AircraftParams p1;
  AircraftParams p2;
  p2.aero.c_lift_alpha = 1.0;
  p2.aero.c_roll_p = -2.0;
  const AeroCoefficientValues<double> c{0.05, 0.01, 0.5, 0.002, -0.01, 0.001};
  EXPECT_EQ(dynamics_from_coefficients(pt.x, pt.u, c, pt.wind, p1),
            dynamics_from_coefficients(pt.x, pt.u, c, pt.wind, p2));
  // And a larger C_L is more lift: a more negative body-z specific force.
  AeroCoefficientValues<double> c_more = c;
  c_more.c_lift += 0.1;
  EXPECT_LT(specific_force_from_coefficients(pt.x, pt.u, c_more, p1)(2),
            specific_force_from_coefficients(pt.x, pt.u, c, p1)(2));
}

// ---------------------------------------------------------------------------------------------
// The 18-state model

TEST(CoeffModel, FIsRk4OfTheCoefficientDynamicsPlusARandomWalk) {
  const CoeffModel model;
  std::mt19937 rng(33);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int k = 0; k < 50; ++k) {
    const Point pt = random_point(rng);
    const CoefficientArray c = coefficients_at(AircraftParams{}, pt.x, pt.u);
    const Vec x = coeff_state(pt.x, c);
    const Vec next = coeff_f(model, x, Vec(pt.u), Vec::Zero(18));
    const State12 expected = rk4_step_from_coefficients(
        pt.x, pt.u, coefficient_values<double>(c), Vec3::Zero().eval(), AircraftParams{}, 0.05);
    for (int i = 0; i < 12; ++i) EXPECT_EQ(next(i), expected(i)) << i;
    Vec w(18);
    for (int i = 0; i < 18; ++i) w(i) = 0.01 * normal(rng);
    const Vec noisy = coeff_f(model, x, Vec(pt.u), w);
    for (int i = 0; i < 6; ++i) {
      EXPECT_EQ(next(12 + i), c[i]);
      EXPECT_EQ(noisy(12 + i), c[i] + w(12 + i));
    }
    for (int i = 0; i < 12; ++i) EXPECT_NEAR(noisy(i) - next(i), w(i), 1e-12);
  }
}

TEST(CoeffModel, HoldingTheCoefficientsOverAStepCostsWhatTheRandomWalkMustCover) {
  // The random walk holds the coefficients over each 0.05 s step, while eq. (35) moves them with
  // the state inside the step (above all C_l through C_l_p p^ as a roll rate decays, tau 0.12 s).
  // The difference after one step from a cruise-like state with moderate rates, against the
  // 34-state model; the coefficient process noise has to absorb the corresponding change of C.
  const CoeffModel coeff;
  const AeroModel aero;
  std::mt19937 rng(34);
  std::uniform_real_distribution<double> rate(-0.2, 0.2);
  std::uniform_real_distribution<double> surface(-0.05, 0.05);
  double worst_v = 0.0;
  double worst_rate = 0.0;
  for (int k = 0; k < 100; ++k) {
    State12 x;
    x << 25.0, 0.065, rate(rng), 0.07, rate(rng), 0.2, rate(rng), 1.0, 0.2 * rate(rng), 0.0, 0.0,
        300.0;
    Input u;
    u << 11.0, 0.005 + surface(rng), surface(rng), surface(rng), 0.0;
    const Vec a = coeff_f(coeff, coeff_state(x, coefficients_at(AircraftParams{}, x, u)),
                          Vec(u), Vec::Zero(18));
    Vec x34(34);
    x34 << x, table2_defaults();
    const Vec b = aero_f(aero, x34, Vec(u), Vec::Zero(34));
    worst_v = std::max(worst_v, std::abs(a(kV) - b(kV)));
    for (int i : {kP, kQ, kR}) worst_rate = std::max(worst_rate, std::abs(a(i) - b(i)));
  }
  std::printf("held vs eq. (35) coefficients over 0.05 s, |p, q, r| <= 0.2 rad/s: max |dV| "
              "%.2e m/s, max |d rate| %.2e rad/s\n", worst_v, worst_rate);
  EXPECT_LT(worst_v, 5e-3);
  EXPECT_LT(worst_rate, 0.1);  // mostly p: a 3 deg aileron gives 4 rad/s^2 of roll acceleration
}

TEST(CoeffModel, HEqualsTheAeroModelsHWhenTheCoefficientsComeFromEq35) {
  const CoeffModel coeff;
  const AeroModel aero;
  std::mt19937 rng(35);
  for (int k = 0; k < 20; ++k) {
    const Point pt = random_point(rng);
    const Vec xc = coeff_state(pt.x, coefficients_at(AircraftParams{}, pt.x, pt.u));
    Vec xa(34);
    xa << pt.x, table2_defaults();
    for (std::uint32_t mask = 0; mask < 32; ++mask) {
      const Vec yc = coeff_h(coeff, xc, Vec(pt.u), Vec::Zero(16), mask);
      const Vec ya = aero_h(aero, xa, Vec(pt.u), Vec::Zero(16), mask);
      ASSERT_EQ(yc.size(), ya.size());
      for (int i = 0; i < yc.size(); ++i) {
        EXPECT_NEAR(yc(i), ya(i), 1e-12 * (1.0 + std::abs(ya(i)))) << mask << " " << i;
      }
    }
  }
  // The accelerometer follows the coefficient states: +0.1 on C_L lowers a_z by q S 0.1 cos(a)/m.
  const Point pt = random_point(rng);
  CoefficientArray c = coefficients_at(AircraftParams{}, pt.x, pt.u);
  const Vec y0 = coeff_h(coeff, coeff_state(pt.x, c), Vec(pt.u), Vec::Zero(16), sim::kSensorAccel);
  c[kCoeffLift] += 0.1;
  const Vec y1 = coeff_h(coeff, coeff_state(pt.x, c), Vec(pt.u), Vec::Zero(16), sim::kSensorAccel);
  const double qbar = 0.5 * air_density(pt.x(kH), AircraftParams{}) * pt.x(kV) * pt.x(kV);
  EXPECT_NEAR(y1(2) - y0(2), -qbar * 0.72 * 0.1 * std::cos(pt.x(kAlpha)) / 13.2, 1e-10);
}

TEST(CoeffModel, DefaultsAndSampleExtraction) {
  const CoeffModel model;
  const Eigen::MatrixXd q = coeff_process_noise_sqrt(model);
  ASSERT_EQ(q.rows(), 18);
  EXPECT_TRUE(q.isDiagonal());
  EXPECT_NEAR(q(coefficient_state(kCoeffLift), coefficient_state(kCoeffLift)), 3.0 * 0.05, 1e-15);
  EXPECT_NEAR(q(kV, kV), 1.5 * 0.05, 1e-15);
  const Eigen::MatrixXd s0 =
      coeff_initial_sqrt_covariance(default_initial_state_sigma(), default_coefficient_sigma());
  ASSERT_EQ(s0.rows(), 18);
  EXPECT_EQ(s0(coefficient_state(kCoeffYaw), coefficient_state(kCoeffYaw)), 0.005);
  EXPECT_EQ(coefficient_names()[kCoeffRoll], "C_l");

  Vec x18(18);
  for (int i = 0; i < 18; ++i) x18(i) = i + 1.0;
  Vec u(5);
  u << 10, 0.1, 0.2, 0.3, 0.4;
  const TwoStepSample s = two_step_sample(x18, u);
  EXPECT_EQ(s.x(kH), 12.0);
  EXPECT_EQ(s.u(kFlap), 0.4);
  EXPECT_EQ(s.coefficients[kCoeffDrag], 13.0);
  EXPECT_EQ(s.coefficients[kCoeffYaw], 18.0);
  EXPECT_FALSE(s.x_moments.has_value());
  // Time-aligned: moments at the midpoint of the step, forces and coefficients at its end.
  const Vec previous = Vec::Zero(18);
  const TwoStepSample a = two_step_sample(x18, previous, u);
  EXPECT_EQ(a.x(kH), 12.0);
  ASSERT_TRUE(a.x_moments.has_value());
  EXPECT_EQ((*a.x_moments)(kH), 6.0);
  EXPECT_EQ(a.coefficients[kCoeffYaw], 18.0);
}

// ---------------------------------------------------------------------------------------------
// The least-squares fit

TEST(TwoStepFit, RecoversAllDerivativesExactlyFromNoiseFreeCoefficients) {
  std::mt19937 rng(41);
  const AircraftParams truth = perturbed_truth(rng);
  const std::vector<TwoStepSample> samples = samples_from(truth, 300, rng);
  const TwoStepFit fit = fit_derivatives(samples, truth);
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_EQ(fit.samples, 300);
  EXPECT_TRUE(fit.unidentifiable.empty());
  EXPECT_EQ(fit.value.size(), 22u);
  const Derivatives expected = derivatives_of(truth);
  for (int i = 0; i < kNumDerivatives; ++i) {
    const std::string& key = table2_keys()[i];
    EXPECT_NEAR(fit.value.at(key), expected(i), 1e-8) << key;
    EXPECT_LT(fit.std_error.at(key), 1e-8) << key;
  }
  for (int e = 0; e < kNumCoefficients; ++e) {
    EXPECT_LT(fit.residual_rms[e], 1e-12) << coefficient_names()[e];
    EXPECT_EQ(fit.rank[e], fit.unknowns[e]);
  }
  // apply_fit puts them back into a parameter set.
  const AircraftParams applied = apply_fit(fit, AircraftParams{});
  const Derivatives back = derivatives_of(applied);
  for (int i = 0; i < kNumDerivatives; ++i) EXPECT_NEAR(back(i), expected(i), 1e-8);
  EXPECT_EQ(applied.aero.c_lift_0, AircraftParams{}.aero.c_lift_0);  // not fitted
}

TEST(TwoStepFit, FitsTheConstantTermsAsInterceptsWhenAsked) {
  std::mt19937 rng(42);
  const AircraftParams truth = perturbed_truth(rng);
  const std::vector<TwoStepSample> samples = samples_from(truth, 300, rng);
  AircraftParams known = truth;  // the constants in `known` are now wrong and must not matter
  known.aero.c_lift_0 = 0.3;
  known.aero.c_drag_0 = 0.0;
  known.aero.c_pitch_0 = -0.1;
  TwoStepOptions options;
  options.fit_intercepts = true;
  const TwoStepFit fit = fit_derivatives(samples, known, options);
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_EQ(fit.value.size(), 28u);
  EXPECT_NEAR(fit.value.at("C_D_0"), 0.031, 1e-9);
  EXPECT_NEAR(fit.value.at("C_L_0"), 0.12, 1e-9);
  EXPECT_NEAR(fit.value.at("C_m_0"), 0.05, 1e-9);
  for (const char* key : {"C_Y_0", "C_l_0", "C_n_0"}) EXPECT_NEAR(fit.value.at(key), 0.0, 1e-9);
  const Derivatives expected = derivatives_of(truth);
  for (int i = 0; i < kNumDerivatives; ++i) {
    EXPECT_NEAR(fit.value.at(table2_keys()[i]), expected(i), 1e-8) << table2_keys()[i];
  }
  const AircraftParams applied = apply_fit(fit, AircraftParams{});
  EXPECT_NEAR(applied.aero.c_lift_0, 0.12, 1e-9);

  // Subtracting the wrong constants as known instead biases the fit: the default mode trusts
  // `known`, which is why it must be the filter's own configuration.
  const TwoStepFit biased = fit_derivatives(samples, known);
  EXPECT_GT(std::abs(biased.value.at("C_L_alpha") - truth.aero.c_lift_alpha), 1e-3);
}

TEST(TwoStepFit, StandardErrorsMatchTheSpreadOfTheEstimatesUnderNoise) {
  // Fixed design, 300 noise draws: the reported standard error equals the Monte Carlo standard
  // deviation of the estimates, and the truth lies within 3 standard errors almost always.
  std::mt19937 rng(43);
  const AircraftParams truth = perturbed_truth(rng);
  const std::vector<TwoStepSample> clean = samples_from(truth, 200, rng);
  const CoefficientArray noise_sigma{0.002, 0.002, 0.01, 0.0005, 0.001, 0.0003};
  std::normal_distribution<double> normal(0.0, 1.0);
  const Derivatives expected = derivatives_of(truth);
  const int runs = 300;
  Eigen::MatrixXd estimates(runs, kNumDerivatives);
  Eigen::MatrixXd errors(runs, kNumDerivatives);
  int within_3se = 0;
  int single_run_within = 0;
  for (int run = 0; run < runs; ++run) {
    std::vector<TwoStepSample> noisy = clean;
    for (TwoStepSample& s : noisy) {
      for (int e = 0; e < kNumCoefficients; ++e) s.coefficients[e] += noise_sigma[e] * normal(rng);
    }
    const TwoStepFit fit = fit_derivatives(noisy, truth);
    ASSERT_TRUE(fit.ok) << fit.message;
    for (int i = 0; i < kNumDerivatives; ++i) {
      const std::string& key = table2_keys()[i];
      estimates(run, i) = fit.value.at(key);
      errors(run, i) = fit.std_error.at(key);
      const bool inside = std::abs(fit.value.at(key) - expected(i)) < 3.0 * fit.std_error.at(key);
      within_3se += inside ? 1 : 0;
      if (run == 0) single_run_within += inside ? 1 : 0;
    }
    if (run == 0) {
      for (int e = 0; e < kNumCoefficients; ++e) {
        EXPECT_NEAR(fit.residual_rms[e], noise_sigma[e], 0.15 * noise_sigma[e]);
      }
    }
  }
  EXPECT_GE(single_run_within, 20);  // "the truth within 3 SE for most"
  EXPECT_GT(within_3se, 0.98 * runs * kNumDerivatives);
  std::printf("  derivative     truth      mean est   MC std     mean SE\n");
  for (int i = 0; i < kNumDerivatives; ++i) {
    const double mean = estimates.col(i).mean();
    const double sd = std::sqrt((estimates.col(i).array() - mean).square().sum() / (runs - 1));
    const double se = errors.col(i).mean();
    std::printf("  %-13s %9.4f  %9.4f  %9.2e  %9.2e\n", table2_keys()[i].c_str(), expected(i),
                mean, sd, se);
    EXPECT_NEAR(sd / se, 1.0, 0.15) << table2_keys()[i];
    EXPECT_NEAR(mean, expected(i), 4.0 * sd / std::sqrt(runs)) << table2_keys()[i];  // unbiased
  }
}

TEST(TwoStepFit, AnUnexcitedRudderIsReportedAndTheRestIsStillFitted) {
  std::mt19937 rng(44);
  const AircraftParams truth = perturbed_truth(rng);
  std::vector<TwoStepSample> samples;
  for (int k = 0; k < 200; ++k) {
    Point pt = random_point(rng);
    pt.u(kRudder) = 0.0;
    samples.push_back(TwoStepSample{pt.x, pt.u, coefficients_at(truth, pt.x, pt.u), std::nullopt});
  }
  const TwoStepFit fit = fit_derivatives(samples, truth);
  EXPECT_FALSE(fit.ok);
  EXPECT_EQ(fit.unidentifiable,
            (std::vector<std::string>{"C_Y_delta_r", "C_l_delta_r", "C_n_delta_r"}));
  EXPECT_NE(fit.message.find("C_l_delta_r"), std::string::npos) << fit.message;
  std::printf("message: %s\n", fit.message.c_str());
  const Derivatives expected = derivatives_of(truth);
  for (int i = 0; i < kNumDerivatives; ++i) {
    const std::string& key = table2_keys()[i];
    if (i == kCYDeltaR || i == kClDeltaR || i == kCnDeltaR) {
      EXPECT_TRUE(std::isnan(fit.value.at(key))) << key;
      EXPECT_TRUE(std::isinf(fit.std_error.at(key))) << key;
    } else {
      EXPECT_NEAR(fit.value.at(key), expected(i), 1e-8) << key;
    }
  }
  EXPECT_EQ(fit.rank[kCoeffRoll], 4);
  // apply_fit keeps the base's rudder derivatives.
  const AircraftParams applied = apply_fit(fit, AircraftParams{});
  EXPECT_EQ(applied.aero.c_roll_delta_r, AircraftParams{}.aero.c_roll_delta_r);
  EXPECT_NEAR(applied.aero.c_roll_delta_a, truth.aero.c_roll_delta_a, 1e-8);
}

TEST(TwoStepFit, CollinearControlsAreReportedForTheEquationsTheyShare) {
  // A mixer that always moves the rudder with the aileron (dr = 0.5 da): C_l and C_n cannot
  // separate the two; C_Y (no aileron term) can still identify C_Y_delta_r.
  std::mt19937 rng(45);
  const AircraftParams truth = perturbed_truth(rng);
  std::vector<TwoStepSample> samples;
  for (int k = 0; k < 200; ++k) {
    Point pt = random_point(rng);
    pt.u(kRudder) = 0.5 * pt.u(kAileron);
    samples.push_back(TwoStepSample{pt.x, pt.u, coefficients_at(truth, pt.x, pt.u), std::nullopt});
  }
  const TwoStepFit fit = fit_derivatives(samples, truth);
  EXPECT_FALSE(fit.ok);
  EXPECT_EQ(fit.unidentifiable, (std::vector<std::string>{"C_l_delta_r", "C_l_delta_a",
                                                          "C_n_delta_r", "C_n_delta_a"}));
  EXPECT_NEAR(fit.value.at("C_Y_delta_r"), truth.aero.c_side_delta_r, 1e-8);
  EXPECT_NEAR(fit.value.at("C_l_p"), truth.aero.c_roll_p, 1e-8);
  EXPECT_NEAR(fit.value.at("C_n_beta"), truth.aero.c_yaw_beta, 1e-8);
}

TEST(TwoStepFit, TooFewOrInvalidSamplesFailWithAMessageNotACrash) {
  std::mt19937 rng(46);
  const AircraftParams truth;
  const TwoStepFit empty = fit_derivatives({}, truth);
  EXPECT_FALSE(empty.ok);
  EXPECT_FALSE(empty.message.empty());

  const std::vector<TwoStepSample> few = samples_from(truth, 4, rng);
  const TwoStepFit f4 = fit_derivatives(few, truth);
  EXPECT_FALSE(f4.ok);
  EXPECT_NE(f4.message.find("no residual"), std::string::npos) << f4.message;
  // Four samples still determine the two-term drag equation, with a residual left for errors.
  EXPECT_NEAR(f4.value.at("C_D_alpha"), truth.aero.c_drag_alpha, 1e-8);
  EXPECT_TRUE(std::isfinite(f4.std_error.at("C_D_alpha")));

  std::vector<TwoStepSample> bad = samples_from(truth, 50, rng);
  bad[7].coefficients[kCoeffPitch] = std::nan("");
  const TwoStepFit fnan = fit_derivatives(bad, truth);
  EXPECT_FALSE(fnan.ok);
  EXPECT_NE(fnan.message.find("sample 7"), std::string::npos) << fnan.message;
  EXPECT_TRUE(fnan.value.empty());

  bad = samples_from(truth, 50, rng);
  bad[3].x(kV) = 0.0;
  EXPECT_NE(fit_derivatives(bad, truth).message.find("sample 3"), std::string::npos);

  TwoStepOptions o;
  o.rank_tolerance = 0.0;
  EXPECT_FALSE(fit_derivatives(samples_from(truth, 50, rng), truth, o).ok);
}

TEST(TwoStepFit, FromTheCoefficientModelsStateAlongAFlight) {
  // Step 1 stood in for by the truth: the 18-state vector holding the true coefficients along a
  // simulated manoeuvre (RK4 of the truth model, all controls moving), sampled at 20 Hz, then
  // step 2. Checks the plumbing from an 18-state estimate to the fit.
  std::mt19937 rng(47);
  const AircraftParams truth = perturbed_truth(rng);
  State12 x;
  x << 25.0, 0.07, 0.0, 0.07, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 500.0;
  std::vector<TwoStepSample> samples;
  for (int k = 0; k < 400; ++k) {
    const double t = 0.05 * k;
    Input u;
    u << 11.0 + 2.0 * std::sin(0.7 * t), 0.005 + 0.03 * std::sin(1.3 * t),
        0.04 * std::sin(2.1 * t), 0.04 * std::sin(1.7 * t + 1.0), 0.03 * (1.0 + std::sin(0.5 * t));
    const Vec x18 = coeff_state(x, coefficients_at(truth, x, u));
    samples.push_back(two_step_sample(x18, Vec(u)));
    x = rk4_step(x, u, Vec3::Zero().eval(), truth, 0.05);
  }
  const TwoStepFit fit = fit_derivatives(samples, truth);
  ASSERT_TRUE(fit.ok) << fit.message;
  const Derivatives expected = derivatives_of(truth);
  for (int i = 0; i < kNumDerivatives; ++i) {
    EXPECT_NEAR(fit.value.at(table2_keys()[i]), expected(i), 1e-7) << table2_keys()[i];
  }
}

TEST(TwoStepFit, MomentEquationsUseTheMomentStateWhenGiven) {
  // Force coefficients generated at x, moment coefficients at a different state x_moments: the
  // fit recovers everything exactly only if it routes each equation to its own state.
  std::mt19937 rng(48);
  const AircraftParams truth = perturbed_truth(rng);
  std::vector<TwoStepSample> samples;
  for (int k = 0; k < 200; ++k) {
    const Point a = random_point(rng);
    const Point b = random_point(rng);
    const CoefficientArray ca = coefficients_at(truth, a.x, a.u);
    const CoefficientArray cb = coefficients_at(truth, b.x, a.u);
    samples.push_back(TwoStepSample{a.x, a.u, {ca[0], ca[1], ca[2], cb[3], cb[4], cb[5]}, b.x});
  }
  const TwoStepFit fit = fit_derivatives(samples, truth);
  ASSERT_TRUE(fit.ok) << fit.message;
  const Derivatives expected = derivatives_of(truth);
  for (int i = 0; i < kNumDerivatives; ++i) {
    EXPECT_NEAR(fit.value.at(table2_keys()[i]), expected(i), 1e-8) << table2_keys()[i];
  }
  // Without x_moments the moment equations are wrong (and their residuals show it).
  for (TwoStepSample& s : samples) s.x_moments.reset();
  const TwoStepFit wrong = fit_derivatives(samples, truth);
  EXPECT_GT(wrong.residual_rms[kCoeffRoll], 1e-3);
  EXPECT_LT(wrong.residual_rms[kCoeffLift], 1e-12);
}

TEST(TwoStepFit, AutocorrelatedResidualsWidenTheStandardErrors) {
  // Samples along a flight (smooth regressors) with AR(1) coefficient noise, rho = 0.8, as a
  // filter's estimates have: the plain OLS errors are too small by about sqrt((1+rho)/(1-rho)) =
  // 3; the corrected ones match the Monte Carlo spread to within the AR(1) approximation.
  std::mt19937 rng(49);
  const AircraftParams truth = perturbed_truth(rng);
  State12 x;
  x << 25.0, 0.07, 0.0, 0.07, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 500.0;
  std::vector<TwoStepSample> clean;
  for (int k = 0; k < 600; ++k) {
    const double t = 0.05 * k;
    Input u;
    u << 11.0 + 2.0 * std::sin(0.7 * t), 0.005 + 0.03 * std::sin(1.3 * t),
        0.04 * std::sin(2.1 * t), 0.04 * std::sin(1.7 * t + 1.0), 0.03 * (1.0 + std::sin(0.5 * t));
    clean.push_back(TwoStepSample{x, u, coefficients_at(truth, x, u), std::nullopt});
    x = rk4_step(x, u, Vec3::Zero().eval(), truth, 0.05);
  }
  const double rho = 0.8;
  const CoefficientArray sigma{0.002, 0.002, 0.01, 0.0005, 0.001, 0.0003};
  std::normal_distribution<double> normal(0.0, 1.0);
  TwoStepOptions plain;
  plain.autocorrelation_correction = false;
  const int runs = 200;
  Eigen::MatrixXd est(runs, kNumDerivatives), se(runs, kNumDerivatives),
      se_plain(runs, kNumDerivatives);
  for (int run = 0; run < runs; ++run) {
    std::vector<TwoStepSample> noisy = clean;
    CoefficientArray e{};
    for (int e_i = 0; e_i < kNumCoefficients; ++e_i) e[e_i] = sigma[e_i] * normal(rng);
    for (TwoStepSample& s : noisy) {
      for (int c = 0; c < kNumCoefficients; ++c) {
        e[c] = rho * e[c] + std::sqrt(1.0 - rho * rho) * sigma[c] * normal(rng);
        s.coefficients[c] += e[c];
      }
    }
    const TwoStepFit fit = fit_derivatives(noisy, truth);
    const TwoStepFit fit_plain = fit_derivatives(noisy, truth, plain);
    ASSERT_TRUE(fit.ok) << fit.message;
    if (run == 0) {
      EXPECT_NEAR(fit.residual_autocorrelation[kCoeffRoll], rho, 0.1);
    }
    for (int i = 0; i < kNumDerivatives; ++i) {
      est(run, i) = fit.value.at(table2_keys()[i]);
      se(run, i) = fit.std_error.at(table2_keys()[i]);
      se_plain(run, i) = fit_plain.std_error.at(table2_keys()[i]);
    }
  }
  double worst_plain = 0.0;
  double worst_corrected = 0.0;
  for (int i = 0; i < kNumDerivatives; ++i) {
    const double mean = est.col(i).mean();
    const double sd = std::sqrt((est.col(i).array() - mean).square().sum() / (runs - 1));
    const double ratio_plain = sd / se_plain.col(i).mean();
    const double ratio = sd / se.col(i).mean();
    worst_plain = std::max(worst_plain, std::abs(std::log(ratio_plain)));
    worst_corrected = std::max(worst_corrected, std::abs(std::log(ratio)));
    EXPECT_GT(ratio_plain, 1.8) << table2_keys()[i];  // plain OLS: far too optimistic
    EXPECT_NEAR(ratio, 1.0, 0.3) << table2_keys()[i];
  }
  std::printf("AR(1) rho 0.8: worst MC std / SE ratio, plain %.2f, corrected %.2f (log-symmetric)\n",
              std::exp(worst_plain), std::exp(worst_corrected));
}

}  // namespace
}  // namespace ocp::spf
