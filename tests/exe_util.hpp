// Helpers for tests that run the `ocp` executable (OCP_EXE) as a user does: start it with its
// output in a file, wait for its exit status, read files.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../ocp_core/test/scratch.hpp"

namespace ocp::test {

/// `name` in a directory of this test process's own under the system's temporary directory
/// (`prefix` + pid), made when needed.
inline std::string scratch(const std::string& prefix, const std::string& name) {
  return (scratch_dir(prefix) / name).string();
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Starts `ocp args...` with stdout and stderr into `out`; returns its pid.
inline pid_t start(const std::vector<std::string>& args, const std::string& out) {
  const pid_t pid = fork();
  if (pid == 0) {
    FILE* f = std::fopen(out.c_str(), "w");
    dup2(fileno(f), STDOUT_FILENO);
    dup2(fileno(f), STDERR_FILENO);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(OCP_EXE));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(OCP_EXE, argv.data());
    _exit(127);
  }
  return pid;
}

/// The exit status, or 128 + the signal that ended it.
inline int wait_exit(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

inline int run(const std::vector<std::string>& args, const std::string& out) { return wait_exit(start(args, out)); }

/// Waits up to timeout for `text` to appear in the file `path` (a started process's output);
/// true when it did.
inline bool wait_for_text(const std::string& path, const std::string& text,
                          std::chrono::seconds timeout = std::chrono::seconds(30)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (slurp(path).find(text) == std::string::npos) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

/// Per topic, the traced samples in order (hex CDR; a topic's writer lives in one process, so
/// the files of a multi-process run merge into one map).
inline std::map<std::string, std::vector<std::string>> topics_of(const std::vector<std::string>& files) {
  std::map<std::string, std::vector<std::string>> m;
  for (const auto& f : files) {
    std::ifstream in(f);
    for (std::string topic, hex; in >> topic >> hex;) m[topic].push_back(hex);
  }
  return m;
}

}  // namespace ocp::test
