// Small discrete-time blocks for the framework's demo and test deployments: a square-wave set
// point, a PI controller with saturation and anti-windup, and a first-order plant. Pure
// functions of their state; no middleware. The components in demo_component.cpp wrap them.
#pragma once

#include <cstdint>

namespace ocp::demo {

/// Square wave: offset + amplitude for the first half of each period, offset for the second.
struct SquareWave {
  double amplitude = 1.0;
  double period_s = 2.0;
  double offset = 0.0;
  double at(double t_s) const;
};

/// u = kp e + ki integral(e), clamped to [u_min, u_max]; the integral stops growing while the
/// output is saturated in the direction of the error (conditional integration).
class PiController {
 public:
  PiController(double kp, double ki, double u_min, double u_max)
      : kp_(kp), ki_(ki), u_min_(u_min), u_max_(u_max) {}
  double step(double setpoint, double measurement, double dt_s);
  double integral() const { return integral_; }
  void reset() { integral_ = 0.0; }

 private:
  double kp_, ki_, u_min_, u_max_;
  double integral_ = 0.0;
};

/// dx/dt = -pole x + gain u, integrated with explicit Euler at the task period.
class FirstOrderPlant {
 public:
  FirstOrderPlant(double pole_radps, double gain, double x0)
      : pole_(pole_radps), gain_(gain), x_(x0) {}
  double x() const { return x_; }
  double step(double u, double dt_s) {
    x_ += dt_s * (gain_ * u - pole_ * x_);
    return x_;
  }

 private:
  double pole_, gain_, x_;
};

/// Count, mean (Welford's update, stable for long runs), min and max.
struct RunningStats {
  std::uint64_t count = 0;
  double mean = 0.0;
  double min = 0.0;
  double max = 0.0;
  void add(double v) {
    ++count;
    mean += (v - mean) / static_cast<double>(count);
    min = count == 1 ? v : (v < min ? v : min);
    max = count == 1 ? v : (v > max ? v : max);
  }
};

}  // namespace ocp::demo
