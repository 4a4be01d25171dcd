// Helpers for tests that run real deployments: temporary files, running a descriptor in this
// process with a trace, and decoding the trace (CDR payloads, via the generated type support).
#pragma once

#include <ocp/container.hpp>
#include <ocp/deployment.hpp>
#include <ocp/type_registry.hpp>

#include "scratch.hpp"

#include <fastdds/rtps/common/SerializedPayload.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace ocp::test {

inline std::string temp_path(const std::string& name) {
  return (scratch_dir("ocp_test_") / name).string();
}

inline std::string write_file(const std::string& name, const std::string& text) {
  const std::string p = temp_path(name);
  std::ofstream(p) << text;
  return p;
}

inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct TraceLine {
  std::string topic;
  std::vector<unsigned char> cdr;
};

inline std::vector<TraceLine> read_trace(const std::string& path) {
  std::vector<TraceLine> out;
  std::ifstream in(path);
  std::string topic, hex;
  while (in >> topic >> hex) {
    TraceLine l{topic, {}};
    for (std::size_t i = 0; i + 1 < hex.size(); i += 2)
      l.cdr.push_back(static_cast<unsigned char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
    out.push_back(std::move(l));
  }
  return out;
}

/// Deserializes a traced sample with the type's own Fast DDS type support.
template <class T>
T decode(const TraceLine& l) {
  const TypeInfo* ti = TypeRegistry::instance().find(TypeSupport<T>::kName);
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> ts(ti->make_type_support());
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(l.cdr.size()));
  std::copy(l.cdr.begin(), l.cdr.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(l.cdr.size());
  T sample;
  if (!ts->deserialize(&payload, &sample)) throw std::runtime_error("cannot decode " + l.topic);
  return sample;
}

/// Per topic, the samples in publication order.
inline std::map<std::string, std::vector<std::vector<unsigned char>>> by_topic(
    const std::vector<TraceLine>& lines) {
  std::map<std::string, std::vector<std::vector<unsigned char>>> m;
  for (const auto& l : lines) m[l.topic].push_back(l.cdr);
  return m;
}

/// The header stamp of a traced sample (every message begins with its Header; little-endian CDR).
inline std::int64_t stamp_of(const TraceLine& l) {
  std::int64_t s = 0;
  for (int i = 7; i >= 0; --i) s = (s << 8) | l.cdr[static_cast<std::size_t>(4 + i)];
  return s;
}

/// An evaluator's summary file (<out>/<instance>.summary.yaml): measure -> value (.nan: NaN).
inline std::map<std::string, double> read_summary(const std::string& path) {
  std::map<std::string, double> m;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(": ");
    if (line.empty() || line[0] == '#' || colon == std::string::npos) continue;
    const std::string v = line.substr(colon + 2);
    m[line.substr(0, colon)] = v == ".nan" ? std::nan("") : std::stod(v);
  }
  return m;
}

struct RunResult {
  RunSummary summary;
  std::vector<TraceLine> trace;
  std::string health_table;
  std::map<std::string, std::map<std::string, std::int64_t>> counters;  // component -> name -> value
};

/// Loads a descriptor file (with --set overrides), runs it in this process on `domain` and
/// returns the summary and the trace. Throws on configuration errors.
inline RunResult run_deployment(const std::string& file, int domain,
                                const std::vector<std::string>& sets = {},
                                const std::string& trace_name = "trace.txt",
                                const std::string& output_dir = "") {
  Diagnostics d;
  ConfigNode tree = load_descriptor_tree(file, sets, d);
  DeploymentConfig cfg = parse_deployment(tree, file, d);
  cfg.domain = domain;
  auto assembly = d.empty() ? Assembly::build(cfg, d) : nullptr;
  if (!d.empty()) throw std::runtime_error(d.str());
  RunOptions opts;
  opts.trace_path = trace_name.empty() ? std::string() : temp_path(std::to_string(domain) + "_" + trace_name);
  opts.output_dir = output_dir;
  opts.run_id = "test-" + std::to_string(domain) + "-" + std::to_string(::getpid());
  RunResult r;
  {
    Container c(*assembly, opts);
    c.connect();
    r.summary = c.run_lockstep();
    r.health_table = c.health_table();
    r.counters = c.counters();
  }
  if (!opts.trace_path.empty()) r.trace = read_trace(opts.trace_path);
  return r;
}

/// The run's trace without the samples of its last tick: what an evaluator had delivered when
/// the run ended (a sample is visible from the tick after the one that wrote it).
inline RunResult without_last_tick(const RunResult& r, std::int64_t tick_ns) {
  RunResult cut;
  cut.summary = r.summary;
  const std::int64_t last = r.summary.logical_ns - tick_ns;
  for (const auto& l : r.trace)
    if (stamp_of(l) < last) cut.trace.push_back(l);
  return cut;
}

}  // namespace ocp::test
