// A container hosts the components a descriptor places in one process: it owns the process's
// single DomainParticipant, one DataWriter per bound output port and one DataReader per bound
// input port, and runs the tasks with an executor. Components never see any of it.
#pragma once

#include <ocp/deployment.hpp>
#include <ocp/time.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <map>
#include <string>
#include <vector>

namespace ocp {

struct RunOptions {
  std::string process = "main";   ///< process name, shown in health and logs
  std::string run_id;             ///< DDS partition isolating this run; "" = "ocp"
  int participant_id = -1;        ///< set by the launcher for its containers; -1: automatic
  std::string trace_path;         ///< if set: every published sample, one line each
  std::string output_dir;         ///< where components write artefacts (ctx.output_path); "" = none
  double stop_after_s = 0.0;      ///< overrides stop.after_s when > 0
  double match_timeout_s = 10.0;  ///< how long to wait for every port to match
  double delivery_timeout_s = 5.0;
  const std::atomic<bool>* interrupted = nullptr;  ///< set by SIGINT/SIGTERM handlers
  /// Called about every 0.2 s of wall time with (tick, logical time).
  std::function<void(std::uint64_t, TimeNs)> progress;
  /// One of several containers of a run: ticks come from the clock master (the launcher) on
  /// /ocp/clock/tick and are acknowledged on /ocp/clock/ack. Run with run_follower().
  bool distributed = false;
  /// Seconds a follower waits for the next tick before it gives up on the master.
  double tick_timeout_s = 30.0;
};

struct RunSummary {
  std::uint64_t ticks = 0;
  TimeNs logical_ns = 0;
  double wall_s = 0.0;
  std::string stop_reason;
  std::vector<std::string> warnings;  ///< health problems worth a line each
  bool failed = false;                ///< a component failed (its task threw)
  int threads = 1;                    ///< lockstep: threads the ticks were shared among
  std::uint64_t shared_ticks = 0;     ///< lockstep: ticks whose components ran on several threads
};

/// One task's figures at the end of a run (what the health topic carried last, and more).
struct TaskReport {
  std::string component;
  std::string task;
  double rate_hz = 0.0;           ///< configured; 0 for message-triggered
  std::uint64_t count = 0;
  double measured_rate_hz = 0.0;  ///< runs per second of run time (first to last release)
  TimeNs exec_p50_ns = 0, exec_p99_ns = 0, exec_max_ns = 0;
  TimeNs jitter_p50_ns = 0, jitter_p99_ns = 0, jitter_max_ns = 0;  ///< real time only
  std::uint64_t overruns = 0;
  std::uint64_t stale_inputs = 0;
};

class Container {
 public:
  Container(Assembly& assembly, RunOptions options);
  ~Container();
  Container(const Container&) = delete;
  Container& operator=(const Container&) = delete;

  /// Creates the participant, topics, writers and readers and binds every port; then waits
  /// until every port matched its peers. Throws std::runtime_error naming unmatched ports.
  void connect();

  /// Runs in lockstep until the stop condition, an interrupt or a stop request (one process).
  RunSummary run_lockstep();

  /// Real time in one process: a thread per rate group (absolute-time wake-ups, SCHED_FIFO by
  /// rate where permitted), message-triggered tasks on data arrival, health at its rate.
  RunSummary run_realtime();

  /// Distributed lockstep: announces readiness, then runs each tick the master announces,
  /// acknowledging it once its due tasks ran and every sample they wrote was acknowledged by
  /// its readers. Returns when the master announces the last tick.
  RunSummary run_follower();

  /// A per-task table (rate, count, p50/p99/max, overruns, stale inputs).
  std::string health_table() const;
  /// Every component's health counters (ctx.counter()) in this process: component -> name -> value.
  std::map<std::string, std::map<std::string, std::int64_t>> counters() const;

  std::vector<TaskReport> task_reports() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ocp
