// Deployment descriptors: loading (YAML, `extends:`, `--set`), the typed configuration, and
// the assembly of component instances with every check done before anything starts.
// docs/descriptor.md documents every key.
#pragma once

#include <ocp/component.hpp>
#include <ocp/config_node.hpp>
#include <ocp/error.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ocp {

struct ClockConfig {
  enum class Mode { kLockstep, kRealtime };
  Mode mode = Mode::kLockstep;
  double tick_hz = 100.0;
  double speed = 0.0;  ///< real-time factor; 0 = as fast as possible ("max")
  /// Lockstep: threads per process that share the components due at a tick (the outputs do
  /// not depend on it); 0 = one per processor this process may run on ("auto", the default).
  /// Real time: not used (one thread per rate group).
  int threads = 0;
};

struct StopConfig {
  double after_s = 0.0;  ///< logical seconds; 0 = until a component asks to stop or SIGINT
};

/// The descriptor's `dds:` section. The defaults keep every byte on this host.
struct DdsConfig {
  std::string transport = "both";                        ///< shm, udp or both
  std::vector<std::string> interfaces = {"127.0.0.1"};   ///< UDP whitelist; [] = all
  std::vector<std::string> initial_peers = {"127.0.0.1"};
  std::string discovery_server;                          ///< "host:port" or ""
  double match_timeout_s = 10.0;
};

/// The descriptor's `security:` section: DDS Security (authentication, access control and
/// encryption) for every participant of the run, from the files `ocp security init` makes.
struct SecurityConfig {
  bool enabled = false;
  std::string dir;                     ///< resolved against the file that names it
  std::string protection = "encrypt";  ///< encrypt, sign or none (authentication and access only)
  SourceLoc loc;                       ///< the `security:` key
  SourceLoc dir_loc;
};

struct TaskConfig {
  std::string name;
  double rate_hz = 0.0;
  SourceLoc loc;
};

struct PortBinding {
  std::string port;
  std::string topic;
  std::optional<double> max_age_s;
  bool required = false;  ///< the start fails unless a peer matches (an external writer, say)
  SourceLoc loc;
};

struct ComponentConfig {
  std::string name;
  std::string type;
  SourceLoc loc;         ///< the component's key
  SourceLoc type_loc;
  std::vector<TaskConfig> tasks;
  ConfigNode params;
  SourceLoc params_loc;
  std::vector<PortBinding> ports;
  /// false: the component starts stopped (its tasks idle) until a start command arrives on the
  /// deployment's control topic.
  bool enabled = true;
  SourceLoc enabled_loc;
};

struct DeploymentConfig {
  std::string name;
  std::string description;
  std::string file;
  int domain = 0;
  std::uint64_t seed = 1;
  ClockConfig clock;
  StopConfig stop;
  double health_rate_hz = 1.0;
  DdsConfig dds;
  SecurityConfig security;
  /// Ground commands (idl/ground.idl) on this topic start and stop components: kCmdStopComponent
  /// and kCmdStartComponent whose target is the instance name. "" : no control topic.
  std::string control_topic;
  SourceLoc control_loc;
  /// Process name -> component names, in descriptor order; empty: one process "main".
  std::vector<std::pair<std::string, std::vector<std::string>>> processes;
  /// supervision.optional: in real time, processes whose end the launcher reports while the
  /// others run on (a payload computer that dies while the vehicle flies); the run then exits 1.
  std::vector<std::string> optional_processes;
  /// supervision.stall_report_s / stall_fail_s: in lockstep, a tick some process has not
  /// acknowledged for this long is reported by name (once per stall), and fails the run after
  /// the second.
  double stall_report_s = 2.0;
  double stall_fail_s = 15.0;
  std::vector<ComponentConfig> components;
  ConfigNode tree;  ///< the descriptor after `extends:` and `--set` were applied
};

/// Reads a descriptor file, resolves `extends:` (relative to the file, recursively) and applies
/// `--set path=value` overrides ("comp.params.gain=2", or a top-level path like
/// "clock.tick_hz=200"). Problems go to `diags`.
ConfigNode load_descriptor_tree(const std::string& path, const std::vector<std::string>& sets,
                                Diagnostics& diags);

/// Checks the descriptor's shape and fills the typed configuration.
DeploymentConfig parse_deployment(const ConfigNode& tree, const std::string& file,
                                  Diagnostics& diags);

/// One component instance, constructed but not yet connected to DDS.
struct Instance {
  std::unique_ptr<detail::ComponentSlot> slot;
  std::unique_ptr<Component> component;
};

struct TopicInfo {
  std::string name;
  std::string type_name;
  std::vector<std::pair<std::string, std::string>> writers;  ///< (component, port)
  std::vector<std::pair<std::string, std::string>> readers;
  std::vector<std::string> processes;  ///< processes with an endpoint on it, sorted, unique
};

/// The deployment's components, constructed (ports, tasks, parameters declared and checked)
/// and wired (every binding checked), with no DDS entity created.
class Assembly {
 public:
  /// Constructs every component of `cfg` (or only those placed in `process`, when given),
  /// checking the whole deployment. Returns nullptr if `diags` got any error.
  static std::unique_ptr<Assembly> build(const DeploymentConfig& cfg, Diagnostics& diags,
                                         const std::string& process = "");

  const DeploymentConfig& config() const { return cfg_; }
  std::vector<Instance>& instances() { return instances_; }
  const std::vector<Instance>& instances() const { return instances_; }
  const std::map<std::string, TopicInfo>& topics() const { return topics_; }
  std::uint64_t tick_period_ns() const { return tick_period_ns_; }

 private:
  DeploymentConfig cfg_;
  std::vector<Instance> instances_;
  std::map<std::string, TopicInfo> topics_;
  std::uint64_t tick_period_ns_ = 0;
};

/// Constructs one component with default parameters, for `ocp describe`.
Instance describe_instance(const std::string& type, Diagnostics& diags);

}  // namespace ocp
