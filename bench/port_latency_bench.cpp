// Port-to-port latency in one process, next to raw Fast DDS in the same run with the same
// sample (1 KB), the same participant profile and the same QoS.
//
// One iteration = one sample from writer to reader, in the writer's thread (Fast DDS delivers
// intra-process samples by a direct call in synchronous publish mode):
//   raw:  DataWriter::write, then DataReader::take_next_sample;
//   ocp:  Output<T>::publish (header stamping + write), then InputPort::drain (take into the
//         port's time-ordered buffer) and Input::latest().
// Best effort is what the container uses for topics inside one process; reliable what it uses
// across processes (shown for comparison, and to show Fast DDS's reliable-reader cost here).
#include <ocp/dds.hpp>
#include <ocp/detail/dds_backends.hpp>
#include <ocp/msg/bench_traits.hpp>
#include <ocp/port.hpp>

#include <benchmark/benchmark.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <chrono>
#include <stdexcept>
#include <thread>

namespace {

namespace dds = eprosima::fastdds::dds;
using ocp::msg::BenchSample;

/// One participant with one matched writer/reader pair on a 1 KB topic.
struct Pair {
  dds::DomainParticipant* participant = nullptr;
  dds::DataWriter* writer = nullptr;
  dds::DataReader* reader = nullptr;

  Pair(int domain, bool reliable, const std::string& topic_name) {
    ocp::DdsOptions o;
    o.participant_name = "bench";
    participant = dds::DomainParticipantFactory::get_instance()->create_participant(
        domain, ocp::participant_qos(o));
    if (participant == nullptr) throw std::runtime_error("no participant");
    dds::TypeSupport ts(new ocp::TypeSupport<BenchSample>::PubSubType());
    ts.register_type(participant, ocp::TypeSupport<BenchSample>::kName);
    auto* topic = participant->create_topic(topic_name, ocp::TypeSupport<BenchSample>::kName,
                                            dds::TOPIC_QOS_DEFAULT);
    writer = participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT)
                 ->create_datawriter(topic, ocp::writer_qos(16, reliable));
    reader = participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT)
                 ->create_datareader(topic, ocp::reader_qos(64, reliable));
    for (int i = 0; i < 2000; ++i) {
      dds::PublicationMatchedStatus s;
      writer->get_publication_matched_status(s);
      if (s.current_count > 0) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    throw std::runtime_error("writer and reader did not match");
  }
  ~Pair() {
    participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
};

void RawFastDds(benchmark::State& state) {
  const bool reliable = state.range(0) != 0;
  Pair p(60, reliable, "/bench/raw");
  BenchSample out;
  BenchSample in;
  dds::SampleInfo info;
  std::uint64_t seq = 0;
  for (auto _ : state) {
    out.header().seq(seq++);
    p.writer->write(&out);
    if (p.reader->take_next_sample(&in, &info) != ReturnCode_t::RETCODE_OK)
      state.SkipWithError("sample not delivered");
    benchmark::DoNotOptimize(in.payload()[0]);
  }
  state.SetLabel(reliable ? "reliable" : "best effort");
}

void OcpPorts(benchmark::State& state) {
  const bool reliable = state.range(0) != 0;
  Pair p(61, reliable, "/bench/ports");
  ocp::detail::PortClock clock;
  std::atomic<std::uint64_t> written{0};
  ocp::detail::PortInfo oi{"out", ocp::TypeSupport<BenchSample>::kName, false};
  ocp::detail::PortInfo ii{"in", ocp::TypeSupport<BenchSample>::kName, true};
  ocp::detail::OutputPort<BenchSample> out_port(oi, &clock, 1);
  ocp::detail::InputPort<BenchSample> in_port(ii, &clock);
  out_port.bind(std::make_unique<ocp::detail::DdsWriterBackend>(p.writer, &written, nullptr));
  in_port.bind(std::make_unique<ocp::detail::DdsReaderBackend>(p.reader));
  ocp::Output<BenchSample> out(&out_port);
  ocp::Input<BenchSample> in(&in_port);
  BenchSample msg;
  for (auto _ : state) {
    clock.now_ns += 1;           // the next tick: the previous sample becomes visible
    out.publish(msg);
    if (in_port.drain() != 1) state.SkipWithError("sample not delivered");
    benchmark::DoNotOptimize(in.latest());
  }
  state.SetLabel(reliable ? "reliable" : "best effort");
}

BENCHMARK(RawFastDds)->Arg(0)->Arg(1);
BENCHMARK(OcpPorts)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
