// The NMPC's aircraft prediction model (aircraft_nmpc_model.hpp).
#include "aircraft_nmpc_model.hpp"

#include <unsupported/Eigen/AutoDiff>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace ocp::nmpc {

namespace {

constexpr int kAllDirections = aircraft::kNumStates + aircraft::kNumInputs;  // 17
constexpr int kReducedDirections = aircraft::kNumStates - 2 + 4;          // 14: no north, east; four inputs

/// A and B by forward AD over D directions: dirs[k] < 12 is state dirs[k], else input dirs[k] - 12.
/// The columns of the states and inputs not among them are left zero.
template <int D>
Linearization linearize_over(const std::array<int, D>& dirs, const Vec& x, const Vec& u,
                             const Eigen::Vector3d& wind, const aircraft::AircraftParams& params,
                             double h, int substeps) {
  using Derivative = Eigen::Matrix<double, D, 1>;
  using Ad = Eigen::AutoDiffScalar<Derivative>;
  aircraft::StateVector<Ad> s;
  aircraft::InputVector<Ad> in;
  for (int i = 0; i < aircraft::kNumStates; ++i) s(i) = Ad(x(i), Derivative::Zero());
  for (int j = 0; j < aircraft::kNumInputs; ++j) in(j) = Ad(u(j), Derivative::Zero());
  for (int k = 0; k < D; ++k) {
    if (dirs[static_cast<std::size_t>(k)] < aircraft::kNumStates) s(dirs[static_cast<std::size_t>(k)]).derivatives()(k) = 1.0;
    else in(dirs[static_cast<std::size_t>(k)] - aircraft::kNumStates).derivatives()(k) = 1.0;
  }
  const aircraft::Vector3<Ad> w = wind.cast<Ad>();
  const aircraft::Vector3<Ad> wd = aircraft::Vector3<Ad>::Zero();
  for (int i = 0; i < substeps; ++i) s = aircraft::rk4_step(s, in, w, wd, params, h);
  Linearization l;
  l.x_next.resize(aircraft::kNumStates);
  l.A = Eigen::MatrixXd::Zero(aircraft::kNumStates, aircraft::kNumStates);
  l.B = Eigen::MatrixXd::Zero(aircraft::kNumStates, aircraft::kNumInputs);
  for (int i = 0; i < aircraft::kNumStates; ++i) {
    l.x_next(i) = s(i).value();
    const Derivative& d = s(i).derivatives();
    for (int k = 0; k < D; ++k) {
      const int c = dirs[static_cast<std::size_t>(k)];
      if (c < aircraft::kNumStates) l.A(i, c) = d(k);
      else l.B(i, c - aircraft::kNumStates) = d(k);
    }
  }
  return l;
}

}  // namespace

AircraftNmpcModel::AircraftNmpcModel(aircraft::AircraftParams params, double step_s, int substeps,
                                     Eigen::Vector3d wind_ned_mps)
    : params_(std::move(params)), step_s_(step_s), substeps_(substeps), wind_(std::move(wind_ned_mps)) {
  if (!(step_s > 0.0) || !std::isfinite(step_s)) throw std::invalid_argument("AircraftNmpcModel: step_s must be finite and > 0");
  if (substeps < 1 || substeps > 1000) throw std::invalid_argument("AircraftNmpcModel: substeps must be 1 to 1000");
}

Vec AircraftNmpcModel::step(const Vec& x, const Vec& u) const {
  aircraft::StateVector<double> s = x;
  const aircraft::InputVector<double> in = u;
  const double h = step_s_ / substeps_;
  for (int i = 0; i < substeps_; ++i)
    s = aircraft::rk4_step(s, in, wind_, Eigen::Vector3d::Zero().eval(), params_, h);
  return s;
}

Vec AircraftNmpcModel::advance(const Vec& x, const Vec& u, double dt) const {
  if (!(dt > 0.0)) return x;
  const int n = std::max(1, static_cast<int>(std::ceil(dt / (step_s_ / substeps_) - 1e-9)));
  aircraft::StateVector<double> s = x;
  const aircraft::InputVector<double> in = u;
  for (int i = 0; i < n; ++i) s = aircraft::rk4_step(s, in, wind_, Eigen::Vector3d::Zero().eval(), params_, dt / n);
  return s;
}

void AircraftNmpcModel::set_fixed_inputs(const std::vector<int>& inputs) {
  free_inputs_.clear();
  for (int j = 0; j < aircraft::kNumInputs; ++j)
    if (std::find(inputs.begin(), inputs.end(), j) == inputs.end()) free_inputs_.push_back(j);
  if (static_cast<int>(free_inputs_.size()) == aircraft::kNumInputs) free_inputs_.clear();
}

Linearization AircraftNmpcModel::linearize_full(const Vec& x, const Vec& u) const {
  std::array<int, kAllDirections> dirs{};
  for (int k = 0; k < kAllDirections; ++k) dirs[static_cast<std::size_t>(k)] = k;
  return linearize_over<kAllDirections>(dirs, x, u, wind_, params_, step_s_ / substeps_, substeps_);
}

Linearization AircraftNmpcModel::linearize(const Vec& x, const Vec& u) const {
  if (free_inputs_.size() != 4) return linearize_full(x, u);
  std::array<int, kReducedDirections> dirs{};
  std::size_t k = 0;
  for (int i = 0; i < aircraft::kNumStates; ++i)
    if (i != aircraft::kX && i != aircraft::kY) dirs[k++] = i;
  for (const int j : free_inputs_) dirs[k++] = aircraft::kNumStates + j;
  Linearization l = linearize_over<kReducedDirections>(dirs, x, u, wind_, params_, step_s_ / substeps_, substeps_);
  // North and east enter nothing: x_next = x + (terms without them) in those rows, and no
  // other row depends on them.
  l.A(aircraft::kX, aircraft::kX) = 1.0;
  l.A(aircraft::kY, aircraft::kY) = 1.0;
  return l;
}

}  // namespace ocp::nmpc
