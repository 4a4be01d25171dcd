// The NMPC's prediction model: the shared SeaScan model (sim/aircraft, eq. 32-35: 12 states,
// thrust and the four surfaces as inputs) discretised with RK4 over the NMPC step, the input
// held, in a steady wind. Jacobians by forward automatic differentiation through the same RK4
// steps (Eigen's AutoDiffScalar over the 12 + 5 directions), so A and B are the exact
// derivatives of the discretised map the solver optimises over. Middleware-free.
#pragma once

#include "nmpc.hpp"

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"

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
  double step_s() const { return step_s_; }

 private:
  aircraft::AircraftParams params_;
  double step_s_;
  int substeps_;
  Eigen::Vector3d wind_;
};

}  // namespace ocp::nmpc
