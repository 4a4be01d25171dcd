// Regression testing on recordings: two MCAP files compared topic by topic, message by message
// and field by field (each message decoded with its file's own omgidl schema, idl_cdr.hpp),
// with per-field tolerances from a small YAML file; the result names the first divergence in
// log time (topic, time, field, both values). `ocp compare A.mcap B.mcap --tolerances T.yaml`
// and the tests use it (docs/recording.md).
//
// Tolerances file:
//
//   default: {abs: 0, rel: 0}          # every numeric field, unless a rule below says otherwise
//   ignore_topics: ["/ocp/health"]     # globs; topics left out on both sides
//   topics:
//     /spf/estimate:                   # a topic name or glob
//       mean: {abs: 1e-9, rel: 1e-6}   # a field path: covers the field, its elements, its members
//       "sqrt_covariance": {rel: 1e-3}
//       header.seq: ignore
//     /spf/health: ignore              # the whole topic
//
// Numbers match when |a - b| <= abs + rel * max(|a|, |b|); everything else must be equal. Field
// paths are written as decoded: "header.stamp_ns", "mean" (all elements) or "mean[3]"; globs
// work ("*_sigma"); the longest matching rule wins. Log times are compared like a field
// "log_time_ns" (give it a rule to allow shifts).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ocp {

struct FieldTolerance {
  double abs = 0.0;
  double rel = 0.0;
  bool ignore = false;
};

struct CompareTolerances {
  FieldTolerance default_tolerance;
  std::vector<std::string> ignore_topics;  ///< globs
  /// (topic glob, (field glob, tolerance)); a topic rule with field "" is the whole topic.
  std::vector<std::pair<std::string, std::vector<std::pair<std::string, FieldTolerance>>>> topics;

  /// Reads a tolerances file; throws ConfigError (file:line:column, key, expected, found).
  static CompareTolerances load(const std::string& path);
  /// The rule for a field of a topic (longest matching field pattern of the first matching topic).
  FieldTolerance rule(const std::string& topic, const std::string& field) const;
  bool topic_ignored(const std::string& topic) const;
};

struct Divergence {
  std::string topic;
  std::uint64_t log_time_ns = 0;   ///< of A's message (or B's, when A has none there)
  std::uint64_t index = 0;         ///< message number on the topic, from 0
  std::string field;               ///< "mean[3]", "log_time_ns", "(message count)", "(schema)"
  std::string a, b;                ///< the values, as text
  std::string what;                ///< one sentence
};

struct TopicComparison {
  std::uint64_t messages_a = 0, messages_b = 0;
  std::uint64_t compared = 0;      ///< message pairs compared field by field
  std::uint64_t diverging = 0;     ///< pairs with at least one field out of tolerance
  double max_abs_difference = 0.0; ///< over numeric fields within or out of tolerance
  std::optional<Divergence> first;
};

struct CompareResult {
  bool equal = true;
  std::optional<Divergence> first;               ///< earliest in log time over all topics
  std::map<std::string, TopicComparison> topics; ///< every topic of either file, not ignored
  /// "recordings agree: ..." or "first divergence: topic /x at t = 1.25 s (message 25), field
  /// mean[3]: A 0.1 vs B 0.2 (...)", then one line per topic.
  std::string report() const;
};

/// Compares two recordings. Throws McapError when a file cannot be read.
CompareResult compare_recordings(const std::string& a_path, const std::string& b_path,
                                 const CompareTolerances& tolerances = {});

}  // namespace ocp
