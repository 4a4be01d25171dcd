// Live introspection of a running deployment over DDS: `ocp topics` and `ocp echo`. Both join
// the domain as an extra participant (the project's loopback profile) and read every run's
// partition.
#pragma once

#include <atomic>
#include <string>

namespace ocp {

/// Prints every topic seen on `domain`: type, writers and readers per process, and the rate
/// measured over `sample_s`. Returns 0, or 1 if nothing was found within `discover_s`.
int print_topics(int domain, double discover_s, double sample_s);

/// Prints samples of `topic` as YAML documents (decoded with the type's IDL) until `count`
/// samples (0: until interrupted) or `timeout_s` without a writer.
int echo_topic(int domain, const std::string& topic, int count, double timeout_s,
               const std::atomic<bool>* interrupted);

}  // namespace ocp
