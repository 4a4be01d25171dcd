#include "demo_blocks.hpp"

#include <algorithm>
#include <cmath>

namespace ocp::demo {

double SquareWave::at(double t_s) const {
  const double phase = std::fmod(t_s, period_s);
  return phase < 0.5 * period_s ? offset + amplitude : offset;
}

double PiController::step(double setpoint, double measurement, double dt_s) {
  const double e = setpoint - measurement;
  const double candidate = integral_ + e * dt_s;
  const double u_unclamped = g_.kp * e + g_.ki * candidate;
  const double u = std::clamp(u_unclamped, g_.u_min, g_.u_max);
  // Integrate only if that does not drive the output further into saturation.
  if (u == u_unclamped || (u_unclamped > g_.u_max && e < 0) || (u_unclamped < g_.u_min && e > 0)) {
    integral_ = candidate;
  }
  return std::clamp(g_.kp * e + g_.ki * integral_, g_.u_min, g_.u_max);
}

}  // namespace ocp::demo
