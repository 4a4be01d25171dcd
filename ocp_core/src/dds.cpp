#include <ocp/dds.hpp>
#include <ocp/deployment.hpp>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/rtps/attributes/ServerAttributes.h>

#include <cstdio>
#include <cstdlib>
#include <memory>

namespace ocp {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastdds::rtps;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

namespace {

Locator_t udp_locator(const std::string& spec, std::uint32_t default_port) {
  Locator_t l;
  l.kind = LOCATOR_KIND_UDPv4;
  const auto colon = spec.rfind(':');
  const std::string host = colon == std::string::npos ? spec : spec.substr(0, colon);
  IPLocator::setIPv4(l, host);
  l.port = colon == std::string::npos ? default_port : static_cast<std::uint32_t>(std::stoul(spec.substr(colon + 1)));
  return l;
}

}  // namespace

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
  for (const auto& i : opts.interfaces) udp->interfaceWhiteList.push_back(i);
  // Unicast discovery probes the well-known ports of participant ids 0..range-1 on the peer.
  udp->maxInitialPeersRange = opts.max_participants;
  t.user_transports.push_back(udp);

  auto& b = q.wire_protocol().builtin;
  const bool loopback_only = opts.interfaces.size() == 1 && opts.interfaces[0] == "127.0.0.1";
  if (!opts.discovery_server.empty()) {
    // Client of a discovery server: the server's well-known GUID prefix for id 0.
    b.discovery_config.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
    eprosima::fastrtps::rtps::RemoteServerAttributes server;
    server.ReadguidPrefix("44.53.00.5f.45.50.52.4f.53.49.4d.41");
    server.metatrafficUnicastLocatorList.push_back(udp_locator(opts.discovery_server, 11811));
    b.discovery_config.m_DiscoveryServers.push_back(server);
  } else {
    for (const auto& p : opts.initial_peers) b.initialPeersList.push_back(udp_locator(p, 0));
  }
  if (loopback_only) {
    // A unicast metatraffic locator on 127.0.0.1 (port 0: the well-known port of this
    // participant id) replaces the default multicast discovery locator: nothing is sent to a
    // group address and nothing leaves the host.
    Locator_t meta;
    meta.kind = LOCATOR_KIND_UDPv4;
    IPLocator::setIPv4(meta, "127.0.0.1");
    meta.port = 0;
    b.metatrafficUnicastLocatorList.push_back(meta);
    // User data on UDP 127.0.0.1 too. Leaving this list empty lets the shared-memory transport
    // carry user data (faster: docs/performance.md), but a killed process's shared-memory
    // segments then raced the clean-up check in CI; not enabled until that is understood.
    q.wire_protocol().default_unicast_locator_list.push_back(meta);
  }
  b.metatrafficMulticastLocatorList.clear();
  b.avoid_builtin_multicast = true;
  q.wire_protocol().default_multicast_locator_list.clear();
  b.discovery_config.initial_announcements.count = 5;
  b.discovery_config.initial_announcements.period = {0, 50'000'000};
  // Announce every second (default 3 s): a tool that joins a running deployment (ocp topics,
  // ocp echo) hears every participant within a second.
  b.discovery_config.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(1, 0);
  q.wire_protocol().participant_id = opts.participant_id;
  if (opts.security.enabled()) {
    // Fast DDS's built-in plugins; the governance document says what they protect.
    auto& props = q.properties().properties();
    auto file = [](const std::string& path) { return "file://" + path; };
    props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file(opts.security.ca));
    props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(opts.security.certificate));
    props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file(opts.security.private_key));
    props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca",
                       file(opts.security.permissions_ca.empty() ? opts.security.ca : opts.security.permissions_ca));
    props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file(opts.security.governance));
    props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file(opts.security.permissions));
    props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }
  return q;
}

void apply_dds_config(const DdsConfig& cfg, DdsOptions& opts) {
  opts.shared_memory = cfg.transport != "udp";
  opts.interfaces = cfg.interfaces;
  opts.initial_peers = cfg.initial_peers;
  opts.discovery_server = cfg.discovery_server;
}

dds::DataWriterQos writer_qos(std::int32_t depth, bool reliable) {
  dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = dds::VOLATILE_DURABILITY_QOS;
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  q.publish_mode().kind = dds::SYNCHRONOUS_PUBLISH_MODE;
  q.data_sharing().off();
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
  q.data_sharing().off();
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
