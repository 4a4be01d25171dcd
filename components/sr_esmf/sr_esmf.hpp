// SrEsmf: the square-root extended set-membership filter of the paper (section "Square Root
// Extended Set-Membership Filter", eqs. 7-16; Appendix B, B1-B15; ref. 20, Scholte and Campbell).
// Middleware-free: std, Eigen, Boost.Interval (through sim/aircraft's Interval) only.
//
// It keeps an ellipsoid that holds the true state whenever the assumptions of eq. 9 hold (the
// initial state, the process disturbance and the measurement noise inside their stated
// ellipsoids, f and h twice differentiable on the sets):
//
//   predict(u, dt)   B1-B6: the centre through f; the linearisation remainder of f over the box
//                    of the current set bounded by interval Hessians (B2-B3, remainder.hpp), put
//                    in an ellipsoid (B4) and added to the disturbance bound (B5); the set mapped
//                    by A_k and added to that bound, in square-root form by one QR (B6, Theta)
//   update(y)        B7-B15: the same for h over the box of the predicted set (B7-B10), the
//                    intersection with the measurement set by one QR (B11, Phi; R_a upper
//                    triangular, eq. 13), the centre and delta (B12-B13, B15), and the set's
//                    shape (B14)
//   reachable_sets() the prediction iterated over an input sequence (the NMPC's reachable sets)
//
// beta_k, rho_k+1 (and beta_Q, beta_R of B5, B10) are chosen by trace (eq. 15, closed form for
// the sums), volume (eq. 16, a one-dimensional search) or fixed, per SrEsmfOptions.
//
// The delta check (eq. 14, B14-B15): the update reports delta_k+1 and max_rho delta(rho); the
// latter >= 1 proves the predicted set and the measurement set do not intersect, i.e. the
// assumptions were violated (a sensor fault, a model error, bounds too small). The filter then
// inflates the measurement bound (and, if configured, the predicted set) until the sets clearly
// intersect, updates, and says so in the Status (and counters()); if no inflation helps it skips
// the update and keeps the predicted set. It never throws in predict/update: anomalies are
// statuses (docs/style.md, errors).
//
// Usage:
//   SrEsmf filter(model, options);
//   filter.initialize(x0_hat, sigma0_sqrt);          // x0 in E(x0_hat, sigma0_sqrt sigma0_sqrt^T)
//   filter.predict(u, dt);
//   Status s = filter.update(y);                     // h at the input of the last predict
//   filter.center(); filter.shape_sqrt(); s.delta;
#pragma once

#include "ellipsoid.hpp"
#include "esmf_model.hpp"
#include "set_kernels.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace ocp::esmf {

enum class RemainderBound : int {
  kEllipsoid = 0,
  kSegments = 1,
};

/// What "trace" means in eq. 15 (and for rho).
enum class TraceWeighting : int {
  kNone = 0,      // the paper's trace: sum of squared semi-axes in the state's own units
  kRelative = 1,  // each axis scaled by the set's own extent before the step (unit-free)
};

struct SrEsmfOptions {
  /// beta_k, rho_k+1, beta_Q, beta_R: eq. 15 (kTrace), eq. 16 (kVolume) or the fixed_* values.
  ParameterChoice parameter_choice = ParameterChoice::kTrace;
  /// kNone is eq. 15 literally; with a state in mixed units (m, rad, rad/s) the metres then
  /// decide beta and rho alone and the small-unit axes balloon (README.md), hence kRelative.
  TraceWeighting trace_weighting = TraceWeighting::kRelative;
  /// Per-state factors on the trace of eq. 15 (and of rho's choice), on top of trace_weighting:
  /// empty (all 1), or N values > 0. Larger: that axis counts more when a single weight trades
  /// some axes against others (e.g. position for an obstacle constraint).
  Eigen::VectorXd state_weights;
  double fixed_beta = 0.5;    // kFixed: beta_k of B6, in (0, 1)
  double fixed_rho = 0.5;     // kFixed: rho_k+1 of B11, in (0, 1)
  double fixed_beta_q = 0.5;  // kFixed: beta_Q of B5, in (0, 1)
  double fixed_beta_r = 0.5;  // kFixed: beta_R of B10, in (0, 1)
  /// How the remainder box of f enters the predicted set.
  ///  kEllipsoid (the paper, B4-B6): one ellipsoid around the box (box_bound), added to Q (B5),
  ///    then to the mapped set (B6).
  ///  kSegments: the box is exactly the Minkowski sum of its axis segments [-c_i, c_i] e_i; the
  ///    mapped set is added to Q (B6 with Q_hat = Q) and then to each segment in turn, each sum
  ///    with its own weight (eq. 15/16). Avoids the sqrt(n) of B4 and the single weight that
  ///    inflates every axis when one remainder component is large against the set (README.md).
  RemainderBound remainder_bound = RemainderBound::kSegments;
  /// The ellipsoid around a remainder box (B4 with kEllipsoid, B9 always).
  BoxBound box_bound = BoxBound::kVolume;
  /// false (the paper): the remainder is bounded about zero (B1's centre f(x_hat)). true: the
  /// centre moves by the midpoint of the remainder box and the bound is its radius (tighter when
  /// the curvature has one sign; still guaranteed).
  bool center_remainder = false;
  /// delta check: when the sets do not intersect, the measurement bound R_hat is multiplied by
  /// inflation_factor (its square root by sqrt(inflation_factor)) until max_rho delta <=
  /// inflation_delta_max, at most max_inflations times; then the update is skipped.
  double inflation_factor = 4.0;
  int max_inflations = 40;
  double inflation_delta_max = 0.5;
  /// Also inflate the predicted set by the same factor (when the model, not the sensor, broke
  /// the assumptions).
  bool inflate_process = false;
  /// true: predict from the set's own shape Sigma_k,k = (1 - delta_k) Sigmabar_k (B14) with the
  /// level reset to zero, so that eq. 15/16 choose beta for the set the state is in; the
  /// delta of B15 then counts from the last prediction. false: the level is carried through the
  /// prediction (Scholte and Campbell's form, delta_k+1 = (1 - beta)(1 - rho) delta_k + ...), a
  /// reparametrisation of the same bounds in which eq. 15 optimises Sigmabar instead of the set.
  bool renormalize_level = true;
  /// With a model that has measurement_blocks() (HasMeasurementBlocks): intersect with one
  /// independently bounded block at a time (B11-B15 per block, all linearised at the predicted
  /// centre), instead of once with the product bound of all blocks.
  bool sequential_blocks = true;
  /// Relative allowance for the rounding of the filter's own double evaluations of f, h and the
  /// Jacobians (the interval bounds are rigorous; the point values are not): added to each
  /// remainder half-width as rounding_margin (|g_i(x_hat)| + sum_j |J_ij| s_j).
  double rounding_margin = 1e-12;
  SearchOptions search;
};

/// Throws std::invalid_argument naming the field, the value and what was expected.
void validate_options(const SrEsmfOptions& options);

enum class StatusCode : int {
  kOk = 0,
  kNotInitialized = 1,
  kNoRows = 2,               // update with an empty measurement: nothing done
  kDisjointInflated = 3,     // the sets did not intersect; updated with inflated bounds
  kDisjointSkipped = 4,      // the sets did not intersect even inflated; update skipped
  kRemainderNotFinite = 5,   // interval bound failed (box outside the model's domain); step skipped
  kNumericalFailure = 6,     // non-finite model value or Jacobian, or a failed factorisation
  kBadInput = 7,             // non-finite measurement, wrong size, or dt <= 0; step skipped
};

const char* to_string(StatusCode code);

/// What predict() did (B1-B6).
struct PredictStatus {
  StatusCode code = StatusCode::kOk;
  double beta = 0.0;    // beta_k of B6
  double beta_q = 0.0;  // beta_Q of B5 (1 when the remainder bound is zero, and with kSegments)
  /// Half-widths c_i of the remainder box (B3), the noise-free part of Q_hat.
  Eigen::VectorXd remainder_half_widths;
  /// A_k, the Jacobian of f at the set's centre (B1): with the remainder box, f over the set is
  /// within f(x_hat) + shift + A_k (x - x_hat) +- c (a decoupled bound on some states uses it).
  Eigen::MatrixXd jacobian;
  bool ok() const { return code == StatusCode::kOk; }
};

/// What update() did (B7-B15). With sequential blocks, B11-B15 run once per block: delta is the
/// final one, delta_max and inflation_factor the largest, rho and beta_r the last block's.
struct Status {
  StatusCode code = StatusCode::kOk;
  int rows = 0;
  int blocks = 0;              // measurement blocks intersected (1 without sequential blocks)
  int blocks_skipped = 0;      // blocks whose update was skipped (kDisjointSkipped)
  double delta = 0.0;          // delta_k+1 of B15 (the filter's delta after this update)
  double delta_max = 0.0;      // max_rho delta(rho) before any inflation: >= 1, sets disjoint
  bool sets_disjoint = false;
  int inflation_steps = 0;
  double inflation_factor = 1.0;  // applied to R_hat (shape) in this update
  double rho = 0.0;            // rho_k+1 of B11
  double beta_r = 0.0;         // beta_R of B10
  bool ok() const { return code == StatusCode::kOk || code == StatusCode::kNoRows; }
};

/// Since construction (initialize() keeps them).
struct SrEsmfCounters {
  std::uint64_t predictions = 0;
  std::uint64_t updates = 0;              // updates that changed the set
  std::uint64_t disjoint_updates = 0;     // delta check fired
  std::uint64_t inflation_steps = 0;
  std::uint64_t skipped_blocks = 0;       // measurement blocks not intersected (disjoint)
  std::uint64_t remainder_failures = 0;
  std::uint64_t numerical_failures = 0;
  std::uint64_t bad_inputs = 0;
};

/// The set in the filter's level form: { x : (x - center)^T (S S^T)^-1 (x - center) <= 1 - delta }
/// with S = shape_sqrt_bar.
template <int N>
struct LevelSet {
  Eigen::Matrix<double, N, 1> center = Eigen::Matrix<double, N, 1>::Zero();
  Eigen::Matrix<double, N, N> shape_sqrt_bar = Eigen::Matrix<double, N, N>::Zero();
  double delta = 0.0;

  /// The set as an Ellipsoid: shape square root sqrt(1 - delta) S (B14).
  Ellipsoid<N> ellipsoid() const {
    return Ellipsoid<N>{center, std::sqrt(std::max(1.0 - delta, 0.0)) * shape_sqrt_bar};
  }
  /// B2, B7: the half-widths of the set's bounding box.
  Eigen::Matrix<double, N, 1> half_widths() const {
    return std::sqrt(std::max(1.0 - delta, 0.0)) * shape_sqrt_bar.rowwise().norm();
  }
};

/// log det of the set's own shape (1 - delta) Sigmabar: what eq. 16 minimises.
template <int N>
double set_log_det(const LevelSet<N>& set) {
  return N * std::log(std::max(1.0 - set.delta, 0.0)) + log_det_sqrt(set.shape_sqrt_bar);
}

namespace detail {

/// The trace weights of a state-space choice: `w` (empty: all 1) times options.state_weights.
inline VectorX state_trace_weights(const VectorX& w, const SrEsmfOptions& options) {
  if (options.state_weights.size() == 0) return w;
  if (w.size() == 0) return options.state_weights;
  return w.cwiseProduct(options.state_weights);
}

/// The remainder half-widths and centre shift of B3/B8 with the rounding allowance.
void remainder_half_widths(const RemainderBox& box, const VectorX& value, const MatrixX& jacobian,
                           const VectorX& s, const SrEsmfOptions& options, VectorX* half_widths,
                           VectorX* shift);

}  // namespace detail

/// B1-B6 from `from` with input u over dt: the predicted set, or `from` unchanged with a failing
/// status. The pure function behind SrEsmf::predict() and reachable_sets().
template <EsmfModel Model>
LevelSet<Model::kStateDim> predict_set(const Model& model, const SrEsmfOptions& options,
                                       const LevelSet<Model::kStateDim>& given,
                                       const typename Model::Input& u, double dt,
                                       PredictStatus* status) {
  constexpr int N = Model::kStateDim;
  LevelSet<N> from = given;
  if (options.renormalize_level) {
    from.shape_sqrt_bar *= std::sqrt(std::max(1.0 - from.delta, 0.0));
    from.delta = 0.0;
  }
  PredictStatus st;
  const auto fail = [&](StatusCode code) {
    st.code = code;
    if (status != nullptr) *status = st;
    return given;
  };
  if (!(std::isfinite(dt) && dt > 0.0)) return fail(StatusCode::kBadInput);
  // state_weights: none or one per state (SrEsmf's constructor throws; this is the free function).
  if (options.state_weights.size() != 0 && options.state_weights.size() != N) {
    return fail(StatusCode::kBadInput);
  }
  const Eigen::Matrix<double, N, 1> s = from.half_widths();                         // B2
  const Eigen::Matrix<double, N, 1> fx = model.f(from.center, u, dt);              // B1
  const Eigen::Matrix<double, N, N> a = model.jacobian_f(from.center, u, dt);      // A_k
  if (!fx.allFinite() || !a.allFinite()) return fail(StatusCode::kNumericalFailure);
  const RemainderBox rb = model.remainder_f(from.center, s, u, dt);               // B3
  if (!rb.finite() || rb.lower.size() != N) return fail(StatusCode::kRemainderNotFinite);
  VectorX c;
  VectorX shift;
  detail::remainder_half_widths(rb, fx, a, s, options, &c, &shift);
  st.remainder_half_widths = c;
  st.jacobian = a;

  const VectorX qbar_axes = box_ellipsoid_semi_axes(c, options.box_bound);         // B4
  const MatrixX qbar_sqrt = qbar_axes.asDiagonal();
  const MatrixX q_sqrt = model.process_bound_sqrt(dt);
  if (q_sqrt.rows() != N || q_sqrt.cols() != N || !q_sqrt.allFinite()) {
    return fail(StatusCode::kNumericalFailure);
  }
  const MatrixX as = a * from.shape_sqrt_bar;
  const bool no_remainder = qbar_axes.isZero(0.0);
  // B5 with beta_Q chosen as choice_q, then B6 with beta chosen as options say (eq. 15/16).
  const bool relative = options.trace_weighting == TraceWeighting::kRelative;
  const auto predict_with = [&](ParameterChoice choice_q, double* beta_q, double* beta) {
    *beta_q = no_remainder
                  ? 1.0
                  : choose_weight(qbar_sqrt, q_sqrt, choice_q, options.fixed_beta_q,
                                  options.search,
                                  detail::state_trace_weights(relative ? relative_trace_weights(qbar_sqrt, q_sqrt) : VectorX(), options));
    const MatrixX qhat_sqrt = minkowski_sum_sqrt(qbar_sqrt, q_sqrt, *beta_q);        // B5
    *beta = choose_weight(as, qhat_sqrt, options.parameter_choice, options.fixed_beta,
                          options.search,
                          detail::state_trace_weights(relative ? relative_trace_weights(as, qhat_sqrt) : VectorX(), options),
                          from.delta);                                              // eq. 15/16
    return minkowski_sum_sqrt(as, qhat_sqrt, *beta);                                // B6
  };
  LevelSet<N> out;
  out.center = fx + shift;
  if (options.remainder_bound == RemainderBound::kSegments) {
    // B6 with Q_hat = Q, then the remainder box segment by segment: the level 1 - delta of each
    // sum is (1 - b)(1 - delta) + b, so delta shrinks by (1 - b) every time.
    const auto segments_with = [&](ParameterChoice choice, LevelSet<N>* set, double* beta) {
      *beta = choose_weight(as, q_sqrt, choice, options.fixed_beta, options.search,
                            detail::state_trace_weights(relative ? relative_trace_weights(as, q_sqrt) : VectorX(), options),
                            from.delta);
      MatrixX sb = minkowski_sum_sqrt(as, q_sqrt, *beta);                           // B6, Q_hat = Q
      double delta = (1.0 - *beta) * from.delta;
      for (int i = 0; i < N; ++i) {
        if (!(c(i) > 0.0)) continue;
        const VectorX seg = VectorX::Unit(N, i) * c(i);
        const double b = choose_weight(sb, seg, choice, options.fixed_beta_q, options.search,
                                       detail::state_trace_weights(relative ? relative_trace_weights(sb, seg) : VectorX(), options),
                                       delta);
        sb = rank_one_sum_sqrt(sb, seg, b);
        delta *= 1.0 - b;
      }
      set->shape_sqrt_bar = sb;
      set->delta = delta;
    };
    st.beta_q = 1.0;
    segments_with(options.parameter_choice, &out, &st.beta);
    if (options.parameter_choice == ParameterChoice::kVolume) {
      // Each weight is the least-volume one for its own sum; also try the trace sequence, so that
      // volume mode is never worse than trace mode on the same step.
      LevelSet<N> alt;
      double beta = 0.0;
      segments_with(ParameterChoice::kTrace, &alt, &beta);
      if (set_log_det(alt) < set_log_det(out)) {
        out.shape_sqrt_bar = alt.shape_sqrt_bar;
        out.delta = alt.delta;
        st.beta = beta;
      }
    }
    if (!out.shape_sqrt_bar.allFinite()) return fail(StatusCode::kNumericalFailure);
    if (status != nullptr) *status = st;
    return out;
  }
  out.shape_sqrt_bar = predict_with(options.parameter_choice, &st.beta_q, &st.beta);
  if (options.parameter_choice == ParameterChoice::kVolume && !no_remainder) {
    // beta_Q of least volume of Q_hat alone need not give the least volume after B6: also try
    // the trace beta_Q, so that volume mode is never worse than trace mode on the same step.
    double beta_q = 0.0;
    double beta = 0.0;
    LevelSet<N> alt;
    alt.shape_sqrt_bar = predict_with(ParameterChoice::kTrace, &beta_q, &beta);
    alt.delta = (1.0 - beta) * from.delta;
    LevelSet<N> mine = out;
    mine.delta = (1.0 - st.beta) * from.delta;
    if (set_log_det(alt) < set_log_det(mine)) {
      out.shape_sqrt_bar = alt.shape_sqrt_bar;
      st.beta_q = beta_q;
      st.beta = beta;
    }
  }
  // The level 1 - delta of the sum: (1 - beta)(1 - delta) + beta = 1 - (1 - beta) delta.
  out.delta = (1.0 - st.beta) * from.delta;
  if (!out.shape_sqrt_bar.allFinite()) return fail(StatusCode::kNumericalFailure);
  if (status != nullptr) *status = st;
  return out;
}

/// The prediction iterated over inputs (the paper's integration item 2: "the prediction step of
/// the SR-ESMF [Eqs. (B1-B6)] is used over a prediction horizon N to solve for a reachable space").
/// Returns the sets after each input (fewer when a prediction fails; the failing status is the
/// last of *statuses).
template <EsmfModel Model>
std::vector<Ellipsoid<Model::kStateDim>> reachable_sets(
    const Model& model, const SrEsmfOptions& options, const LevelSet<Model::kStateDim>& start,
    const std::vector<typename Model::Input>& inputs, double dt,
    std::vector<PredictStatus>* statuses = nullptr) {
  std::vector<Ellipsoid<Model::kStateDim>> out;
  out.reserve(inputs.size());
  if (statuses != nullptr) statuses->clear();
  LevelSet<Model::kStateDim> set = start;
  for (const auto& u : inputs) {
    PredictStatus st;
    set = predict_set(model, options, set, u, dt, &st);
    if (statuses != nullptr) statuses->push_back(st);
    if (!st.ok()) break;
    out.push_back(set.ellipsoid());
  }
  return out;
}

template <EsmfModel Model>
class SrEsmf {
 public:
  static constexpr int N = Model::kStateDim;
  using Input = typename Model::Input;
  using Measurement = typename Model::Measurement;
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;

  /// Validates the options (throws std::invalid_argument naming the field).
  explicit SrEsmf(Model model, SrEsmfOptions options = SrEsmfOptions{})
      : model_(std::move(model)), options_(std::move(options)) {
    validate_options(options_);
    if (options_.state_weights.size() != 0 && options_.state_weights.size() != N) {
      throw std::invalid_argument("SrEsmfOptions.state_weights has " +
                                  std::to_string(options_.state_weights.size()) +
                                  " values: expected none or one per state (" +
                                  std::to_string(N) + ")");
    }
  }

  /// x_0 in E(center, S S^T) (eq. 9); delta_0 = 0. Any square root S is accepted.
  void initialize(const Vector& center, const Matrix& shape_sqrt) {
    set_.center = center;
    set_.shape_sqrt_bar = lower_triangular_sqrt(shape_sqrt);
    set_.delta = 0.0;
    initialized_ = true;
  }
  void initialize(const Ellipsoid<N>& set) { initialize(set.center, set.shape_sqrt); }
  bool initialized() const { return initialized_; }

  /// B1-B6 with u held over dt. On failure the set is kept (see PredictStatus).
  PredictStatus predict(const Input& u, double dt) {
    PredictStatus st;
    if (!initialized_) {
      st.code = StatusCode::kNotInitialized;
      return st;
    }
    set_ = predict_set(model_, options_, set_, u, dt, &st);
    last_input_ = u;
    has_input_ = true;
    count(st.code);
    if (st.ok()) ++counters_.predictions;
    return st;
  }

  /// B7-B15 with h at the input of the last predict() (a default Input before the first).
  Status update(const Measurement& y) { return update(y, has_input_ ? last_input_ : Input{}); }
  Status update(const Measurement& y, const Input& u);

  /// The centre of the set (B13).
  const Vector& center() const { return set_.center; }
  /// A square root of the set's shape: sqrt(1 - delta) Sigmabar^(1/2) (B14), lower triangular.
  Matrix shape_sqrt() const { return set_.ellipsoid().shape_sqrt; }
  Ellipsoid<N> ellipsoid() const { return set_.ellipsoid(); }
  /// delta_k of B15.
  double delta() const { return set_.delta; }
  /// Sigmabar^(1/2) of B11 (the level form: the set is Sigmabar scaled by 1 - delta).
  const Matrix& shape_sqrt_bar() const { return set_.shape_sqrt_bar; }
  const LevelSet<N>& level_set() const { return set_; }

  /// Reachable sets from the current set for the inputs, dt apart (the filter is unchanged).
  std::vector<Ellipsoid<N>> reachable_sets(const std::vector<Input>& inputs, double dt,
                                           std::vector<PredictStatus>* statuses = nullptr) const {
    return esmf::reachable_sets(model_, options_, set_, inputs, dt, statuses);
  }

  const SrEsmfCounters& counters() const { return counters_; }
  const Model& model() const { return model_; }
  const SrEsmfOptions& options() const { return options_; }

 private:
  void count(StatusCode code) {
    switch (code) {
      case StatusCode::kRemainderNotFinite: ++counters_.remainder_failures; break;
      case StatusCode::kNumericalFailure: ++counters_.numerical_failures; break;
      case StatusCode::kBadInput: ++counters_.bad_inputs; break;
      default: break;
    }
  }

  Model model_;
  SrEsmfOptions options_;
  LevelSet<N> set_;
  bool initialized_ = false;
  Input last_input_{};
  bool has_input_ = false;
  SrEsmfCounters counters_;
};

template <EsmfModel Model>
Status SrEsmf<Model>::update(const Measurement& y, const Input& u) {
  Status st;
  if (!initialized_) {
    st.code = StatusCode::kNotInitialized;
    return st;
  }
  const auto fail = [&](StatusCode code) {
    st.code = code;
    count(code);
    return st;
  };
  const VectorX yv = model_.measurement_values(y);
  st.rows = static_cast<int>(yv.size());
  if (yv.size() == 0) {
    st.code = StatusCode::kNoRows;
    return st;
  }
  if (!yv.allFinite()) return fail(StatusCode::kBadInput);
  const Eigen::Index m = yv.size();

  // B7-B8 once, at the predicted centre over the box of the predicted set: every block below is
  // linearised there, so one remainder bound serves them all.
  const Vector s = set_.half_widths();                                              // B7
  const VectorX hx = model_.h(set_.center, u, y);
  const MatrixX c = model_.jacobian_h(set_.center, u, y);                           // C_k+1
  if (hx.size() != m || c.rows() != m || c.cols() != N) return fail(StatusCode::kBadInput);
  if (!hx.allFinite() || !c.allFinite()) return fail(StatusCode::kNumericalFailure);
  const RemainderBox rb = model_.remainder_h(set_.center, s, u, y);                 // B8
  if (!rb.finite() || rb.lower.size() != m) return fail(StatusCode::kRemainderNotFinite);
  VectorX ch;
  VectorX shift;
  detail::remainder_half_widths(rb, hx, c, s, options_, &ch, &shift);

  std::vector<MeasurementBlock> blocks;
  if constexpr (HasMeasurementBlocks<Model>) {
    if (options_.sequential_blocks) blocks = model_.measurement_blocks(y);
  }
  if (blocks.empty()) blocks.push_back(MeasurementBlock{0, static_cast<int>(m), model_.measurement_bound_sqrt(y)});
  int next_row = 0;
  for (const MeasurementBlock& b : blocks) {
    if (b.first_row != next_row || b.rows <= 0 || b.bound_sqrt.rows() != b.rows ||
        b.bound_sqrt.cols() != b.rows || !b.bound_sqrt.allFinite()) {
      return fail(StatusCode::kBadInput);
    }
    next_row += b.rows;
  }
  if (next_row != m) return fail(StatusCode::kBadInput);

  const Vector x_pred = set_.center;
  const VectorX h_pred = hx + shift;
  const bool relative = options_.trace_weighting == TraceWeighting::kRelative;
  LevelSet<N> work = set_;
  bool any_disjoint = false;
  for (const MeasurementBlock& block : blocks) {
    const Eigen::Index r0 = block.first_row;
    const Eigen::Index nb = block.rows;
    const MatrixX cb = c.middleRows(r0, nb);
    // The innovation of this block's linear measurement set (linearised at x_pred), seen from the
    // current centre.
    const VectorX innovation =
        yv.segment(r0, nb) - h_pred.segment(r0, nb) - cb * (work.center - x_pred);
    const VectorX rbar_axes = box_ellipsoid_semi_axes(ch.segment(r0, nb), options_.box_bound);  // B9
    const MatrixX rbar_sqrt = rbar_axes.asDiagonal();
    const MatrixX& r_sqrt = block.bound_sqrt;
    const bool no_remainder = rbar_axes.isZero(0.0);
    MatrixX s_pred = work.shape_sqrt_bar;
    const VectorX rho_weights =
        detail::state_trace_weights(relative ? relative_trace_weights(s_pred) : VectorX(), options_);
    // B10 with beta_R chosen as choice_r, and rho for it.
    const auto plan = [&](ParameterChoice choice_r, double* beta_r, MatrixX* rhat_sqrt,
                          UpdateGeometry* g, RhoChoice* rc) {
      *beta_r = no_remainder
                    ? 1.0
                    : choose_weight(rbar_sqrt, r_sqrt, choice_r, options_.fixed_beta_r,
                                    options_.search,
                                    relative ? relative_trace_weights(rbar_sqrt, r_sqrt) : VectorX());
      *rhat_sqrt = minkowski_sum_sqrt(rbar_sqrt, r_sqrt, *beta_r);                   // B10
      *g = update_geometry(s_pred, cb, *rhat_sqrt, innovation, work.delta, rho_weights);
      *rc = choose_rho(*g, options_.parameter_choice, options_.fixed_rho, options_.search);
    };
    double beta_r = 0.0;
    MatrixX rhat_sqrt;
    UpdateGeometry g;
    RhoChoice rc;
    plan(options_.parameter_choice, &beta_r, &rhat_sqrt, &g, &rc);
    if (options_.parameter_choice == ParameterChoice::kVolume && !no_remainder && !rc.disjoint) {
      // As in the prediction: also the trace beta_R, keep the smaller updated set.
      double beta_alt = 0.0;
      MatrixX rhat_alt;
      UpdateGeometry g_alt;
      RhoChoice rc_alt;
      plan(ParameterChoice::kTrace, &beta_alt, &rhat_alt, &g_alt, &rc_alt);
      if (!rc_alt.disjoint && updated_log_det(g_alt, rc_alt.rho) < updated_log_det(g, rc.rho)) {
        beta_r = beta_alt;
        rhat_sqrt = rhat_alt;
        g = g_alt;
        rc = rc_alt;
      }
    }
    // R_hat must be positive definite (the measurement bound of eq. 9 is an ellipsoid with
    // interior); the canonical square root has a non-negative diagonal.
    if (!(rhat_sqrt.diagonal().minCoeff() > 0.0)) return fail(StatusCode::kBadInput);
    ++st.blocks;
    st.delta_max = std::max(st.delta_max, rc.delta_max);
    if (rc.disjoint) {
      // Eq. 14's check fired: the assumptions of eq. 9 do not hold for this block. Inflate the
      // noise bound(s) until the sets clearly intersect (the paper: "the noise bounds can be
      // appropriately increased in size if delta >= 1").
      any_disjoint = true;
      st.sets_disjoint = true;
      const double k = std::sqrt(options_.inflation_factor);
      const auto clear = [&] { return !rc.disjoint && rc.delta_max <= options_.inflation_delta_max; };
      double factor = 1.0;
      int steps = 0;
      while (steps < options_.max_inflations && !clear()) {
        rhat_sqrt *= k;
        if (options_.inflate_process) s_pred *= k;
        factor *= options_.inflation_factor;
        ++steps;
        g = update_geometry(s_pred, cb, rhat_sqrt, innovation, work.delta, rho_weights);
        rc = choose_rho(g, options_.parameter_choice, options_.fixed_rho, options_.search);
      }
      st.inflation_steps += steps;
      st.inflation_factor = std::max(st.inflation_factor, factor);
      counters_.inflation_steps += static_cast<std::uint64_t>(steps);
      if (!clear()) {
        ++counters_.skipped_blocks;
        ++st.blocks_skipped;
        st.code = StatusCode::kDisjointSkipped;
        continue;
      }
      if (st.code == StatusCode::kOk) st.code = StatusCode::kDisjointInflated;
    }
    const UpdateResult r = sr_update(s_pred, cb, rhat_sqrt, innovation, work.delta, rc.rho);  // B11-B15
    if (!(r.delta < 1.0) || !r.correction.allFinite() || !r.shape_sqrt_bar.allFinite()) {
      return fail(StatusCode::kNumericalFailure);
    }
    work.center += r.correction;                                                     // B13
    work.shape_sqrt_bar = r.shape_sqrt_bar;                                          // B11
    work.delta = r.delta;                                                            // B15
    st.rho = rc.rho;
    st.beta_r = beta_r;
  }
  if (any_disjoint) ++counters_.disjoint_updates;
  set_ = work;
  st.delta = set_.delta;
  if (st.blocks > st.blocks_skipped) ++counters_.updates;
  return st;
}

}  // namespace ocp::esmf
