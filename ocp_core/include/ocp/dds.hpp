// The project's DDS profile, in code: what every participant, writer and reader of the
// framework uses. Benchmarks use the same functions for their raw Fast DDS baselines.
//
// Default: all traffic stays on this host. Built-in transports off; shared memory plus UDPv4
// restricted to 127.0.0.1; discovery by unicast to the initial peer 127.0.0.1 (well-known
// ports of participant ids 0..max_participants-1); no multicast locator at all.
#pragma once

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace ocp {

struct DdsOptions {
  std::string participant_name = "ocp";
  bool shared_memory = true;      ///< shared-memory transport (same host, fastest)
  /// UDP interface whitelist; empty = every interface (traffic may leave the host).
  std::vector<std::string> interfaces = {"127.0.0.1"};
  /// Unicast discovery peers, "address" or "address:port" (port: a participant's metatraffic
  /// port; without one, the well-known ports of participant ids 0..max_participants-1).
  std::vector<std::string> initial_peers = {"127.0.0.1"};
  /// "address:port" of a Fast DDS discovery server (`fastdds discovery -i 0`); when set, this
  /// participant is its client instead of using the initial peers.
  std::string discovery_server;
  std::uint32_t max_participants = 32;  ///< participant ids probed by unicast discovery
  /// The participant id (its well-known ports). -1: Fast DDS picks one. The launcher assigns
  /// ids itself (master 0, containers 1..N): processes starting at the same moment can
  /// otherwise race for one id, and two participants sharing an id share its shared-memory
  /// discovery port, which breaks discovery one way (seen here: a ready message never
  /// arrived, in about one start of three).
  std::int32_t participant_id = -1;
  /// DDS Security (ocp/security.hpp): file paths of this participant's identity, its
  /// permissions and the deployment's CA and governance. All empty: security off.
  struct Security {
    std::string ca;           ///< identity CA certificate (PEM); the permissions CA too unless set
    std::string permissions_ca;
    std::string certificate;  ///< this participant's identity certificate (PEM)
    std::string private_key;  ///< its private key (PEM)
    std::string governance;   ///< signed governance document (S/MIME)
    std::string permissions;  ///< signed permissions document (S/MIME)
    bool enabled() const { return !certificate.empty(); }
  } security;
};

eprosima::fastdds::dds::DomainParticipantQos participant_qos(const DdsOptions& opts);

struct DdsConfig;
/// Copies a descriptor's `dds:` section into the options.
void apply_dds_config(const DdsConfig& cfg, DdsOptions& opts);

/// Volatile, keep-last `depth`; reliable or best effort.
///
/// The container makes a topic reliable when it crosses a process boundary and best effort when
/// every writer and reader of it lives in this process. Within a process Fast DDS delivers by a
/// direct call in the writer's thread (intra-process delivery), which cannot lose a sample while
/// the reader's history has room; the container drains every reader at the end of each tick and
/// checks that it received every sample written, so a loss would stop the run with an error
/// instead of passing silently. Reliable readers cost about 15 us more per sample here (Fast DDS
/// 2.9's reliable reader asks the kernel for the thread id ~14 times per sample; see
/// docs/performance.md).
eprosima::fastdds::dds::DataWriterQos writer_qos(std::int32_t depth, bool reliable);
eprosima::fastdds::dds::DataReaderQos reader_qos(std::int32_t depth, bool reliable);

/// Appends a line to the file named by the environment variable OCP_ENTITY_LOG, if set.
/// A documented hook for tests: the container writes one line per DomainParticipant it creates,
/// so a test can show that a rejected descriptor created none.
void log_entity_created(const std::string& what);

}  // namespace ocp
