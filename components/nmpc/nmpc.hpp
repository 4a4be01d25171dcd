// Robust nonlinear model predictive control, the solver core (the paper, DOI 10.2514/1.29719,
// sections "Robust Nonlinear Model Predictive Control (NMPC)", "Feasible Nonlinear SQP" and
// "Contractive MPC", eqs. 17-25, in the tracking form of eq. 31). Middleware-free: std, Eigen
// and NLopt.
//
// The problem, over inputs z = (u_0, ..., u_{N-1}) from a measured x_0 (single shooting: the
// states are the model's rollout, so the dynamics of eq. 17 hold exactly at every iterate):
//
//   (19/31) min J(z) = sum_{k<N} e_k^T Q e_k + (u_k - u_ref,k)^T R (u_k - u_ref,k) + e_N^T Q_F e_N,
//           e_k = x_k - x_ref,k,   x_{k+1} = f(x_k, u_k)
//   (20)    u_min <= u_k <= u_max;  |u_k - u_{k-1}| <= du_max (u_{-1}: the input applied now);
//           x_min <= x_k[i] <= x_max for the bounded states, k = 1..N;
//           outside each obstacle circle: r^2 - |p_k - c|^2 <= 0, k = 1..N (normalised by r^2)
//   (25)    contraction in the tracking error: e_N^T W e_N <= alpha^2 max(e_0^T W e_0, floor^2),
//           0 <= alpha < 1 (the floor: the terminal set holds a ball of that radius, so a plan
//           that starts on the reference is not asked to end exactly on it)
//
// Gradients are exact: the cost's by the adjoint of the discretised model (lambda_N = 2 Q_F e_N,
// lambda_k = 2 Q e_k + A_k^T lambda_{k+1}, dJ/du_k = 2 R (u_k - u_ref,k) + B_k^T lambda_{k+1}),
// the constraints' by forward sensitivities (S_{k+1} = A_k S_k + B_k at block k), with A_k, B_k
// from the model (automatic differentiation for the aircraft, aircraft_model.hpp).
//
// Anytime feasibility (the paper's feasible SQP): NLopt's return code is never trusted (Debian
// 12's 2.7.1 SLSQP can stop "successfully" at an infeasible point). Every point NLopt evaluates
// is checked here (finite, max violation <= feasibility_tol) and the best feasible one kept; the
// candidates tried first (the shifted previous plan, the reference inputs) are checked the same
// way, so a solve cut off by its budget returns the best feasible point seen. No feasible point:
// the least violating one, flagged (Plan::feasible false, Status::kNoFeasiblePlan): the caller's
// documented fallback applies (README.md).
#pragma once

#include <Eigen/Core>

#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace ocp::nmpc {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

/// x_{k+1} = f(x_k, u_k) and its Jacobians A = df/dx, B = df/du at (x, u).
struct Linearization {
  Vec x_next;
  Mat A, B;
};

/// The discrete model of eq. (17) without its noise. Implementations must be pure.
class DiscreteModel {
 public:
  virtual ~DiscreteModel() = default;
  virtual int nx() const = 0;
  virtual int nu() const = 0;
  virtual Vec step(const Vec& x, const Vec& u) const = 0;
  virtual Linearization linearize(const Vec& x, const Vec& u) const = 0;
};

/// x_{k+1} = A x_k + B u_k (tests, and the LQ oracle).
class LinearModel final : public DiscreteModel {
 public:
  LinearModel(Mat A, Mat B) : A_(std::move(A)), B_(std::move(B)) {}
  int nx() const override { return static_cast<int>(A_.rows()); }
  int nu() const override { return static_cast<int>(B_.cols()); }
  Vec step(const Vec& x, const Vec& u) const override { return A_ * x + B_ * u; }
  Linearization linearize(const Vec& x, const Vec& u) const override { return {step(x, u), A_, B_}; }

 private:
  Mat A_, B_;
};

enum class Algorithm { kSlsqp, kMma, kCcsaq };
const char* to_string(Algorithm a);

struct StateBound {
  int index = 0;
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
};

/// A circle the positions (x[north_index], x[east_index]) must stay out of, k = 1..N.
struct Obstacle {
  double north_m = 0.0, east_m = 0.0, radius_m = 0.0;
};

struct NmpcOptions {
  int horizon = 20;  ///< N
  Vec q, r, q_final;  ///< diagonals of Q (nx), R (nu), Q_F (nx)
  Vec u_min, u_max;   ///< input bounds (nu)
  Vec du_max;         ///< per-step input-rate bound (nu; +inf: none; empty: none)
  std::vector<StateBound> state_bounds;
  int north_index = -1, east_index = -1;  ///< the position states obstacles constrain
  bool contraction = true;
  double alpha = 0.9;        ///< eq. (25), 0 <= alpha < 1
  Vec contraction_weights;   ///< W's diagonal (nx); empty: Q's
  double contraction_floor = 1.0;  ///< in the W norm
  /// Move blocking: the inputs are held over blocks of these many steps (each >= 1, summing to
  /// the horizon; empty: one block per step). Inputs with u_min == u_max are fixed at that
  /// value and are not decision variables. Fewer variables make SLSQP's dense subproblem (its
  /// cost grows with the cube of their number) cheap enough for a 20 Hz loop.
  std::vector<int> move_blocks;
  /// NLopt works on u / input_scale (nu values > 0; empty: 1): inputs of unlike units (thrust
  /// in N, surfaces in rad) on one scale, which the quasi-Newton solvers need.
  Vec input_scale;
  Algorithm algorithm = Algorithm::kSlsqp;
  double feasibility_tol = 1e-6;   ///< max constraint violation of a plan called feasible
  double max_time_s = 0.05;        ///< per solve (NLopt maxtime)
  int max_evaluations = 400;       ///< per solve
  double xtol_rel = 1e-10;
  double ftol_rel = 1e-12;
};

/// Throws std::invalid_argument naming the field when the options cannot define a problem for
/// a model of nx states and nu inputs (sizes, alpha outside [0, 1), N < 1, crossed bounds, ...).
void validate(const NmpcOptions& o, int nx, int nu);

enum class Status {
  kConverged,        ///< NLopt stopped on its tolerances at a feasible point
  kBudgetHit,        ///< stopped by maxtime or the evaluation cap; the best feasible point seen
  kStopped,          ///< another NLopt stop (failure, roundoff) with a feasible point seen
  kNoFeasiblePlan,   ///< no feasible point: the least violating one, flagged
  kInvalidInput,     ///< non-finite x_0, reference or warm start: nothing solved
};
const char* to_string(Status s);

struct Plan {
  std::vector<Vec> u;  ///< N inputs
  std::vector<Vec> x;  ///< N + 1 states, x[0] = x_0
  double cost = std::numeric_limits<double>::quiet_NaN();
  double max_violation = std::numeric_limits<double>::infinity();
  bool feasible = false;
  bool contraction_met = false;
  Status status = Status::kInvalidInput;
  int evaluations = 0;
  int nlopt_result = 0;  ///< NLopt's own code, for the record only
  double solve_s = 0.0;
  std::string message;
};

/// The reference x_ref,0..N and u_ref,0..N-1 (eq. 31: the planner's trajectory x_pla,k).
struct Reference {
  std::vector<Vec> x;
  std::vector<Vec> u;
};

class NmpcSolver {
 public:
  /// Validates (throws std::invalid_argument). The model must outlive the solver.
  NmpcSolver(const DiscreteModel& model, NmpcOptions options);

  /// One solve from x0. `u_applied`: the input in force now (the rate bound's u_{-1}; empty:
  /// none). `warm_start`: N inputs to try first (e.g. the previous plan shifted; empty: none).
  Plan solve(const Vec& x0, const Reference& ref, const std::vector<Obstacle>& obstacles,
             const Vec& u_applied = Vec(), const std::vector<Vec>& warm_start = {});

  /// The previous plan shifted by one step, the last input repeated: the warm start and the
  /// certified fallback's candidate.
  static std::vector<Vec> shifted(const Plan& plan);

  /// The decision vector z: for each block b and each free input j (u_min(j) < u_max(j)),
  /// z(b nf + f) is u_k(j) for every step k of block b.
  int decision_size() const { return nz_; }
  /// z from per-step inputs (each block takes its first step's values; N inputs of nu).
  Vec decision(const std::vector<Vec>& u) const;
  /// The per-step inputs z holds (fixed inputs at their value).
  std::vector<Vec> inputs(const Vec& z) const;

  // The problem's functions at z (decision_size() values), for tests and benchmarks; set by
  // set_problem() (solve() calls it).
  void set_problem(const Vec& x0, const Reference& ref, const std::vector<Obstacle>& obstacles, const Vec& u_applied);
  double cost(const Vec& z, Vec* gradient);
  /// Constraint values (all <= 0 when feasible) and, when asked, their Jacobian (rows: m).
  Vec constraints(const Vec& z, Mat* jacobian);
  int num_constraints() const;
  const NmpcOptions& options() const { return o_; }
  /// The largest violation at z of the constraints c = constraints(z) and of the input box
  /// (+inf when anything is not finite).
  double violation(const Vec& z, const Vec& c) const;

 private:
  void rollout(const Vec& z, bool linearize);

  const DiscreteModel& model_;
  NmpcOptions o_;
  int nx_, nu_;
  // The decision vector's layout.
  std::vector<int> free_;         // the free inputs' indices
  std::vector<int> block_of_;     // step -> block
  int nb_ = 0, nf_ = 0, nz_ = 0;
  Vec lo_, hi_, scale_;           // z's box and NLopt's scale
  // The problem of the present solve.
  Vec x0_, u_applied_;
  Reference ref_;
  std::vector<Obstacle> obstacles_;
  // The rollout's cache.
  Vec z_cached_;
  bool cached_linearized_ = false;
  std::vector<Vec> xs_;
  std::vector<Mat> A_, B_;        // B_: the free inputs' columns only
};

}  // namespace ocp::nmpc
