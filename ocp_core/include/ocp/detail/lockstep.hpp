// One component's share of a lockstep tick, used by the container's lockstep executors and by
// the component test harness (ocp/testing/harness.hpp), so that both run tasks the same way.
#pragma once

#include <ocp/component.hpp>

#include <cstdint>

namespace ocp::detail {

/// Runs the tasks of `slot` due at tick k (logical time t): periodic tasks with
/// k % divisor == 0, message-triggered tasks whose trigger holds unseen samples, in declaration
/// order, after the slot's control input was polled; a paused slot runs none (what its message
/// tasks would have seen is dropped). A task that throws marks the slot failed (its remaining
/// tasks do not run, now or later). Records each run's execution time. Returns the number run.
std::uint32_t run_due_tasks(ComponentSlot& slot, std::uint64_t k, TimeNs t);

}  // namespace ocp::detail
