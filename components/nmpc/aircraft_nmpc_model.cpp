// The NMPC's aircraft prediction model (aircraft_nmpc_model.hpp).
#include "aircraft_nmpc_model.hpp"

#include <unsupported/Eigen/AutoDiff>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ocp::nmpc {

namespace {
constexpr int kDirections = aircraft::kNumStates + aircraft::kNumInputs;
using Derivative = Eigen::Matrix<double, kDirections, 1>;
using Ad = Eigen::AutoDiffScalar<Derivative>;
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

Linearization AircraftNmpcModel::linearize(const Vec& x, const Vec& u) const {
  aircraft::StateVector<Ad> s;
  aircraft::InputVector<Ad> in;
  for (int i = 0; i < aircraft::kNumStates; ++i) s(i) = Ad(x(i), kDirections, i);
  for (int j = 0; j < aircraft::kNumInputs; ++j) in(j) = Ad(u(j), kDirections, aircraft::kNumStates + j);
  const aircraft::Vector3<Ad> w = wind_.cast<Ad>();
  const aircraft::Vector3<Ad> wd = aircraft::Vector3<Ad>::Zero();
  const double h = step_s_ / substeps_;
  for (int i = 0; i < substeps_; ++i) s = aircraft::rk4_step(s, in, w, wd, params_, h);
  Linearization l;
  l.x_next.resize(aircraft::kNumStates);
  l.A.resize(aircraft::kNumStates, aircraft::kNumStates);
  l.B.resize(aircraft::kNumStates, aircraft::kNumInputs);
  for (int i = 0; i < aircraft::kNumStates; ++i) {
    l.x_next(i) = s(i).value();
    const Derivative& d = s(i).derivatives();
    l.A.row(i) = d.head<aircraft::kNumStates>().transpose();
    l.B.row(i) = d.tail<aircraft::kNumInputs>().transpose();
  }
  return l;
}

}  // namespace ocp::nmpc
