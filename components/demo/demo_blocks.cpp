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
  const double u_unclamped = kp_ * e + ki_ * candidate;
  const double u = std::clamp(u_unclamped, u_min_, u_max_);
  // Integrate only if that does not drive the output further into saturation.
  if (u == u_unclamped || (u_unclamped > u_max_ && e < 0) || (u_unclamped < u_min_ && e > 0)) {
    integral_ = candidate;
  }
  return std::clamp(kp_ * e + ki_ * integral_, u_min_, u_max_);
}

}  // namespace ocp::demo
