// Ellipsoidal sets in square-root form, the sets the SR-ESMF propagates (paper eq. 9):
//
//     E(c, Sigma) = { x : (x - c)^T Sigma^-1 (x - c) <= 1 },   Sigma = S S^T,
//
// kept as the centre c and a square root S of the shape (the filter's S is lower triangular, but
// any square root describes the same set: E(c, S S^T) = { c + S z : |z| <= 1 }). A bounded noise
// w in E(0, Q) (eq. 9) is an Ellipsoid with c = 0 and S = Q^(1/2).
//
// Also here: the bounding box (the state box of B2 and B7), semi-axes, and projections on a
// subset of the coordinates (e.g. the position or the attitude of the aircraft).
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <cmath>
#include <limits>
#include <vector>

namespace ocp::esmf {

template <int N>
struct Ellipsoid {
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;

  Vector center = Vector::Zero();
  Matrix shape_sqrt = Matrix::Zero();  // S, with Sigma = S S^T

  Matrix shape() const { return shape_sqrt * shape_sqrt.transpose(); }

  /// sqrt(Sigma_ii): the half-widths of the smallest box holding the set (B2, B7).
  Vector half_widths() const { return shape_sqrt.rowwise().norm(); }

  /// (x - c)^T Sigma^-1 (x - c): <= 1 inside. Infinite for a point outside the range of a
  /// singular S.
  double normalized_distance_squared(const Vector& x) const {
    const Vector d = x - center;
    Vector z;
    if (shape_sqrt.isLowerTriangular(0.0)) {
      bool regular = true;
      for (int i = 0; i < shape_sqrt.rows(); ++i) regular = regular && shape_sqrt(i, i) != 0.0;
      if (regular) {
        z = shape_sqrt.template triangularView<Eigen::Lower>().solve(d);
        return z.squaredNorm();
      }
    }
    // General (or singular) square root: least-squares z with S z = d, and a check that the
    // residual vanishes.
    const Eigen::CompleteOrthogonalDecomposition<Matrix> cod(shape_sqrt);
    z = cod.solve(d);
    const double residual = (shape_sqrt * z - d).norm();
    if (residual > 1e-9 * (1.0 + d.norm())) return std::numeric_limits<double>::infinity();
    return z.squaredNorm();
  }

  /// True when x lies in the set, with (x - c)^T Sigma^-1 (x - c) <= 1 + tolerance.
  bool contains(const Vector& x, double tolerance = 0.0) const {
    return normalized_distance_squared(x) <= 1.0 + tolerance;
  }

  /// Semi-axis lengths (the singular values of S), largest first.
  Eigen::VectorXd semi_axes() const {
    return Eigen::JacobiSVD<Eigen::MatrixXd>(Eigen::MatrixXd(shape_sqrt)).singularValues();
  }
};

/// Semi-axes of the projection of e on the coordinates `indices` (largest first): the projected
/// set is E(c_I, S_I S_I^T) with S_I the rows `indices` of S.
template <int N>
Eigen::VectorXd projected_semi_axes(const Ellipsoid<N>& e, const std::vector<int>& indices) {
  Eigen::MatrixXd rows(static_cast<Eigen::Index>(indices.size()), e.shape_sqrt.cols());
  for (std::size_t i = 0; i < indices.size(); ++i) {
    rows.row(static_cast<Eigen::Index>(i)) = e.shape_sqrt.row(indices[i]);
  }
  return Eigen::JacobiSVD<Eigen::MatrixXd>(rows).singularValues();
}

}  // namespace ocp::esmf
