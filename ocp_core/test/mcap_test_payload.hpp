// The deterministic payload of message `seq` that mcap_crash_writer writes and mcap_test checks
// after recovering the killed writer's file: 100..400 bytes, the sequence number first.
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

namespace ocp::test {

inline std::vector<std::uint8_t> crash_payload(std::uint64_t seq) {
  std::vector<std::uint8_t> p(100 + static_cast<std::size_t>((seq * 7919) % 301));
  std::memcpy(p.data(), &seq, sizeof seq);
  for (std::size_t i = sizeof seq; i < p.size(); ++i) p[i] = static_cast<std::uint8_t>(seq * 31 + i);
  return p;
}

/// The crash writer's log time of message `seq`: 1 ms apart.
inline std::uint64_t crash_log_time(std::uint64_t seq) { return 1'000'000 + seq * 1'000'000; }

}  // namespace ocp::test
