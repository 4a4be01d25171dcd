// The aircraft tracking problem the NMPC tests and benchmarks share: the weights, the actuator
// and rate bounds, three state bounds and the position states obstacles constrain.
#pragma once

#include "nmpc.hpp"

#include "sim/aircraft/aircraft_model.hpp"

#include <limits>

namespace ocp::nmpc::test {

inline NmpcOptions aircraft_options(int horizon) {
  NmpcOptions o;
  o.horizon = horizon;
  o.q = Vec::Zero(12);
  o.q(aircraft::kX) = o.q(aircraft::kY) = o.q(aircraft::kH) = 0.01;
  o.q(aircraft::kV) = 0.1;
  o.q(aircraft::kPhi) = o.q(aircraft::kTheta) = 1.0;
  o.q_final = 10.0 * o.q;
  o.r = Vec::Constant(5, 1.0);
  o.r(aircraft::kThrust) = 1e-3;
  o.u_min = Vec(5);
  o.u_max = Vec(5);
  o.u_min << 0.0, -0.436, -0.436, -0.436, 0.0;
  o.u_max << 30.0, 0.436, 0.436, 0.436, 0.0;
  o.du_max = Vec(5);
  o.du_max << 10.0, 0.3, 0.3, 0.3, std::numeric_limits<double>::infinity();
  o.state_bounds = {{aircraft::kPhi, -0.8, 0.8}, {aircraft::kAlpha, -0.2, 0.3}, {aircraft::kV, 18.0, 35.0}};
  o.north_index = aircraft::kX;
  o.east_index = aircraft::kY;
  o.alpha = 0.9;
  o.contraction_floor = 5.0;
  o.input_scale = Vec(5);
  o.input_scale << 5.0, 0.1, 0.1, 0.1, 0.1;
  return o;
}

}  // namespace ocp::nmpc::test
