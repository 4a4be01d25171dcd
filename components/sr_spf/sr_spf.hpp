// The square root sigma point filter (SR-SPF) of the paper (DOI 10.2514/1.29719,
// section "Square Root Sigma Point Filter (SR-SPF)", eqs. (1)-(6), and "Appendix A: Summary of
// the SR-SPF Algorithm", eqs. (A1)-(A10)). Middleware-free: std and Eigen only.
//
// Model (eqs. 1-2; the control u is bound into f and h by the caller):
//     x_{k+1} = f(x_k, w_k),   w ~ N(0, Q), Q = sqrt_Q sqrt_Q^T   (ProcessFn)
//     y_{k+1} = h(x_{k+1}, v),  v ~ N(0, R), R = sqrt_R sqrt_R^T   (MeasurementFn)
// Noises enter f and h arbitrarily (not necessarily additively): the filter augments the state
// with them, x^a = [x; w; v] (eq. 3), S^a = blockdiag(S_xx, sqrt_Q, sqrt_R) (eqs. 4, A9), and
// draws 2 n_a + 1 sigma points from (x^a, S^a) (eqs. 5, A10), n_a = n + n_w + n_v.
//
// Weights (eq. 6), with n := n_a, the augmented dimension (this makes the mean weights sum to 1:
// W0m + 2 n_a W = 1; the paper's n is that of the UKF derivation, where the points live in the
// augmented space):
//     W0m = (sf^2 - n_a) / sf^2,   W0c = W0m + 3 - sf^2 / n_a,   W = 1 / (2 sf^2)
// i.e. the scaled unscented transform with alpha^2 = sf^2 / n_a, kappa = 0, beta = 2. W0c > 0
// for 0.268 n_a < sf^2 < 3.73 n_a (2 -+ sqrt 3); otherwise the 0th point enters the covariance
// through a Cholesky downdate, which can fail (reported, see Recovery).
//
// One step k -> k+1 (step()):
//   (A10)  sigma points from (x_k, S_xx,k, sqrt_Q, sqrt_R)
//   (A1)   X^x-_i = f(X^x_i, X^w_i), every point (see SrSpfOptions::reuse_f_for_v_points)
//   (A2)   Y_i = h(X^x-_i, X^v_i), the same points (no redraw), when a measurement is given
//   (A3-A6) weighted means and deviations X_c0 | X_c, Y_c0 | Y_c
//   (A7)   K = Pxy Pyy^-1, computed in square-root form:
//              S_yy = up{orth{sqrt(W) Y_c}, sqrt|W0c| Y_c0, sgn W0c}   (Pyy = S_yy S_yy^T)
//              K^T = S_yy^-T (S_yy^-1 Pxy^T)          (two triangular solves, no inverse)
//          x_{k+1} = x^-_{k+1} + K residual(y, y^-)
//   (A8)   S_xx,k+1 = up{orth{(X_c - K Y_c) sqrt(W)}, (X_c0 - K Y_c0) sqrt|W0c|, sgn W0c}
//   without a measurement: S_xx,k+1 = up{orth{X_c sqrt(W)}, X_c0 sqrt|W0c|, sgn W0c}
// orth{A} is the lower-triangular L with L L^T = A A^T (Householder QR of A^T); up{L, v, +-1} is
// the rank-one Cholesky update/downdate L L^T +- v v^T (cholesky_rank_one below).
//
// Recovery (the filter never throws from step(), never leaves a non-finite or non-triangular S):
//   - the measurement part fails (h non-finite or of the wrong size, the residual non-finite,
//     the S_yy or S_xx downdate not positive definite, a non-finite gain): the measurement is
//     rejected and the step is a prediction-only step from the same propagated points;
//     A bad sqrt_R or y (size, non-finite values) rejects the measurement the same way.
//     So does an exception thrown by h or the residual.
//   - the prediction fails (f non-finite, of the wrong size or throwing, the predicted downdate
//     fails, a bad sqrt_Q): the step is rejected, x is kept and S is kept, multiplied by
//     SrSpfOptions::reject_inflation (1 by default: unchanged); the time index does not advance.
//   StepReport says which (recovered, downdate_failed, non_finite, invalid_input, message); the
//   component counts it in its health.
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>

#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace ocp::spf {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

/// x_{k+1} = f(x_k, w_k), eq. (1) (u bound by the caller). Must be a pure function of (x, w).
using ProcessFn = std::function<Vec(const Vec& x, const Vec& w)>;
/// y = h(x, v), eq. (2): takes the full v (n_v) and returns only the rows being measured.
using MeasurementFn = std::function<Vec(const Vec& x, const Vec& v)>;
/// y - y_hat (the default when empty); e.g. wraps bearing rows to (-pi, pi].
using ResidualFn = std::function<Vec(const Vec& y, const Vec& y_hat)>;

/// The weights of eq. (6) for n_a augmented dimensions and scaling sigma_f.
struct SigmaWeights {
  int n_a = 0;
  double sigma_f = 0.0;
  double mean0 = 0.0;  // W0m = (sf^2 - n_a) / sf^2
  double cov0 = 0.0;   // W0c = W0m + 3 - sf^2 / n_a (beta = 2)
  double other = 0.0;  // W = 1 / (2 sf^2), points 1 .. 2 n_a (mean and covariance)
};

/// Throws std::invalid_argument for n_a < 1, a non-finite or non-positive sigma_f or a
/// non-finite beta. beta = 2 is eq. (6); in general W0c = W0m + 1 - sf^2 / n_a + beta (the
/// scaled unscented transform's beta).
SigmaWeights sigma_weights(int n_a, double sigma_f, double beta = 2.0);

struct SrSpfOptions {
  /// Distance of the sigma points from the mean, in standard deviations (eq. 5). sqrt(3):
  /// Julier's sf^2 = n + kappa = 3, which matches the Gaussian's fourth moment along each axis.
  /// W0c is then > 0 for n_a <= 11 and < 0 above (e.g. -24 at n_a = 84: one downdate per step).
  double sigma_f = 1.7320508075688772;
  /// W0c = W0m + 1 - sf^2 / n_a + beta; the paper's eq. (6) is beta = 2 (optimal for Gaussian
  /// priors). For beta >= 0 the weighted covariances of A7/A8 are positive semi-definite for
  /// any point values (README, "Why a downdate rarely fails"), so a downdate fails only by
  /// rounding; beta < 0 removes that guarantee (sr_spf_test forces a failure with beta = -10).
  double beta = 2.0;
  /// The 2 n_v points that perturb only v have the (x, w) of point 0, so f gives the same value
  /// there: it is copied instead of evaluated (2 n_v fewer f calls). Exact for a pure f; switch
  /// off for an f with side effects (call counters in tests).
  bool reuse_f_for_v_points = true;
  /// The model's process noise is additive, f(x, w) = f(x, 0) + w (n_w = n). The 2 n_w points
  /// that perturb only w then give f(x, 0) + w_i: computed from point 0 instead of evaluated
  /// (2 n_w fewer f calls, exact). The aircraft models (aero_model.hpp, two_step.hpp) are.
  bool additive_process_noise = false;
  /// When a whole step is rejected, S is multiplied by this (>= 1) to account for the process
  /// noise of the skipped interval; 1 keeps S unchanged.
  double reject_inflation = 1.0;
};

/// What one step did. Not an error channel for configuration: those throw at construction.
struct StepReport {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  bool predicted = false;      // x, S advanced to k+1 (A1, A3, A5 and the covariance)
  bool updated = false;        // the measurement was used (A7, A8)
  double nis = kNaN;           // residual^T Pyy^-1 residual, when S_yy could be formed
  int innovation_dim = 0;      // rows of y (0 without a measurement)
  bool downdate_failed = false;  // a rank-one downdate would not be positive definite
  bool non_finite = false;       // f, h, the residual or an intermediate was NaN/inf
  bool invalid_input = false;    // wrong sizes of sqrt_Q, sqrt_R, y, f(), h() or residual()
  bool recovered = false;        // something was rejected (measurement or whole step)
  std::string message;           // empty on success; what was rejected and why otherwise
  /// Each row's innovation over its own predicted standard deviation, (y - y^-)_i / sqrt(Pyy_ii)
  /// (when updated): what a change detector watches, row by row.
  Eigen::VectorXd row_normalized_innovation;
};

/// Rank-one Cholesky update/downdate, up{L, v, sign} of the paper: on return L L^T =
/// L0 L0^T + sign v v^T (sign > 0: update, < 0: downdate, 0: nothing). L is n x n lower
/// triangular with a non-negative diagonal (the strict upper part is neither read nor written);
/// v is overwritten. Returns false when the downdate result would not be positive definite
/// (a pivot L_kk^2 - v_k^2 <= 0) or a value is not finite; L is then partly modified.
bool cholesky_rank_one(Eigen::Ref<Mat> L, Eigen::Ref<Vec> v, double sign);

/// orth{} of the paper from the transposed factor: given At (m x n), returns in `L` (n x n) the
/// lower-triangular L with a non-negative diagonal and L L^T = At^T At, by Householder QR of At
/// (At = Q R, L = R^T). `qr` is the caller's workspace (reused without allocation when the
/// sizes repeat). For m < n the missing rows of R are zero.
void triangularize(const Eigen::Ref<const Mat>& At, Eigen::HouseholderQR<Mat>& qr, Mat& L);

class SrSpf {
 public:
  /// n states, n_w process noises, n_v measurement noises (n_w, n_v >= 0). Throws
  /// std::invalid_argument for a bad dimension or option (naming it and its value).
  SrSpf(int n, int nw, int nv, const SrSpfOptions& options = {});

  /// x0 (n) and S0 (n x n, lower triangular, P0 = S0 S0^T; the strict upper part is ignored).
  /// Throws std::invalid_argument for wrong sizes or non-finite values.
  void reset(const Vec& x0, const Mat& S0);

  /// One step k -> k+1 (see the header comment): A10, A1, A3, A5 with sqrt_Q (n_w x n_w, any
  /// square root of Q, lower triangular by convention); if h and y are given, A2, A4, A6, A7, A8
  /// with sqrt_R (n_v x n_v) and y (the rows h returns), otherwise prediction only (sqrt_R may
  /// then be empty). residual(y, y_hat) defaults to y - y_hat; when given, it is also used for
  /// the sigma-point deviations (anchored at point 0), so that angles straddling +-pi average
  /// correctly. Never throws.
  StepReport step(const ProcessFn& f, const Mat& sqrt_Q, const MeasurementFn* h, const Vec* y,
                  const Mat& sqrt_R, const ResidualFn& residual = {}) noexcept;

  const Vec& x() const { return x_; }
  /// Lower-triangular square root of the covariance, P = S S^T, non-negative diagonal.
  const Mat& S() const { return S_; }
  /// P += v v^T (a rank-one update of S): releases the covariance along v, as a change detector
  /// does when the model changed. False (nothing done) for a wrong size or a non-finite v.
  bool add_covariance(const Vec& v);
  Mat covariance() const { return S_ * S_.transpose(); }

  int n() const { return n_; }
  int nw() const { return nw_; }
  int nv() const { return nv_; }
  int n_a() const { return n_a_; }
  int sigma_point_count() const { return 2 * n_a_ + 1; }
  const SigmaWeights& weights() const { return weights_; }
  const SrSpfOptions& options() const { return options_; }

 private:
  // The propagated point i (A1); false on a wrong size or a non-finite value.
  bool propagate(const ProcessFn& f, const Mat& sqrt_Q, std::string& why);
  // A2, A4, A6 and the square-root A7/A8 into x_new_, S_new_; false with the reason.
  bool update(const MeasurementFn& h, const Vec& y, const Mat& sqrt_R, const ResidualFn& residual,
              StepReport& report);
  // The prediction-only S into S_new_ (x_pred_ is the mean); false when the downdate fails.
  bool predicted_sqrt_covariance();
  StepReport run(const ProcessFn& f, const Mat& sqrt_Q, const MeasurementFn* h, const Vec* y,
                 const Mat& sqrt_R, const ResidualFn& residual);

  int n_, nw_, nv_, n_a_, m_;  // m_ = 2 n_a: the deviation columns besides the 0th
  SrSpfOptions options_;
  SigmaWeights weights_;
  double sqrt_w_, sqrt_abs_w0c_, sign_w0c_;

  Vec x_;
  Mat S_;

  // Work storage, sized at construction (the measurement-sized part when the row count changes).
  std::vector<Vec> xp_;      // A1: propagated points, 2 n_a + 1
  std::vector<Vec> yp_;      // A2: predicted measurements
  Vec xi_, wi_, vi_, w0_, v0_;
  Vec x_pred_;               // A3
  Vec xc0_;                  // A5, 0th deviation
  Mat Xct_;                  // A5, deviations 1 .. 2 n_a as rows (m_ x n)
  Vec y_pred_, yc0_, innovation_;
  Mat Yct_;                  // A6, as rows (m_ x n_y)
  Mat Syy_, Kt_, Dt_, S_new_;
  Vec x_new_, d0_, tmp_y_;
  Eigen::HouseholderQR<Mat> qr_x_, qr_y_;
};

}  // namespace ocp::spf
