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

  /// The parameters (ComponentContext::params reads them; `ocp describe` lists them).
  template <class V>
  void visit(V& v) {
    v("amplitude", amplitude, {.description = "step height"});
    v("period_s", period_s, {.unit = "s", .min = 1e-3, .description = "square-wave period"});
    v("offset", offset, {.description = "low level"});
  }
};

struct PiGains {
  double kp = 1.0;
  double ki = 0.0;
  double u_min = -10.0;
  double u_max = 10.0;

  template <class V>
  void visit(V& v) {
    v("kp", kp, {.min = 0.0, .description = "proportional gain"});
    v("ki", ki, {.unit = "1/s", .min = 0.0, .description = "integral gain"});
    v("u_min", u_min, {.description = "lower command limit"});
    v("u_max", u_max, {.description = "upper command limit"});
  }
  template <class E>
  void check(E& error) const {
    if (!(u_min <= u_max)) error("u_max", "a limit >= u_min", "a smaller one");
  }
};

/// u = kp e + ki integral(e), clamped to [u_min, u_max]; the integral stops growing while the
/// output is saturated in the direction of the error (conditional integration).
class PiController {
 public:
  explicit PiController(const PiGains& g) : g_(g) {}
  double step(double setpoint, double measurement, double dt_s);
  double integral() const { return integral_; }
  void reset() { integral_ = 0.0; }

 private:
  PiGains g_;
  double integral_ = 0.0;
};

struct FirstOrderPlantParams {
  double pole_radps = 1.0;
  double gain = 1.0;
  double x0 = 0.0;

  template <class V>
  void visit(V& v) {
    v("pole_radps", pole_radps, {.unit = "rad/s", .min = 0.0, .description = "pole a of dx/dt = -a x + b u"});
    v("gain", gain, {.description = "input gain b"});
    v("x0", x0, {.description = "initial state"});
  }
};

/// dx/dt = -pole x + gain u, integrated with explicit Euler at the task period.
class FirstOrderPlant {
 public:
  explicit FirstOrderPlant(const FirstOrderPlantParams& p) : p_(p), x_(p.x0) {}
  double x() const { return x_; }
  double step(double u, double dt_s) {
    x_ += dt_s * (p_.gain * u - p_.pole_radps * x_);
    return x_;
  }

 private:
  FirstOrderPlantParams p_;
  double x_;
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
