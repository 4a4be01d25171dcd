// The NMPC solver core (nmpc.hpp).
#include "nmpc.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ocp::nmpc {

const char* to_string(Algorithm a) {
  switch (a) {
    case Algorithm::kSlsqp: return "slsqp";
    case Algorithm::kMma: return "mma";
    case Algorithm::kCcsaq: return "ccsaq";
  }
  return "?";
}

const char* to_string(Status s) {
  switch (s) {
    case Status::kConverged: return "converged";
    case Status::kBudgetHit: return "budget_hit";
    case Status::kStopped: return "stopped";
    case Status::kNoFeasiblePlan: return "no_feasible_plan";
    case Status::kInvalidInput: return "invalid_input";
  }
  return "?";
}

namespace {

void demand(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument("NmpcOptions." + field + ": " + what);
}

bool finite_all(const std::vector<Vec>& v) {
  return std::all_of(v.begin(), v.end(), [](const Vec& x) { return x.allFinite(); });
}

}  // namespace

void validate(const NmpcOptions& o, int nx, int nu) {
  demand(o.horizon >= 1 && o.horizon <= 1000, "horizon", "expected 1 to 1000, found " + std::to_string(o.horizon));
  demand(o.q.size() == nx && (o.q.array() >= 0.0).all() && o.q.allFinite(), "q", "expected " + std::to_string(nx) + " finite values >= 0");
  demand(o.r.size() == nu && (o.r.array() >= 0.0).all() && o.r.allFinite(), "r", "expected " + std::to_string(nu) + " finite values >= 0");
  demand(o.q_final.size() == nx && (o.q_final.array() >= 0.0).all() && o.q_final.allFinite(), "q_final", "expected " + std::to_string(nx) + " finite values >= 0");
  demand(o.u_min.size() == nu && o.u_max.size() == nu, "u_min/u_max", "expected " + std::to_string(nu) + " values each");
  for (int j = 0; j < nu; ++j)
    demand(!std::isnan(o.u_min(j)) && !std::isnan(o.u_max(j)) && o.u_min(j) <= o.u_max(j), "u_min/u_max",
           "bounds crossed or NaN at input " + std::to_string(j));
  demand(o.du_max.size() == 0 || (o.du_max.size() == nu && (o.du_max.array() > 0.0).all()), "du_max",
         "expected empty or " + std::to_string(nu) + " values > 0 (inf: none)");
  for (const StateBound& b : o.state_bounds)
    demand(b.index >= 0 && b.index < nx && !std::isnan(b.min) && !std::isnan(b.max) && b.min <= b.max, "state_bounds",
           "index in [0, nx) and min <= max, found index " + std::to_string(b.index));
  demand((o.north_index == -1 && o.east_index == -1) ||
             (o.north_index >= 0 && o.north_index < nx && o.east_index >= 0 && o.east_index < nx && o.north_index != o.east_index),
         "north_index/east_index", "both -1 (no obstacles) or two different states");
  demand(o.alpha >= 0.0 && o.alpha < 1.0, "alpha", "0 <= alpha < 1 (eq. 25)");
  demand(o.contraction_weights.size() == 0 || (o.contraction_weights.size() == nx && (o.contraction_weights.array() >= 0.0).all()),
         "contraction_weights", "expected empty or " + std::to_string(nx) + " values >= 0");
  demand(o.contraction_floor > 0.0 && std::isfinite(o.contraction_floor), "contraction_floor", "a finite value > 0");
  demand(o.input_scale.size() == 0 || (o.input_scale.size() == nu && (o.input_scale.array() > 0.0).all() && o.input_scale.allFinite()),
         "input_scale", "expected empty or " + std::to_string(nu) + " finite values > 0");
  if (!o.move_blocks.empty()) {
    long sum = 0;
    for (const int b : o.move_blocks) {
      demand(b >= 1 && b <= 1000, "move_blocks", "blocks of 1 to 1000 steps, found " + std::to_string(b));
      sum += b;
    }
    demand(sum == o.horizon, "move_blocks",
           "blocks summing to the horizon " + std::to_string(o.horizon) + ", found " + std::to_string(sum));
  }
  demand(o.feasibility_tol > 0.0, "feasibility_tol", "> 0");
  demand(o.max_time_s > 0.0 && o.max_evaluations >= 1, "max_time_s/max_evaluations", "> 0 and >= 1");
}

NmpcSolver::NmpcSolver(const DiscreteModel& model, NmpcOptions options)
    : model_(model), o_(std::move(options)), nx_(model.nx()), nu_(model.nu()) {
  validate(o_, nx_, nu_);
  if (o_.contraction_weights.size() == 0) o_.contraction_weights = o_.q;
  if (o_.input_scale.size() == 0) o_.input_scale = Vec::Ones(nu_);
  if (o_.move_blocks.empty()) o_.move_blocks.assign(static_cast<std::size_t>(o_.horizon), 1);
  for (int j = 0; j < nu_; ++j)
    if (o_.u_min(j) < o_.u_max(j)) free_.push_back(j);
  nb_ = static_cast<int>(o_.move_blocks.size());
  nf_ = static_cast<int>(free_.size());
  nz_ = nb_ * nf_;
  demand(nf_ > 0, "u_min/u_max", "at least one input with u_min < u_max (a free input)");
  for (int b = 0; b < nb_; ++b) block_of_.insert(block_of_.end(), static_cast<std::size_t>(o_.move_blocks[static_cast<std::size_t>(b)]), b);
  lo_.resize(nz_);
  hi_.resize(nz_);
  scale_.resize(nz_);
  for (int b = 0; b < nb_; ++b)
    for (int f = 0; f < nf_; ++f) {
      const int j = free_[static_cast<std::size_t>(f)];
      lo_(b * nf_ + f) = o_.u_min(j);
      hi_(b * nf_ + f) = o_.u_max(j);
      scale_(b * nf_ + f) = o_.input_scale(j);
    }
}

Vec NmpcSolver::decision(const std::vector<Vec>& u) const {
  Vec z(nz_);
  for (int k = o_.horizon - 1; k >= 0; --k)  // backwards: each block keeps its first step's values
    for (int f = 0; f < nf_; ++f) z(block_of_[static_cast<std::size_t>(k)] * nf_ + f) = u[static_cast<std::size_t>(k)](free_[static_cast<std::size_t>(f)]);
  return z;
}

std::vector<Vec> NmpcSolver::inputs(const Vec& z) const {
  std::vector<Vec> u(static_cast<std::size_t>(o_.horizon), o_.u_min);
  for (int k = 0; k < o_.horizon; ++k)
    for (int f = 0; f < nf_; ++f) u[static_cast<std::size_t>(k)](free_[static_cast<std::size_t>(f)]) = z(block_of_[static_cast<std::size_t>(k)] * nf_ + f);
  return u;
}

std::vector<Vec> NmpcSolver::shifted(const Plan& plan) {
  std::vector<Vec> u;
  if (plan.u.empty()) return u;
  u.assign(plan.u.begin() + 1, plan.u.end());
  u.push_back(plan.u.back());
  return u;
}

void NmpcSolver::set_problem(const Vec& x0, const Reference& ref, const std::vector<Obstacle>& obstacles, const Vec& u_applied) {
  x0_ = x0;
  ref_ = ref;
  obstacles_ = obstacles;
  u_applied_ = u_applied;
  z_cached_.resize(0);
}

int NmpcSolver::num_constraints() const {
  int m = 0;
  if (o_.du_max.size() == nu_) {
    for (const int j : free_)
      if (std::isfinite(o_.du_max(j))) m += 2 * (nb_ - 1 + (u_applied_.size() == nu_ ? 1 : 0));
  }
  for (const StateBound& b : o_.state_bounds) m += o_.horizon * ((std::isfinite(b.max) ? 1 : 0) + (std::isfinite(b.min) ? 1 : 0));
  if (o_.north_index >= 0) m += o_.horizon * static_cast<int>(obstacles_.size());
  if (o_.contraction) m += 1;
  return m;
}

void NmpcSolver::rollout(const Vec& z, bool linearize) {
  if (z_cached_.size() == z.size() && z_cached_ == z && (cached_linearized_ || !linearize)) return;
  const int N = o_.horizon;
  xs_.assign(static_cast<std::size_t>(N) + 1, Vec());
  xs_[0] = x0_;
  A_.resize(static_cast<std::size_t>(N));
  B_.resize(static_cast<std::size_t>(N));
  const std::vector<Vec> u = inputs(z);
  for (int k = 0; k < N; ++k) {
    const auto K = static_cast<std::size_t>(k);
    if (linearize) {
      Linearization l = model_.linearize(xs_[K], u[K]);
      xs_[K + 1] = std::move(l.x_next);
      A_[K] = std::move(l.A);
      B_[K].resize(nx_, nf_);
      for (int f = 0; f < nf_; ++f) B_[K].col(f) = l.B.col(free_[static_cast<std::size_t>(f)]);
    } else {
      xs_[K + 1] = model_.step(xs_[K], u[K]);
    }
  }
  z_cached_ = z;
  cached_linearized_ = linearize;
}

double NmpcSolver::cost(const Vec& z, Vec* gradient) {
  const int N = o_.horizon;
  rollout(z, gradient != nullptr);
  const std::vector<Vec> u = inputs(z);
  double J = 0.0;
  for (int k = 0; k < N; ++k) {
    const auto K = static_cast<std::size_t>(k);
    const Vec e = xs_[K] - ref_.x[K];
    const Vec du = u[K] - ref_.u[K];
    J += e.dot(o_.q.cwiseProduct(e)) + du.dot(o_.r.cwiseProduct(du));
  }
  const Vec eN = xs_[static_cast<std::size_t>(N)] - ref_.x[static_cast<std::size_t>(N)];
  J += eN.dot(o_.q_final.cwiseProduct(eN));
  if (gradient != nullptr) {
    gradient->setZero(nz_);
    // The adjoint: lambda_N = 2 Q_F e_N; lambda_k = 2 Q e_k + A_k^T lambda_{k+1};
    // dJ/du_k = 2 R (u_k - u_ref,k) + B_k^T lambda_{k+1}, summed over each block's steps.
    Vec lambda = 2.0 * o_.q_final.cwiseProduct(eN);
    for (int k = N - 1; k >= 0; --k) {
      const auto K = static_cast<std::size_t>(k);
      const Vec du = u[K] - ref_.u[K];
      const Vec g = B_[K].transpose() * lambda;
      const int b = block_of_[K];
      for (int f = 0; f < nf_; ++f) {
        const int j = free_[static_cast<std::size_t>(f)];
        (*gradient)(b * nf_ + f) += 2.0 * o_.r(j) * du(j) + g(f);
      }
      const Vec e = xs_[K] - ref_.x[K];
      lambda = 2.0 * o_.q.cwiseProduct(e) + A_[K].transpose() * lambda;
    }
  }
  return J;
}

Vec NmpcSolver::constraints(const Vec& z, Mat* jacobian) {
  const int N = o_.horizon, nz = nz_;
  rollout(z, jacobian != nullptr);
  const int m = num_constraints();
  Vec c(m);
  if (jacobian != nullptr) jacobian->setZero(m, nz);
  // Sensitivities S_k = dx_k/dz, only when the Jacobian is asked.
  std::vector<Mat> S;
  if (jacobian != nullptr) {
    S.assign(static_cast<std::size_t>(N) + 1, Mat::Zero(nx_, nz));
    for (int k = 0; k < N; ++k) {
      S[static_cast<std::size_t>(k) + 1] = A_[static_cast<std::size_t>(k)] * S[static_cast<std::size_t>(k)];
      S[static_cast<std::size_t>(k) + 1].middleCols(block_of_[static_cast<std::size_t>(k)] * nf_, nf_) += B_[static_cast<std::size_t>(k)];
    }
  }
  int row = 0;
  // Input rates at the blocks' first steps: +-(u_b - u_{b-1}) - du_max <= 0 (u_{-1}: the input
  // in force; inside a block the input does not change).
  if (o_.du_max.size() == nu_) {
    const bool first = u_applied_.size() == nu_;
    for (int b = first ? 0 : 1; b < nb_; ++b)
      for (int f = 0; f < nf_; ++f) {
        const int j = free_[static_cast<std::size_t>(f)];
        if (!std::isfinite(o_.du_max(j))) continue;
        const double previous = b == 0 ? u_applied_(j) : z((b - 1) * nf_ + f);
        const double d = z(b * nf_ + f) - previous;
        for (const double sign : {1.0, -1.0}) {
          c(row) = sign * d - o_.du_max(j);
          if (jacobian != nullptr) {
            (*jacobian)(row, b * nf_ + f) = sign;
            if (b > 0) (*jacobian)(row, (b - 1) * nf_ + f) = -sign;
          }
          ++row;
        }
      }
  }
  // State bounds, k = 1..N.
  for (const StateBound& b : o_.state_bounds)
    for (int k = 1; k <= N; ++k) {
      const double v = xs_[static_cast<std::size_t>(k)](b.index);
      if (std::isfinite(b.max)) {
        c(row) = v - b.max;
        if (jacobian != nullptr) jacobian->row(row) = S[static_cast<std::size_t>(k)].row(b.index);
        ++row;
      }
      if (std::isfinite(b.min)) {
        c(row) = b.min - v;
        if (jacobian != nullptr) jacobian->row(row) = -S[static_cast<std::size_t>(k)].row(b.index);
        ++row;
      }
    }
  // Obstacles: 1 - |p_k - c|^2 / r^2 <= 0.
  if (o_.north_index >= 0)
    for (const Obstacle& ob : obstacles_)
      for (int k = 1; k <= N; ++k) {
        const Vec& x = xs_[static_cast<std::size_t>(k)];
        const double dn = x(o_.north_index) - ob.north_m, de = x(o_.east_index) - ob.east_m;
        const double r2 = std::max(ob.radius_m * ob.radius_m, 1e-12);
        c(row) = 1.0 - (dn * dn + de * de) / r2;
        if (jacobian != nullptr)
          jacobian->row(row) = -(2.0 * dn / r2) * S[static_cast<std::size_t>(k)].row(o_.north_index) -
                               (2.0 * de / r2) * S[static_cast<std::size_t>(k)].row(o_.east_index);
        ++row;
      }
  // Contraction, eq. (25), squared and normalised: e_N^T W e_N / rhs - alpha^2 <= 0.
  if (o_.contraction) {
    const Vec& W = o_.contraction_weights;
    const Vec e0 = x0_ - ref_.x[0];
    const Vec eN = xs_[static_cast<std::size_t>(N)] - ref_.x[static_cast<std::size_t>(N)];
    const double rhs = std::max(e0.dot(W.cwiseProduct(e0)), o_.contraction_floor * o_.contraction_floor);
    c(row) = eN.dot(W.cwiseProduct(eN)) / rhs - o_.alpha * o_.alpha;
    if (jacobian != nullptr) jacobian->row(row) = (2.0 / rhs) * W.cwiseProduct(eN).transpose() * S[static_cast<std::size_t>(N)];
    ++row;
  }
  return c;
}

double NmpcSolver::violation(const Vec& z, const Vec& c) const {
  if (!c.allFinite()) return std::numeric_limits<double>::infinity();
  double v = c.size() > 0 ? std::max(0.0, c.maxCoeff()) : 0.0;
  // Input bounds are NLopt's box; a candidate from outside is checked here too.
  if (z.size() != nz_ || !z.allFinite()) return std::numeric_limits<double>::infinity();
  for (int i = 0; i < nz_; ++i) v = std::max({v, lo_(i) - z(i), z(i) - hi_(i)});
  return v;
}

namespace {

struct Callback {
  NmpcSolver* solver;
  int evaluations = 0;
  Vec best_z, least_z;
  double best_cost = std::numeric_limits<double>::infinity();
  double least_violation = std::numeric_limits<double>::infinity();
  double tol = 1e-6;
  Vec lo, hi;
  Vec scale;  // z = scale .* (NLopt's variables)

  // Every point evaluated is a candidate: the best feasible one and the least violating one kept.
  void consider(const Vec& z, double J) {
    const double v = solver->violation(z, solver->constraints(z, nullptr));
    if (!std::isfinite(J) || !std::isfinite(v)) return;
    if (v <= tol && J < best_cost) {
      best_cost = J;
      best_z = z;
    }
    if (v < least_violation) {
      least_violation = v;
      least_z = z;
    }
  }
};

double objective(unsigned n, const double* x, double* grad, void* data) {
  auto* cb = static_cast<Callback*>(data);
  const Vec z = Eigen::Map<const Vec>(x, n).cwiseProduct(cb->scale);
  Vec g;
  const double J = cb->solver->cost(z, grad != nullptr ? &g : nullptr);
  if (grad != nullptr) Eigen::Map<Vec>(grad, n) = g.allFinite() ? Vec(g.cwiseProduct(cb->scale)) : Vec::Zero(n);
  ++cb->evaluations;
  cb->consider(z, J);
  return std::isfinite(J) ? J : 1e300;
}

void inequalities(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto* cb = static_cast<Callback*>(data);
  const Vec z = Eigen::Map<const Vec>(x, n).cwiseProduct(cb->scale);
  Mat J;
  const Vec c = cb->solver->constraints(z, grad != nullptr ? &J : nullptr);
  for (unsigned i = 0; i < m; ++i) result[i] = std::isfinite(c(i)) ? c(i) : 1e300;
  if (grad != nullptr)
    for (unsigned i = 0; i < m; ++i)
      for (unsigned j = 0; j < n; ++j) grad[i * n + j] = std::isfinite(J(i, j)) ? J(i, j) * cb->scale(j) : 0.0;
}

}  // namespace

Plan NmpcSolver::solve(const Vec& x0, const Reference& ref, const std::vector<Obstacle>& obstacles, const Vec& u_applied,
                       const std::vector<Vec>& warm_start) {
  const auto t0 = std::chrono::steady_clock::now();
  const int N = o_.horizon, nz = nz_;
  Plan plan;
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const bool sizes = x0.size() == nx_ && ref.x.size() == static_cast<std::size_t>(N) + 1 &&
                     ref.u.size() == static_cast<std::size_t>(N) &&
                     std::all_of(ref.x.begin(), ref.x.end(), [&](const Vec& v) { return v.size() == nx_; }) &&
                     std::all_of(ref.u.begin(), ref.u.end(), [&](const Vec& v) { return v.size() == nu_; }) &&
                     (u_applied.size() == 0 || u_applied.size() == nu_);
  if (!sizes || !x0.allFinite() || !finite_all(ref.x) || !finite_all(ref.u) || !u_applied.allFinite()) {
    plan.message = "non-finite or mis-sized x0, reference or applied input";
    return plan;
  }
  set_problem(x0, ref, obstacles, u_applied);

  Callback cb;
  cb.solver = this;
  cb.tol = o_.feasibility_tol;
  cb.lo = lo_;
  cb.hi = hi_;
  cb.scale = scale_;
  // Candidates: the warm start (the shifted previous plan), the reference inputs; clamped into
  // the box, each checked. NLopt starts from the best of them.
  std::vector<Vec> candidates;
  auto stack = [&](const std::vector<Vec>& u) { return Vec(decision(u).cwiseMax(cb.lo).cwiseMin(cb.hi)); };
  if (warm_start.size() == static_cast<std::size_t>(N) && finite_all(warm_start) &&
      std::all_of(warm_start.begin(), warm_start.end(), [&](const Vec& v) { return v.size() == nu_; }))
    candidates.push_back(stack(warm_start));
  candidates.push_back(stack(ref.u));
  for (const Vec& z : candidates) {
    ++cb.evaluations;
    cb.consider(z, cost(z, nullptr));
  }
  Vec start = cb.best_z.size() == nz ? cb.best_z : (cb.least_z.size() == nz ? cb.least_z : candidates.back());

  nlopt::algorithm alg = nlopt::LD_SLSQP;
  if (o_.algorithm == Algorithm::kMma) alg = nlopt::LD_MMA;
  if (o_.algorithm == Algorithm::kCcsaq) alg = nlopt::LD_CCSAQ;
  nlopt::opt opt(alg, static_cast<unsigned>(nz));
  const Vec lo_scaled = cb.lo.cwiseQuotient(cb.scale), hi_scaled = cb.hi.cwiseQuotient(cb.scale);
  opt.set_lower_bounds(std::vector<double>(lo_scaled.data(), lo_scaled.data() + nz));
  opt.set_upper_bounds(std::vector<double>(hi_scaled.data(), hi_scaled.data() + nz));
  opt.set_min_objective(objective, &cb);
  const int m = num_constraints();
  if (m > 0) opt.add_inequality_mconstraint(inequalities, &cb, std::vector<double>(static_cast<std::size_t>(m), o_.feasibility_tol * 0.1));
  const double remaining = o_.max_time_s - elapsed();
  const int evals_left = o_.max_evaluations - cb.evaluations;
  bool budget = remaining <= 0.0 || evals_left <= 0;
  if (!budget) {
    opt.set_maxtime(remaining);
    opt.set_maxeval(evals_left);
    opt.set_xtol_rel(o_.xtol_rel);
    opt.set_ftol_rel(o_.ftol_rel);
    const Vec start_scaled = start.cwiseQuotient(cb.scale);
    std::vector<double> x(start_scaled.data(), start_scaled.data() + nz);
    double f = 0.0;
    try {
      const nlopt::result r = opt.optimize(x, f);
      plan.nlopt_result = static_cast<int>(r);
      budget = r == nlopt::MAXTIME_REACHED || r == nlopt::MAXEVAL_REACHED;
      // NLopt's answer is one more candidate, checked like the others.
      const Vec z = Eigen::Map<const Vec>(x.data(), nz).cwiseProduct(cb.scale);
      cb.consider(z, cost(z, nullptr));
    } catch (const std::exception& e) {
      plan.nlopt_result = -1;
      plan.message = std::string("nlopt: ") + e.what();
    }
  }
  plan.evaluations = cb.evaluations;
  const bool feasible = cb.best_z.size() == nz;
  const Vec z = feasible ? cb.best_z : (cb.least_z.size() == nz ? cb.least_z : start);
  rollout(z, false);
  plan.u = inputs(z);
  plan.x = xs_;
  plan.cost = cost(z, nullptr);
  const Vec c = constraints(z, nullptr);
  plan.max_violation = violation(z, c);
  plan.feasible = feasible && plan.max_violation <= o_.feasibility_tol;
  // The contraction row is the last constraint (eq. 25, normalised).
  plan.contraction_met = !o_.contraction || (c.size() > 0 && c(c.size() - 1) <= o_.feasibility_tol);
  if (!plan.feasible) plan.status = Status::kNoFeasiblePlan;
  else if (budget) plan.status = Status::kBudgetHit;
  else if (plan.nlopt_result > 0 && plan.nlopt_result != static_cast<int>(nlopt::MAXTIME_REACHED) &&
           plan.nlopt_result != static_cast<int>(nlopt::MAXEVAL_REACHED)) plan.status = Status::kConverged;
  else plan.status = Status::kStopped;
  plan.solve_s = elapsed();
  return plan;
}

}  // namespace ocp::nmpc
