// The input the plant applied, reconstructed from the commands: a first-order actuator lag with
// a rate limit, driven by a piecewise-constant command. The filter's u over one step is the
// average of this signal over the step (AERO.md, "The input u"). Middleware-free, header-only.
//
// Model, per channel: dy/dt = sat_R((c - y) / tau), c held constant over a piece of length h.
//   - While |c - y| > R tau the rate limit holds: y moves at R towards c (a ramp).
//   - Then the lag: y = c + (y1 - c) exp(-t / tau), averaging c + (y1 - c) tau/h2 (1 - exp(-h2/tau))
//     over the rest h2 of the piece.
//   - tau = 0: a pure rate limit (a ramp to c, then c); R = inf: the pure lag (no ramp).
// Exact (no time step) for piecewise-constant commands, so the filter's input does not depend on
// how its step falls on the simulator's tick.
#pragma once

#include <cmath>
#include <limits>

namespace ocp::spf {

/// One piece of constant command: where the signal ends and its integral over the piece.
struct ActuatorPiece {
  double end = 0.0;       ///< y(h)
  double integral = 0.0;  ///< integral of y over [0, h]
};

/// Advances y0 towards the held command c over h >= 0 seconds (time constant tau >= 0 [s], rate
/// limit rate_max > 0 [unit/s], infinity for none).
inline ActuatorPiece advance_actuator(double y0, double c, double h, double tau, double rate_max) {
  ActuatorPiece out;
  if (!(h > 0.0)) {
    out.end = y0;
    return out;
  }
  const double d = c - y0;
  const double dir = d >= 0.0 ? 1.0 : -1.0;
  const bool limited = std::isfinite(rate_max);
  // Length of the ramp: until |c - y| = R tau (the lag's own rate equals the limit there).
  double ramp = 0.0;
  if (limited) {
    const double excess = std::fabs(d) - rate_max * tau;
    if (excess > 0.0) ramp = excess / rate_max;
  } else if (tau == 0.0) {
    out.end = c;  // neither lag nor limit: the command itself
    out.integral = c * h;
    return out;
  }
  if (h <= ramp) {
    out.end = y0 + dir * rate_max * h;
    out.integral = y0 * h + dir * rate_max * h * h / 2.0;
    return out;
  }
  const double y1 = ramp > 0.0 ? y0 + dir * rate_max * ramp : y0;
  out.integral = ramp > 0.0 ? y0 * ramp + dir * rate_max * ramp * ramp / 2.0 : 0.0;
  const double h2 = h - ramp;
  if (tau > 0.0) {
    const double e = std::exp(-h2 / tau);
    out.integral += c * h2 + (y1 - c) * tau * (1.0 - e);
    out.end = c + (y1 - c) * e;
  } else {
    out.integral += c * h2;
    out.end = c;
  }
  return out;
}

}  // namespace ocp::spf
