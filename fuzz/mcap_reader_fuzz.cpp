// libFuzzer target: the MCAP reader (ocp_core/src/mcap_reader.cpp, mcap_records.cpp,
// mcap_verify.cpp) on arbitrary files: the indexed reader (summary, chunk indexes, messages,
// metadata, attachments, verify) and the recovery scan of an unfinished file either read or
// throw McapError, never crash or hang. Each input is written to a file (the reader maps files).
// Built and run by scripts/fuzz.sh (clang, -fsanitize=fuzzer,address,undefined); seeds: the
// recordings in tests/data/recordings.
#include <ocp/mcap.hpp>

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

// The file each input is written to; removed when the fuzzer exits.
struct InputFile {
  std::string path = (std::filesystem::temp_directory_path() /
                      ("ocp_mcap_fuzz_" + std::to_string(::getpid()) + ".mcap")).string();
  ~InputFile() { std::remove(path.c_str()); }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const InputFile input;
  const std::string& path = input.path;
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
  } else {
    std::abort();
  }
  std::uint64_t bytes = 0;
  const auto count = [&](const ocp::McapMessageView& m) {
    if (m.size > 0 && m.data == nullptr) std::abort();
    for (std::size_t i = 0; i < m.size; ++i) bytes += m.data[i];  // every byte must be readable
  };
  try {
    ocp::McapReader r(path);
    (void)r.read(count);
    (void)r.verify();
    (void)r.metadata();
    (void)r.attachments();
  } catch (const ocp::McapError&) {
  }
  try {
    (void)ocp::McapReader::recover(path, count);
  } catch (const ocp::McapError&) {
  }
  static volatile std::uint64_t sink;
  sink = bytes;
  return 0;
}
