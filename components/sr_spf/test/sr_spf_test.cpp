// Tests of the generic SR-SPF (sr_spf.hpp): the weights of eq. (6), the rank-one update/downdate
// and orth{} against dense factorizations, the square-root filter against a full-covariance
// sigma point filter with the same augmentation and weights (nonlinear model, steps with full,
// partial and no measurements, W0c < 0 and > 0), against the Kalman filter on a linear model,
// Monte Carlo NEES/NIS consistency, an unobserved state that converges, and recovery.
#include "sr_spf.hpp"

#include "chi_square.hpp"
#include "sim/sensors/noise.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace ocp::spf {
namespace {

using sim::NoiseRng;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Vec normal_vec(NoiseRng& rng, int n) {
  Vec v(n);
  for (int i = 0; i < n; ++i) v(i) = rng.normal();
  return v;
}

Mat lower_cholesky(const Mat& P) { return P.llt().matrixL(); }

bool is_lower_with_nonnegative_diagonal(const Mat& S) {
  for (Eigen::Index j = 0; j < S.cols(); ++j) {
    if (S(j, j) < 0.0) return false;
    for (Eigen::Index i = 0; i < j; ++i) {
      if (S(i, j) != 0.0) return false;
    }
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// A nonlinear test model: a damped pendulum with an unknown gravity/length ratio k, noise
// entering non-additively (k is multiplied by exp(w1); one measurement row has a
// multiplicative noise).
//   x = [theta, omega, k], w = [w_omega, w_k], v = [v0, v1, v2]
//   f: theta+ = theta + dt omega, omega+ = omega + dt (-k sin theta - c omega) + w_omega,
//      k+ = k exp(w_k)
//   h rows: 0: sin theta + v0, 1: (1 - cos theta)(1 + v1) + 0.05 v1, 2: omega + v2
constexpr int kN = 3;
constexpr int kNw = 2;
constexpr int kNv = 3;
constexpr double kDt = 0.05;
constexpr double kDamping = 0.1;

Vec pendulum_f(const Vec& x, const Vec& w) {
  Vec out(kN);
  out(0) = x(0) + kDt * x(1);
  out(1) = x(1) + kDt * (-x(2) * std::sin(x(0)) - kDamping * x(1)) + w(0);
  out(2) = x(2) * std::exp(w(1));
  return out;
}

Vec pendulum_h_all(const Vec& x, const Vec& v) {
  Vec y(kNv);
  y(0) = std::sin(x(0)) + v(0);
  y(1) = (1.0 - std::cos(x(0))) * (1.0 + v(1)) + 0.05 * v(1);
  y(2) = x(1) + v(2);
  return y;
}

// The measured rows of step k: all, none, or a subset (partial measurements).
std::vector<int> rows_at(int k) {
  switch (k % 5) {
    case 2: return {0};
    case 3: return {1, 2};
    case 4: return {};
    default: return {0, 1, 2};
  }
}

MeasurementFn select_rows(const std::vector<int>& rows) {
  return [rows](const Vec& x, const Vec& v) -> Vec {
    const Vec all = pendulum_h_all(x, v);
    Vec y(static_cast<Eigen::Index>(rows.size()));
    for (std::size_t i = 0; i < rows.size(); ++i) y(static_cast<Eigen::Index>(i)) = all(rows[i]);
    return y;
  };
}

Mat pendulum_sqrt_Q() {
  Mat s = Mat::Zero(kNw, kNw);
  s(0, 0) = 0.02;
  s(1, 0) = 0.001;  // correlated noises: a full lower-triangular square root
  s(1, 1) = 0.002;
  return s;
}

Mat pendulum_sqrt_R() {
  Mat s = Mat::Zero(kNv, kNv);
  s(0, 0) = 0.02;
  s(1, 1) = 0.05;
  s(2, 0) = 0.01;
  s(2, 2) = 0.03;
  return s;
}

Vec pendulum_x0() { return Vec::Map(std::vector<double>{0.6, -0.2, 9.0}.data(), kN); }

Mat pendulum_S0() {
  Mat s = Mat::Zero(kN, kN);
  s(0, 0) = 0.05;
  s(1, 0) = 0.01;
  s(1, 1) = 0.1;
  s(2, 2) = 0.3;
  return s;
}

// ---------------------------------------------------------------------------------------------
// The oracle: the same augmented sigma point filter with full covariances (eqs. 3-6, A1-A7),
// P from weighted outer products and K = Pxy Pyy^-1; P+ = P- - K Pyy K^T.
class FullCovarianceSpf {
 public:
  FullCovarianceSpf(int n, int nw, int nv, double sigma_f)
      : n_(n), nw_(nw), nv_(nv), w_(sigma_weights(n + nw + nv, sigma_f)) {}

  void reset(const Vec& x0, const Mat& P0) {
    x_ = x0;
    P_ = P0;
  }

  void step(const ProcessFn& f, const Mat& Q, const MeasurementFn* h, const Vec* y,
            const Mat& R) {
    const int na = n_ + nw_ + nv_;
    Mat Pa = Mat::Zero(na, na);
    Pa.topLeftCorner(n_, n_) = P_;
    if (nw_ > 0) Pa.block(n_, n_, nw_, nw_) = Q;
    if (nv_ > 0) Pa.bottomRightCorner(nv_, nv_) = R;
    Mat Sa = Mat::Zero(na, na);  // blockdiag of the Cholesky factors (eq. 4)
    Sa.topLeftCorner(n_, n_) = lower_cholesky(P_);
    if (nw_ > 0) Sa.block(n_, n_, nw_, nw_) = lower_cholesky(Q);
    if (nv_ > 0) Sa.bottomRightCorner(nv_, nv_) = lower_cholesky(R);
    Vec xa = Vec::Zero(na);
    xa.head(n_) = x_;
    std::vector<Vec> pts;  // eq. (5)
    pts.push_back(xa);
    for (int j = 0; j < na; ++j) pts.push_back(xa + w_.sigma_f * Sa.col(j));
    for (int j = 0; j < na; ++j) pts.push_back(xa - w_.sigma_f * Sa.col(j));
    const int count = 2 * na + 1;
    std::vector<Vec> xp(count);
    Vec mean = Vec::Zero(n_);
    for (int i = 0; i < count; ++i) {
      xp[i] = f(pts[i].head(n_), pts[i].segment(n_, nw_));
      mean += wm(i) * xp[i];
    }
    Mat P = Mat::Zero(n_, n_);
    for (int i = 0; i < count; ++i) P += wc(i) * (xp[i] - mean) * (xp[i] - mean).transpose();
    if (h == nullptr || y == nullptr || y->size() == 0) {
      x_ = mean;
      P_ = P;
      return;
    }
    std::vector<Vec> yp(count);
    Vec ymean = Vec::Zero(y->size());
    for (int i = 0; i < count; ++i) {
      yp[i] = (*h)(xp[i], pts[i].tail(nv_));
      ymean += wm(i) * yp[i];
    }
    Mat Pyy = Mat::Zero(y->size(), y->size());
    Mat Pxy = Mat::Zero(n_, y->size());
    for (int i = 0; i < count; ++i) {
      Pyy += wc(i) * (yp[i] - ymean) * (yp[i] - ymean).transpose();
      Pxy += wc(i) * (xp[i] - mean) * (yp[i] - ymean).transpose();
    }
    const Mat K = Pxy * Pyy.inverse();  // (A7)
    x_ = mean + K * (*y - ymean);
    P_ = P - K * Pyy * K.transpose();
  }

  const Vec& x() const { return x_; }
  const Mat& P() const { return P_; }

 private:
  double wm(int i) const { return i == 0 ? w_.mean0 : w_.other; }
  double wc(int i) const { return i == 0 ? w_.cov0 : w_.other; }

  int n_, nw_, nv_;
  SigmaWeights w_;
  Vec x_;
  Mat P_;
};

// ---------------------------------------------------------------------------------------------

TEST(SigmaWeights, MeanWeightsSumToOneWithTheAugmentedDimension) {
  for (int na : {1, 3, 8, 84}) {
    for (double sf : {0.3, 1.0, std::sqrt(3.0), 3.0, std::sqrt(static_cast<double>(na)), 20.0}) {
      const SigmaWeights w = sigma_weights(na, sf);
      EXPECT_NEAR(w.mean0 + 2 * na * w.other, 1.0, 1e-12) << na << " " << sf;
      EXPECT_DOUBLE_EQ(w.cov0, w.mean0 + 3.0 - sf * sf / na);
      EXPECT_DOUBLE_EQ(w.other, 1.0 / (2.0 * sf * sf));
      // The covariance weights reproduce the spread of the points: sum_i W (sf s)^2 = s^2.
      EXPECT_NEAR(2.0 * w.other * sf * sf, 1.0, 1e-15);
    }
  }
  // sf^2 = n_a: alpha = 1, W0m = 0, W0c = 2 (beta = 2).
  EXPECT_NEAR(sigma_weights(8, std::sqrt(8.0)).mean0, 0.0, 1e-15);
  EXPECT_NEAR(sigma_weights(8, std::sqrt(8.0)).cov0, 2.0, 1e-15);
  // Signs of W0c: > 0 for 2 - sqrt 3 < sf^2 / n_a < 2 + sqrt 3.
  EXPECT_LT(sigma_weights(8, 1.0).cov0, 0.0);
  EXPECT_GT(sigma_weights(8, std::sqrt(3.0)).cov0, 0.0);
  EXPECT_LT(sigma_weights(8, 6.0).cov0, 0.0);
  EXPECT_LT(sigma_weights(84, std::sqrt(3.0)).cov0, 0.0);
}

TEST(SigmaWeights, RejectsBadConfiguration) {
  EXPECT_THROW(sigma_weights(0, 1.0), std::invalid_argument);
  EXPECT_THROW(sigma_weights(3, 0.0), std::invalid_argument);
  EXPECT_THROW(sigma_weights(3, kNaN), std::invalid_argument);
  SrSpfOptions bad;
  bad.sigma_f = -1.0;
  EXPECT_THROW(SrSpf(3, 1, 1, bad), std::invalid_argument);
  SrSpfOptions bad_inflation;
  bad_inflation.reject_inflation = 0.5;
  EXPECT_THROW(SrSpf(3, 1, 1, bad_inflation), std::invalid_argument);
  EXPECT_THROW(SrSpf(0, 1, 1), std::invalid_argument);
  EXPECT_THROW(SrSpf(2, -1, 1), std::invalid_argument);
  SrSpf ok(2, 0, 0);
  EXPECT_THROW(ok.reset(Vec::Zero(3), Mat::Identity(2, 2)), std::invalid_argument);
  EXPECT_THROW(ok.reset(Vec::Zero(2), Mat::Identity(3, 3)), std::invalid_argument);
  EXPECT_THROW(ok.reset(Vec::Constant(2, kNaN), Mat::Identity(2, 2)), std::invalid_argument);
}

// The weighted covariance sum_i Wc_i (g_i - g_mean)(g_i - g_mean)^T with the weights of eq. (6)
// is positive semi-definite for ANY point values g_i, even when W0c < 0: W0m (g_0 - g_mean) =
// -W sum_i>0 (g_i - g_mean) bounds the negative term (README, "Why a downdate rarely fails").
TEST(SigmaWeights, WeightedCovarianceIsPositiveSemiDefiniteForAnyPoints) {
  NoiseRng rng(7);
  for (int na : {2, 5, 12}) {
    for (double sf : {0.2, 0.7, 1.0, 2.0, 6.0, 15.0}) {
      const SigmaWeights w = sigma_weights(na, sf);
      for (int trial = 0; trial < 50; ++trial) {
        const int dim = 3;
        std::vector<Vec> g;
        for (int i = 0; i <= 2 * na; ++i) {
          // Wild values: outliers at random points, the centre included.
          g.push_back(normal_vec(rng, dim) * (rng.uniform() < 0.2 ? 100.0 : 1.0));
        }
        Vec mean = w.mean0 * g[0];
        for (int i = 1; i <= 2 * na; ++i) mean += w.other * g[i];
        Mat C = w.cov0 * (g[0] - mean) * (g[0] - mean).transpose();
        for (int i = 1; i <= 2 * na; ++i) C += w.other * (g[i] - mean) * (g[i] - mean).transpose();
        const double min_eig = Eigen::SelfAdjointEigenSolver<Mat>(C).eigenvalues().minCoeff();
        EXPECT_GE(min_eig, -1e-9 * C.norm()) << na << " " << sf;
      }
    }
  }
}

TEST(CholeskyRankOne, UpdateAndDowndateMatchTheDenseFactorization) {
  NoiseRng rng(11);
  for (int n : {1, 2, 5, 34}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Mat A = Mat::NullaryExpr(n, n, [&] { return rng.normal(); });
      const Mat P = A * A.transpose() + 0.5 * Mat::Identity(n, n);
      const Vec v = 0.7 * normal_vec(rng, n);
      Mat L = lower_cholesky(P);
      Vec tmp = v;
      ASSERT_TRUE(cholesky_rank_one(L, tmp, 1.0));
      EXPECT_LT((L * L.transpose() - (P + v * v.transpose())).norm(), 1e-10 * P.norm());
      EXPECT_TRUE(is_lower_with_nonnegative_diagonal(L.triangularView<Eigen::Lower>()));
      EXPECT_LT((Mat(L.triangularView<Eigen::Lower>()) - lower_cholesky(P + v * v.transpose()))
                    .norm(),
                1e-10 * P.norm());
      // And back down.
      tmp = v;
      ASSERT_TRUE(cholesky_rank_one(L, tmp, -1.0));
      EXPECT_LT((L * L.transpose() - P).norm(), 1e-9 * P.norm());
    }
  }
}

TEST(CholeskyRankOne, DetectsADowndateThatIsNotPositiveDefinite) {
  Mat L = Mat::Identity(3, 3);
  Vec v(3);
  v << 0.0, 1.5, 0.0;  // I - v v^T has eigenvalue 1 - 2.25 < 0
  EXPECT_FALSE(cholesky_rank_one(L, v, -1.0));
  L = Mat::Identity(3, 3);
  v << 0.0, 0.0, 1.0;  // exactly singular: not positive definite either
  EXPECT_FALSE(cholesky_rank_one(L, v, -1.0));
  L = Mat::Identity(3, 3);
  v << 0.6, 0.6, 0.5;  // |v|^2 = 0.97 < 1: positive definite
  EXPECT_TRUE(cholesky_rank_one(L, v, -1.0));
  L = Mat::Identity(3, 3);
  v << 0.0, kNaN, 0.0;
  EXPECT_FALSE(cholesky_rank_one(L, v, 1.0));
  // A zero pivot is fine for an update (semi-definite L).
  L = Mat::Zero(2, 2);
  v << 3.0, 4.0, 0.0;
  Vec v2 = v.head(2);
  EXPECT_TRUE(cholesky_rank_one(L, v2, 1.0));
  EXPECT_LT((L * L.transpose() - v.head(2) * v.head(2).transpose()).norm(), 1e-14);
}

TEST(Triangularize, GivesTheLowerFactorOfTheGramMatrix) {
  NoiseRng rng(5);
  Eigen::HouseholderQR<Mat> qr;
  Mat L;
  for (auto [m, n] : {std::pair{168, 34}, std::pair{16, 4}, std::pair{2, 5}}) {
    const Mat At = Mat::NullaryExpr(m, n, [&] { return rng.normal(); });
    triangularize(At, qr, L);
    EXPECT_TRUE(is_lower_with_nonnegative_diagonal(L));
    EXPECT_LT((L * L.transpose() - At.transpose() * At).norm(), 1e-11 * (At.transpose() * At).norm());
  }
}

// ---------------------------------------------------------------------------------------------

class SrSpfVsFullCovariance : public ::testing::TestWithParam<double> {};

TEST_P(SrSpfVsFullCovariance, EqualsTheFullCovarianceFilterStepByStep) {
  const double sf = GetParam();
  SrSpfOptions options;
  options.sigma_f = sf;
  options.reuse_f_for_v_points = (sf != 1.0);  // both ways of evaluating A1
  SrSpf sr(kN, kNw, kNv, options);
  FullCovarianceSpf full(kN, kNw, kNv, sf);
  const Mat sQ = pendulum_sqrt_Q();
  const Mat sR = pendulum_sqrt_R();
  const Mat Q = sQ * sQ.transpose();
  const Mat R = sR * sR.transpose();
  sr.reset(pendulum_x0(), pendulum_S0());
  full.reset(pendulum_x0(), pendulum_S0() * pendulum_S0().transpose());

  // Truth and measurements.
  NoiseRng rng(2024);
  Vec xt = pendulum_x0() + pendulum_S0() * normal_vec(rng, kN);
  int partial_steps = 0;
  int empty_steps = 0;
  for (int k = 0; k < 150; ++k) {
    xt = pendulum_f(xt, sQ * normal_vec(rng, kNw));
    const std::vector<int> rows = rows_at(k);
    const MeasurementFn h = select_rows(rows);
    const Vec y = h(xt, sR * normal_vec(rng, kNv));
    if (rows.empty()) {
      ++empty_steps;
      const StepReport r = sr.step(pendulum_f, sQ, nullptr, nullptr, sR);
      EXPECT_FALSE(r.updated);
      full.step(pendulum_f, Q, nullptr, nullptr, R);
    } else {
      if (rows.size() < 3) ++partial_steps;
      const StepReport r = sr.step(pendulum_f, sQ, &h, &y, sR);
      ASSERT_TRUE(r.updated) << "step " << k << ": " << r.message;
      ASSERT_FALSE(r.recovered);
      EXPECT_EQ(r.innovation_dim, static_cast<int>(rows.size()));
      full.step(pendulum_f, Q, &h, &y, R);
    }
    ASSERT_TRUE(is_lower_with_nonnegative_diagonal(sr.S())) << "step " << k;
    ASSERT_LT((sr.x() - full.x()).cwiseAbs().maxCoeff(), 1e-9) << "step " << k;
    ASSERT_LT((sr.covariance() - full.P()).cwiseAbs().maxCoeff(), 1e-9) << "step " << k;
  }
  EXPECT_GT(partial_steps, 40);
  EXPECT_GT(empty_steps, 20);
  // The filter tracked: the final state error is within a few sigma.
  const Vec e = xt - sr.x();
  EXPECT_LT(e.dot(sr.covariance().ldlt().solve(e)), 25.0);
}

// sf = 1 and 6: W0c < 0 (the rank-one downdate path of A8 and of S_yy at every step); sqrt 3
// and sqrt 8 (= sqrt n_a): W0c > 0 (the update path).
INSTANTIATE_TEST_SUITE_P(SigmaScalings, SrSpfVsFullCovariance,
                         ::testing::Values(1.0, std::sqrt(3.0), std::sqrt(8.0), 6.0));

TEST(SrSpfVsFullCovariance, BothSignsOfW0cAreCovered) {
  EXPECT_LT(SrSpf(kN, kNw, kNv, SrSpfOptions{1.0}).weights().cov0, 0.0);
  EXPECT_GT(SrSpf(kN, kNw, kNv, SrSpfOptions{std::sqrt(3.0)}).weights().cov0, 0.0);
  EXPECT_GT(SrSpf(kN, kNw, kNv, SrSpfOptions{std::sqrt(8.0)}).weights().cov0, 0.0);
  EXPECT_LT(SrSpf(kN, kNw, kNv, SrSpfOptions{6.0}).weights().cov0, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Linear-Gaussian model: the unscented transform is exact, so the SR-SPF is the Kalman filter.

class SrSpfVsKalman : public ::testing::TestWithParam<double> {};

TEST_P(SrSpfVsKalman, EqualsTheKalmanFilterOnALinearModel) {
  constexpr int n = 4;
  constexpr int nw = 2;
  constexpr int nv = 3;
  Mat A(n, n);
  A << 1.0, 0.1, 0.0, 0.0,  //
      -0.2, 0.95, 0.1, 0.0,  //
      0.0, 0.0, 1.0, 0.1,    //
      0.05, 0.0, -0.3, 0.9;
  Mat B(n, nw);
  B << 0.005, 0.0, 0.1, 0.02, 0.0, 0.005, 0.01, 0.1;
  Mat C(nv, n);
  C << 1.0, 0.0, 0.0, 0.0,  //
      0.0, 0.0, 1.0, 0.0,   //
      0.5, 0.5, 0.0, 1.0;
  Mat D(nv, nv);  // y = C x + D v
  D << 1.0, 0.0, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0, 2.0;
  const ProcessFn f = [&](const Vec& x, const Vec& w) -> Vec { return A * x + B * w; };
  Mat sQ(nw, nw);
  sQ << 0.5, 0.0, 0.2, 0.3;
  const Mat sR = 0.1 * Mat::Identity(nv, nv);
  const Mat Q = sQ * sQ.transpose();
  const Mat R = sR * sR.transpose();

  SrSpfOptions options;
  options.sigma_f = GetParam();
  SrSpf sr(n, nw, nv, options);
  Vec x(n);
  x << 1.0, -1.0, 0.5, 2.0;
  Mat S0 = Mat::Identity(n, n);
  S0(2, 0) = 0.5;
  sr.reset(x, S0);
  Mat P = S0 * S0.transpose();

  NoiseRng rng(99);
  Vec xt = x + S0 * normal_vec(rng, n);
  for (int k = 0; k < 120; ++k) {
    xt = f(xt, sQ * normal_vec(rng, nw));
    x = A * x;
    P = A * P * A.transpose() + B * Q * B.transpose();
    // Rows measured: all, the first two, the last one, or none.
    std::vector<int> rows;
    if (k % 4 == 0) rows = {0, 1, 2};
    if (k % 4 == 1) rows = {0, 1};
    if (k % 4 == 2) rows = {2};
    Mat Cs(rows.size(), n);
    Mat Ds(rows.size(), nv);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      Cs.row(i) = C.row(rows[i]);
      Ds.row(i) = D.row(rows[i]);
    }
    const MeasurementFn h = [&](const Vec& xs, const Vec& v) -> Vec { return Cs * xs + Ds * v; };
    if (rows.empty()) {
      sr.step(f, sQ, nullptr, nullptr, sR);
    } else {
      const Vec y = h(xt, sR * normal_vec(rng, nv));
      const StepReport r = sr.step(f, sQ, &h, &y, sR);
      ASSERT_TRUE(r.updated) << r.message;
      const Mat Syy = Cs * P * Cs.transpose() + Ds * R * Ds.transpose();
      const Mat K = P * Cs.transpose() * Syy.inverse();
      const Vec innovation = y - Cs * x;
      EXPECT_NEAR(r.nis, innovation.dot(Syy.inverse() * innovation), 1e-9 * (1.0 + r.nis));
      x = x + K * innovation;
      P = (Mat::Identity(n, n) - K * Cs) * P;
      P = 0.5 * (P + P.transpose());
    }
    ASSERT_LT((sr.x() - x).cwiseAbs().maxCoeff(), 1e-9) << "step " << k;
    ASSERT_LT((sr.covariance() - P).cwiseAbs().maxCoeff(), 1e-9) << "step " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(SigmaScalings, SrSpfVsKalman,
                         ::testing::Values(1.0, std::sqrt(3.0), 3.0, 10.0));

// ---------------------------------------------------------------------------------------------
// Monte Carlo consistency on the nonlinear pendulum: truth drawn from the filter's own model.

// With an additive-noise model, skipping the f evaluations of the w points (f(x, 0) + w) gives
// the same filter, and f is called 2 n_w times less.
TEST(SrSpfAdditiveNoise, SkippingTheWPointsGivesTheSameFilterWithFewerCalls) {
  const int n = 4;
  int calls = 0;
  const ProcessFn f = [&](const Vec& x, const Vec& w) {
    ++calls;
    Vec out(n);
    out << x(0) + 0.1 * std::sin(x(1)), x(1) + 0.1 * x(0) * x(2), 0.95 * x(2) + 0.05 * std::cos(x(3)), x(3);
    return (out + w).eval();
  };
  const MeasurementFn h = [&](const Vec& x, const Vec& v) {
    Vec y(2);
    y << std::atan2(x(1), 1.0 + x(0) * x(0)) + v(0), x(2) * x(3) + v(1);
    return y;
  };
  Mat sqrt_Q = 0.05 * Mat::Identity(n, n);
  sqrt_Q(2, 1) = 0.02;
  const Mat sqrt_R = 0.1 * Mat::Identity(2, 2);
  Vec x0(n);
  x0 << 0.3, -0.2, 1.0, 0.5;
  const Mat S0 = 0.3 * Mat::Identity(n, n);
  SrSpfOptions plain, additive;
  additive.additive_process_noise = true;
  SrSpf a(n, n, 2, plain), b(n, n, 2, additive);
  a.reset(x0, S0);
  b.reset(x0, S0);
  int calls_a = 0, calls_b = 0;
  for (int k = 0; k < 50; ++k) {
    Vec y(2);
    y << 0.1 * std::sin(0.3 * k), 0.4 + 0.05 * k;
    calls = 0;
    a.step(f, sqrt_Q, &h, &y, sqrt_R);
    calls_a += calls;
    calls = 0;
    b.step(f, sqrt_Q, &h, &y, sqrt_R);
    calls_b += calls;
    ASSERT_LT((a.x() - b.x()).cwiseAbs().maxCoeff(), 1e-12) << "step " << k;
    ASSERT_LT((a.covariance() - b.covariance()).cwiseAbs().maxCoeff(), 1e-12) << "step " << k;
  }
  EXPECT_EQ(calls_a - calls_b, 50 * 2 * n);
}

TEST(SrSpfConsistency, NeesAndNisAreWithinChiSquareBoundsOverFiftyRuns) {
  constexpr int kRuns = 50;
  constexpr int kSteps = 200;
  const Mat sQ = pendulum_sqrt_Q();
  const Mat sR = pendulum_sqrt_R();
  std::vector<double> nees_sum(kSteps, 0.0);
  double nis_total = 0.0;
  double nis_dof = 0.0;
  for (int run = 0; run < kRuns; ++run) {
    NoiseRng rng(1000 + run);
    SrSpf filter(kN, kNw, kNv);
    filter.reset(pendulum_x0(), pendulum_S0());
    Vec xt = pendulum_x0() + pendulum_S0() * normal_vec(rng, kN);
    for (int k = 0; k < kSteps; ++k) {
      xt = pendulum_f(xt, sQ * normal_vec(rng, kNw));
      const std::vector<int> rows = rows_at(k);
      const MeasurementFn h = select_rows(rows);
      const Vec y = h(xt, sR * normal_vec(rng, kNv));
      const StepReport r = rows.empty() ? filter.step(pendulum_f, sQ, nullptr, nullptr, sR)
                                        : filter.step(pendulum_f, sQ, &h, &y, sR);
      ASSERT_FALSE(r.recovered) << r.message;
      if (r.updated) {
        nis_total += r.nis;
        nis_dof += r.innovation_dim;
      }
      const Vec e = xt - filter.x();
      nees_sum[k] += e.dot(filter.covariance().ldlt().solve(e));
    }
  }
  // Per step: the run average times kRuns is chi-square(kRuns n).
  const double lo = test::chi_square_quantile(0.025, kRuns * kN) / kRuns;
  const double hi = test::chi_square_quantile(0.975, kRuns * kN) / kRuns;
  int inside = 0;
  double nees_mean = 0.0;
  for (int k = 0; k < kSteps; ++k) {
    const double avg = nees_sum[k] / kRuns;
    nees_mean += avg / kSteps;
    if (avg >= lo && avg <= hi) ++inside;
  }
  // 95 % of the steps are expected inside; consecutive steps are correlated, so allow 85 %.
  EXPECT_GE(inside, 0.85 * kSteps) << "lo " << lo << " hi " << hi;
  // The time average of the per-step averages varies less than one of them: the same bounds.
  EXPECT_GT(nees_mean, lo);
  EXPECT_LT(nees_mean, hi);
  // NIS: innovations are white, the total is chi-square(total rows).
  const double nis_lo = test::chi_square_quantile(0.025, nis_dof);
  const double nis_hi = test::chi_square_quantile(0.975, nis_dof);
  EXPECT_GT(nis_total, nis_lo) << "mean NIS per row " << nis_total / nis_dof;
  EXPECT_LT(nis_total, nis_hi) << "mean NIS per row " << nis_total / nis_dof;
  std::printf("pendulum, %d runs x %d steps: mean NEES %.3f (n = %d; per-step 95%% bounds "
              "[%.3f, %.3f], %d/%d steps inside); NIS per row %.4f (95%% bounds [%.4f, %.4f], "
              "%g dof)\n",
              kRuns, kSteps, nees_mean, kN, lo, hi, inside, kSteps, nis_total / nis_dof,
              nis_lo / nis_dof, nis_hi / nis_dof, nis_dof);
}

TEST(ChiSquare, QuantilesMatchTables) {
  // Tabulated values (e.g. NIST/SEMATECH e-Handbook, table 1.3.6.7.4).
  EXPECT_NEAR(test::chi_square_quantile(0.975, 1), 5.024, 1e-3);
  EXPECT_NEAR(test::chi_square_quantile(0.025, 1), 0.000982, 2e-6);
  EXPECT_NEAR(test::chi_square_quantile(0.975, 2), 7.378, 1e-3);
  EXPECT_NEAR(test::chi_square_quantile(0.025, 10), 3.247, 1e-3);
  EXPECT_NEAR(test::chi_square_quantile(0.975, 10), 20.483, 1e-3);
  EXPECT_NEAR(test::chi_square_quantile(0.025, 100), 74.222, 1e-3);
  EXPECT_NEAR(test::chi_square_quantile(0.975, 100), 129.561, 1e-3);
  // Large k: against Wilson-Hilferty (relative error well below 1e-3 there).
  for (double k : {150.0, 200.0, 2000.0, 20000.0}) {
    EXPECT_NEAR(test::chi_square_quantile(0.975, k),
                test::chi_square_quantile_wilson_hilferty(1.959963984540054, k), 1e-3 * k);
    EXPECT_NEAR(test::chi_square_quantile(0.025, k),
                test::chi_square_quantile_wilson_hilferty(-1.959963984540054, k), 1e-3 * k);
  }
}

// ---------------------------------------------------------------------------------------------

TEST(SrSpfObservability, UnmeasuredStatesConvergeFromThePositionAlone) {
  // Only sin(theta) is measured: omega and k are not, yet both converge.
  const Mat sQ = 0.1 * pendulum_sqrt_Q();
  const Mat sR = pendulum_sqrt_R();
  NoiseRng rng(77);
  SrSpf filter(kN, kNw, kNv);
  Vec x0 = pendulum_x0();
  x0(1) = 0.5;  // omega off by 0.7 rad/s
  x0(2) = 6.0;  // k off by 3.8 (truth 9.8)
  Mat S0 = Mat::Zero(kN, kN);
  S0.diagonal() << 0.1, 1.0, 4.0;
  filter.reset(x0, S0);
  Vec xt(kN);
  xt << 0.6, -0.2, 9.8;
  const MeasurementFn h = select_rows({0});
  for (int k = 0; k < 400; ++k) {  // 20 s
    xt = pendulum_f(xt, sQ * normal_vec(rng, kNw));
    const Vec y = h(xt, sR * normal_vec(rng, kNv));
    const StepReport r = filter.step(pendulum_f, sQ, &h, &y, sR);
    ASSERT_TRUE(r.updated) << r.message;
  }
  const Vec e = xt - filter.x();
  const Vec sigma = filter.covariance().diagonal().cwiseSqrt();
  EXPECT_LT(std::abs(e(1)), 3.0 * sigma(1));
  EXPECT_LT(std::abs(e(2)), 3.0 * sigma(2));
  EXPECT_LT(sigma(1), 0.05 * S0(1, 1));
  EXPECT_LT(sigma(2), 0.05 * S0(2, 2));
  EXPECT_LT(std::abs(e(2)), 0.2);
}

// ---------------------------------------------------------------------------------------------
// Recovery: never throw, never leave a broken estimate.

TEST(SrSpfRecovery, NonFiniteMeasurementIsRejectedAndTheStepIsAPrediction) {
  const Mat sQ = pendulum_sqrt_Q();
  const Mat sR = pendulum_sqrt_R();
  SrSpf a(kN, kNw, kNv);
  SrSpf b(kN, kNw, kNv);
  a.reset(pendulum_x0(), pendulum_S0());
  b.reset(pendulum_x0(), pendulum_S0());
  int calls = 0;
  const MeasurementFn h_nan = [&](const Vec& x, const Vec& v) -> Vec {
    Vec y = pendulum_h_all(x, v);
    if (++calls == 5) y(1) = kNaN;  // one sigma point
    return y;
  };
  const Vec y = Vec::Zero(kNv);
  const StepReport r = a.step(pendulum_f, sQ, &h_nan, &y, sR);
  EXPECT_TRUE(r.recovered);
  EXPECT_TRUE(r.non_finite);
  EXPECT_TRUE(r.predicted);
  EXPECT_FALSE(r.updated);
  EXPECT_NE(r.message.find("measurement rejected"), std::string::npos) << r.message;
  const StepReport rb = b.step(pendulum_f, sQ, nullptr, nullptr, sR);
  EXPECT_FALSE(rb.recovered);
  EXPECT_EQ(a.x(), b.x());
  EXPECT_EQ(a.S(), b.S());

  // A non-finite y and a y of the wrong size are rejected the same way.
  const MeasurementFn h = select_rows({0, 1, 2});
  const Vec y_nan = Vec::Constant(kNv, kNaN);
  EXPECT_TRUE(a.step(pendulum_f, sQ, &h, &y_nan, sR).non_finite);
  const Vec y_short = Vec::Zero(2);
  const StepReport r_short = a.step(pendulum_f, sQ, &h, &y_short, sR);
  EXPECT_TRUE(r_short.invalid_input);
  EXPECT_TRUE(r_short.predicted);
  b.step(pendulum_f, sQ, nullptr, nullptr, sR);
  b.step(pendulum_f, sQ, nullptr, nullptr, sR);
  EXPECT_EQ(a.x(), b.x());
  EXPECT_EQ(a.S(), b.S());
  // A wrong sqrt_R.
  EXPECT_TRUE(a.step(pendulum_f, sQ, &h, &y, Mat::Identity(2, 2)).invalid_input);
}

TEST(SrSpfRecovery, NonFiniteProcessModelRejectsTheStepAndKeepsTheEstimate) {
  const Mat sQ = pendulum_sqrt_Q();
  const Mat sR = pendulum_sqrt_R();
  const ProcessFn f_nan = [](const Vec& x, const Vec& w) -> Vec {
    Vec out = pendulum_f(x, w);
    if (x(0) > 0.6 + 1e-6) out(2) = std::numeric_limits<double>::infinity();  // one point
    return out;
  };
  SrSpf filter(kN, kNw, kNv);
  filter.reset(pendulum_x0(), pendulum_S0());
  const Vec x_before = filter.x();
  const Mat S_before = filter.S();
  const MeasurementFn h = select_rows({0, 1, 2});
  const Vec y = Vec::Zero(kNv);
  const StepReport r = filter.step(f_nan, sQ, &h, &y, sR);
  EXPECT_TRUE(r.recovered);
  EXPECT_TRUE(r.non_finite);
  EXPECT_FALSE(r.predicted);
  EXPECT_FALSE(r.updated);
  EXPECT_NE(r.message.find("step rejected"), std::string::npos) << r.message;
  EXPECT_EQ(filter.x(), x_before);
  EXPECT_EQ(filter.S(), S_before);

  // With an inflation factor the kept S grows by it.
  SrSpfOptions options;
  options.reject_inflation = 1.5;
  SrSpf inflating(kN, kNw, kNv, options);
  inflating.reset(pendulum_x0(), pendulum_S0());
  EXPECT_TRUE(inflating.step(f_nan, sQ, nullptr, nullptr, sR).recovered);
  EXPECT_EQ(inflating.x(), x_before);
  EXPECT_LT((inflating.S() - 1.5 * S_before).norm(), 1e-15);

  // A throwing model and a wrong sqrt_Q do not unwind either.
  const ProcessFn f_throw = [](const Vec&, const Vec&) -> Vec { throw std::runtime_error("boom"); };
  const StepReport rt = filter.step(f_throw, sQ, nullptr, nullptr, sR);
  EXPECT_TRUE(rt.recovered);
  EXPECT_NE(rt.message.find("boom"), std::string::npos);
  EXPECT_TRUE(filter.step(pendulum_f, Mat::Identity(3, 3), nullptr, nullptr, sR).invalid_input);
  const ProcessFn f_short = [](const Vec&, const Vec&) -> Vec { return Vec::Zero(2); };
  EXPECT_TRUE(filter.step(f_short, sQ, nullptr, nullptr, sR).invalid_input);
  EXPECT_EQ(filter.x(), x_before);
  EXPECT_EQ(filter.S(), S_before);
  // A throwing h rejects only the measurement.
  const MeasurementFn h_throw = [](const Vec&, const Vec&) -> Vec {
    throw std::runtime_error("h boom");
  };
  SrSpf c(kN, kNw, kNv);
  SrSpf d(kN, kNw, kNv);
  c.reset(pendulum_x0(), pendulum_S0());
  d.reset(pendulum_x0(), pendulum_S0());
  const StepReport rh = c.step(pendulum_f, sQ, &h_throw, &y, sR);
  EXPECT_TRUE(rh.recovered);
  EXPECT_TRUE(rh.predicted);
  EXPECT_NE(rh.message.find("h boom"), std::string::npos) << rh.message;
  d.step(pendulum_f, sQ, nullptr, nullptr, sR);
  EXPECT_EQ(c.x(), d.x());
  EXPECT_EQ(c.S(), d.S());
  // And the filter still works afterwards.
  EXPECT_TRUE(filter.step(pendulum_f, sQ, &h, &y, sR).updated);
}

// By SigmaWeights.WeightedCovarianceIsPositiveSemiDefiniteForAnyPoints (beta = 2) a downdate
// can fail only by rounding. Even a tiny sigma_f (the alpha = 1e-3 .. 1e-5 of many UKF
// references: W0m = 1 - n_a / sf^2 down to -5e10, so the weighted means cancel massively) gives
// none here: the square-root form stays a valid factor.
TEST(SrSpfRecovery, TinySigmaScalingStaysPositiveDefinite) {
  const ProcessFn f = [](const Vec& x, const Vec& w) -> Vec {
    Vec out(2);
    out(0) = x(0) + 0.3 * x(1) + 0.1 * std::sin(x(0)) + w(0);
    out(1) = x(1) - 0.2 * x(0) + 0.05 * x(0) * x(0) + w(1);
    return out;
  };
  const MeasurementFn h = [](const Vec& x, const Vec& v) -> Vec {
    Vec y(1);
    y(0) = x(0) + 0.1 * x(1) * x(1) + v(0);
    return y;
  };
  for (int trial = 0; trial < 200; ++trial) {
    SrSpfOptions options;
    options.sigma_f = std::pow(10.0, -5.0 + 2.0 * trial / 200.0);
    SrSpf a(2, 2, 1, options);
    Mat S0(2, 2);
    S0 << 0.5, 0.0, 0.2, 0.3;
    Vec x0(2);
    x0 << 1.0 + 0.01 * trial, -2.0;
    a.reset(x0, S0);
    const Mat sQ = 0.05 * Mat::Identity(2, 2);
    const Mat sR = 0.1 * Mat::Identity(1, 1);
    const Vec y = Vec::Constant(1, 1.5);
    for (int k = 0; k < 5; ++k) {
      const StepReport r =
          k % 2 == 0 ? a.step(f, sQ, &h, &y, sR) : a.step(f, sQ, nullptr, nullptr, sR);
      ASSERT_FALSE(r.recovered) << "sigma_f " << options.sigma_f << ": " << r.message;
      ASSERT_TRUE(is_lower_with_nonnegative_diagonal(a.S()));
      ASSERT_GT(a.S().diagonal().minCoeff(), 0.0);
    }
  }
}

// With beta = -10 (W0c = -11.3 at n_a = 3, sf = 1) the guarantee is gone and a curved model
// makes the weighted covariance indefinite by a wide margin: h = x^2 + v and f = x^2 + w at
// x = 0 put every non-centre point on one side of the centre. Hand computation: P_yy = 0.5 (0 +
// 2.0002 + 0.81 + 1.21) - 11.33 * 1.0002 < 0; prediction: 0.5 (2.0002 + 2) - 11.33 < 0.
TEST(SrSpfRecovery, FailedDowndateRejectsTheMeasurementOrTheStep) {
  SrSpfOptions options;
  options.sigma_f = 1.0;
  options.beta = -10.0;
  const Mat sQ = 0.01 * Mat::Identity(1, 1);
  const Mat sR = 0.1 * Mat::Identity(1, 1);
  const Vec x0 = Vec::Zero(1);
  const Mat S0 = Mat::Identity(1, 1);
  const Vec y = Vec::Constant(1, 1e6);  // a wildly inconsistent measurement, for good measure

  // The measurement's downdate (S_yy) fails: the measurement is rejected, the step predicted.
  const ProcessFn f_linear = [](const Vec& x, const Vec& w) -> Vec { return x + w; };
  const MeasurementFn h_square = [](const Vec& x, const Vec& v) -> Vec {
    return x.cwiseAbs2() + v;
  };
  SrSpf a(1, 1, 1, options);
  SrSpf b(1, 1, 1, options);
  a.reset(x0, S0);
  b.reset(x0, S0);
  const StepReport r = a.step(f_linear, sQ, &h_square, &y, sR);
  EXPECT_TRUE(r.downdate_failed);
  EXPECT_TRUE(r.recovered);
  EXPECT_TRUE(r.predicted);
  EXPECT_FALSE(r.updated);
  EXPECT_NE(r.message.find("P_yy downdate"), std::string::npos) << r.message;
  EXPECT_TRUE(b.step(f_linear, sQ, nullptr, nullptr, sR).predicted);
  EXPECT_EQ(a.x(), b.x());
  EXPECT_EQ(a.S(), b.S());

  // The prediction's downdate fails: the step is rejected and the estimate kept.
  const ProcessFn f_square = [](const Vec& x, const Vec& w) -> Vec { return x.cwiseAbs2() + w; };
  SrSpf c(1, 1, 1, options);
  c.reset(x0, S0);
  const StepReport rc = c.step(f_square, sQ, nullptr, nullptr, sR);
  EXPECT_TRUE(rc.downdate_failed);
  EXPECT_TRUE(rc.recovered);
  EXPECT_FALSE(rc.predicted);
  EXPECT_NE(rc.message.find("predicted covariance downdate"), std::string::npos) << rc.message;
  EXPECT_EQ(c.x(), x0);
  EXPECT_EQ(c.S(), S0);

  // With the paper's beta = 2 the same models are fine.
  SrSpf d(1, 1, 1, SrSpfOptions{1.0});
  d.reset(x0, S0);
  EXPECT_FALSE(d.step(f_linear, sQ, &h_square, &y, sR).recovered);
  EXPECT_FALSE(d.step(f_square, sQ, nullptr, nullptr, sR).recovered);
}

}  // namespace
}  // namespace ocp::spf
