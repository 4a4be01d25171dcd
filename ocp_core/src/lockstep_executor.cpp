// The lockstep executor: logical time advances tick by tick, every task due at a tick runs, and
// every sample written during it is delivered before the next. In one process (run_lockstep) or
// as the follower of a multi-process run, paced by the clock master's ticks and answering each
// with an acknowledgement that carries this process's written counts (the tick/ack protocol).
#include "container_impl.hpp"

#include <ocp/detail/lockstep.hpp>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <cmath>
#include <map>
#include <stdexcept>
#include <thread>

namespace ocp {

/// Runs every task due at tick k, then health when due. Returns the number of tasks run.
std::uint32_t Container::Impl::run_tick(std::uint64_t k, TimeNs t, std::uint64_t health_div) {
  std::uint32_t ran = 0;
  for (auto& inst : assembly.instances()) ran += detail::run_due_tasks(*inst.slot, k, t);
  if (k % health_div == 0) publish_health(t);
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
    if (const std::string who = stop_requester(); !who.empty()) {
      sum.stop_reason = "stop requested by " + who;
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
  a.stop_requested(!stop_requester().empty());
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
