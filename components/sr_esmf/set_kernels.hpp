// The numerical kernels of the SR-ESMF (paper, section "Square Root Extended Set-Membership
// Filter", eqs. 13-16, and Appendix B), as pure functions on dense matrices: no model, no state.
// SrEsmf (sr_esmf.hpp) is these kernels around a model; the tests call them directly (the
// "for tests" surface (docs/style.md, testing): every function here is also what the filter runs).
//
//   minkowski_sum_sqrt()     B5, B6, B10: square root of S1 S1^T / (1 - b) + S2 S2^T / b, the
//                            outer bound of the sum of E(0, S1 S1^T) and E(0, S2 S2^T), by a QR
//                            of [S1 / sqrt(1 - b), S2 / sqrt(b)] (the unitary Theta of B6)
//   trace_optimal_weight()   eq. 15 in closed form
//   volume_optimal_weight()  eq. 16 by a one-dimensional search
//   box_ellipsoid_semi_axes()  B4, B9: a zero-centred ellipsoid holding the remainder box
//   update_geometry(), delta_at(), choose_rho()   the rho-dependence of B11-B15 in closed form
//   sr_update()              B11-B15 by a QR of the pre-array (the unitary Phi of B11), with
//                            R_a upper triangular (eq. 13)
//
// Conventions. Square roots are "column" square roots, Sigma = S S^T; the kernels return lower
// triangular ones. The filter keeps the level form of Scholte and Campbell (the paper's ref. 20):
// the set is { x : (x - c)^T Sigmabar^-1 (x - c) <= 1 - delta }, so the set's own shape is
// (1 - delta) Sigmabar and B14 scales the square root by sqrt(1 - delta) (B14 as printed drops
// the square root; the derivation is in README.md).
#pragma once

#include <Eigen/Core>

#include <functional>

namespace ocp::esmf {

using MatrixX = Eigen::MatrixXd;
using VectorX = Eigen::VectorXd;

/// How the free parameters beta_k, rho_k+1 (and beta_Q, beta_R of B5, B10) are chosen.
enum class ParameterChoice : int {
  kTrace = 0,   // eq. 15: least sum of squared semi-axes (closed form for the sums)
  kVolume = 1,  // eq. 16: least volume (one-dimensional search)
  kFixed = 2,   // the configured constants
};

/// The zero-centred ellipsoid E(0, diag(q)) that holds the remainder box [-c, c] (B4, B9).
enum class BoxBound : int {
  kVolume = 0,  // q_i = n c_i^2 (n = number of c_i > 0): the least-volume (Loewner) ellipsoid of
                // the box; does not depend on the units of the coordinates
  kTrace = 1,   // q_i = c_i sum_j c_j: the least-trace ellipsoid holding the box
};

/// The one-dimensional searches over b in (0, 1): a grid in logit(b) = log(b / (1 - b)), then a
/// golden-section refinement around the best grid point.
struct SearchOptions {
  int grid_points = 29;      // over logit(b) in [-logit_span, logit_span]
  double logit_span = 14.0;  // b from 8.3e-7 to 1 - 8.3e-7
  double tolerance = 1e-10;  // golden-section tolerance in logit(b)
};

/// b = 1 / (1 + exp(-u)).
double logistic(double u);

/// Minimises objective(b) over b in (0, 1) as SearchOptions describes; objective may return
/// +infinity where b is not allowed. Returns the best b; *best_value (if given) its value.
double minimize_weight(const std::function<double(double)>& objective,
                       const SearchOptions& search, double* best_value = nullptr);

/// Eq. 15: argmin_b trace1 / (1 - b) + trace2 / b = sqrt(trace2) / (sqrt(trace1) + sqrt(trace2)),
/// the weight of the least-trace outer bound of a sum of two ellipsoids with the given traces.
/// 0 when trace2 = 0 (nothing to add), 1 when trace1 = 0.
double trace_optimal_weight(double trace1, double trace2);

/// The n x n lower triangular L with L L^T = W W^T for an n x k matrix W (k >= n): W Theta =
/// [L 0] with Theta unitary, from a Householder QR of W^T.
MatrixX lower_triangular_sqrt(const MatrixX& wide);

/// Lower triangular square root of S1 S1^T / (1 - b) + S2 S2^T / b (B5, B6, B10). b = 0 returns
/// the square root of S1 S1^T alone, b = 1 that of S2 S2^T alone.
MatrixX minkowski_sum_sqrt(const MatrixX& s1, const MatrixX& s2, double b);

/// log det(L L^T) of a triangular square root L: 2 sum_i log |L_ii| (-infinity if singular).
double log_det_sqrt(const MatrixX& l);

/// Lower triangular square root of L L^T / (1 - b) + v v^T / b for a lower triangular L with a
/// positive diagonal, by a rank-one Cholesky update (O(n^2)); falls back to minkowski_sum_sqrt
/// when L is singular.
MatrixX rank_one_sum_sqrt(const MatrixX& l, const VectorX& v, double b);

/// The squared generalised singular values lambda_i of (S1, S2): the eigenvalues of
/// S2^-1 S1 S1^T S2^-T, so that det(S1 S1^T / (1 - b) + S2 S2^T / b) =
/// det(S2 S2^T) prod_i (lambda_i / (1 - b) + 1 / b). False (lambda untouched) when S2 is singular.
bool generalized_eigenvalues(const MatrixX& s1, const MatrixX& s2, VectorX* lambda);

/// sum_i log(lambda_i / (1 - b) + 1 / b): log det of the sum bound minus log det(S2 S2^T).
double minkowski_log_det_excess(const VectorX& lambda, double b);

/// Eq. 16 for an ellipsoid E(0, L L^T) plus a segment [-v, v] (gamma = v^T (L L^T)^-1 v > 0): the
/// b in (0, 1) minimising det(L L^T / (1 - b) + v v^T / b) in n dimensions, in closed form.
double segment_volume_weight(double gamma, int n);

/// Eq. 16: the b of least volume of the sum bound, by minimize_weight(); never worse than
/// `candidate` (e.g. the trace-optimal weight), which is kept when the search finds nothing better.
double volume_optimal_weight(const VectorX& lambda, double candidate, const SearchOptions& search);

/// The weight of the sum bound of E(0, S1 S1^T) and E(0, S2 S2^T) chosen as `choice` says (kFixed:
/// `fixed`). kTrace minimises sum_i w_i Sigma_ii with w = trace_weights (empty: all 1, the
/// paper's trace). kVolume falls back to the trace weight when S2 is singular.
///
/// level_delta: the sum is the filter's level set { q <= 1 - delta } plus a bound, whose level
/// is 1 - (1 - b) delta; kVolume then minimises the volume of that set,
/// n log(1 - (1 - b) delta) + log det(S1 S1^T / (1 - b) + S2 S2^T / b) (eq. 16 for the set the
/// state is in; delta = 0 is eq. 16 as printed). kTrace is eq. 15 as printed either way.
double choose_weight(const MatrixX& s1, const MatrixX& s2, ParameterChoice choice, double fixed,
                     const SearchOptions& search, const VectorX& trace_weights = VectorX(),
                     double level_delta = 0.0);

/// Weights 1 / (diag(S1 S1^T) + diag(S2 S2^T)) (0 where that is 0): the trace in coordinates
/// scaled by the sum's own per-axis extent, which does not depend on the units of the state
/// (TraceWeighting::kRelative).
VectorX relative_trace_weights(const MatrixX& s1, const MatrixX& s2);
/// 1 / diag(S S^T) (0 where that is 0).
VectorX relative_trace_weights(const MatrixX& s);

/// Semi-axes sqrt(q_i) of the zero-centred diagonal ellipsoid holding the box [-c, c] (B4, B9;
/// see BoxBound). The paper's B4 prints q_i = 2 (X^+ - X^-)^2, which holds the box only for up
/// to two non-zero c_i; these bounds hold it in any dimension (README.md).
VectorX box_ellipsoid_semi_axes(const VectorX& c, BoxBound bound);

// --- Update (B11-B15) -------------------------------------------------------------------------

/// The rho-dependence of the update in closed form. With L = Sigma_k+1,k^(1/2) (the predicted
/// square root, level form), G = Rhat^(1/2), e the innovation and the thin SVD
/// M = G^-1 C L = U diag(sigma) V^T (r = min(m, n) singular values):
///     Sigmabar(rho) = L [ I / (1 - rho) - sum_i v_i v_i^T rho sigma_i^2 /
///                          ((1 - rho)(1 - rho + rho sigma_i^2)) ] L^T               (B11)
///     delta(rho) = (1 - rho) delta0 + sum_i b_i^2 rho (1 - rho) / (1 - rho + rho sigma_i^2)
///                  + rho e_perp^2                                                  (B15)
/// with b = U^T G^-1 e and e_perp the part of G^-1 e outside the range of U (m > n). delta0 is
/// the level the prediction left. A thin SVD of M itself (not an eigen-decomposition of M^T M)
/// keeps the small sigma_i accurate, and no formula divides by them.
struct UpdateGeometry {
  int n = 0;                  // state dimension
  double trace_prior = 0.0;   // trace(W L L^T)
  VectorX lambda;             // sigma_i^2, i = 1..r
  VectorX trace_weight;       // |W^(1/2) L v_i|^2 sigma_i^2 (W = diag(trace_weights))
  VectorX innovation_weight;  // b_i^2
  double innovation_perp = 0.0;  // e_perp^2
  double delta0 = 0.0;
  double log_det_prior = 0.0;  // log det(L L^T)
};

/// trace_weights: as in choose_weight(), for updated_trace() (empty: all 1).
UpdateGeometry update_geometry(const MatrixX& s_pred, const MatrixX& c, const MatrixX& rhat_sqrt,
                               const VectorX& innovation, double delta0,
                               const VectorX& trace_weights = VectorX());

/// B15 at rho.
double delta_at(const UpdateGeometry& g, double rho);
/// trace(W (1 - delta) Sigmabar) at rho: the (weighted) sum of squared semi-axes of the updated
/// set (B14).
double updated_trace(const UpdateGeometry& g, double rho);
/// log det((1 - delta) Sigmabar) at rho (-infinity when delta >= 1).
double updated_log_det(const UpdateGeometry& g, double rho);

/// The update parameter and the intersection test.
///  - delta_max = max over rho of delta(rho) (delta is concave in rho: the minimum over x of
///    functions affine in rho). The fused set of B11 holds the intersection of the predicted
///    set and the measurement set for every rho, and it is empty where delta(rho) >= 1, so
///    delta_max >= 1 proves the two sets do not intersect (and for two ellipsoids the converse
///    holds too). kFixed mode uses the paper's test at its rho, delta(rho) >= 1.
///  - rho: the least trace (kTrace) or volume (kVolume) of the updated set (1 - delta) Sigmabar
///    among the rho with delta(rho) < 1 ("similar definitions" to eqs. 15, 16 for rho); kVolume
///    is never worse than the trace choice.
struct RhoChoice {
  double rho = 0.5;
  double delta = 0.0;             // delta(rho)
  double delta_max = 0.0;         // max_rho delta(rho)
  double rho_at_delta_max = 0.5;
  bool disjoint = false;
};

RhoChoice choose_rho(const UpdateGeometry& g, ParameterChoice choice, double fixed_rho,
                     const SearchOptions& search);

/// B11-B15 at rho by one QR. Returns the centre correction K_a R_a^-1 e (B12, B13), Sigmabar^(1/2)
/// (B11, lower triangular), R_a (upper triangular, eq. 13), K_a, and delta_k+1 (B15).
struct UpdateResult {
  VectorX correction;
  MatrixX shape_sqrt_bar;
  MatrixX ra;
  MatrixX ka;
  double delta = 0.0;
};

UpdateResult sr_update(const MatrixX& s_pred, const MatrixX& c, const MatrixX& rhat_sqrt,
                       const VectorX& innovation, double delta0, double rho);

}  // namespace ocp::esmf
