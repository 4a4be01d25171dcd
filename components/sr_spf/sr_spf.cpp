// SR-SPF implementation; the equations are listed in sr_spf.hpp. Notes on the non-obvious:
//  - Sigma point i (eq. 5/A10): i = 0 is the mean; i = 1 .. n_a add sigma_f times column i - 1
//    of S^a = blockdiag(S_xx, sqrt_Q, sqrt_R); i = n_a + 1 .. 2 n_a subtract column i - n_a - 1.
//    S^a is never formed: column j lies in exactly one block, so a point perturbs x, w or v.
//  - Deviations are stored transposed (one row per point, m_ = 2 n_a rows) so that orth{} is a
//    Householder QR of a tall matrix, whose R^T is the lower-triangular factor.
//  - All equal weights W of points 1 .. 2 n_a are applied after the QR (orth{sqrt(W) A} =
//    sqrt(W) orth{A}); the 0th deviation goes in by one rank-one update (W0c > 0) or downdate
//    (W0c < 0) with sqrt|W0c| (A8).
//  - x_ and S_ are written only at the very end of a step, by swapping in the new values, so any
//    failure (or an exception from a user function) leaves the previous estimate intact.
#include "sr_spf.hpp"

#include <Eigen/Cholesky>

#include <cmath>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace ocp::spf {

namespace {

std::string show(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

[[noreturn]] void bad_config(const std::string& field, const std::string& value,
                             const std::string& expected) {
  throw std::invalid_argument("SrSpf: " + field + " = " + value + ": expected " + expected);
}

std::string size_of(const Mat& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}

}  // namespace

SigmaWeights sigma_weights(int n_a, double sigma_f, double beta) {
  if (n_a < 1) bad_config("n_a", std::to_string(n_a), ">= 1");
  if (!std::isfinite(sigma_f) || sigma_f <= 0.0) {
    bad_config("sigma_f", show(sigma_f), "a finite value > 0");
  }
  if (!std::isfinite(beta)) bad_config("beta", show(beta), "a finite value");
  const double sf2 = sigma_f * sigma_f;
  const double n = static_cast<double>(n_a);
  SigmaWeights w;
  w.n_a = n_a;
  w.sigma_f = sigma_f;
  w.mean0 = (sf2 - n) / sf2;            // eq. (6)
  w.cov0 = w.mean0 + 1.0 - sf2 / n + beta;  // eq. (6): beta = 2
  w.other = 1.0 / (2.0 * sf2);          // eq. (6)
  return w;
}

bool cholesky_rank_one(Eigen::Ref<Mat> L, Eigen::Ref<Vec> v, double sign) {
  const Eigen::Index n = L.rows();
  if (sign == 0.0) return true;
  if (!v.allFinite()) return false;
  if (sign > 0.0) {
    // Update: Givens rotations of [L v] from the right zero v column by column; works for a zero
    // pivot too (a semi-definite L).
    for (Eigen::Index k = 0; k < n; ++k) {
      const double vk = v(k);
      if (vk == 0.0) continue;
      const double lkk = L(k, k);
      const double r = std::sqrt(lkk * lkk + vk * vk);
      const double c = lkk / r;
      const double s = vk / r;
      L(k, k) = r;
      for (Eigen::Index i = k + 1; i < n; ++i) {
        const double lik = L(i, k);
        L(i, k) = c * lik + s * v(i);
        v(i) = c * v(i) - s * lik;
      }
    }
  } else {
    // Downdate: hyperbolic rotations; the pivot L_kk^2 - v_k^2 must stay > 0 (positive definite
    // result). (lkk - vk)(lkk + vk) loses less than lkk^2 - vk^2 when they are close.
    for (Eigen::Index k = 0; k < n; ++k) {
      const double vk = v(k);
      if (vk == 0.0) continue;
      const double lkk = L(k, k);
      const double r2 = (lkk - vk) * (lkk + vk);
      if (!(r2 > 0.0)) return false;  // also NaN
      const double r = std::sqrt(r2);
      const double c = r / lkk;
      const double s = vk / lkk;
      L(k, k) = r;
      for (Eigen::Index i = k + 1; i < n; ++i) {
        const double lik = (L(i, k) - s * v(i)) / c;
        L(i, k) = lik;
        v(i) = c * v(i) - s * lik;
      }
    }
  }
  return L.triangularView<Eigen::Lower>().toDenseMatrix().allFinite();
}

void triangularize(const Eigen::Ref<const Mat>& At, Eigen::HouseholderQR<Mat>& qr, Mat& L) {
  const Eigen::Index m = At.rows();
  const Eigen::Index n = At.cols();
  if (L.rows() != n || L.cols() != n) L.resize(n, n);
  L.setZero();
  if (m == 0 || n == 0) return;
  qr.compute(At);
  const Mat& R = qr.matrixQR();  // R in the upper triangle (rows 0 .. min(m, n) - 1)
  const Eigen::Index k = std::min(m, n);
  for (Eigen::Index j = 0; j < k; ++j) {
    // Row j of R is column j of L = R^T; a negative diagonal flips the column (L L^T unchanged).
    const double sgn = R(j, j) < 0.0 ? -1.0 : 1.0;
    for (Eigen::Index i = j; i < n; ++i) L(i, j) = sgn * R(j, i);
  }
}

SrSpf::SrSpf(int n, int nw, int nv, const SrSpfOptions& options)
    : n_(n), nw_(nw), nv_(nv), n_a_(n + nw + nv), m_(2 * (n + nw + nv)), options_(options) {
  if (n < 1) bad_config("n", std::to_string(n), ">= 1");
  if (nw < 0) bad_config("nw", std::to_string(nw), ">= 0");
  if (nv < 0) bad_config("nv", std::to_string(nv), ">= 0");
  if (!std::isfinite(options.reject_inflation) || options.reject_inflation < 1.0) {
    bad_config("SrSpfOptions.reject_inflation", show(options.reject_inflation),
               "a finite value >= 1");
  }
  weights_ = sigma_weights(n_a_, options.sigma_f, options.beta);  // throws for bad values
  sqrt_w_ = std::sqrt(weights_.other);
  sqrt_abs_w0c_ = std::sqrt(std::abs(weights_.cov0));
  sign_w0c_ = weights_.cov0 > 0.0 ? 1.0 : (weights_.cov0 < 0.0 ? -1.0 : 0.0);

  x_ = Vec::Zero(n);
  S_ = Mat::Zero(n, n);
  xp_.assign(static_cast<std::size_t>(m_ + 1), Vec::Zero(n));
  yp_.assign(static_cast<std::size_t>(m_ + 1), Vec());
  xi_ = Vec::Zero(n);
  wi_ = Vec::Zero(nw);
  w0_ = Vec::Zero(nw);
  vi_ = Vec::Zero(nv);
  v0_ = Vec::Zero(nv);
  x_pred_ = Vec::Zero(n);
  xc0_ = Vec::Zero(n);
  Xct_ = Mat::Zero(m_, n);
  Dt_ = Mat::Zero(m_, n);
  S_new_ = Mat::Zero(n, n);
  x_new_ = Vec::Zero(n);
  d0_ = Vec::Zero(n);
  qr_x_ = Eigen::HouseholderQR<Mat>(m_, n);
}

void SrSpf::reset(const Vec& x0, const Mat& S0) {
  if (x0.size() != n_) {
    throw std::invalid_argument("SrSpf::reset: x0 has " + std::to_string(x0.size()) +
                                " rows: expected n = " + std::to_string(n_));
  }
  if (S0.rows() != n_ || S0.cols() != n_) {
    throw std::invalid_argument("SrSpf::reset: S0 is " + size_of(S0) + ": expected " +
                                std::to_string(n_) + "x" + std::to_string(n_));
  }
  Mat L = S0.triangularView<Eigen::Lower>();
  if (!x0.allFinite() || !L.allFinite()) {
    throw std::invalid_argument("SrSpf::reset: x0 or S0 has a non-finite value: expected finite");
  }
  // A negative diagonal entry flips its column: same P, and the downdate needs L_kk >= 0.
  for (int j = 0; j < n_; ++j) {
    if (L(j, j) < 0.0) L.col(j) *= -1.0;
  }
  x_ = x0;
  S_ = L;
}

bool SrSpf::propagate(const ProcessFn& f, const Mat& sqrt_Q, std::string& why) {
  const double sf = weights_.sigma_f;
  for (int i = 0; i <= m_; ++i) {
    const Vec* xin = &x_;
    const Vec* win = &w0_;
    if (i > 0) {
      const int j = (i - 1) % n_a_;           // column of S^a
      const double s = i <= n_a_ ? sf : -sf;  // eq. (5): + block, then - block
      if (j < n_) {
        xi_ = x_ + s * S_.col(j);
        xin = &xi_;
      } else if (j < n_ + nw_) {
        wi_ = s * sqrt_Q.col(j - n_);
        win = &wi_;
        if (options_.additive_process_noise && nw_ == n_) {
          xp_[static_cast<std::size_t>(i)] = xp_[0] + wi_;  // f(x, w) = f(x, 0) + w
          continue;
        }
      } else if (options_.reuse_f_for_v_points) {
        xp_[static_cast<std::size_t>(i)] = xp_[0];  // (x, w) of point 0: same f value
        continue;
      }
    }
    Vec& out = xp_[static_cast<std::size_t>(i)];
    out = f(*xin, *win);  // (A1)
    if (out.size() != n_) {
      why = "f returned " + std::to_string(out.size()) + " rows at sigma point " +
            std::to_string(i) + ": expected n = " + std::to_string(n_);
      out = Vec::Zero(n_);
      return false;
    }
    if (!out.allFinite()) {
      why = "f is not finite at sigma point " + std::to_string(i);
      return false;
    }
  }
  // (A3) the weighted mean; (A5) the deviations.
  const double w0 = weights_.mean0;
  const double w = weights_.other;
  x_pred_ = w0 * xp_[0];
  for (int i = 1; i <= m_; ++i) x_pred_ += w * xp_[static_cast<std::size_t>(i)];
  xc0_ = xp_[0] - x_pred_;
  for (int i = 1; i <= m_; ++i) {
    Xct_.row(i - 1) = (xp_[static_cast<std::size_t>(i)] - x_pred_).transpose();
  }
  if (!x_pred_.allFinite()) {
    why = "the predicted mean is not finite";
    return false;
  }
  return true;
}

bool SrSpf::predicted_sqrt_covariance() {
  // S_xx = up{orth{X_c sqrt(W)}, X_c0 sqrt|W0c|, sgn W0c}: A8 with K = 0.
  triangularize(Xct_, qr_x_, S_new_);
  S_new_ *= sqrt_w_;
  d0_ = sqrt_abs_w0c_ * xc0_;
  return cholesky_rank_one(S_new_, d0_, sign_w0c_);
}

bool SrSpf::update(const MeasurementFn& h, const Vec& y, const Mat& sqrt_R,
                   const ResidualFn& residual, StepReport& report) {
  const Eigen::Index ny = y.size();
  const double sf = weights_.sigma_f;
  auto reject = [&](std::string why) {
    report.message = "measurement rejected: " + why;
    return false;
  };
  if (sqrt_R.rows() != nv_ || sqrt_R.cols() != nv_) {
    report.invalid_input = true;
    return reject("sqrt_R is " + size_of(sqrt_R) + ", expected " + std::to_string(nv_) + "x" +
                  std::to_string(nv_));
  }
  if (!sqrt_R.allFinite() || !y.allFinite()) {
    report.non_finite = true;
    return reject("sqrt_R or y is not finite");
  }

  // (A2) the same propagated points, with their v part.
  for (int i = 0; i <= m_; ++i) {
    const Vec* vin = &v0_;
    if (i > 0) {
      const int j = (i - 1) % n_a_;
      if (j >= n_ + nw_) {
        vi_ = (i <= n_a_ ? sf : -sf) * sqrt_R.col(j - n_ - nw_);
        vin = &vi_;
      }
    }
    Vec& out = yp_[static_cast<std::size_t>(i)];
    out = h(xp_[static_cast<std::size_t>(i)], *vin);
    if (out.size() != ny) {
      report.invalid_input = true;
      return reject("h returned " + std::to_string(out.size()) + " rows at sigma point " +
                    std::to_string(i) + ", y has " + std::to_string(ny));
    }
    if (!out.allFinite()) {
      report.non_finite = true;
      return reject("h is not finite at sigma point " + std::to_string(i));
    }
  }

  // (A4) mean and (A6) deviations.
  if (Yct_.rows() != m_ || Yct_.cols() != ny) Yct_.resize(m_, ny);
  const double w0 = weights_.mean0;
  const double w = weights_.other;
  if (residual) {
    // Deviations from point 0 through the residual (wrapped angles), then the weighted mean of
    // them: y^- = Y_0 + sum_i W_i (Y_i - Y_0), identical to (A4) when residual is y - y_hat
    // because the mean weights sum to 1.
    for (int i = 1; i <= m_; ++i) {
      const Vec d = residual(yp_[static_cast<std::size_t>(i)], yp_[0]);
      if (d.size() != ny) {
        report.invalid_input = true;
        return reject("residual returned " + std::to_string(d.size()) + " rows, expected " +
                      std::to_string(ny));
      }
      Yct_.row(i - 1) = d.transpose();
    }
    const Vec mean_dev = w * Yct_.colwise().sum().transpose();
    y_pred_ = yp_[0] + mean_dev;
    Yct_.rowwise() -= mean_dev.transpose();
    yc0_ = -mean_dev;
    innovation_ = residual(y, y_pred_);
    if (innovation_.size() != ny) {
      report.invalid_input = true;
      return reject("residual returned " + std::to_string(innovation_.size()) +
                    " rows, expected " + std::to_string(ny));
    }
  } else {
    y_pred_ = w0 * yp_[0];
    for (int i = 1; i <= m_; ++i) y_pred_ += w * yp_[static_cast<std::size_t>(i)];
    for (int i = 1; i <= m_; ++i) {
      Yct_.row(i - 1) = (yp_[static_cast<std::size_t>(i)] - y_pred_).transpose();
    }
    yc0_ = yp_[0] - y_pred_;
    innovation_ = y - y_pred_;
  }
  if (!Yct_.allFinite() || !innovation_.allFinite() || !yc0_.allFinite()) {
    report.non_finite = true;
    return reject("the predicted measurement or the residual is not finite");
  }

  // (A7) in square-root form: S_yy = up{orth{sqrt(W) Y_c}, sqrt|W0c| Y_c0, sgn W0c}.
  triangularize(Yct_, qr_y_, Syy_);
  Syy_ *= sqrt_w_;
  tmp_y_ = sqrt_abs_w0c_ * yc0_;
  if (!cholesky_rank_one(Syy_, tmp_y_, sign_w0c_)) {
    report.downdate_failed = true;
    return reject("the P_yy downdate (W0c = " + show(weights_.cov0) +
                  " < 0) is not positive definite");
  }
  if (ny > 0 && !(Syy_.diagonal().minCoeff() > 0.0)) {
    return reject("P_yy is singular");
  }
  // Pxy^T = W Y_c X_c^T + W0c Y_c0 X_c0^T (ny x n); K^T = S_yy^-T S_yy^-1 Pxy^T.
  Kt_.noalias() = w * (Yct_.transpose() * Xct_);
  Kt_.noalias() += weights_.cov0 * (yc0_ * xc0_.transpose());
  Syy_.triangularView<Eigen::Lower>().solveInPlace(Kt_);
  Syy_.triangularView<Eigen::Lower>().transpose().solveInPlace(Kt_);
  tmp_y_ = innovation_;
  Syy_.triangularView<Eigen::Lower>().solveInPlace(tmp_y_);
  report.nis = tmp_y_.squaredNorm();
  report.row_normalized_innovation.resize(ny);
  for (Eigen::Index i = 0; i < ny; ++i)
    report.row_normalized_innovation(i) = innovation_(i) / Syy_.row(i).head(i + 1).norm();
  if (!Kt_.allFinite() || !std::isfinite(report.nis)) {
    report.non_finite = true;
    return reject("the gain is not finite");
  }
  x_new_.noalias() = Kt_.transpose() * innovation_;
  x_new_ += x_pred_;

  // (A8) S_xx = up{orth{(X_c - K Y_c) sqrt(W)}, (X_c0 - K Y_c0) sqrt|W0c|, sgn W0c}.
  Dt_ = Xct_;
  Dt_.noalias() -= Yct_ * Kt_;
  triangularize(Dt_, qr_x_, S_new_);
  S_new_ *= sqrt_w_;
  d0_ = xc0_;
  d0_.noalias() -= Kt_.transpose() * yc0_;
  d0_ *= sqrt_abs_w0c_;
  if (!cholesky_rank_one(S_new_, d0_, sign_w0c_)) {
    report.downdate_failed = true;
    return reject("the S_xx downdate (W0c = " + show(weights_.cov0) +
                  " < 0) is not positive definite");
  }
  if (!x_new_.allFinite() || !S_new_.allFinite()) {
    report.non_finite = true;
    return reject("the updated state is not finite");
  }
  return true;
}

bool SrSpf::add_covariance(const Vec& v) {
  if (v.size() != n_ || !v.allFinite() || S_.rows() != n_) return false;
  Vec w = v;
  return cholesky_rank_one(S_, w, 1.0);
}

StepReport SrSpf::run(const ProcessFn& f, const Mat& sqrt_Q, const MeasurementFn* h,
                      const Vec* y, const Mat& sqrt_R, const ResidualFn& residual) {
  StepReport report;
  auto reject_step = [&](const std::string& why) {
    // Keep x; keep S, inflated by the documented factor (1: unchanged).
    if (options_.reject_inflation != 1.0) S_ *= options_.reject_inflation;
    report.recovered = true;
    report.predicted = false;
    report.updated = false;
    report.message = report.message.empty() ? "step rejected: " + why
                                            : report.message + "; step rejected: " + why;
    return report;
  };
  if (!f) {
    report.invalid_input = true;
    return reject_step("no process function");
  }
  if (sqrt_Q.rows() != nw_ || sqrt_Q.cols() != nw_) {
    report.invalid_input = true;
    return reject_step("sqrt_Q is " + size_of(sqrt_Q) + ", expected " + std::to_string(nw_) +
                       "x" + std::to_string(nw_));
  }
  if (!sqrt_Q.allFinite()) {
    report.non_finite = true;
    return reject_step("sqrt_Q is not finite");
  }

  std::string why;
  bool propagated = false;
  try {
    propagated = propagate(f, sqrt_Q, why);  // (A10), (A1), (A3), (A5)
  } catch (const std::exception& e) {
    why = std::string("f threw: ") + e.what();
  } catch (...) {
    why = "f threw";
  }
  if (!propagated) {
    report.non_finite = why.find("not finite") != std::string::npos;
    report.invalid_input = why.find("rows") != std::string::npos;
    return reject_step(why);
  }

  const bool measure = h != nullptr && static_cast<bool>(*h) && y != nullptr;
  if (measure) report.innovation_dim = static_cast<int>(y->size());
  if (measure && y->size() > 0) {
    bool updated = false;
    try {
      updated = update(*h, *y, sqrt_R, residual, report);  // (A2), (A4), (A6), (A7), (A8)
    } catch (const std::exception& e) {
      report.message = std::string("measurement rejected: h or the residual threw: ") + e.what();
    } catch (...) {
      report.message = "measurement rejected: h or the residual threw";
    }
    if (updated) {
      x_.swap(x_new_);
      S_.swap(S_new_);
      report.predicted = true;
      report.updated = true;
      return report;
    }
    report.recovered = true;  // the measurement was rejected: fall back to the prediction
  }
  if (!predicted_sqrt_covariance()) {
    report.downdate_failed = true;
    return reject_step("the predicted covariance downdate (W0c = " + show(weights_.cov0) +
                       " < 0) is not positive definite");
  }
  if (!S_new_.allFinite()) {
    report.non_finite = true;
    return reject_step("the predicted covariance is not finite");
  }
  x_ = x_pred_;
  S_.swap(S_new_);
  report.predicted = true;
  return report;
}

StepReport SrSpf::step(const ProcessFn& f, const Mat& sqrt_Q, const MeasurementFn* h,
                       const Vec* y, const Mat& sqrt_R, const ResidualFn& residual) noexcept {
  try {
    return run(f, sqrt_Q, h, y, sqrt_R, residual);
  } catch (const std::exception& e) {
    // Exceptions of f, h and the residual are handled in run(); this is the rest (an allocation
    // failure): x_ and S_ were not touched.
    StepReport report;
    report.recovered = true;
    try {
      report.message = std::string("step rejected: exception: ") + e.what();
    } catch (...) {
    }
    return report;
  } catch (...) {
    StepReport report;
    report.recovered = true;
    try {
      report.message = "step rejected: unknown exception";
    } catch (...) {
    }
    return report;
  }
}

}  // namespace ocp::spf
