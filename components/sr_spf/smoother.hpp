// A fixed-lag unscented Rauch-Tung-Striebel smoother for models with additive process noise,
// x_{k+1} = f(x_k) + w_k, w ~ N(0, Q) (Sarkka, "Unscented Rauch-Tung-Striebel Smoother", IEEE
// TAC 53(3), 2008, eqs. 10-12). Middleware-free: std and Eigen only.
//
// The two-step method (two_step.hpp) regresses eq. (35) on step 1's coefficient estimates. A
// filter's estimate of a random-walk coefficient at t_k uses the measurements up to t_k only:
// the coefficient's effect on the body rates shows over the following steps, so the filtered
// value lags and smooths the true one, unequally per axis and with the manoeuvre's frequency,
// and the fit turns that into wrong damping derivatives (AERO.md, "Step 1's smoother"). The
// classical two-step method (estimation before modelling) therefore regresses on smoothed
// estimates; a fixed lag of L steps gives each estimate the measurements of the next L steps
// at a bounded memory (L entries of n + n + n^2 numbers).
//
// Per step k -> k+1, given the filtered (x_k, S_k) before the filter's step:
//   sigma points X_i = x_k +- sf S_k columns (2n + 1, the weights of eq. 6 with n_a = n)
//   x-_{k+1} = sum Wm_i f(X_i),  P-_{k+1} = sum Wc_i (f(X_i) - x-)(f(X_i) - x-)^T + Q
//   C_k = sum Wc_i (X_i - x_k)(f(X_i) - x-)^T,  G_k = C_k (P-_{k+1})^-1
// and backwards from the newest filtered estimate x_{N|N}:
//   x_{k|N} = x_{k|k} + G_k (x_{k+1|N} - x-_{k+1})
// Only the means are smoothed (the regression needs no smoothed covariance).
#pragma once

#include "sr_spf.hpp"

#include <deque>
#include <functional>
#include <optional>

namespace ocp::spf {

class FixedLagSmoother {
 public:
  /// lag_steps >= 1: each estimate is smoothed with the next lag_steps steps. sigma_f as the
  /// filter's (SrSpfOptions::sigma_f).
  FixedLagSmoother(int lag_steps, double sigma_f);

  /// Before a filter step from the filtered (x, S) (the newest estimate pushed): the step's
  /// prediction statistics. f: the step's model without noise; sqrt_Q its process noise. A
  /// non-finite prediction or a singular predicted covariance ends the chain there.
  void predict(const Vec& x, const Mat& S, const std::function<Vec(const Vec&)>& f, const Mat& sqrt_Q);
  /// After the step's update (or the first estimate): the new filtered estimate. Returns the
  /// estimates that leave the window, smoothed, oldest first: the one lag_steps back once the
  /// window is full; the whole window, smoothed with what there is, when the chain ended (no
  /// prediction since the last push: a rejected step or a failed predict). Then x starts anew.
  std::vector<Vec> push(const Vec& x);
  /// The estimates still in the window, smoothed with what there is (oldest first), without
  /// changing the window: what a caller takes at the end of the data.
  std::vector<Vec> window() const;
  /// Forgets the window (the next push starts a chain).
  void clear() { entries_.clear(); }
  int size() const { return static_cast<int>(entries_.size()); }

 private:
  struct Entry {
    Vec x;       // x_{k|k}
    Vec x_next;  // x-_{k+1} (empty until predict)
    Mat gain;    // G_k
  };
  int lag_;
  double sigma_f_;
  std::deque<Entry> entries_;
};

}  // namespace ocp::spf
