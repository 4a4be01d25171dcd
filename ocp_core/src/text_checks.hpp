// Linear-time checks of the descriptor's names, topics and addresses, written out instead of
// std::regex: libstdc++'s matcher recurses once per character, and a name of 30k characters
// overflows the stack.
#pragma once

#include <string>

namespace ocp::detail {

inline constexpr std::size_t kMaxNameLength = 128;
inline constexpr std::size_t kMaxTopicLength = 255;

/// [a-z][a-z0-9_]*, at most kMaxNameLength characters.
inline bool is_lower_snake(const std::string& s) {
  if (s.empty() || s.size() > kMaxNameLength || s[0] < 'a' || s[0] > 'z') return false;
  for (const char c : s)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

/// (/[A-Za-z0-9_]+)+, at most kMaxTopicLength characters.
inline bool is_topic_name(const std::string& s) {
  if (s.size() < 2 || s.size() > kMaxTopicLength || s[0] != '/' || s.back() == '/') return false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '/') {
      if (i + 1 < s.size() && s[i + 1] == '/') return false;
      continue;
    }
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')) return false;
  }
  return true;
}

/// A dotted-quad IPv4 address, each part 0-255 without leading zeros, and with allow_port an
/// optional :port of 1-65535.
inline bool is_ipv4(const std::string& s, bool allow_port) {
  std::size_t i = 0;
  auto number = [&](long max, long min) {
    const std::size_t start = i;
    long v = 0;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9' && i - start < 6) v = v * 10 + (s[i++] - '0');
    const std::size_t digits = i - start;
    if (digits == 0 || (digits > 1 && s[start] == '0')) return false;
    return v >= min && v <= max;
  };
  for (int part = 0; part < 4; ++part) {
    if (part > 0) {
      if (i >= s.size() || s[i] != '.') return false;
      ++i;
    }
    if (!number(255, 0)) return false;
  }
  if (i == s.size()) return true;
  if (!allow_port || s[i] != ':') return false;
  ++i;
  return number(65535, 1) && i == s.size();
}

}  // namespace ocp::detail
