// Per-task execution statistics, reported on the health topic.
#pragma once

#include <ocp/time.hpp>

#include <array>
#include <cstdint>

namespace ocp::detail {

struct TaskStats {
  static constexpr std::size_t kWindow = 1024;  ///< executions the percentiles are taken over

  std::uint64_t count = 0;
  std::uint64_t overruns = 0;
  std::uint64_t stale_inputs = 0;
  TimeNs exec_max_ns = 0;
  std::array<TimeNs, kWindow> window{};
  // Real time only: how late each release started (wake-up latency).
  std::array<TimeNs, kWindow> jitter_window{};
  std::uint64_t jitter_count = 0;
  TimeNs jitter_max_ns = 0;

  // Logical times of the first and the last run, for the measured rate.
  TimeNs first_ns = -1;
  TimeNs last_ns = -1;
  void mark_run(TimeNs t) {
    if (first_ns < 0) first_ns = t;
    last_ns = t;
  }
  /// Runs per second between the first and the last run (0 before the second run).
  double measured_rate_hz() const {
    return count > 1 && last_ns > first_ns
               ? static_cast<double>(count - 1) / to_seconds(last_ns - first_ns)
               : 0.0;
  }

  void record_jitter(TimeNs late_ns) {
    jitter_window[jitter_count % kWindow] = late_ns;
    ++jitter_count;
    if (late_ns > jitter_max_ns) jitter_max_ns = late_ns;
  }
  TimeNs jitter_percentile(double q) const;

  void record(TimeNs exec_ns, TimeNs period_ns) {
    window[count % kWindow] = exec_ns;
    ++count;
    if (exec_ns > exec_max_ns) exec_max_ns = exec_ns;
    if (period_ns > 0 && exec_ns > period_ns) ++overruns;
  }
  /// q in [0, 1] over the last min(count, kWindow) executions.
  TimeNs percentile(double q) const;
};

}  // namespace ocp::detail
