#include "set_kernels.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ocp::esmf {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Golden-section minimisation of a unimodal g over [a, b].
double golden_section(const std::function<double(double)>& g, double a, double b, double tol,
                      double* best) {
  const double inv_phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - inv_phi * (b - a);
  double d = a + inv_phi * (b - a);
  double fc = g(c);
  double fd = g(d);
  // The bracket shrinks by inv_phi per step; the cap only guards against a non-finite tol.
  for (int it = 0; it < 200 && b - a > tol; ++it) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - inv_phi * (b - a);
      fc = g(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + inv_phi * (b - a);
      fd = g(d);
    }
  }
  if (fc < fd) {
    *best = fc;
    return c;
  }
  *best = fd;
  return d;
}

// Makes the diagonal of a lower triangular square root non-negative (a column sign flip is a
// unitary factor): one canonical factor per shape, whatever signs the QR produced.
void canonical_signs(MatrixX* l) {
  for (Eigen::Index j = 0; j < l->cols() && j < l->rows(); ++j) {
    if ((*l)(j, j) < 0.0) l->col(j) = -l->col(j);
  }
}

}  // namespace

double logistic(double u) { return 1.0 / (1.0 + std::exp(-u)); }

double minimize_weight(const std::function<double(double)>& objective,
                       const SearchOptions& search, double* best_value) {
  const int k = std::max(search.grid_points, 3);
  const double span = search.logit_span;
  const double step = 2.0 * span / (k - 1);
  const auto g = [&](double u) { return objective(logistic(u)); };
  int best_j = 0;
  double best = kInf;
  for (int j = 0; j < k; ++j) {
    const double v = g(-span + j * step);
    if (v < best) {
      best = v;
      best_j = j;
    }
  }
  double u_best = -span + best_j * step;
  if (std::isfinite(best)) {
    const double lo = -span + std::max(best_j - 1, 0) * step;
    const double hi = -span + std::min(best_j + 1, k - 1) * step;
    double refined_value = kInf;
    const double u = golden_section(g, lo, hi, search.tolerance, &refined_value);
    if (refined_value < best) {
      best = refined_value;
      u_best = u;
    }
  }
  if (best_value != nullptr) *best_value = best;
  return logistic(u_best);
}

double trace_optimal_weight(double trace1, double trace2) {
  const double s1 = std::sqrt(std::max(trace1, 0.0));
  const double s2 = std::sqrt(std::max(trace2, 0.0));
  if (s1 + s2 == 0.0) return 0.5;
  return s2 / (s1 + s2);
}

MatrixX lower_triangular_sqrt(const MatrixX& wide) {
  const Eigen::Index n = wide.rows();
  const Eigen::Index k = wide.cols();
  MatrixX wt = MatrixX::Zero(std::max(k, n), n);
  wt.topRows(k) = wide.transpose();
  const Eigen::HouseholderQR<MatrixX> qr(wt);
  MatrixX l = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>().transpose();
  canonical_signs(&l);
  return l;
}

MatrixX minkowski_sum_sqrt(const MatrixX& s1, const MatrixX& s2, double b) {
  if (b <= 0.0) return lower_triangular_sqrt(s1);
  if (b >= 1.0) return lower_triangular_sqrt(s2);
  MatrixX w(s1.rows(), s1.cols() + s2.cols());
  w << s1 / std::sqrt(1.0 - b), s2 / std::sqrt(b);
  return lower_triangular_sqrt(w);
}

MatrixX rank_one_sum_sqrt(const MatrixX& l, const VectorX& v, double b) {
  const Eigen::Index n = l.rows();
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!(l(k, k) > 0.0)) return minkowski_sum_sqrt(l, v, b);
  }
  if (b <= 0.0) return l;
  if (b >= 1.0) return lower_triangular_sqrt(v);
  MatrixX out = l / std::sqrt(1.0 - b);
  VectorX x = v / std::sqrt(b);
  // Givens-style update of L L^T + x x^T, column by column.
  for (Eigen::Index k = 0; k < n; ++k) {
    const double lkk = out(k, k);
    const double r = std::hypot(lkk, x(k));
    const double c = r / lkk;
    const double s = x(k) / lkk;
    out(k, k) = r;
    const Eigen::Index rest = n - k - 1;
    if (rest > 0) {
      out.col(k).tail(rest) = (out.col(k).tail(rest) + s * x.tail(rest)) / c;
      x.tail(rest) = c * x.tail(rest) - s * out.col(k).tail(rest);
    }
  }
  return out;
}

double log_det_sqrt(const MatrixX& l) {
  double out = 0.0;
  for (Eigen::Index i = 0; i < l.rows(); ++i) out += std::log(std::abs(l(i, i)));
  return 2.0 * out;
}

bool generalized_eigenvalues(const MatrixX& s1, const MatrixX& s2, VectorX* lambda) {
  const MatrixX l2 = lower_triangular_sqrt(s2);
  const double scale = l2.diagonal().cwiseAbs().maxCoeff();
  if (!(scale > 0.0) || !std::isfinite(scale)) return false;
  if (l2.diagonal().cwiseAbs().minCoeff() <= 1e-14 * scale) return false;
  const MatrixX x = l2.triangularView<Eigen::Lower>().solve(s1);
  const Eigen::SelfAdjointEigenSolver<MatrixX> eig(x * x.transpose(), Eigen::EigenvaluesOnly);
  *lambda = eig.eigenvalues().cwiseMax(0.0);
  return true;
}

double minkowski_log_det_excess(const VectorX& lambda, double b) {
  double out = 0.0;
  int zeros = 0;
  for (Eigen::Index i = 0; i < lambda.size(); ++i) {
    if (lambda(i) == 0.0) {
      ++zeros;
    } else {
      out += std::log(lambda(i) / (1.0 - b) + 1.0 / b);
    }
  }
  return out - zeros * std::log(b);
}

double segment_volume_weight(double gamma, int n) {
  if (!(gamma > 0.0)) return 0.0;
  if (n <= 0) return 0.5;
  // F(b) = -n log(1 - b) + log(1 + gamma (1 - b) / b); F'(b) = 0 is
  // n (1 - gamma) b^2 + (n + 1) gamma b - gamma = 0, with exactly one root in (0, 1).
  const double a = n * (1.0 - gamma);
  const double bq = (n + 1.0) * gamma;
  if (std::abs(a) < 1e-12 * bq) return gamma / bq;  // gamma = 1: b = 1 / (n + 1)
  // The root of a b^2 + bq b - gamma in (0, 1), in the form without cancellation.
  return 2.0 * gamma / (bq + std::sqrt(bq * bq + 4.0 * a * gamma));
}

double volume_optimal_weight(const VectorX& lambda, double candidate, const SearchOptions& search) {
  const auto objective = [&](double b) { return minkowski_log_det_excess(lambda, b); };
  double best = kInf;
  const double b = minimize_weight(objective, search, &best);
  if (candidate > 0.0 && candidate < 1.0 && objective(candidate) <= best) return candidate;
  return b;
}

VectorX relative_trace_weights(const MatrixX& s) {
  const VectorX d = s.rowwise().squaredNorm();
  VectorX w(d.size());
  for (Eigen::Index i = 0; i < d.size(); ++i) w(i) = d(i) > 0.0 ? 1.0 / d(i) : 0.0;
  return w;
}

VectorX relative_trace_weights(const MatrixX& s1, const MatrixX& s2) {
  const VectorX d = s1.rowwise().squaredNorm() + s2.rowwise().squaredNorm();
  VectorX w(d.size());
  for (Eigen::Index i = 0; i < d.size(); ++i) w(i) = d(i) > 0.0 ? 1.0 / d(i) : 0.0;
  return w;
}

double choose_weight(const MatrixX& s1, const MatrixX& s2, ParameterChoice choice, double fixed,
                     const SearchOptions& search, const VectorX& trace_weights,
                     double level_delta) {
  if (choice == ParameterChoice::kFixed) return fixed;
  const bool weighted = trace_weights.size() == s1.rows();
  const double t1 = weighted ? trace_weights.dot(s1.rowwise().squaredNorm()) : s1.squaredNorm();
  const double t2 = weighted ? trace_weights.dot(s2.rowwise().squaredNorm()) : s2.squaredNorm();
  const double b_trace = trace_optimal_weight(t1, t2);
  if (choice == ParameterChoice::kTrace || t1 == 0.0 || t2 == 0.0) return b_trace;

  // log det of the sum bound, up to a constant, as a function of b, from generalised
  // eigenvalues: lambda of S2^-1 S1 (`forward`) or, when S2 is singular (a segment), mu of
  // S1^-1 S2 with det = det(S1 S1^T) prod (1 / (1 - b) + mu_i / b).
  const Eigen::Index n = s1.rows();
  VectorX lambda;
  bool forward = true;
  // A rank-one term (a segment of the remainder box): its one eigenvalue, without a
  // factorisation when the other factor is already lower triangular.
  const auto rank_one = [&](const MatrixX& full, const MatrixX& column) {
    const MatrixX l = full.isLowerTriangular(0.0) ? full : lower_triangular_sqrt(full);
    if (!(l.diagonal().minCoeff() > 0.0)) return false;
    lambda = VectorX::Zero(n);
    lambda(0) = l.triangularView<Eigen::Lower>().solve(column).squaredNorm();
    return true;
  };
  if (s2.cols() == 1 && n > 1 && rank_one(s1, s2)) {
    forward = false;
  } else if (s1.cols() == 1 && n > 1 && rank_one(s2, s1)) {
    forward = true;
  } else if (generalized_eigenvalues(s1, s2, &lambda)) {
    forward = true;
  } else if (generalized_eigenvalues(s2, s1, &lambda)) {
    forward = false;
  } else {
    return b_trace;
  }
  if (level_delta == 0.0 && lambda.size() == n && n > 1 && (lambda.tail(n - 1).array() == 0.0).all()) {
    // Eq. 16 for an ellipsoid plus a segment, in closed form (forward: the segment is S1).
    const double b_seg = segment_volume_weight(lambda(0), static_cast<int>(n));
    return forward ? 1.0 - b_seg : b_seg;
  }
  const double level = static_cast<double>(n);
  const auto objective = [&](double b) {
    const double excess =
        forward ? minkowski_log_det_excess(lambda, b) : minkowski_log_det_excess(lambda, 1.0 - b);
    const double l = 1.0 - (1.0 - b) * level_delta;
    return excess + (level_delta != 0.0 ? level * std::log(l) : 0.0);
  };
  double best = kInf;
  const double b = minimize_weight(objective, search, &best);
  return objective(b_trace) <= best ? b_trace : b;
}

VectorX box_ellipsoid_semi_axes(const VectorX& c, BoxBound bound) {
  VectorX out = VectorX::Zero(c.size());
  int nonzero = 0;
  double sum = 0.0;
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    if (c(i) > 0.0) {
      ++nonzero;
      sum += c(i);
    }
  }
  if (nonzero == 0) return out;
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    if (!(c(i) > 0.0)) continue;
    // Both hold every vertex of the box on or inside the boundary: sum_i c_i^2 / q_i = 1.
    out(i) = bound == BoxBound::kVolume ? std::sqrt(static_cast<double>(nonzero)) * c(i)
                                        : std::sqrt(c(i) * sum);
  }
  return out;
}

UpdateGeometry update_geometry(const MatrixX& s_pred, const MatrixX& c, const MatrixX& rhat_sqrt,
                               const VectorX& innovation, double delta0,
                               const VectorX& trace_weights) {
  UpdateGeometry g;
  g.delta0 = delta0;
  g.n = static_cast<int>(s_pred.rows());
  const MatrixX gl = rhat_sqrt.isLowerTriangular(0.0) ? rhat_sqrt : lower_triangular_sqrt(rhat_sqrt);
  const MatrixX mm = gl.triangularView<Eigen::Lower>().solve(c * s_pred);
  const VectorX e_white = gl.triangularView<Eigen::Lower>().solve(innovation);
  const Eigen::JacobiSVD<MatrixX> svd(mm, Eigen::ComputeThinU | Eigen::ComputeThinV);
  g.lambda = svd.singularValues().array().square().matrix();
  // W^(1/2) L and its columns along the right singular vectors.
  MatrixX wl = s_pred;
  if (trace_weights.size() == s_pred.rows()) wl = trace_weights.cwiseSqrt().asDiagonal() * s_pred;
  g.trace_prior = wl.squaredNorm();
  g.trace_weight = ((wl * svd.matrixV()).colwise().squaredNorm().transpose().array() *
                    g.lambda.array()).matrix();
  g.innovation_weight = (svd.matrixU().transpose() * e_white).array().square().matrix();
  g.innovation_perp = std::max(e_white.squaredNorm() - g.innovation_weight.sum(), 0.0);
  if (s_pred.isLowerTriangular(0.0)) {
    g.log_det_prior = log_det_sqrt(s_pred);
  } else {
    g.log_det_prior = 2.0 * Eigen::HouseholderQR<MatrixX>(s_pred).logAbsDeterminant();
  }
  return g;
}

double delta_at(const UpdateGeometry& g, double rho) {
  const double om = 1.0 - rho;
  double d = om * g.delta0 + rho * g.innovation_perp;
  for (Eigen::Index i = 0; i < g.lambda.size(); ++i) {
    d += g.innovation_weight(i) * rho * om / (om + rho * g.lambda(i));
  }
  return d;
}

double updated_trace(const UpdateGeometry& g, double rho) {
  const double om = 1.0 - rho;
  double t = g.trace_prior / om;
  for (Eigen::Index i = 0; i < g.lambda.size(); ++i) {
    t -= g.trace_weight(i) * rho / (om * (om + rho * g.lambda(i)));
  }
  return (1.0 - delta_at(g, rho)) * t;
}

double updated_log_det(const UpdateGeometry& g, double rho) {
  const double d = delta_at(g, rho);
  if (!(d < 1.0)) return -kInf;
  const double om = 1.0 - rho;
  const Eigen::Index r = g.lambda.size();
  double out = g.n * std::log(1.0 - d) + g.log_det_prior - (g.n - r) * std::log(om);
  for (Eigen::Index i = 0; i < r; ++i) out -= std::log(om + rho * g.lambda(i));
  return out;
}

RhoChoice choose_rho(const UpdateGeometry& g, ParameterChoice choice, double fixed_rho,
                     const SearchOptions& search) {
  RhoChoice out;
  double neg_max = 0.0;
  out.rho_at_delta_max =
      minimize_weight([&](double rho) { return -delta_at(g, rho); }, search, &neg_max);
  out.delta_max = -neg_max;
  if (choice == ParameterChoice::kFixed) {
    out.rho = fixed_rho;
    out.delta = delta_at(g, fixed_rho);
    out.disjoint = !(out.delta < 1.0);
    return out;
  }
  out.disjoint = !(out.delta_max < 1.0);
  const auto trace_objective = [&](double rho) {
    return delta_at(g, rho) < 1.0 ? updated_trace(g, rho) : kInf;
  };
  const double rho_trace = minimize_weight(trace_objective, search);
  out.rho = rho_trace;
  if (choice == ParameterChoice::kVolume) {
    const auto volume_objective = [&](double rho) {
      return delta_at(g, rho) < 1.0 ? updated_log_det(g, rho) : kInf;
    };
    double best = kInf;
    const double rho_volume = minimize_weight(volume_objective, search, &best);
    out.rho = volume_objective(rho_trace) <= best ? rho_trace : rho_volume;
  }
  out.delta = delta_at(g, out.rho);
  return out;
}

UpdateResult sr_update(const MatrixX& s_pred, const MatrixX& c, const MatrixX& rhat_sqrt,
                       const VectorX& innovation, double delta0, double rho) {
  const Eigen::Index n = s_pred.rows();
  const Eigen::Index m = c.rows();
  // B11's pre-array, with the first m rows in reverse order: the QR then yields a lower
  // triangular top-left block L11, and R_a = E L11 E (E the exchange matrix) is upper triangular
  // as eq. 13 has it; the post-multiplication by diag(E, I) that this needs is unitary, so it is
  // part of Phi.
  const double a = 1.0 / std::sqrt(rho);
  const double b = 1.0 / std::sqrt(1.0 - rho);
  MatrixX pre = MatrixX::Zero(m + n, m + n);
  pre.topLeftCorner(m, m) = (rhat_sqrt * a).colwise().reverse();
  pre.topRightCorner(m, n) = (c * s_pred * b).colwise().reverse();
  pre.bottomRightCorner(n, n) = s_pred * b;
  const MatrixX post = lower_triangular_sqrt(pre);

  UpdateResult out;
  out.ra = post.topLeftCorner(m, m).reverse();
  out.ka = post.bottomLeftCorner(n, m).rowwise().reverse();
  out.shape_sqrt_bar = post.bottomRightCorner(n, n);
  // B13 (printed K_a R_a; the gain is K_a R_a^-1 = Sigma C^T S^-1 / (1 - rho)) and B15.
  const VectorX w = out.ra.triangularView<Eigen::Upper>().solve(innovation);
  out.correction = out.ka * w;
  out.delta = (1.0 - rho) * delta0 + w.squaredNorm();
  return out;
}

}  // namespace ocp::esmf
