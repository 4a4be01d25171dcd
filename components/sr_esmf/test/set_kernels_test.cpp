// The SR-ESMF kernels against independent computations: numerical minimisation, the
// full-covariance formulas, sampled set memberships, and an exact intersection test.
#include "set_kernels.hpp"

#include "test_models.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include <cmath>
#include <functional>
#include <random>

namespace ocp::esmf {
namespace {

using test::log_det;

MatrixX random_matrix(std::mt19937_64& rng, int rows, int cols, double scale = 1.0) {
  std::normal_distribution<double> n(0.0, scale);
  MatrixX m(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) m(i, j) = n(rng);
  }
  return m;
}

// Square roots with widely different scales per coordinate, like a state with metres and radians.
MatrixX random_sqrt(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> e(-3.0, 1.0);
  MatrixX s = random_matrix(rng, n, n);
  for (int i = 0; i < n; ++i) s.row(i) *= std::pow(10.0, e(rng));
  return s;
}

// An independent golden-section search on [a, b] straight in b (not the kernels' logit search).
double golden_minimum(const std::function<double(double)>& g, double a, double b, double tol) {
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - r * (b - a);
  double d = a + r * (b - a);
  double fc = g(c);
  double fd = g(d);
  while (b - a > tol) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - r * (b - a);
      fc = g(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + r * (b - a);
      fd = g(d);
    }
  }
  return 0.5 * (a + b);
}

TEST(SetKernels, ClosedFormBetaMatchesNumericalTraceMinimisationOfTheQrSum) {
  // Eq. 15: the trace of the B6 square root (computed by the QR), minimised numerically over
  // beta, against the closed form, to 1e-6 in beta.
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 11;
    const MatrixX as = random_sqrt(rng, n);
    const MatrixX q = random_sqrt(rng, n);
    const double closed = trace_optimal_weight(as.squaredNorm(), q.squaredNorm());
    const double numerical = golden_minimum(
        [&](double b) { return minkowski_sum_sqrt(as, q, b).squaredNorm(); }, 1e-9, 1.0 - 1e-9,
        1e-12);
    EXPECT_NEAR(closed, numerical, 1e-6) << "trial " << trial << " n " << n;
  }
}

TEST(SetKernels, TraceOptimalWeightEdgeCases) {
  EXPECT_EQ(trace_optimal_weight(1.0, 0.0), 0.0);  // nothing to add: keep the first set
  EXPECT_EQ(trace_optimal_weight(0.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(trace_optimal_weight(4.0, 1.0), 1.0 / 3.0);
}

TEST(SetKernels, VolumeWeightIsTheGridMinimumAndNeverWorseThanTheTraceWeight) {
  // Eq. 16: log det of the B6 square root at the volume weight against the trace weight and
  // against a brute-force grid of 2000 weights.
  std::mt19937_64 rng(11);
  int strictly_smaller = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 2 + trial % 11;
    const MatrixX as = random_sqrt(rng, n);
    const MatrixX q = random_sqrt(rng, n);
    const SearchOptions search;
    const double b_trace = choose_weight(as, q, ParameterChoice::kTrace, 0.5, search);
    const double b_volume = choose_weight(as, q, ParameterChoice::kVolume, 0.5, search);
    const double ld_trace = log_det(minkowski_sum_sqrt(as, q, b_trace));
    const double ld_volume = log_det(minkowski_sum_sqrt(as, q, b_volume));
    EXPECT_LE(ld_volume, ld_trace + 1e-12 * std::abs(ld_trace)) << "trial " << trial;
    if (ld_volume < ld_trace - 1e-9) ++strictly_smaller;
    double grid_min = std::numeric_limits<double>::infinity();
    for (int i = 1; i < 2000; ++i) {
      grid_min = std::min(grid_min, log_det(minkowski_sum_sqrt(as, q, i / 2000.0)));
    }
    EXPECT_LE(ld_volume, grid_min + 1e-9 * (1.0 + std::abs(grid_min))) << "trial " << trial;
  }
  // The two criteria differ on most random problems.
  EXPECT_GT(strictly_smaller, 50);
}

TEST(SetKernels, SegmentVolumeWeightIsTheNumericalMinimum) {
  // Ellipsoid plus segment: the closed form against golden-section minimisation of log det of the
  // rank-one update (computed by the Cholesky update itself).
  std::mt19937_64 rng(31);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 2 + trial % 11;
    const MatrixX l = lower_triangular_sqrt(random_sqrt(rng, n));
    const VectorX v = random_matrix(rng, n, 1, std::pow(10.0, (trial % 7) - 4.0));
    const double gamma = l.triangularView<Eigen::Lower>().solve(v).squaredNorm();
    const double closed = segment_volume_weight(gamma, n);
    const double numerical = golden_minimum(
        [&](double b) { return log_det(minkowski_sum_sqrt(l, v, b)); }, 1e-12, 1.0 - 1e-9, 1e-13);
    // The log det is flat at its minimum (and rounded): 1e-5 in b is ~1e-10 in log det.
    EXPECT_NEAR(closed, numerical, 1e-5 * closed) << "trial " << trial << " gamma " << gamma;
    EXPECT_NEAR(choose_weight(l, v, ParameterChoice::kVolume, 0.5, SearchOptions{}), closed,
                1e-12 * closed);
  }
  EXPECT_DOUBLE_EQ(segment_volume_weight(1.0, 3), 0.25);
}

TEST(SetKernels, RankOneSumSqrtMatchesTheQr) {
  std::mt19937_64 rng(37);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 1 + trial % 12;
    const MatrixX l = lower_triangular_sqrt(random_sqrt(rng, n));
    const VectorX v = random_matrix(rng, n, 1);
    const double b = 0.05 + 0.9 * (trial % 10) / 9.0;
    const MatrixX r = rank_one_sum_sqrt(l, v, b);
    EXPECT_TRUE(r.isLowerTriangular(0.0));
    EXPECT_TRUE((r * r.transpose()).isApprox(l * l.transpose() / (1.0 - b) + v * v.transpose() / b, 1e-12));
  }
}

TEST(SetKernels, MinkowskiSumSqrtIsLowerTriangularAndMatchesTheFullFormula) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 1 + trial % 12;
    const MatrixX s1 = random_sqrt(rng, n);
    const MatrixX s2 = random_sqrt(rng, n);
    const double b = 0.05 + 0.9 * (trial % 10) / 9.0;
    const MatrixX l = minkowski_sum_sqrt(s1, s2, b);
    EXPECT_TRUE(l.isLowerTriangular(0.0));
    const MatrixX full = s1 * s1.transpose() / (1.0 - b) + s2 * s2.transpose() / b;
    EXPECT_TRUE((l * l.transpose()).isApprox(full, 1e-12)) << "trial " << trial;
    EXPECT_GE(l.diagonal().minCoeff(), 0.0);
  }
}

TEST(SetKernels, MinkowskiSumBoundHoldsEverySumOfPoints) {
  // z1 in E(0, S1 S1^T), z2 in E(0, S2 S2^T), on the boundaries half of the time: z1 + z2 lies in
  // the sum bound for every b.
  std::mt19937_64 rng(5);
  sim::NoiseRng noise(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d s1 = random_sqrt(rng, 3);
    const Eigen::Matrix3d s2 = random_sqrt(rng, 3);
    for (const double b : {0.01, 0.3, 0.5, 0.9, 0.999}) {
      const Eigen::Matrix3d l = minkowski_sum_sqrt(s1, s2, b);
      for (int k = 0; k < 200; ++k) {
        const Eigen::Vector3d z = test::sample_in_ellipsoid<3>(noise, s1) +
                                  test::sample_in_ellipsoid<3>(noise, s2);
        const Eigen::Vector3d w = l.triangularView<Eigen::Lower>().solve(z);
        EXPECT_LE(w.squaredNorm(), 1.0 + 1e-9);
      }
    }
  }
}

TEST(SetKernels, BoxEllipsoidsHoldEveryVertexOfTheBox) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> e(-8.0, 0.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 1 + trial % 12;
    VectorX c(n);
    for (int i = 0; i < n; ++i) c(i) = (trial % 3 == 0 && i == 0) ? 0.0 : std::pow(10.0, e(rng));
    for (const BoxBound bound : {BoxBound::kVolume, BoxBound::kTrace}) {
      const VectorX q = box_ellipsoid_semi_axes(c, bound);
      double worst = 0.0;
      for (int i = 0; i < n; ++i) {
        if (c(i) > 0.0) worst += (c(i) / q(i)) * (c(i) / q(i));
      }
      // A vertex (+-c_1, ..., +-c_n) has (x / q)^2 summed = worst: on the boundary, not outside.
      if (c.maxCoeff() > 0.0) {
        EXPECT_NEAR(worst, 1.0, 1e-12);
      }
    }
  }
  // Zero box: zero ellipsoid.
  EXPECT_TRUE(box_ellipsoid_semi_axes(VectorX::Zero(4), BoxBound::kVolume).isZero(0.0));
}

TEST(SetKernels, PaperB4BoundMissesBoxVerticesInTwelveDimensions) {
  // Why B4 is not taken literally: q_i = 2 (X^+ - X^-)^2 for a remainder box [0, c] (one-signed
  // curvature) puts the vertex (c, ..., c) at sum c^2 / (2 c^2) = n / 2, outside for n > 2.
  const int n = 12;
  double vertex = 0.0;
  for (int i = 0; i < n; ++i) vertex += 1.0 / (2.0 * 1.0 * 1.0);
  EXPECT_GT(vertex, 1.0);
  const VectorX q = box_ellipsoid_semi_axes(VectorX::Ones(n), BoxBound::kVolume);
  EXPECT_NEAR((VectorX::Ones(n).array() / q.array()).square().sum(), 1.0, 1e-12);
}

struct RandomUpdate {
  MatrixX s;      // predicted square root (n x n)
  MatrixX c;      // m x n
  MatrixX g;      // R_hat^(1/2), m x m
  VectorX e;      // innovation
  double delta0;
};

RandomUpdate random_update(std::mt19937_64& rng, int n, int m, double innovation_scale) {
  RandomUpdate u;
  u.s = lower_triangular_sqrt(random_sqrt(rng, n));
  u.c = random_matrix(rng, m, n);
  u.g = lower_triangular_sqrt(random_sqrt(rng, m));
  u.e = innovation_scale * random_matrix(rng, m, 1);
  std::uniform_real_distribution<double> d(0.0, 0.3);
  u.delta0 = d(rng);
  return u;
}

TEST(SetKernels, SquareRootUpdateMatchesTheFullCovarianceFormulas) {
  // The oracle: B11-B15 by QR against Sigmabar = P - P C^T S^-1 C P, x correction P C^T S^-1 e,
  // delta = (1 - rho) delta0 + e^T S^-1 e, with P = Sigma / (1 - rho), S = C P C^T + R_hat / rho.
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 1 + trial % 12;
    const int m = 1 + trial % 7;
    const RandomUpdate u = random_update(rng, n, m, 0.1);
    const double rho = 0.05 + 0.9 * ((trial * 7) % 10) / 9.0;
    const UpdateResult r = sr_update(u.s, u.c, u.g, u.e, u.delta0, rho);
    const MatrixX p = u.s * u.s.transpose() / (1.0 - rho);
    const MatrixX s = u.c * p * u.c.transpose() + u.g * u.g.transpose() / rho;
    const Eigen::LDLT<MatrixX> sl(s);
    const MatrixX sigma_bar = p - p * u.c.transpose() * sl.solve(u.c * p);
    const VectorX correction = p * u.c.transpose() * sl.solve(u.e);
    const double delta = (1.0 - rho) * u.delta0 + u.e.dot(sl.solve(u.e));

    EXPECT_TRUE(r.ra.isUpperTriangular(0.0)) << "eq. 13: R_a upper triangular";
    EXPECT_TRUE((r.ra * r.ra.transpose()).isApprox(s, 1e-10)) << "eq. 13, trial " << trial;
    EXPECT_TRUE(r.shape_sqrt_bar.isLowerTriangular(0.0));
    EXPECT_LT(((r.shape_sqrt_bar * r.shape_sqrt_bar.transpose()) - sigma_bar).norm(),
              1e-9 * p.norm())
        << "trial " << trial;
    EXPECT_LT((r.correction - correction).norm(), 1e-9 * (1.0 + correction.norm()));
    EXPECT_NEAR(r.delta, delta, 1e-9 * (1.0 + delta));
    // B12 with its factor 1 / (1 - rho): K_a R_a^T = Sigma C^T / (1 - rho).
    EXPECT_TRUE((r.ka * r.ra.transpose()).isApprox(p * u.c.transpose(), 1e-9));
  }
}

TEST(SetKernels, ClosedFormRhoDependenceMatchesTheQrUpdate) {
  std::mt19937_64 rng(19);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 1 + trial % 12;
    const int m = 1 + trial % 9;  // also m > n: innovation outside the range of C
    const RandomUpdate u = random_update(rng, n, m, 0.3);
    const UpdateGeometry g = update_geometry(u.s, u.c, u.g, u.e, u.delta0);
    for (const double rho : {1e-4, 0.1, 0.5, 0.9, 0.9999}) {
      const UpdateResult r = sr_update(u.s, u.c, u.g, u.e, u.delta0, rho);
      EXPECT_NEAR(delta_at(g, rho), r.delta, 1e-9 * (1.0 + r.delta)) << trial << " " << rho;
      if (r.delta < 1.0) {
        // The closed form subtracts the informed directions from trace(L L^T) / (1 - rho): its
        // absolute accuracy is relative to that (it only chooses rho; the QR computes the set).
        const double trace = (1.0 - r.delta) * r.shape_sqrt_bar.squaredNorm();
        EXPECT_NEAR(updated_trace(g, rho), trace, 1e-8 * trace + 1e-12 * g.trace_prior / (1.0 - rho))
            << trial << " " << rho;
        const double ld = n * std::log(1.0 - r.delta) + log_det(r.shape_sqrt_bar);
        EXPECT_NEAR(updated_log_det(g, rho), ld, 1e-8 * (1.0 + std::abs(ld))) << trial << " " << rho;
      }
    }
  }
}

TEST(SetKernels, DeltaMaxIsAnExactIntersectionTest) {
  // Predicted set: the unit disc (level 1, delta0 = 0). Measurement y = x_1 + v, |v| <= r. The
  // sets intersect exactly when |y| <= 1 + r.
  const MatrixX s = MatrixX::Identity(2, 2);
  MatrixX c(1, 2);
  c << 1.0, 0.0;
  const double r = 0.3;
  const MatrixX g = MatrixX::Constant(1, 1, r);
  const SearchOptions search;
  for (const double y : {0.0, 0.9, 1.25, 1.29, 1.31, 1.5, 3.0, -1.31, -1.29}) {
    const VectorX e = VectorX::Constant(1, y);
    const RhoChoice choice =
        choose_rho(update_geometry(s, c, g, e, 0.0), ParameterChoice::kTrace, 0.5, search);
    EXPECT_EQ(choice.disjoint, std::abs(y) > 1.0 + r) << "y = " << y;
    if (!choice.disjoint) {
      EXPECT_LT(choice.delta, 1.0);
    }
  }
}

TEST(SetKernels, UpdatedSetHoldsEveryPointOfTheIntersection) {
  // Points of the predicted set (level 1 - delta0) that are also in the measurement set lie in
  // the updated set, for the chosen rho and for arbitrary ones.
  std::mt19937_64 rng(23);
  sim::NoiseRng noise(23);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 3;
    const int m = 2;
    RandomUpdate u = random_update(rng, n, m, 0.0);
    u.s = lower_triangular_sqrt(random_matrix(rng, n, n));
    u.g = lower_triangular_sqrt(random_matrix(rng, m, m));
    // y = C x_true + v with x_true in the predicted set and v in the measurement bound.
    const Eigen::Matrix3d s_level = std::sqrt(1.0 - u.delta0) * u.s;
    const Eigen::Vector3d x_true = test::sample_in_ellipsoid<3>(noise, s_level, 0.0);
    const Eigen::Vector2d y = u.c * x_true + test::sample_in_ellipsoid<2>(noise, Eigen::Matrix2d(u.g), 0.0);
    const UpdateGeometry geometry = update_geometry(u.s, u.c, u.g, y, u.delta0);
    for (const ParameterChoice choice : {ParameterChoice::kTrace, ParameterChoice::kVolume}) {
      const RhoChoice rc = choose_rho(geometry, choice, 0.5, SearchOptions{});
      ASSERT_FALSE(rc.disjoint);
      for (const double rho : {rc.rho, 0.2, 0.7}) {
        const UpdateResult r = sr_update(u.s, u.c, u.g, y, u.delta0, rho);
        if (!(r.delta < 1.0)) continue;
        const Eigen::Matrix3d post = std::sqrt(1.0 - r.delta) * r.shape_sqrt_bar;
        int inside_both = 0;
        for (int k = 0; k < 4000 && inside_both < 300; ++k) {
          const Eigen::Vector3d x = test::sample_in_ellipsoid<3>(noise, s_level, 0.2);
          const Eigen::Vector2d v = u.g.triangularView<Eigen::Lower>().solve(y - u.c * x);
          if (v.squaredNorm() > 1.0) continue;
          ++inside_both;
          const Eigen::Vector3d z =
              post.triangularView<Eigen::Lower>().solve(x - r.correction);
          EXPECT_LE(z.squaredNorm(), 1.0 + 1e-9) << "trial " << trial << " rho " << rho;
        }
      }
    }
  }
}

TEST(SetKernels, VolumeRhoNeverWorseThanTraceRho) {
  std::mt19937_64 rng(29);
  for (int trial = 0; trial < 100; ++trial) {
    const RandomUpdate u = random_update(rng, 1 + trial % 12, 1 + trial % 6, 0.05);
    const UpdateGeometry g = update_geometry(u.s, u.c, u.g, u.e, u.delta0);
    const RhoChoice t = choose_rho(g, ParameterChoice::kTrace, 0.5, SearchOptions{});
    const RhoChoice v = choose_rho(g, ParameterChoice::kVolume, 0.5, SearchOptions{});
    if (t.disjoint) continue;
    EXPECT_LE(updated_log_det(g, v.rho), updated_log_det(g, t.rho) + 1e-12);
    EXPECT_LE(updated_trace(g, t.rho), updated_trace(g, v.rho) * (1.0 + 1e-12));
  }
}

}  // namespace
}  // namespace ocp::esmf
