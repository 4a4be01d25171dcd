// Live introspection of a running deployment over DDS: `ocp topics`, `ocp echo`, `ocp record`. They join
// the domain as an extra participant (the project's loopback profile) and read every run's
// partition. With a security directory (`ocp security init`) they join a secured deployment as
// its observer identity, which may read every topic and write none.
#pragma once

#include <atomic>
#include <string>
#include <vector>

namespace ocp {

/// Prints every topic seen on `domain`: type, writers and readers per process, and the rate
/// measured over `sample_s`. Returns 0, or 1 if nothing was found within `discover_s`.
int print_topics(int domain, double discover_s, double sample_s, const std::string& security_dir = "");

/// Prints samples of `topic` as YAML documents (decoded with the type's IDL) until `count`
/// samples (0: until interrupted) or `timeout_s` without a writer.
int echo_topic(int domain, const std::string& topic, int count, double timeout_s,
               const std::atomic<bool>* interrupted, const std::string& security_dir = "");

struct RecordOptions {
  std::string path = "recording.mcap";
  std::vector<std::string> topic_globs{"*"};
  double discover_s = 2.0;   ///< topics are those seen within this time after joining
  double duration_s = 0.0;   ///< 0: until interrupted, or `idle_s` without any sample
  double idle_s = 5.0;
  bool zstd = false;
  std::string security_dir;  ///< "" : an unsecured participant
};

/// `ocp record`: joins `domain`, records every topic matching the globs (of a type this program
/// links) into an MCAP file with log time = the samples' header stamps, until the duration, an
/// interruption or `idle_s` without samples once something came. Returns 0, 1 if no topic
/// matched.
int record_topics(int domain, const RecordOptions& opts, const std::atomic<bool>* interrupted);

}  // namespace ocp
