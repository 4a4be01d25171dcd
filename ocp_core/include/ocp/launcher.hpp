// The multi-process launcher: one container process per entry of the descriptor's
// `processes:` (fork/exec of `ocp container`), the lockstep clock master, supervision.
#pragma once

#include <ocp/deployment.hpp>

#include <atomic>
#include <string>
#include <vector>

namespace ocp {

struct LaunchOptions {
  std::string exe;                ///< the ocp executable to run containers with
  std::string file;               ///< descriptor, passed on to every container
  std::vector<std::string> sets;  ///< --set overrides, passed on
  int domain = -1;                ///< --domain override, passed on
  std::string trace_path;         ///< each container writes <trace_path>.<process>
  std::string output_dir;         ///< passed on (--out): where components write artefacts
  double stop_after_s = 0.0;
  bool quiet = false;
  bool progress = false;          ///< a progress line on the terminal
  double match_timeout_s = 10.0;
  const std::atomic<bool>* interrupted = nullptr;
};

/// Runs `cfg` as one process per placement in lockstep, driven by a clock master in this
/// process. Returns the exit status: 0, 1 if a component or a process failed.
int launch_distributed(const DeploymentConfig& cfg, const LaunchOptions& opts);

}  // namespace ocp
