// Logical time and the tick a task runs at.
#pragma once

#include <cstdint>

namespace ocp {

/// Time in nanoseconds. Logical time in lockstep runs, wall-clock (CLOCK_MONOTONIC) otherwise.
using TimeNs = std::int64_t;

constexpr TimeNs kNsPerS = 1'000'000'000;

constexpr double to_seconds(TimeNs t) { return static_cast<double>(t) * 1e-9; }

/// What a task is told when it runs: which tick, the logical time its outputs will carry, and
/// its own period (0 for message-triggered tasks).
struct Tick {
  std::uint64_t index = 0;    ///< tick number of the clock, from 0
  TimeNs time_ns = 0;         ///< logical time of this tick; outputs are stamped with it
  TimeNs period_ns = 0;       ///< the task's period; 0 if the task is message-triggered

  double time_s() const { return to_seconds(time_ns); }
  double period_s() const { return to_seconds(period_ns); }
};

}  // namespace ocp
