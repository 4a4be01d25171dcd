// Test helper for McapRecovery.SigkilledWriterLosesAtMostItsOpenChunk: writes deterministic
// messages (mcap_test_payload.hpp) to an MCAP file until it is killed, and prints
// "durable N" on stdout each time N messages sit in closed chunks (handed to the kernel), so the
// test knows what a SIGKILL must not take away. Exits by itself after `max_s` seconds without
// closing the file, in case the test that started it died.
//
// usage: mcap_crash_writer PATH CHUNK_BYTES none|zstd [max_s]
#include "mcap_test_payload.hpp"

#include <ocp/mcap.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s PATH CHUNK_BYTES none|zstd [max_s]\n", argv[0]);
    return 2;
  }
  ocp::McapWriterOptions opt;
  opt.chunk_size_bytes = std::stoul(argv[2]);
  opt.compression = std::string(argv[3]) == "zstd" ? ocp::McapCompression::kZstd : ocp::McapCompression::kNone;
  const double max_s = argc > 4 ? std::stod(argv[4]) : 30.0;
  auto* w = new ocp::McapWriter(argv[1], opt);  // never deleted: the file stays unfinished
  const std::uint16_t schema = w->add_schema("test::Blob", "omgidl", "module test { struct Blob { octet b; }; };");
  const std::uint16_t channel = w->add_channel("/crash/blob", "cdr", schema);
  w->add_metadata("crash_writer", {{"chunk_bytes", argv[2]}});
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t reported = 0;
  for (std::uint64_t seq = 0;; ++seq) {
    const auto p = ocp::test::crash_payload(seq);
    w->write(channel, ocp::test::crash_log_time(seq), ocp::test::crash_log_time(seq), p.data(), p.size());
    if (w->durable_message_count() != reported) {
      reported = w->durable_message_count();
      std::printf("durable %llu\n", static_cast<unsigned long long>(reported));
      std::fflush(stdout);
    }
    if (seq % 8 == 7) std::this_thread::sleep_for(std::chrono::microseconds(500));
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > max_s) std::_Exit(3);
  }
}
