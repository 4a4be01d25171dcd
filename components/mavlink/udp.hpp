// A UDP endpoint for the MAVLink link (POSIX sockets, middleware-free): bound to a local
// address and port, sending to one remote address and port, receiving without blocking.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace ocp::mavlink {

class UdpEndpoint {
 public:
  /// Throws std::runtime_error naming the address when a socket cannot be made or bound, and
  /// std::invalid_argument for an address that is not dotted-quad IPv4.
  UdpEndpoint(const std::string& bind_address, int bind_port, const std::string& remote_address, int remote_port);
  ~UdpEndpoint();
  /// Throws std::invalid_argument as the constructor would for this address and port, binding
  /// nothing (a descriptor check).
  static void check(const std::string& address, int port, const char* what);
  UdpEndpoint(const UdpEndpoint&) = delete;
  UdpEndpoint& operator=(const UdpEndpoint&) = delete;

  /// One datagram; false when the system refused it (the link's loss shows in the peer's silence).
  bool send(std::span<const std::uint8_t> datagram);
  /// Every datagram waiting now (at most `max`), without blocking.
  std::vector<std::vector<std::uint8_t>> receive(int max = 256);
  int bound_port() const { return bound_port_; }

 private:
  int fd_ = -1;
  int bound_port_ = 0;
  std::vector<std::uint8_t> remote_;  // sockaddr_in bytes
};

}  // namespace ocp::mavlink
