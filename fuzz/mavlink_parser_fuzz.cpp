// libFuzzer target: the MAVLink streaming parser (components/mavlink/mavlink.hpp) on arbitrary
// bytes, fed in pieces whose sizes come from the input, with and without a signing key. Every
// frame it accepts must re-encode to a frame that parses to the same message. Built and run by
// scripts/fuzz.sh (clang, -fsanitize=fuzzer,address,undefined).
#include "components/mavlink/mavlink.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

using namespace ocp::mavlink;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  SigningKey key;
  key.secret.fill(0x42);
  Parser plain, signing(key, (data[0] & 1) != 0);
  const std::span<const std::uint8_t> all(data + 1, size - 1);
  std::size_t at = 0, step = 1 + data[0] % 97;
  while (at < all.size()) {
    const std::size_t n = std::min(step, all.size() - at);
    for (const Frame& f : plain.feed(all.subspan(at, n))) {
      Parser again;
      const auto frames = again.feed(encode(f.message, f.header));
      if (frames.size() != 1 || !(frames[0].message == f.message)) std::abort();
    }
    (void)signing.feed(all.subspan(at, n));
    at += n;
    step = 1 + (step * 31 + 7) % 257;
  }
  return 0;
}
