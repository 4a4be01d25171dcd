// SrEsmf on small models: the linear oracle (full-covariance set-membership formulas), the
// guarantee on a nonlinear pendulum over many seeded runs, volume against trace mode on the same
// step, the delta check with an injected sensor fault, reachable sets, statuses and options.
#include "sr_esmf.hpp"

#include "test_models.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp::esmf {
namespace {

using test::LinearModel;
using test::Pendulum;
using test::sample_in_ellipsoid;
using test::VectorMeasurement;

constexpr double kDt = 0.05;
constexpr double kInsideTolerance = 1e-9;

double pendulum_input(int k) { return 0.5 * std::sin(0.3 * k * kDt); }

LinearModel make_linear_model() {
  LinearModel m;
  m.a << 1.0, 0.05, 0.0, -0.2, 0.95, 0.05, 0.0, 0.1, 0.9;
  m.b << 0.0, 0.05, 0.02;
  m.c << 1.0, 0.0, 0.0, 0.0, 0.5, 1.0;
  m.q_sqrt << 0.01, 0.0, 0.0, 0.002, 0.02, 0.0, 0.0, 0.001, 0.01;
  m.r_sqrt << 0.1, 0.0, 0.02, 0.05;
  return m;
}

TEST(SrEsmf, LinearModelMatchesTheFullCovarianceSetMembershipFilter) {
  // With a linear model the remainders vanish and B1-B15 are the linear set-membership filter
  // (Schweppe; Scholte and Campbell's level form). Oracle in full covariances, fixed beta, rho.
  const LinearModel model = make_linear_model();
  for (const bool renormalize : {false, true}) {
  SCOPED_TRACE(renormalize ? "level renormalised at each prediction" : "level carried (B15)");
  SrEsmfOptions o;
  o.renormalize_level = renormalize;
  o.parameter_choice = ParameterChoice::kFixed;
  o.fixed_beta = 0.3;
  o.fixed_rho = 0.6;
  o.rounding_margin = 0.0;  // exact zero remainder, so Q_hat = Q, R_hat = R
  SrEsmf filter(model, o);
  Eigen::Vector3d x(0.2, -0.1, 0.3);
  Eigen::Matrix3d sigma = Eigen::Vector3d(0.5, 0.4, 0.3).asDiagonal();
  sigma = sigma * sigma;
  double delta = 0.0;
  filter.initialize(x, Eigen::Matrix3d(sigma.llt().matrixL()));
  const Eigen::Matrix3d q = model.q_sqrt * model.q_sqrt.transpose();
  const Eigen::Matrix2d r = model.r_sqrt * model.r_sqrt.transpose();
  for (int k = 0; k < 60; ++k) {
    const double u = std::sin(0.1 * k);
    if (renormalize) {
      sigma *= 1.0 - delta;
      delta = 0.0;
    }
    const PredictStatus ps = filter.predict(u, kDt);
    ASSERT_TRUE(ps.ok());
    EXPECT_DOUBLE_EQ(ps.beta, 0.3);
    x = model.a * x + model.b * u;
    sigma = model.a * sigma * model.a.transpose() / (1.0 - o.fixed_beta) + q / o.fixed_beta;
    delta *= 1.0 - o.fixed_beta;

    EXPECT_LT((filter.center() - x).norm(), 1e-10 * (1.0 + x.norm())) << "predict, step " << k;
    EXPECT_LT((filter.shape_sqrt_bar() * filter.shape_sqrt_bar().transpose() - sigma).norm(),
              1e-10 * sigma.norm()) << "predict, step " << k;
    const Eigen::Vector2d y(0.1 * std::cos(0.2 * k), 0.05 * k / 60.0);
    const Status s = filter.update(VectorMeasurement{y});
    ASSERT_EQ(s.code, StatusCode::kOk) << to_string(s.code);
    EXPECT_EQ(s.rho, o.fixed_rho);
    EXPECT_EQ(s.beta_r, 1.0);
    const double rho = o.fixed_rho;
    const Eigen::Matrix3d p = sigma / (1.0 - rho);
    const Eigen::Matrix2d sm = model.c * p * model.c.transpose() + r / rho;
    const Eigen::Vector2d e = y - model.c * x;
    const Eigen::Matrix<double, 3, 2> gain = p * model.c.transpose() * sm.inverse();
    x += gain * e;
    sigma = p - gain * model.c * p;
    delta = (1.0 - rho) * delta + e.dot(sm.inverse() * e);

    EXPECT_LT((filter.center() - x).norm(), 1e-10 * (1.0 + x.norm())) << "step " << k;
    const Eigen::Matrix3d got = filter.shape_sqrt_bar() * filter.shape_sqrt_bar().transpose();
    EXPECT_LT((got - sigma).norm(), 1e-10 * sigma.norm()) << "step " << k;
    EXPECT_NEAR(filter.delta(), delta, 1e-10) << "step " << k;
    EXPECT_NEAR(s.delta, delta, 1e-10);
    // B14: the set's own shape is (1 - delta) Sigmabar.
    const Eigen::Matrix3d own = filter.shape_sqrt() * filter.shape_sqrt().transpose();
    EXPECT_LT((own - (1.0 - delta) * sigma).norm(), 1e-10 * sigma.norm());
  }
  }
}

struct RunStats {
  int steps = 0;
  int inside = 0;
  int not_ok = 0;
  double sum_axis_theta = 0.0;
  double sum_axis_omega = 0.0;
};

// One seeded run: x_k+1 = f(x_k, u_k) + w_k, y = h(x) + v with w, v in their ellipsoids (on the
// boundary half of the time), x_0 in the initial set. Counts the steps whose true state is in
// the predicted and in the updated set.
RunStats run_pendulum(const SrEsmfOptions& options, std::uint64_t seed, int steps,
                      RemainderMethod method = RemainderMethod::kDirectional) {
  Pendulum model;
  model.set_remainder_method(method);
  sim::NoiseRng rng(seed);
  const Eigen::Matrix2d s0 = Eigen::Vector2d(0.2, 0.3).asDiagonal();
  Eigen::Vector2d x_true(1.0, 0.0);
  SrEsmf filter(model, options);
  filter.initialize(x_true - sample_in_ellipsoid<2>(rng, s0), s0);
  const Eigen::Matrix2d q = model.process_bound_sqrt(kDt);
  const Eigen::Matrix2d r = model.measurement_bound_sqrt(VectorMeasurement{});
  RunStats st;
  for (int k = 0; k < steps; ++k) {
    const double u = pendulum_input(k);
    x_true = model.f(x_true, u, kDt) + sample_in_ellipsoid<2>(rng, q);
    if (!filter.predict(u, kDt).ok()) ++st.not_ok;
    ++st.steps;
    if (filter.ellipsoid().contains(x_true, kInsideTolerance)) ++st.inside;
    const Eigen::VectorXd y = model.h(x_true, u, VectorMeasurement{}) + sample_in_ellipsoid<2>(rng, r);
    const Status s = filter.update(VectorMeasurement{y});
    if (s.code != StatusCode::kOk) ++st.not_ok;
    ++st.steps;
    if (filter.ellipsoid().contains(x_true, kInsideTolerance)) ++st.inside;
    st.sum_axis_theta += filter.ellipsoid().half_widths()(0);
    st.sum_axis_omega += filter.ellipsoid().half_widths()(1);
  }
  return st;
}

TEST(SrEsmf, GuaranteeOnANonlinearPendulumOverFiftySeededRuns) {
  struct Case {
    const char* name;
    ParameterChoice choice;
    bool center_remainder;
  };
  for (const Case& c : {Case{"trace", ParameterChoice::kTrace, false},
                        Case{"volume", ParameterChoice::kVolume, false},
                        Case{"trace, centred remainder", ParameterChoice::kTrace, true},
                        Case{"volume, centred remainder", ParameterChoice::kVolume, true}}) {
    SrEsmfOptions o;
    o.parameter_choice = c.choice;
    o.center_remainder = c.center_remainder;
    int steps = 0;
    int inside = 0;
    int not_ok = 0;
    double theta = 0.0;
    double omega = 0.0;
    for (std::uint64_t seed = 1; seed <= 50; ++seed) {
      const RunStats st = run_pendulum(o, seed, 300);
      steps += st.steps;
      inside += st.inside;
      not_ok += st.not_ok;
      theta += st.sum_axis_theta;
      omega += st.sum_axis_omega;
    }
    EXPECT_EQ(inside, steps) << c.name;
    EXPECT_EQ(not_ok, 0) << c.name;
    std::printf("[ pendulum ] %-26s inside %d/%d, mean half-width theta %.4f rad, omega %.4f rad/s\n",
                c.name, inside, steps, theta / (steps / 2), omega / (steps / 2));
  }
}

TEST(SrEsmf, GuaranteeWithTheFullHessianRemainder) {
  SrEsmfOptions o;
  int steps = 0;
  int inside = 0;
  for (std::uint64_t seed = 101; seed <= 110; ++seed) {
    const RunStats st = run_pendulum(o, seed, 200, RemainderMethod::kFullHessian);
    steps += st.steps;
    inside += st.inside;
    EXPECT_EQ(st.not_ok, 0);
  }
  EXPECT_EQ(inside, steps);
}

TEST(SrEsmf, TheBoundsAreNotUseless) {
  // "Guaranteed" is not bought with a useless set: after the initial transient the pendulum's
  // set is a few times the measurement bound wide, not the initial 0.2 rad.
  SrEsmfOptions o;
  const RunStats st = run_pendulum(o, 7, 300);
  EXPECT_LT(st.sum_axis_theta / (st.steps / 2), 0.12);
  EXPECT_LT(st.sum_axis_omega / (st.steps / 2), 0.5);
}

TEST(SrEsmf, VolumeModeGivesASmallerOrEqualDeterminantThanTraceModeOnTheSameStep) {
  // From the same set before each step, predict (and then update) once in trace and once in
  // volume mode; the volume result's determinant is never larger. The run itself follows trace.
  Pendulum model;
  SrEsmfOptions trace_options;
  SrEsmfOptions volume_options;
  volume_options.parameter_choice = ParameterChoice::kVolume;
  sim::NoiseRng rng(42);
  const Eigen::Matrix2d s0 = Eigen::Vector2d(0.2, 0.3).asDiagonal();
  Eigen::Vector2d x_true(1.0, 0.0);
  SrEsmf filter(model, trace_options);
  filter.initialize(x_true - sample_in_ellipsoid<2>(rng, s0), s0);
  int predict_strict = 0;
  int update_strict = 0;
  const int steps = 300;
  for (int k = 0; k < steps; ++k) {
    const double u = pendulum_input(k);
    x_true = model.f(x_true, u, kDt) + sample_in_ellipsoid<2>(rng, Eigen::Matrix2d(model.process_bound_sqrt(kDt)));
    const LevelSet<2> before = filter.level_set();
    PredictStatus st_t;
    PredictStatus st_v;
    const LevelSet<2> pt = predict_set(model, trace_options, before, u, kDt, &st_t);
    const LevelSet<2> pv = predict_set(model, volume_options, before, u, kDt, &st_v);
    ASSERT_TRUE(st_t.ok() && st_v.ok());
    // The determinant of the predicted set the state is in, (1 - delta) Sigma_k+1,k.
    const double ld_t = test::log_det(pt.ellipsoid().shape_sqrt);
    const double ld_v = test::log_det(pv.ellipsoid().shape_sqrt);
    EXPECT_LE(ld_v, ld_t + 1e-12 * std::abs(ld_t)) << "predict, step " << k;
    if (ld_v < ld_t - 1e-9) ++predict_strict;

    filter.predict(u, kDt);
    const Eigen::VectorXd y = model.h(x_true, u, VectorMeasurement{}) +
                              sample_in_ellipsoid<2>(rng, Eigen::Matrix2d(model.measurement_bound_sqrt({})));
    SrEsmf volume_filter(model, volume_options);
    volume_filter.initialize(filter.center(), filter.shape_sqrt());
    SrEsmf trace_filter(model, trace_options);
    trace_filter.initialize(filter.center(), filter.shape_sqrt());
    ASSERT_EQ(volume_filter.update(VectorMeasurement{y}, u).code, StatusCode::kOk);
    ASSERT_EQ(trace_filter.update(VectorMeasurement{y}, u).code, StatusCode::kOk);
    const double ud_t = test::log_det(trace_filter.shape_sqrt());
    const double ud_v = test::log_det(volume_filter.shape_sqrt());
    EXPECT_LE(ud_v, ud_t + 1e-12 * std::abs(ud_t)) << "update, step " << k;
    if (ud_v < ud_t - 1e-9) ++update_strict;
    filter.update(VectorMeasurement{y});
  }
  // Not a tie by construction: the criteria differ on most steps.
  EXPECT_GT(predict_strict, steps / 2);
  EXPECT_GT(update_strict, steps / 2);
}

TEST(SrEsmf, InjectedSensorFaultFlagsDeltaAndTheFilterRecovers) {
  Pendulum model;
  sim::NoiseRng rng(3);
  const Eigen::Matrix2d s0 = Eigen::Vector2d(0.2, 0.3).asDiagonal();
  Eigen::Vector2d x_true(1.0, 0.0);
  SrEsmf filter(model, SrEsmfOptions{});
  filter.initialize(x_true - sample_in_ellipsoid<2>(rng, s0), s0);
  const int fault_step = 120;
  int disjoint_flags = 0;
  int outside_after_recovery = 0;
  double width_before = 0.0;
  double width_after = 0.0;
  for (int k = 0; k < 300; ++k) {
    const double u = pendulum_input(k);
    x_true = model.f(x_true, u, kDt) + sample_in_ellipsoid<2>(rng, Eigen::Matrix2d(model.process_bound_sqrt(kDt)));
    ASSERT_TRUE(filter.predict(u, kDt).ok());
    Eigen::VectorXd y = model.h(x_true, u, VectorMeasurement{}) +
                        sample_in_ellipsoid<2>(rng, Eigen::Matrix2d(model.measurement_bound_sqrt({})));
    if (k == fault_step) y(0) += 100.0 * model.params().measurement_semi_axes(0);  // 100 bounds off
    const Status s = filter.update(VectorMeasurement{y});
    if (k == fault_step) {
      EXPECT_TRUE(s.sets_disjoint);
      EXPECT_GE(s.delta_max, 1.0);
      EXPECT_EQ(s.code, StatusCode::kDisjointInflated);
      EXPECT_GT(s.inflation_steps, 0);
      EXPECT_LT(s.delta, 1.0);
    }
    if (s.sets_disjoint) ++disjoint_flags;
    if (k >= fault_step + 20 && !filter.ellipsoid().contains(x_true, kInsideTolerance)) {
      ++outside_after_recovery;
    }
    if (k >= fault_step - 40 && k < fault_step) width_before += filter.ellipsoid().half_widths().sum();
    if (k >= 260) width_after += filter.ellipsoid().half_widths().sum();
  }
  EXPECT_EQ(outside_after_recovery, 0);
  // One fault, one flag (plus, at most, a few while the set settles back).
  EXPECT_GE(disjoint_flags, 1);
  EXPECT_LE(disjoint_flags, 3);
  EXPECT_EQ(filter.counters().disjoint_updates, static_cast<std::uint64_t>(disjoint_flags));
  // The set is back to its pre-fault size.
  EXPECT_LT(width_after / 40.0, 1.5 * width_before / 40.0);
}

TEST(SrEsmf, ReachableSetsAreIteratedPredictionsAndHoldSampledTrajectories) {
  Pendulum model;
  SrEsmf filter(model, SrEsmfOptions{});
  const Eigen::Matrix2d s0 = Eigen::Vector2d(0.05, 0.1).asDiagonal();
  const Eigen::Vector2d x0(0.8, -0.3);
  filter.initialize(x0, s0);
  std::vector<double> inputs;
  for (int k = 0; k < 20; ++k) inputs.push_back(pendulum_input(k));
  std::vector<PredictStatus> statuses;
  const std::vector<Ellipsoid<2>> sets = filter.reachable_sets(inputs, kDt, &statuses);
  ASSERT_EQ(sets.size(), inputs.size());
  ASSERT_EQ(statuses.size(), inputs.size());
  // The filter is unchanged, and predict() k times gives the k-th set.
  EXPECT_EQ(filter.center(), x0);
  SrEsmf copy = filter;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    ASSERT_TRUE(copy.predict(inputs[k], kDt).ok());
    EXPECT_LT((copy.center() - sets[k].center).norm(), 1e-14);
    EXPECT_LT((copy.shape_sqrt() - sets[k].shape_sqrt).norm(), 1e-14);
  }
  // 2000 trajectories from the initial set with bounded disturbances stay in every set.
  sim::NoiseRng rng(9);
  const Eigen::Matrix2d q = model.process_bound_sqrt(kDt);
  for (int t = 0; t < 2000; ++t) {
    Eigen::Vector2d x = x0 + sample_in_ellipsoid<2>(rng, s0);
    for (std::size_t k = 0; k < inputs.size(); ++k) {
      x = model.f(x, inputs[k], kDt) + sample_in_ellipsoid<2>(rng, q);
      ASSERT_TRUE(sets[k].contains(x, kInsideTolerance)) << "trajectory " << t << " step " << k;
    }
  }
  // The sets grow (no measurements).
  EXPECT_GT(sets.back().half_widths().sum(), sets.front().half_widths().sum());
}

TEST(SrEsmf, StatusesInsteadOfExceptions) {
  Pendulum model;
  SrEsmf filter(model, SrEsmfOptions{});
  EXPECT_EQ(filter.predict(0.0, kDt).code, StatusCode::kNotInitialized);
  EXPECT_EQ(filter.update(VectorMeasurement{Eigen::VectorXd::Zero(2)}).code,
            StatusCode::kNotInitialized);
  filter.initialize(Eigen::Vector2d(0.1, 0.0), Eigen::Matrix2d::Identity() * 0.1);
  EXPECT_EQ(filter.predict(0.0, 0.0).code, StatusCode::kBadInput);
  EXPECT_EQ(filter.predict(0.0, std::nan("")).code, StatusCode::kBadInput);
  EXPECT_EQ(filter.update(VectorMeasurement{Eigen::VectorXd()}).code, StatusCode::kNoRows);
  EXPECT_EQ(filter.update(VectorMeasurement{Eigen::Vector2d(std::nan(""), 0.0)}).code,
            StatusCode::kBadInput);
  EXPECT_EQ(filter.update(VectorMeasurement{Eigen::Vector3d::Zero()}).code, StatusCode::kBadInput);
  EXPECT_EQ(filter.counters().bad_inputs, 4u);
  EXPECT_EQ(filter.center(), Eigen::Vector2d(0.1, 0.0));  // the set is kept
}

TEST(SrEsmf, OptionsAreValidatedWithTheFieldName) {
  const auto message = [](const SrEsmfOptions& o) {
    try {
      validate_options(o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  SrEsmfOptions o;
  EXPECT_EQ(message(o), "");
  o.fixed_rho = 1.0;
  EXPECT_EQ(message(o), "SrEsmfOptions.fixed_rho = 1: expected a value in (0, 1)");
  o = SrEsmfOptions{};
  o.inflation_factor = 0.5;
  EXPECT_NE(message(o).find("SrEsmfOptions.inflation_factor = 0.5"), std::string::npos);
  o = SrEsmfOptions{};
  o.search.grid_points = 1;
  EXPECT_NE(message(o).find("search.grid_points"), std::string::npos);
  EXPECT_THROW({ SrEsmf bad(Pendulum{}, o); }, std::invalid_argument);
}

}  // namespace
}  // namespace ocp::esmf
