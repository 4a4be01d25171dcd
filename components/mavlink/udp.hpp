// A UDP endpoint for the MAVLink link (POSIX sockets, middleware-free): bound to a local
// address and port, sending to one remote address and port, receiving without blocking.
#pragma once

#include <cstdint>
#include <memory>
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

/// The endpoint's parameters (`udp.*` of the components; the defaults are the caller's).
struct UdpParams {
  std::string bind_address = "127.0.0.1";
  int bind_port = 0;
  std::string remote_address = "127.0.0.1";
  int remote_port = 1;
  template <class V>
  void visit(V& v) {
    v("bind_address", bind_address, {.description = "the local IPv4 address the link listens on (loopback by default)"});
    v("bind_port", bind_port, {.min = 0.0, .max = 65535.0, .description = "0: any free port"});
    v("remote_address", remote_address, {.description = "the peer's IPv4 address"});
    v("remote_port", remote_port, {.min = 1.0, .max = 65535.0});
  }
  /// Throws std::invalid_argument for an address or port the endpoint would refuse (binds nothing).
  void check() const;
};

/// An endpoint opened at first use, so that a descriptor check binds nothing: open() binds once;
/// a failure is kept and not retried.
class LazyUdp {
 public:
  explicit LazyUdp(UdpParams p) : p_(std::move(p)) {}
  /// The endpoint, or nullptr when it could not be bound; the reason goes to `fresh_error` once.
  UdpEndpoint* open(std::string* fresh_error);

 private:
  UdpParams p_;
  std::unique_ptr<UdpEndpoint> udp_;
  bool failed_ = false;
};

}  // namespace ocp::mavlink
