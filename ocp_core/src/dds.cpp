#include <ocp/dds.hpp>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <cstdio>
#include <cstdlib>
#include <memory>

namespace ocp {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastdds::rtps;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

dds::DomainParticipantQos participant_qos(const DdsOptions& opts) {
  dds::DomainParticipantQos q;
  q.name(opts.participant_name);
  auto& t = q.transport();
  t.use_builtin_transports = false;
  if (opts.shared_memory) {
    auto shm = std::make_shared<rtps::SharedMemTransportDescriptor>();
    t.user_transports.push_back(shm);
  }
  auto udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  // Unicast discovery probes the well-known ports of participant ids 0..range-1 on the peer.
  udp->maxInitialPeersRange = opts.max_participants;
  t.user_transports.push_back(udp);

  auto& b = q.wire_protocol().builtin;
  Locator_t peer;
  peer.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(peer, "127.0.0.1");
  b.initialPeersList.push_back(peer);
  // A unicast metatraffic locator (port 0: the well-known port of this participant id)
  // replaces the default multicast discovery locator: nothing is sent to a group address.
  Locator_t meta;
  meta.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(meta, "127.0.0.1");
  meta.port = 0;
  b.metatrafficUnicastLocatorList.push_back(meta);
  b.metatrafficMulticastLocatorList.clear();
  b.avoid_builtin_multicast = true;
  q.wire_protocol().default_unicast_locator_list.push_back(meta);
  q.wire_protocol().default_multicast_locator_list.clear();
  q.wire_protocol().builtin.discovery_config.initial_announcements.count = 5;
  q.wire_protocol().builtin.discovery_config.initial_announcements.period = {0, 50'000'000};
  q.wire_protocol().participant_id = opts.participant_id;
  return q;
}

dds::DataWriterQos writer_qos(std::int32_t depth, bool reliable) {
  dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = dds::VOLATILE_DURABILITY_QOS;
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  q.publish_mode().kind = dds::SYNCHRONOUS_PUBLISH_MODE;
  if (reliable) {
    // A lost sample is repaired on the next heartbeat; the default period (3 s) would stall a
    // lockstep run for seconds.
    q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 50'000'000);
  }
  return q;
}

dds::DataReaderQos reader_qos(std::int32_t depth, bool reliable) {
  dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = dds::VOLATILE_DURABILITY_QOS;
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  return q;
}

void log_entity_created(const std::string& what) {
  const char* path = std::getenv("OCP_ENTITY_LOG");
  if (path == nullptr || *path == '\0') return;
  if (FILE* f = std::fopen(path, "a")) {
    std::fprintf(f, "%s\n", what.c_str());
    std::fclose(f);
  }
}

}  // namespace ocp
