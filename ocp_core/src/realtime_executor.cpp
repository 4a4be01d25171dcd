// Real time: one thread per rate group with absolute-time periodic wake-ups, one thread for
// message-triggered tasks, one for health. A component's tasks never run concurrently (one
// mutex per component), so components need no locking of their own.
#include "container_impl.hpp"

#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <mutex>
#include <pthread.h>
#include <sched.h>
#include <thread>
#include <time.h>

namespace ocp {

/// Absolute-time sleep until `release` (CLOCK_MONOTONIC), in steps of at most 50 ms so a stop
/// is seen promptly whatever the period. False if stopped first.
bool Container::Impl::sleep_until(TimeNs release, const std::atomic<bool>& stop) {
  while (!stop.load()) {
    const TimeNs now = monotonic_ns();
    if (now >= release) return true;
    const TimeNs until = std::min<TimeNs>(release, now + 50'000'000);
    timespec ts{static_cast<time_t>(until / kNsPerS), static_cast<long>(until % kNsPerS)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    if (until == release && monotonic_ns() >= release) return !stop.load();
  }
  return false;
}

TimeNs Container::Impl::monotonic_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

/// What the threads of one real-time run share: a lock per component, the rate groups, the stop
/// flag and how the rate groups' threads got their scheduling.
struct Container::Impl::RealtimeRun {
  using TaskRef = std::pair<std::size_t, detail::TaskDecl*>;  // (instance index, task)

  RealtimeRun(Impl& owner, TimeNs epoch, double factor);

  TimeNs wall_of(TimeNs logical) const {
    return epoch_ns + static_cast<TimeNs>(static_cast<double>(logical) / speed);
  }
  TimeNs logical_now() const {
    return static_cast<TimeNs>(static_cast<double>(monotonic_ns() - epoch_ns) * speed);
  }
  void run_task(std::size_t i, detail::TaskDecl& task, TimeNs t, TimeNs late);
  void run_rate_group(TimeNs period, int prio, const std::vector<TaskRef>& tasks);
  void run_message_tasks();
  void run_health();
  void report_scheduling();

  Impl& impl;
  const TimeNs epoch_ns;  // CLOCK_MONOTONIC at logical time 0
  const double speed;
  std::vector<std::unique_ptr<std::mutex>> locks;  // one per component
  // Rate groups, fastest first (rate-monotonic priorities).
  std::map<std::uint64_t, std::vector<std::pair<std::size_t, detail::TaskDecl*>>> groups;
  std::vector<std::pair<std::size_t, detail::TaskDecl*>> message_tasks;
  std::atomic<bool> stop{false};
  std::atomic<int> fifo_ok{0};
  std::atomic<int> fifo_failed{0};
  std::string fifo_error;
  std::mutex fifo_error_lock;
};

Container::Impl::RealtimeRun::RealtimeRun(Impl& owner, TimeNs epoch, double factor)
    : impl(owner), epoch_ns(epoch), speed(factor) {
  for (std::size_t i = 0; i < impl.assembly.instances().size(); ++i)
    locks.push_back(std::make_unique<std::mutex>());
  for (std::size_t i = 0; i < impl.assembly.instances().size(); ++i) {
    for (auto& t : impl.assembly.instances()[i].slot->tasks) {
      if (t->kind == detail::TaskKind::kPeriodic) groups[t->divisor].emplace_back(i, t.get());
      else message_tasks.emplace_back(i, t.get());
    }
  }
}

// `t` is the release's logical time (what outputs are stamped with); the measured rate uses
// the time the task really started.
void Container::Impl::RealtimeRun::run_task(std::size_t i, detail::TaskDecl& task, TimeNs t,
                                            TimeNs late) {
  std::lock_guard<std::mutex> lock(*locks[i]);
  auto& slot = *impl.assembly.instances()[i].slot;
  if (slot.failed) return;
  slot.clock.now_ns = t;
  for (auto& in : slot.inputs) in->drain();
  if (slot.poll_control) slot.poll_control();
  if (slot.paused) {
    if (task.kind == detail::TaskKind::kMessage) task.trigger->mark_seen();
    return;
  }
  if (task.kind == detail::TaskKind::kMessage && task.trigger->unseen() == 0) return;
  slot.clock.current_task = &task.stats;
  const auto t0 = Clock::now();
  try {
    task.fn(Tick{static_cast<std::uint64_t>(task.period_ns > 0 ? t / task.period_ns : 0), t,
                 task.period_ns});
  } catch (const std::exception& e) {
    slot.failed = true;
    slot.anomaly = "task " + task.name + " threw at t=" + std::to_string(to_seconds(t)) +
                   " s: " + e.what();
    slot.logger->error("{}", slot.anomaly);
  }
  const TimeNs exec =
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
  task.stats.record(exec, static_cast<TimeNs>(static_cast<double>(task.period_ns) / speed));
  if (task.kind == detail::TaskKind::kPeriodic) task.stats.record_jitter(late);
  task.stats.mark_run(static_cast<TimeNs>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                              t0.time_since_epoch()).count()));
  slot.clock.current_task = nullptr;
  if (task.kind == detail::TaskKind::kMessage) task.trigger->mark_seen();
}

void Container::Impl::RealtimeRun::run_rate_group(TimeNs period, int prio,
                                                  const std::vector<TaskRef>& tasks) {
  sched_param sp{};
  sp.sched_priority = prio;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0) {
    ++fifo_ok;
  } else {
    ++fifo_failed;
    std::lock_guard<std::mutex> l(fifo_error_lock);
    fifo_error = std::strerror(errno == 0 ? EPERM : errno);
  }
  for (std::int64_t n = 0; !stop.load(); ++n) {
    const TimeNs t = n * period;
    const TimeNs release = wall_of(t);
    if (!sleep_until(release, stop)) break;
    const TimeNs late = monotonic_ns() - release;
    for (auto& [i, task] : tasks) run_task(i, *task, t, late);
    // Releases missed while this one ran are skipped (counted), not bunched.
    const TimeNs next = (n + 1) * period;
    const TimeNs now = logical_now();
    if (now > next) {
      const std::int64_t skip = (now - next) / period + 1;
      // Under each component's lock: the health thread reads the statistics under it.
      for (auto& [i, task] : tasks) {
        std::lock_guard<std::mutex> l(*locks[i]);
        task->stats.overruns += static_cast<std::uint64_t>(skip);
      }
      n += skip;
    }
  }
}

void Container::Impl::RealtimeRun::run_message_tasks() {
  dds::WaitSet ws;
  for (dds::DataReader* r : impl.readers) {
    if (r == impl.tick_reader) continue;
    r->get_statuscondition().set_enabled_statuses(dds::StatusMask::data_available());
    ws.attach_condition(r->get_statuscondition());
  }
  while (!stop.load()) {
    dds::ConditionSeq active;
    ws.wait(active, eprosima::fastrtps::Duration_t(0, 20'000'000));
    const TimeNs now = logical_now();
    for (auto& [i, task] : message_tasks) run_task(i, *task, now, 0);
  }
}

void Container::Impl::RealtimeRun::run_health() {
  const TimeNs hp = static_cast<TimeNs>(1e9 / impl.assembly.config().health_rate_hz);
  for (std::int64_t n = 0; !stop.load(); ++n) {
    const TimeNs release = wall_of(n * hp);
    if (!sleep_until(release, stop)) break;
    std::vector<std::unique_lock<std::mutex>> held;
    for (auto& l : locks) held.emplace_back(*l);
    impl.publish_health(logical_now());
  }
}

/// Says how the rate groups run, once they tried.
void Container::Impl::RealtimeRun::report_scheduling() {
  while (fifo_ok + fifo_failed < static_cast<int>(groups.size()))
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::string rates;
  for (const auto& [divisor, tasks] : groups) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%s%g Hz", rates.empty() ? "" : ", ",
                  impl.assembly.config().clock.tick_hz / static_cast<double>(divisor));
    rates += buf;
  }
  if (fifo_failed == 0) {
    std::fprintf(stderr, "%s: real time: %zu rate groups (%s) on SCHED_FIFO, rate-monotonic priorities\n",
                 impl.opts.process.c_str(), groups.size(), rates.c_str());
  } else {
    std::fprintf(stderr, "%s: real time: %zu rate groups (%s) on plain threads (SCHED_FIFO: %s)\n",
                 impl.opts.process.c_str(), groups.size(), rates.c_str(), fifo_error.c_str());
  }
}

/// Runs until `should_stop` says so. `epoch_ns` (CLOCK_MONOTONIC) is logical time 0; all
/// processes of a run share it. Returns the logical time reached.
TimeNs Container::Impl::run_realtime_from(TimeNs epoch_ns,
                                          const std::function<bool(TimeNs)>& should_stop,
                                          RunSummary& sum) {
  const auto& cfg = assembly.config();
  const double speed = cfg.clock.speed > 0 ? cfg.clock.speed : 1.0;
  RealtimeRun run(*this, epoch_ns, speed);

  std::vector<std::thread> threads;
  int priority = 10 + static_cast<int>(run.groups.size());
  for (auto& [divisor, tasks] : run.groups) {
    const TimeNs period = static_cast<TimeNs>(divisor * assembly.tick_period_ns());
    const int prio = priority--;
    threads.emplace_back(
        [&run, period, prio, tasks = tasks] { run.run_rate_group(period, prio, tasks); });
  }
  if (!run.message_tasks.empty()) threads.emplace_back([&run] { run.run_message_tasks(); });
  threads.emplace_back([&run] { run.run_health(); });
  run.report_scheduling();
  TimeNs reached = 0;
  while (true) {
    reached = run.logical_now();
    if (should_stop(reached)) break;
    if (stop_requested.load(std::memory_order_acquire)) {
      const std::string who = stop_requester();
      sum.stop_reason = "stop requested by " + who;
      break;
    }
    if (opts.progress) opts.progress(0, reached);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  run.stop = true;
  for (auto& t : threads) t.join();
  return reached;
}

/// A follower in real time: from the epoch the master's first tick names until the master
/// ends the run.
TimeNs Container::Impl::follow_realtime(const msg::ClockTick& tick, RunSummary& sum) {
  // The heartbeat: an acknowledgement every 100 ms tells the master this process runs (a
  // stopped or hung one falls silent; the launcher names it).
  auto last_beat = Clock::now() - std::chrono::seconds(1);
  const auto period = static_cast<TimeNs>(assembly.tick_period_ns());
  return run_realtime_from(tick.time_ns(), [&, period](TimeNs now) {
    if (Clock::now() - last_beat >= std::chrono::milliseconds(100)) {
      send_ack(static_cast<std::uint64_t>(std::max<TimeNs>(now, 0) / period), 0);
      last_beat = Clock::now();
    }
    msg::ClockTick t2;
    dds::SampleInfo i2;
    while (tick_reader->take_next_sample(&t2, &i2) == ReturnCode_t::RETCODE_OK) {
      if (i2.valid_data && t2.stop()) {
        sum.stop_reason = "the master ended the run";
        return true;
      }
    }
    if (opts.interrupted && opts.interrupted->load()) {
      sum.stop_reason = "interrupted";
      return true;
    }
    return false;
  }, sum);
}

RunSummary Container::Impl::run_realtime() {
  RunSummary sum;
  const auto& cfg = assembly.config();
  const double stop_s = opts.stop_after_s > 0 ? opts.stop_after_s : cfg.stop.after_s;
  start_components();
  const TimeNs epoch = monotonic_ns() + 20'000'000;
  const auto wall0 = Clock::now() + std::chrono::milliseconds(20);
  const TimeNs reached = run_realtime_from(epoch, [&](TimeNs now) {
    if (opts.interrupted && opts.interrupted->load()) {
      sum.stop_reason = "interrupted";
      return true;
    }
    if (stop_s > 0 && now >= static_cast<TimeNs>(stop_s * 1e9)) {
      sum.stop_reason = "stop.after_s reached";
      return true;
    }
    return false;
  }, sum);
  finish(sum, static_cast<std::uint64_t>(reached / static_cast<TimeNs>(assembly.tick_period_ns())),
         static_cast<TimeNs>(assembly.tick_period_ns()), wall0);
  return sum;
}

}  // namespace ocp
