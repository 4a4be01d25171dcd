#include <ocp/detail/lockstep.hpp>

#include <chrono>
#include <exception>
#include <string>

namespace ocp::detail {

std::uint32_t run_due_tasks(ComponentSlot& slot, std::uint64_t k, TimeNs t) {
  using Clock = std::chrono::steady_clock;
  if (slot.failed) return 0;
  slot.clock.now_ns = t;
  if (slot.poll_control) slot.poll_control();
  if (slot.paused) {
    for (auto& task : slot.tasks)
      if (task->kind == TaskKind::kMessage) task->trigger->mark_seen();
    return 0;
  }
  std::uint32_t ran = 0;
  for (auto& task : slot.tasks) {
    const bool due = task->kind == TaskKind::kPeriodic ? (k % task->divisor == 0)
                                                       : task->trigger->unseen() > 0;
    if (!due) continue;
    ++ran;
    Tick tick{k, t, task->period_ns};
    slot.clock.current_task = &task->stats;
    const auto t0 = Clock::now();
    try {
      task->fn(tick);
    } catch (const std::exception& e) {
      slot.failed = true;
      slot.anomaly = "task " + task->name + " threw at t=" + std::to_string(to_seconds(t)) +
                     " s: " + e.what();
      slot.logger->error("{}", slot.anomaly);
    }
    const TimeNs exec =
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
    task->stats.record(exec, task->period_ns);
    task->stats.mark_run(t);
    slot.clock.current_task = nullptr;
    if (task->kind == TaskKind::kMessage) task->trigger->mark_seen();
    if (slot.failed) break;
  }
  return ran;
}

}  // namespace ocp::detail
