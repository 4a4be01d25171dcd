// The lockstep executor: logical time advances tick by tick, every task due at a tick runs, and
// every sample written during it is delivered before the next. In one process (run_lockstep) or
// as the follower of a multi-process run, paced by the clock master's ticks and answering each
// with an acknowledgement that carries this process's written counts (the tick/ack protocol).
//
// With clock.threads > 1 the components due at a tick are shared among that many threads. The
// outputs do not change: a task sees only samples stamped before the tick (written at earlier
// ticks, delivered between ticks), inputs sort by (stamp, seq, source), a component's own tasks
// run in order on one thread, and the trace holds each component's lines in descriptor order.
#include "container_impl.hpp"

#include <ocp/detail/lockstep.hpp>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <thread>

namespace ocp {

namespace {

/// A tick is shared among threads only when the work beside its longest component is at least
/// this long (by the components' last runs): below it, handing over costs more than it saves.
constexpr TimeNs kWorthSharingNs = 100'000;

/// What the tasks of `slot` due at tick k took at their last runs (0: nothing due).
TimeNs due_cost(detail::ComponentSlot& slot, std::uint64_t k, TimeNs t, bool* due) {
  *due = false;
  if (slot.failed) return 0;
  slot.clock.now_ns = t;  // what run_due_tasks sets first: message triggers count up to t
  TimeNs cost = 0;
  for (const auto& task : slot.tasks) {
    const bool task_due = task->kind == detail::TaskKind::kPeriodic ? (k % task->divisor == 0)
                                                                    : task->trigger->unseen() > 0;
    if (!task_due) continue;
    *due = true;
    const auto& s = task->stats;
    cost += s.count > 0 ? s.window[(s.count - 1) % detail::TaskStats::kWindow] : 0;
  }
  return cost;
}

}  // namespace

/// Runs every task due at tick k, then health when due. Returns the number of tasks run.
std::uint32_t Container::Impl::run_tick(std::uint64_t k, TimeNs t, std::uint64_t health_div) {
  std::uint32_t ran = 0;
  if (tick_pool) {
    ran = run_due_on_pool(k, t);
  } else {
    for (auto& inst : assembly.instances()) ran += detail::run_due_tasks(*inst.slot, k, t);
  }
  if (k % health_div == 0) publish_health(t);
  return ran;
}

/// The components due at tick k, longest first, on the pool's threads when worth it.
std::uint32_t Container::Impl::run_due_on_pool(std::uint64_t k, TimeNs t) {
  auto& instances = assembly.instances();
  struct Due {
    detail::ComponentSlot* slot;
    TimeNs cost;
    std::uint32_t ran;
  };
  std::vector<Due> due;
  due.reserve(instances.size());
  TimeNs total = 0, longest = 0;
  for (auto& inst : instances) {
    bool any = false;
    const TimeNs c = due_cost(*inst.slot, k, t, &any);
    if (!any && !inst.slot->poll_control) continue;
    due.push_back({inst.slot.get(), c, 0});
    total += c;
    longest = std::max(longest, c);
  }
  std::uint32_t ran = 0;
  if (due.size() < 2 || total - longest < kWorthSharingNs) {
    for (auto& d : due) ran += detail::run_due_tasks(*d.slot, k, t);
    return ran;
  }
  std::stable_sort(due.begin(), due.end(), [](const Due& a, const Due& b) { return a.cost > b.cost; });
  ++shared_ticks;
  defer_trace(true);
  tick_pool->run(static_cast<std::uint32_t>(due.size()),
                 [&](std::uint32_t i) { due[i].ran = detail::run_due_tasks(*due[i].slot, k, t); });
  defer_trace(false);  // writes each component's lines, in descriptor order
  for (const auto& d : due) ran += d.ran;
  return ran;
}

/// Before tick k: every reader here holds every sample written on its topic up to tick k-1,
/// wherever the writer runs (the tick message carries the totals).
void Container::Impl::wait_for_previous_tick(const msg::ClockTick& tick) {
  std::map<std::uint32_t, std::uint64_t> total;
  for (const auto& c : tick.written()) total[c.topic_id()] = c.count();
  const auto deadline = Clock::now() + std::chrono::duration<double>(opts.delivery_timeout_s);
  while (true) {
    bool all = true;
    for (auto& [port, ts] : delivery) {
      auto it = total.find(detail::fnv1a32(port->info().topic));
      const std::uint64_t expected = it != total.end() ? it->second : ts->written.load();
      // Only where something is missing, and only as many as are missing: no probing call.
      if (port->received() < expected) port->drain_up_to(expected - port->received());
      if (port->received() < expected) all = false;
    }
    if (all) return;
    if (Clock::now() > deadline) {
      std::string msg = "tick " + std::to_string(tick.tick()) +
                        ": the samples of the previous tick did not all arrive within " +
                        std::to_string(opts.delivery_timeout_s) + " s:";
      for (const auto& [port, ts] : delivery)
        msg += "\n  " + port->info().name + " on " + port->info().topic + ": received " +
               std::to_string(port->received());
      throw std::runtime_error(msg);
    }
    dds::ConditionSeq active;
    reader_waitset->wait(active, eprosima::fastrtps::Duration_t(0, 1'000'000));
  }
}

/// clock.threads, "auto" resolved to the processors this process may run on, and never more
/// than there are components.
int Container::Impl::lockstep_threads() const {
  int threads = assembly.config().clock.threads;
  if (threads == 0) {
    cpu_set_t cpus;
    CPU_ZERO(&cpus);
    threads = sched_getaffinity(0, sizeof cpus, &cpus) == 0
                  ? CPU_COUNT(&cpus)
                  : static_cast<int>(std::thread::hardware_concurrency());
  }
  return std::clamp(threads, 1, std::max(1, static_cast<int>(assembly.instances().size())));
}

void Container::Impl::start_tick_pool() {
  const int threads = lockstep_threads();
  if (threads > 1) tick_pool = std::make_unique<detail::TickPool>(threads);
}

std::uint64_t Container::Impl::health_divisor() const {
  const auto& cfg = assembly.config();
  return std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::llround(cfg.clock.tick_hz / cfg.health_rate_hz)));
}

RunSummary Container::Impl::run_lockstep() {
  RunSummary sum;
  const auto& cfg = assembly.config();
  const auto period = static_cast<TimeNs>(assembly.tick_period_ns());
  const double stop_s = opts.stop_after_s > 0 ? opts.stop_after_s : cfg.stop.after_s;
  const std::uint64_t last_tick =
      stop_s > 0 ? static_cast<std::uint64_t>(std::ceil(stop_s * cfg.clock.tick_hz - 1e-9))
                 : UINT64_MAX;
  const std::uint64_t health_div = health_divisor();
  start_components();
  start_tick_pool();

  const auto wall0 = Clock::now();
  auto next_progress = wall0;
  std::uint64_t k = 0;
  for (; k < last_tick; ++k) {
    const TimeNs t = static_cast<TimeNs>(k) * period;
    if (cfg.clock.speed > 0) {
      std::this_thread::sleep_until(
          wall0 + std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(t) / cfg.clock.speed)));
    }
    run_tick(k, t, health_div);
    deliver(k);
    if (opts.progress && (k & 255) == 0 && Clock::now() >= next_progress) {
      opts.progress(k, t);
      next_progress = Clock::now() + std::chrono::milliseconds(200);
    }
    if (stop_requested.load(std::memory_order_acquire)) {
      sum.stop_reason = "stop requested by " + stop_requester();
      ++k;
      break;
    }
    if (opts.interrupted && opts.interrupted->load()) {
      sum.stop_reason = "interrupted";
      ++k;
      break;
    }
  }
  if (sum.stop_reason.empty()) sum.stop_reason = "stop.after_s reached";
  finish(sum, k, period, wall0);
  return sum;
}

void Container::Impl::send_ack(std::uint64_t tick, std::uint32_t ran) {
  msg::ClockAck a;
  a.tick(tick);
  a.process_id(detail::fnv1a32(opts.process));
  a.tasks_run(ran);
  a.stop_requested(stop_requested.load(std::memory_order_acquire));
  bool failed = false;
  for (const auto& inst : assembly.instances()) failed = failed || inst.slot->failed;
  a.failed(failed);
  for (const auto& r : remote_written) {
    msg::TopicCount c;
    c.topic_id(r.id);
    c.count(r.written->load());
    a.written().push_back(c);
  }
  ack_port->publish(a);
}

RunSummary Container::Impl::run_follower() {
  RunSummary sum;
  const auto period = static_cast<TimeNs>(assembly.tick_period_ns());
  const std::uint64_t health_div = health_divisor();
  start_components();
  start_tick_pool();
  // "Ready" goes out again every 50 ms until the first tick arrives: a sample written before
  // the master's reader has matched this writer (from the reader's side) is never delivered
  // to it (a volatile reader starts at the writer's first heartbeat), and this process cannot
  // see the reader's side of the match.
  send_ack(msg::kTickReady, 0);
  auto last_ready = Clock::now();
  bool ticking = false;

  dds::WaitSet waitset;
  waitset.attach_condition(tick_reader->get_statuscondition());
  tick_reader->get_statuscondition().set_enabled_statuses(dds::StatusMask::data_available());
  const auto wall0 = Clock::now();
  std::uint64_t ticks = 0;
  auto last_tick_wall = Clock::now();
  std::uint32_t last_ran = 0;
  while (true) {
    msg::ClockTick tick;
    dds::SampleInfo info;
    if (tick_reader->take_next_sample(&tick, &info) != ReturnCode_t::RETCODE_OK) {
      if (!ticking && Clock::now() - last_ready > std::chrono::milliseconds(50)) {
        send_ack(msg::kTickReady, 0);
        last_ready = Clock::now();
      }
      if (opts.interrupted && opts.interrupted->load()) {
        sum.stop_reason = "interrupted";
        break;
      }
      if (Clock::now() - last_tick_wall > std::chrono::duration<double>(opts.tick_timeout_s))
        throw std::runtime_error("no tick from the clock master for " +
                                 std::to_string(opts.tick_timeout_s) + " s");
      dds::ConditionSeq active;
      waitset.wait(active, eprosima::fastrtps::Duration_t(0, ticking ? 50'000'000 : 10'000'000));
      continue;
    }
    if (!info.valid_data) continue;
    ticking = true;
    last_tick_wall = Clock::now();
    if (tick.stop()) {
      sum.stop_reason = "the master ended the run";
      break;
    }
    if (assembly.config().clock.mode == ClockConfig::Mode::kRealtime) {
      // Real time across processes: the master's first tick names the shared epoch; the
      // next one it sends ends the run.
      const TimeNs reached = follow_realtime(tick, sum);
      ticks = static_cast<std::uint64_t>(reached / period);
      break;
    }
    const std::uint64_t k = tick.tick();
    if (k < ticks) {
      // A tick already run: the master did not get its acknowledgement; send it again (the
      // counts are unchanged, nothing ran since).
      if (k + 1 == ticks) send_ack(k, last_ran);
      continue;
    }
    const TimeNs t = static_cast<TimeNs>(k) * period;
    OCP_DEMAND(tick.time_ns() == t, "master and container disagree on the tick period");
    OCP_DEMAND(k == ticks, "the master skipped a tick");
    wait_for_previous_tick(tick);  // every sample of tick k-1, from every process, is here
    clock_port_clock.now_ns = t;
    const std::uint32_t ran = run_tick(k, t, health_div);
    deliver(k);                 // local writers to local readers
    send_ack(k, ran);
    last_ran = ran;
    ticks = k + 1;
  }
  finish(sum, ticks, period, wall0);
  return sum;
}

}  // namespace ocp
