// Tests of the fixed-lag unscented RTS smoother (smoother.hpp) against an independent oracle:
// for a linear Gaussian model the unscented transform is exact, so the smoothed means are the
// solution of the batch least-squares problem over every state of the window (the maximum a
// posteriori trajectory), solved here from its normal equations.
#include "smoother.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <random>
#include <vector>

namespace ocp::spf {
namespace {

struct LinearCase {
  Mat A, H, sqrt_Q, sqrt_R, P0;
  Vec m0;
  std::vector<Vec> y;  // y[k] measures x_k, k = 1 .. N (y[0] unused)
};

LinearCase make_case(int n, int steps, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  LinearCase c;
  c.A = Mat::Identity(n, n);
  for (int i = 0; i + 1 < n; ++i) c.A(i, i + 1) = 0.1;  // a chain of integrators
  c.A(n - 1, 0) = -0.05;
  c.H = Mat::Zero(1, n);
  c.H(0, 0) = 1.0;  // only the first state measured: the others need the smoother most
  c.sqrt_Q = (Vec(n).setConstant(0.05)).asDiagonal();
  c.sqrt_R = Mat::Constant(1, 1, 0.2);
  c.P0 = Mat::Identity(n, n);
  c.m0 = Vec::Zero(n);
  Vec x = Vec::Zero(n);
  for (int i = 0; i < n; ++i) x(i) = g(rng);
  c.y.resize(static_cast<std::size_t>(steps) + 1);
  for (int k = 1; k <= steps; ++k) {
    Vec w(n);
    for (int i = 0; i < n; ++i) w(i) = 0.05 * g(rng);
    x = c.A * x + w;
    c.y[static_cast<std::size_t>(k)] = c.H * x + Vec::Constant(1, 0.2 * g(rng));
  }
  return c;
}

// The MAP trajectory x_0 .. x_last from the prior on x_0, the dynamics and y_1 .. y_last.
std::vector<Vec> batch_smoothed(const LinearCase& c, int last) {
  const auto n = static_cast<int>(c.A.rows());
  const int m = n * (last + 1);
  Mat J = Mat::Zero(m, m);
  Vec b = Vec::Zero(m);
  const Mat Qi = (c.sqrt_Q * c.sqrt_Q.transpose()).inverse();
  const Mat Ri = (c.sqrt_R * c.sqrt_R.transpose()).inverse();
  J.block(0, 0, n, n) += c.P0.inverse();
  b.segment(0, n) += c.P0.inverse() * c.m0;
  for (int k = 0; k < last; ++k) {
    // (x_{k+1} - A x_k)^T Qi (x_{k+1} - A x_k)
    const int i = n * k, j = n * (k + 1);
    J.block(i, i, n, n) += c.A.transpose() * Qi * c.A;
    J.block(j, j, n, n) += Qi;
    J.block(i, j, n, n) -= c.A.transpose() * Qi;
    J.block(j, i, n, n) -= Qi * c.A;
  }
  for (int k = 1; k <= last; ++k) {
    const int j = n * k;
    J.block(j, j, n, n) += c.H.transpose() * Ri * c.H;
    b.segment(j, n) += c.H.transpose() * Ri * c.y[static_cast<std::size_t>(k)];
  }
  const Vec x = J.ldlt().solve(b);
  std::vector<Vec> out;
  for (int k = 0; k <= last; ++k) out.push_back(x.segment(n * k, n));
  return out;
}

// A Kalman filter (exact for the linear case) feeding the smoother; returns what it emitted
// (in order) and leaves the smoother holding its window.
std::vector<Vec> run(const LinearCase& c, int steps, FixedLagSmoother& s) {
  Vec x = c.m0;
  Mat P = c.P0;
  std::vector<Vec> emitted;
  auto take = [&](const std::vector<Vec>& v) { emitted.insert(emitted.end(), v.begin(), v.end()); };
  take(s.push(x));
  const Mat Q = c.sqrt_Q * c.sqrt_Q.transpose(), R = c.sqrt_R * c.sqrt_R.transpose();
  for (int k = 1; k <= steps; ++k) {
    const Mat S = P.llt().matrixL();
    s.predict(x, S, [&](const Vec& v) { return Vec(c.A * v); }, c.sqrt_Q);
    x = c.A * x;
    P = c.A * P * c.A.transpose() + Q;
    const Mat K = P * c.H.transpose() * (c.H * P * c.H.transpose() + R).inverse();
    x += K * (c.y[static_cast<std::size_t>(k)] - c.H * x);
    P = (Mat::Identity(P.rows(), P.cols()) - K * c.H) * P;
    take(s.push(x));
  }
  return emitted;
}

TEST(FixedLagSmoother, WithALagLongerThanTheDataItIsTheFullSmootherTheBatchSolution) {
  const LinearCase c = make_case(3, 40, 7);
  FixedLagSmoother s(100, 1.7320508075688772);
  EXPECT_TRUE(run(c, 40, s).empty());
  const std::vector<Vec> window = s.window();
  const std::vector<Vec> oracle = batch_smoothed(c, 40);
  ASSERT_EQ(window.size(), oracle.size());
  for (std::size_t k = 0; k < oracle.size(); ++k) EXPECT_LT((window[k] - oracle[k]).norm(), 1e-9) << "k = " << k;
}

TEST(FixedLagSmoother, EachEmittedEstimateUsesExactlyTheNextLagSteps) {
  const int steps = 30, lag = 5;
  const LinearCase c = make_case(3, steps, 11);
  FixedLagSmoother s(lag, 1.7320508075688772);
  const std::vector<Vec> emitted = run(c, steps, s);
  ASSERT_EQ(static_cast<int>(emitted.size()), steps + 1 - lag);
  for (int k = 0; k < static_cast<int>(emitted.size()); ++k) {
    const std::vector<Vec> oracle = batch_smoothed(c, k + lag);
    EXPECT_LT((emitted[static_cast<std::size_t>(k)] - oracle[static_cast<std::size_t>(k)]).norm(), 1e-9) << "k = " << k;
  }
  EXPECT_EQ(s.size(), lag);  // the window holds the estimates not yet emitted
}

TEST(FixedLagSmoother, ANonFinitePredictionEndsTheChainAndReturnsItsWindow) {
  FixedLagSmoother s(10, 1.7320508075688772);
  const Mat S = Mat::Identity(2, 2);
  EXPECT_TRUE(s.push(Vec::Zero(2)).empty());
  s.predict(Vec::Zero(2), S, [](const Vec& v) { return v; }, S);
  EXPECT_TRUE(s.push(Vec::Ones(2)).empty());
  s.predict(Vec::Ones(2), S, [](const Vec& v) { return Vec(v * std::nan("")); }, S);
  const std::vector<Vec> out = s.push(Vec::Constant(2, 5.0));  // the chain ended before this
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[0].allFinite() && out[1].allFinite());
  EXPECT_EQ(out[1], Vec::Ones(2));  // the chain's newest is its own smoothed value
  EXPECT_EQ(s.size(), 1);           // the new chain
  EXPECT_THROW(FixedLagSmoother(0, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace ocp::spf
