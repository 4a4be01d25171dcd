// Fixed-lag unscented RTS smoother (smoother.hpp).
#include "smoother.hpp"

#include <Eigen/Cholesky>

#include <stdexcept>

namespace ocp::spf {

FixedLagSmoother::FixedLagSmoother(int lag_steps, double sigma_f) : lag_(lag_steps), sigma_f_(sigma_f) {
  if (lag_steps < 1) throw std::invalid_argument("FixedLagSmoother: lag_steps must be >= 1");
  if (!(sigma_f > 0.0)) throw std::invalid_argument("FixedLagSmoother: sigma_f must be > 0");
}

void FixedLagSmoother::predict(const Vec& x, const Mat& S, const std::function<Vec(const Vec&)>& f, const Mat& sqrt_Q) {
  if (entries_.empty()) return;
  const auto n = static_cast<int>(x.size());
  const SigmaWeights w = sigma_weights(n, sigma_f_);
  Mat X(n, 2 * n + 1), Y(n, 2 * n + 1);
  X.col(0) = x;
  for (int i = 0; i < n; ++i) {
    X.col(1 + i) = x + sigma_f_ * S.col(i);
    X.col(1 + n + i) = x - sigma_f_ * S.col(i);
  }
  for (int i = 0; i < 2 * n + 1; ++i) {
    const Vec y = f(X.col(i));
    if (y.size() != n || !y.allFinite()) return;  // no prediction: the chain ends here
    Y.col(i) = y;
  }
  Vec mean = w.mean0 * Y.col(0);
  for (int i = 1; i < 2 * n + 1; ++i) mean += w.other * Y.col(i);
  const Mat dY = Y.colwise() - mean;
  const Mat dX = X.colwise() - x;
  Mat P = w.cov0 * dY.col(0) * dY.col(0).transpose() + sqrt_Q * sqrt_Q.transpose();
  Mat C = w.cov0 * dX.col(0) * dY.col(0).transpose();
  for (int i = 1; i < 2 * n + 1; ++i) {
    P.noalias() += w.other * dY.col(i) * dY.col(i).transpose();
    C.noalias() += w.other * dX.col(i) * dY.col(i).transpose();
  }
  // G = C P^-1 = (P^-1 C^T)^T, P symmetric positive definite (Q > 0 on the diagonal).
  const Eigen::LDLT<Mat> ldlt(P);
  Mat G = ldlt.solve(C.transpose()).transpose();
  if (ldlt.info() != Eigen::Success || !G.allFinite()) return;
  entries_.back().x_next = mean;
  entries_.back().gain = std::move(G);
}

std::vector<Vec> FixedLagSmoother::push(const Vec& x) {
  std::vector<Vec> out;
  if (entries_.empty() || entries_.back().x_next.size() == 0) {
    out = window();  // the chain ended (or this is the first estimate)
    entries_.clear();
    entries_.push_back({x, Vec(), Mat()});
    return out;
  }
  entries_.push_back({x, Vec(), Mat()});
  if (static_cast<int>(entries_.size()) <= lag_) return out;
  // Backwards from the newest: x_{k|N} = x_{k|k} + G_k (x_{k+1|N} - x-_{k+1}).
  Vec xs = entries_.back().x;
  for (auto it = entries_.rbegin() + 1; it != entries_.rend(); ++it) xs = it->x + it->gain * (xs - it->x_next);
  entries_.pop_front();
  out.push_back(std::move(xs));
  return out;
}

std::vector<Vec> FixedLagSmoother::window() const {
  std::vector<Vec> out(entries_.size());
  if (entries_.empty()) return out;
  // The newest entry has no prediction yet: it is its own smoothed value.
  Vec xs = entries_.back().x;
  out.back() = xs;
  for (std::size_t j = entries_.size() - 1; j-- > 0;) {
    const Entry& e = entries_[j];
    xs = e.x + e.gain * (xs - e.x_next);
    out[j] = xs;
  }
  return out;
}

}  // namespace ocp::spf
