// The NMPC's prediction model: the shared SeaScan model (sim/aircraft, eq. 32-35: 12 states,
// thrust and the four surfaces as inputs) discretised with RK4 over the NMPC step, the input
// held, in a steady wind. Jacobians by forward automatic differentiation through the same RK4
// steps (Eigen's AutoDiffScalar), so A and B are the exact derivatives of the discretised map the
// solver optimises over. Directions: the 12 states and 5 inputs; with the inputs the solver holds
// fixed declared (set_fixed_inputs) and four left free, 14: north and east do not enter the
// dynamics (a flat earth, a uniform wind), so their columns of A are unit columns, and a fixed
// input's column of B is not needed. Middleware-free.
#pragma once

#include "nmpc.hpp"

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"

#include <vector>

namespace ocp::nmpc {

class AircraftNmpcModel final : public DiscreteModel {
 public:
  /// step_s: the NMPC step; substeps RK4 steps of step_s / substeps each. Throws
  /// std::invalid_argument for step_s <= 0 or substeps < 1.
  AircraftNmpcModel(aircraft::AircraftParams params, double step_s, int substeps,
                    Eigen::Vector3d wind_ned_mps = Eigen::Vector3d::Zero());
  int nx() const override { return aircraft::kNumStates; }
  int nu() const override { return aircraft::kNumInputs; }
  Vec step(const Vec& x, const Vec& u) const override;
  Linearization linearize(const Vec& x, const Vec& u) const override;

  /// x advanced by dt >= 0 with u held (RK4 steps of at most step_s / substeps): a state of
  /// an earlier time brought to the solve's.
  Vec advance(const Vec& x, const Vec& u, double dt) const;

  /// The model adapts (the failure variant: the SR-SPF's derivative estimates).
  aircraft::AircraftParams& params() { return params_; }
  const aircraft::AircraftParams& params() const { return params_; }
  void set_wind(const Eigen::Vector3d& w) { wind_ = w; }
  /// Inputs the solver holds fixed (u_min = u_max): linearize() may leave their columns of B
  /// zero. Indices outside [0, nu) are ignored.
  void set_fixed_inputs(const std::vector<int>& inputs);
  /// linearize() over all 17 directions, whatever is fixed (the reference for tests).
  Linearization linearize_full(const Vec& x, const Vec& u) const;
  double step_s() const { return step_s_; }

 private:
  aircraft::AircraftParams params_;
  double step_s_;
  int substeps_;
  Eigen::Vector3d wind_;
  std::vector<int> free_inputs_;  // empty: all
};

}  // namespace ocp::nmpc
