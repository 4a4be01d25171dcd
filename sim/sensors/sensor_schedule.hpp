// When a simulated sensor samples, and what it reports: the sampling schedule on integer tick
// counts and the latency delay line, shared by the SeaScan sensor suite (sensor_suite.hpp) and
// the target's range-bearing sensor (sim/target).
//
// The simulator steps at a fixed dt and calls the sensor every step; tick k is the k-th call
// (k = 0 first). With P = 1 / (rate dt) ticks per sample (an integer: the rate must divide the
// step rate) and L = round(latency / dt) ticks of latency, the sensor
//  - samples the truth at the ticks m with m % P == 0 (m >= 0),
//  - reports that sample at tick k = m + L,
// so the value reported at time t is the truth at t - L dt, and the count of reports in any
// window of P consecutive ticks (after the first L) is exactly one. No floating-point time is
// accumulated: the schedule is integer arithmetic on k.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp::sim {

/// Longest latency a sensor may have (the delay line holds latency / dt + 1 truths).
inline constexpr double kMaxSensorLatencyS = 10.0;

/// Rate and latency of one sensor.
struct SensorTiming {
  bool enabled = true;    // false: the sensor never reports (its validity bit stays clear)
  double rate_hz = 100.0;  // samples per second; must divide the simulation step rate 1/dt
  double latency_s = 0.0;  // report delay; quantised to the nearest whole step
};

/// The integer schedule of one sensor (see the header comment).
class SampleSchedule {
 public:
  /// Validates and quantises `timing` for steps of `dt_s`; throws std::invalid_argument naming
  /// `name.rate_hz` or `name.latency_s` with the value and what was expected.
  SampleSchedule(const SensorTiming& timing, double dt_s, const std::string& name)
      : enabled_(timing.enabled) {
    const auto fail = [&](const std::string& field, double value, const std::string& expected) {
      std::ostringstream s;
      s.precision(17);
      s << name << "." << field << " = " << value << ": expected " << expected;
      throw std::invalid_argument(s.str());
    };
    if (!(std::isfinite(dt_s) && dt_s > 0.0)) {
      std::ostringstream s;
      s.precision(17);
      s << "dt_s = " << dt_s << ": expected a finite simulation step > 0 s";
      throw std::invalid_argument(s.str());
    }
    const double step_rate_hz = 1.0 / dt_s;
    if (!(std::isfinite(timing.rate_hz) && timing.rate_hz > 0.0)) {
      fail("rate_hz", timing.rate_hz, "a finite rate > 0 Hz");
    }
    const double ticks = 1.0 / (timing.rate_hz * dt_s);
    const double rounded = std::round(ticks);
    if (rounded < 1.0 || std::abs(ticks - rounded) > 1e-9 * rounded) {
      std::ostringstream expected;
      expected.precision(17);
      expected << "the step rate " << step_rate_hz << " Hz divided by a whole number (e.g. "
               << step_rate_hz << ", " << step_rate_hz / 2 << ", " << step_rate_hz / 4 << " Hz)";
      fail("rate_hz", timing.rate_hz, expected.str());
    }
    period_ticks_ = static_cast<std::int64_t>(rounded);
    if (!(std::isfinite(timing.latency_s) && timing.latency_s >= 0.0 &&
          timing.latency_s <= kMaxSensorLatencyS)) {
      fail("latency_s", timing.latency_s, "0 <= latency_s <= 10 s");
    }
    latency_ticks_ = static_cast<std::int64_t>(std::llround(timing.latency_s / dt_s));
  }

  bool enabled() const { return enabled_; }
  std::int64_t period_ticks() const { return period_ticks_; }
  std::int64_t latency_ticks() const { return latency_ticks_; }

  /// True when the sensor reports at tick k (the sample taken at tick k - latency_ticks()).
  bool reports_at(std::int64_t tick) const {
    const std::int64_t m = tick - latency_ticks_;
    return enabled_ && m >= 0 && m % period_ticks_ == 0;
  }

 private:
  bool enabled_;
  std::int64_t period_ticks_ = 1;
  std::int64_t latency_ticks_ = 0;
};

/// Ring buffer of the last `max_delay + 1` values pushed, one push per tick.
template <typename Value>
class DelayLine {
 public:
  explicit DelayLine(std::int64_t max_delay) : buffer_(static_cast<std::size_t>(max_delay) + 1) {}

  void push(const Value& v) {
    next_ = (next_ + 1) % buffer_.size();
    buffer_[next_] = v;
  }

  /// The value pushed `delay` pushes ago (0: the latest); `delay` <= max_delay and fewer than the
  /// number of pushes so far (the schedule guarantees both).
  const Value& delayed(std::int64_t delay) const {
    const std::size_t n = buffer_.size();
    return buffer_[(next_ + n - static_cast<std::size_t>(delay) % n) % n];
  }

 private:
  std::vector<Value> buffer_;
  std::size_t next_ = 0;
};

}  // namespace ocp::sim
