// The container's account of a run: the health output (one sample per component at
// health.rate_hz), the task reports and counters, the task table printed after a run, and the
// run's summary when it ends.
#include "container_impl.hpp"

#include <spdlog/spdlog.h>

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <exception>

namespace ocp {

namespace {

std::string ns_text(TimeNs ns) {
  char buf[32];
  if (ns < 10'000) {
    std::snprintf(buf, sizeof buf, "%" PRId64 " ns", ns);
  } else if (ns < 10'000'000) {
    std::snprintf(buf, sizeof buf, "%.1f us", static_cast<double>(ns) * 1e-3);
  } else {
    std::snprintf(buf, sizeof buf, "%.1f ms", static_cast<double>(ns) * 1e-6);
  }
  return buf;
}

}  // namespace

void Container::Impl::publish_health(TimeNs now) {
  health_clock.now_ns = now;
  for (auto& inst : assembly.instances()) {
    const auto& slot = *inst.slot;
    msg::Health h;
    h.component_name(slot.name);
    h.process_name(opts.process);
    h.status(slot.failed ? msg::kHealthFailed : (slot.degraded ? msg::kHealthDegraded : msg::kHealthOk));
    for (const auto& t : slot.tasks) {
      if (h.tasks().size() >= 16) break;
      msg::TaskHealth th;
      th.name(t->name);
      th.rate_hz(t->rate_hz);
      th.measured_rate_hz(t->stats.measured_rate_hz());
      th.jitter_p99_ns(t->stats.jitter_percentile(0.99));
      th.jitter_max_ns(t->stats.jitter_max_ns);
      th.count(t->stats.count);
      th.exec_p50_ns(t->stats.percentile(0.5));
      th.exec_p99_ns(t->stats.percentile(0.99));
      th.exec_max_ns(t->stats.exec_max_ns);
      th.overruns(t->stats.overruns);
      th.stale_inputs(t->stats.stale_inputs);
      h.tasks().push_back(th);
    }
    for (const auto& [name, value] : slot.counters) {
      if (h.counter_names().size() >= 16) break;
      h.counter_names().push_back(name);
      h.counter_values().push_back(value);
    }
    h.message(slot.anomaly.substr(0, 160));
    health_port->publish(h);
  }
}

void Container::Impl::finish(RunSummary& sum, std::uint64_t k, TimeNs period,
                             Clock::time_point wall0) {
  if (security_listener != nullptr) {
    if (const std::uint64_t n = security_listener->refused.load(); n > 0)
      sum.warnings.push_back("DDS Security refused " + std::to_string(n) + " participant" + (n == 1 ? "" : "s") +
                             " (no valid identity or permissions of this deployment)");
  }
  sum.ticks = k;
  sum.logical_ns = static_cast<TimeNs>(k) * period;
  if (assembly.config().clock.mode == ClockConfig::Mode::kLockstep) {
    sum.threads = lockstep_threads();
    sum.shared_ticks = shared_ticks;
  }
  sum.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  for (auto& inst : assembly.instances()) {
    try {
      inst.component->stop();
    } catch (const std::exception& e) {
      inst.slot->logger->error("stop() threw: {}", e.what());
    }
    const auto& slot = *inst.slot;
    if (slot.failed) {
      sum.failed = true;
      sum.warnings.push_back(slot.name + ": FAILED: " + slot.anomaly);
    } else if (slot.degraded) {
      sum.warnings.push_back(slot.name + ": degraded: " + slot.anomaly);
    }
    for (const auto& task : slot.tasks) {
      if (task->stats.stale_inputs > 0)
        sum.warnings.push_back(slot.name + "." + task->name + ": " +
                               std::to_string(task->stats.stale_inputs) + " stale inputs");
      if (task->kind == detail::TaskKind::kPeriodic && task->stats.count == 0)
        sum.warnings.push_back(slot.name + "." + task->name + ": never ran");
    }
    for (const auto& in : slot.inputs) {
      if (in->dropped() > 0)
        sum.warnings.push_back(slot.name + "." + in->info().name + ": " +
                               std::to_string(in->dropped()) + " samples dropped (queue full)");
      if (in->future_rejected() > 0)
        sum.warnings.push_back(slot.name + "." + in->info().name + ": " + std::to_string(in->future_rejected()) +
                               " samples refused, stamped more than 10 s ahead (a wrong clock or a writer outside the run)");
    }
  }
}

std::vector<TaskReport> Container::Impl::task_reports() const {
  std::vector<TaskReport> out;
  for (const auto& inst : assembly.instances()) {
    for (const auto& t : inst.slot->tasks) {
      TaskReport r;
      r.component = inst.slot->name;
      r.task = t->name;
      r.rate_hz = t->kind == detail::TaskKind::kPeriodic ? t->rate_hz : 0.0;
      r.count = t->stats.count;
      r.measured_rate_hz = t->stats.measured_rate_hz();
      r.exec_p50_ns = t->stats.percentile(0.5);
      r.exec_p99_ns = t->stats.percentile(0.99);
      r.exec_max_ns = t->stats.exec_max_ns;
      r.jitter_p50_ns = t->stats.jitter_percentile(0.5);
      r.jitter_p99_ns = t->stats.jitter_percentile(0.99);
      r.jitter_max_ns = t->stats.jitter_max_ns;
      r.overruns = t->stats.overruns;
      r.stale_inputs = t->stats.stale_inputs;
      out.push_back(r);
    }
  }
  return out;
}

std::string Container::Impl::health_table() const {
  std::string s;
  char line[256];
  std::snprintf(line, sizeof line, "  %-28s %8s %9s %10s %10s %10s %10s %8s %6s\n", "task", "rate",
                "count", "p50", "p99", "max", "jitter99", "overrun", "stale");
  s += line;
  for (const auto& inst : assembly.instances()) {
    for (const auto& t : inst.slot->tasks) {
      const std::string rate = t->kind == detail::TaskKind::kPeriodic
                                   ? (std::to_string(static_cast<int>(std::lround(t->rate_hz))) + " Hz")
                                   : "on msg";
      std::snprintf(line, sizeof line, "  %-28s %8s %9" PRIu64 " %10s %10s %10s %10s %8" PRIu64 " %6" PRIu64 "\n",
                    (inst.slot->name + "." + t->name).c_str(), rate.c_str(), t->stats.count,
                    ns_text(t->stats.percentile(0.5)).c_str(),
                    ns_text(t->stats.percentile(0.99)).c_str(),
                    ns_text(t->stats.exec_max_ns).c_str(),
                    t->stats.jitter_count ? ns_text(t->stats.jitter_percentile(0.99)).c_str() : "-",
                    t->stats.overruns, t->stats.stale_inputs);
      s += line;
    }
    if (!inst.slot->counters.empty()) {
      std::string c = "  " + inst.slot->name + " counters:";
      for (const auto& [name, value] : inst.slot->counters) c += " " + name + "=" + std::to_string(value);
      s += c + "\n";
    }
  }
  return s;
}

std::map<std::string, std::map<std::string, std::int64_t>> Container::Impl::counters() const {
  std::map<std::string, std::map<std::string, std::int64_t>> out;
  for (const auto& inst : assembly.instances()) out[inst.slot->name] = inst.slot->counters;
  return out;
}

}  // namespace ocp
