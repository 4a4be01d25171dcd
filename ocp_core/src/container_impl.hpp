// The container's private state, Container::Impl, and the declarations its files share. Each
// concept has its own file:
//   container.cpp          the public Container, forwarding to Impl; starting the components
//   dds_binding.cpp        participant, topics, the ports' writers and readers, matching, the
//                          end-of-tick delivery check, the trace tap
//   lockstep_executor.cpp  lockstep in one process, the follower of a multi-process lockstep
//                          run (the tick/ack protocol)
//   realtime_executor.cpp  real time: rate-group threads, message and health threads
//   health.cpp             the health output, task reports, counters, the run's summary
//   lockstep_tick.cpp      one component's share of a lockstep tick (detail::run_due_tasks)
//   tick_pool.hpp          the threads a lockstep tick is shared among (clock.threads > 1)
#pragma once

#include <ocp/container.hpp>

#include "tick_pool.hpp"

#include <ocp/msg/clock_traits.hpp>
#include <ocp/msg/health_traits.hpp>

#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace ocp {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

struct Container::Impl {
  class TraceSink;     // dds_binding.cpp
  class TraceTap;      // dds_binding.cpp
  struct RealtimeRun;  // realtime_executor.cpp

  struct TopicState {
    dds::Topic* topic = nullptr;
    dds::TopicDataType* type = nullptr;  // owned by the TypeSupport registered on the participant
    std::atomic<std::uint64_t> written{0};  // samples written by this process's writers
  };

  Assembly& assembly;
  RunOptions opts;
  std::unique_ptr<TraceSink> trace;
  std::vector<std::unique_ptr<TraceTap>> taps;
  /// Counts the remote participants DDS Security refused (authentication or permissions).
  struct SecurityListener : dds::DomainParticipantListener {
    std::atomic<std::uint64_t> refused{0};
    void onParticipantAuthentication(dds::DomainParticipant*,
                                     eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
      if (info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::UNAUTHORIZED_PARTICIPANT)
        refused.fetch_add(1, std::memory_order_relaxed);
    }
  };
  std::unique_ptr<SecurityListener> security_listener;  // outlives the participant
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  std::map<std::string, TopicState> topics;
  std::vector<dds::DataWriter*> writers;
  std::vector<dds::DataReader*> readers;
  struct Expect {
    std::string who;      // "component.port"
    std::string topic;
    bool is_writer;
    dds::DataWriter* w = nullptr;
    dds::DataReader* r = nullptr;
    int peers = 0;        // matched endpoints expected
  };
  std::vector<Expect> expects;
  // Readers checked at the end of each tick: (port, its topic's state).
  std::vector<std::pair<detail::InputPortBase*, TopicState*>> delivery;
  std::vector<std::pair<detail::InputPortBase*, TopicState*>> local_delivery;  // same-process topics
  // The framework's health output, one sample per component at health.rate_hz.
  detail::PortClock health_clock;
  std::unique_ptr<detail::OutputPort<msg::Health>> health_port;
  /// Who asked to stop first ("" : nobody). Set from tasks, which in real time (and in
  /// lockstep with clock.threads > 1) run on several threads; read through stop_requester().
  /// stop_requested says whether there is one, without the lock (read every tick).
  std::string stop_request;
  std::atomic<bool> stop_requested{false};
  mutable std::mutex stop_request_lock;
  std::string stop_requester() const {
    std::lock_guard<std::mutex> l(stop_request_lock);
    return stop_request;
  }
  // Topics that cross processes and that this process writes: their counts go into each ack.
  struct RemoteTopic {
    std::uint32_t id;
    const std::atomic<std::uint64_t>* written;
  };
  std::vector<RemoteTopic> remote_written;
  // Distributed lockstep: the master's ticks in, this process's acknowledgements out.
  dds::DataReader* tick_reader = nullptr;
  dds::DataWriter* ack_writer = nullptr;
  std::unique_ptr<dds::WaitSet> reader_waitset;  // wakes on data on any reader
  detail::PortClock clock_port_clock;
  std::unique_ptr<detail::OutputPort<msg::ClockAck>> ack_port;
  std::atomic<std::uint64_t> ack_written{0};
  // Lockstep with clock.threads > 1: the threads that share the components due at a tick.
  std::unique_ptr<detail::TickPool> tick_pool;
  std::uint64_t shared_ticks = 0;

  // dds_binding.cpp
  Impl(Assembly& a, RunOptions o);
  ~Impl();
  bool topic_is_local(const std::string& name) const;
  TopicState& topic_state(const std::string& name, const std::string& type_name);
  void connect();
  void create_participant();
  void bind_outputs(detail::ComponentSlot& slot);
  void bind_inputs(detail::ComponentSlot& slot);
  void bind_health();
  void bind_clock();
  void add_remote_written(const std::string& topic, const std::atomic<std::uint64_t>* written);
  int process_count() const;
  void wait_matched();
  void deliver(std::uint64_t tick);
  void defer_trace(bool on);

  // container.cpp
  void start_components();

  // lockstep_executor.cpp
  std::uint32_t run_tick(std::uint64_t k, TimeNs t, std::uint64_t health_div);
  std::uint32_t run_due_on_pool(std::uint64_t k, TimeNs t);
  void start_tick_pool();
  int lockstep_threads() const;
  void wait_for_previous_tick(const msg::ClockTick& tick);
  std::uint64_t health_divisor() const;
  RunSummary run_lockstep();
  void send_ack(std::uint64_t tick, std::uint32_t ran);
  RunSummary run_follower();

  // realtime_executor.cpp
  static bool sleep_until(TimeNs release, const std::atomic<bool>& stop);
  static TimeNs monotonic_ns();
  TimeNs run_realtime_from(TimeNs epoch_ns, const std::function<bool(TimeNs)>& should_stop,
                           RunSummary& sum);
  TimeNs follow_realtime(const msg::ClockTick& tick, RunSummary& sum);
  RunSummary run_realtime();

  // health.cpp
  void publish_health(TimeNs now);
  void finish(RunSummary& sum, std::uint64_t k, TimeNs period, Clock::time_point wall0);
  std::vector<TaskReport> task_reports() const;
  std::string health_table() const;
  std::map<std::string, std::map<std::string, std::int64_t>> counters() const;
};

}  // namespace ocp
