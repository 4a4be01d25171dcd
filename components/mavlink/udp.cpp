// The UDP endpoint (udp.hpp).
#include "udp.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace ocp::mavlink {

namespace {

sockaddr_in address_of(const std::string& address, int port, const char* what) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  if (port < 0 || port > 65535) throw std::invalid_argument(std::string(what) + " port " + std::to_string(port) + ": expected 0 to 65535");
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1)
    throw std::invalid_argument(std::string(what) + " address '" + address + "': expected a dotted-quad IPv4 address");
  return a;
}

}  // namespace

void UdpEndpoint::check(const std::string& address, int port, const char* what) { (void)address_of(address, port, what); }

UdpEndpoint::UdpEndpoint(const std::string& bind_address, int bind_port, const std::string& remote_address, int remote_port) {
  const sockaddr_in local = address_of(bind_address, bind_port, "bind");
  const sockaddr_in remote = address_of(remote_address, remote_port, "remote");
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("udp: socket: ") + std::strerror(errno));
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    const int e = errno;
    ::close(fd_);
    throw std::runtime_error("udp: cannot bind " + bind_address + ":" + std::to_string(bind_port) + ": " + std::strerror(e));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len) == 0) bound_port_ = ntohs(bound.sin_port);
  remote_.resize(sizeof remote);
  std::memcpy(remote_.data(), &remote, sizeof remote);
}

UdpEndpoint::~UdpEndpoint() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpEndpoint::send(std::span<const std::uint8_t> datagram) {
  const ssize_t n = ::sendto(fd_, datagram.data(), datagram.size(), 0, reinterpret_cast<const sockaddr*>(remote_.data()),
                             static_cast<socklen_t>(remote_.size()));
  return n == static_cast<ssize_t>(datagram.size());
}

std::vector<std::vector<std::uint8_t>> UdpEndpoint::receive(int max) {
  std::vector<std::vector<std::uint8_t>> out;
  std::uint8_t buf[65536];
  for (int i = 0; i < max; ++i) {
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n < 0) break;  // EAGAIN: nothing more now (or an ICMP error from a peer not listening yet)
    out.emplace_back(buf, buf + n);
  }
  return out;
}

void UdpParams::check() const {
  UdpEndpoint::check(bind_address, bind_port, "bind");
  UdpEndpoint::check(remote_address, remote_port, "remote");
}

UdpEndpoint* LazyUdp::open(std::string* fresh_error) {
  if (!udp_ && !failed_) {
    try {
      udp_ = std::make_unique<UdpEndpoint>(p_.bind_address, p_.bind_port, p_.remote_address, p_.remote_port);
    } catch (const std::exception& e) {
      failed_ = true;
      if (fresh_error != nullptr) *fresh_error = e.what();
    }
  }
  return udp_.get();
}

}  // namespace ocp::mavlink
