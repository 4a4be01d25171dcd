// Scratch directories for tests: one per prefix and test process, under the system's temporary
// directory. They are removed when every test of the process passed, so a full test run leaves
// nothing behind; after a failure they are kept for inspection and their paths printed. Setting
// OCP_KEEP_TEST_FILES keeps them in any case.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>
#include <string>

namespace ocp::test {

class ScratchDirs : public ::testing::Environment {
 public:
  static ScratchDirs& instance() {
    // Owned by GoogleTest once registered; registered on first use, before or during the run.
    static ScratchDirs* const dirs = [] {
      auto* d = new ScratchDirs;
      ::testing::AddGlobalTestEnvironment(d);
      return d;
    }();
    return *dirs;
  }

  std::filesystem::path get(const std::string& prefix) {
    const std::filesystem::path d =
        std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    const std::lock_guard lock(mutex_);
    dirs_.insert(d);
    return d;
  }

  void TearDown() override {
    const bool keep = std::getenv("OCP_KEEP_TEST_FILES") != nullptr ||
                      !::testing::UnitTest::GetInstance()->Passed();
    const std::lock_guard lock(mutex_);
    for (const auto& d : dirs_) {
      if (keep) {
        std::fprintf(stderr, "test files kept in %s\n", d.c_str());
        continue;
      }
      std::error_code ec;
      std::filesystem::remove_all(d, ec);
    }
  }

 private:
  std::mutex mutex_;
  std::set<std::filesystem::path> dirs_;
};

// The scratch directory for `prefix` (created), e.g. scratch_dir("ocp_rec_").
inline std::filesystem::path scratch_dir(const std::string& prefix) {
  return ScratchDirs::instance().get(prefix);
}

// Registers the environment during static initialisation in every test binary that includes
// this header, so a directory made first inside a test is still cleaned at the end.
inline const ScratchDirs& scratch_dirs_registered = ScratchDirs::instance();

}  // namespace ocp::test
