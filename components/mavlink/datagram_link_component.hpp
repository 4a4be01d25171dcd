// The MAVLink components' link, adapter side: datagrams over UDP (udp.hpp; real time, a real
// autopilot) or over a pair of topics of msg::Datagram (`transport: topic`). Over topics a
// datagram written at tick k is read by the peer at tick k + 1 (the framework's one-tick rule),
// so a lockstep run of the link is deterministic and the same in any process placement; the
// link's bytes are then also recorded and replayed like any topic.
#pragma once

#include "udp.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/link_traits.hpp>

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp::mavlink {

class DatagramLink {
 public:
  /// Reads `transport` and `udp.*` (defaults `udp_defaults`) and declares the ports `rx` and
  /// `tx`, required with `transport: topic`.
  DatagramLink(ComponentContext& ctx, UdpParams udp_defaults)
      : topic_(ctx.param<std::string>("transport", {.default_value = std::string("udp"), .description = "udp: datagrams over UDP (udp.*); topic: over the ports rx and tx (deterministic in lockstep)", .choices = {"udp", "topic"}}) == "topic"),
        rx_(ctx.input<msg::Datagram>("rx", {.policy = InputPolicy::kQueue, .depth = 256, .required = topic_, .description = "transport: topic: the peer's datagrams"})),
        tx_(ctx.output<msg::Datagram>("tx", {.required = topic_, .description = "transport: topic: this side's datagrams"})) {
    ctx.params("udp", udp_defaults);
    if (!topic_) {
      try {  // checked here; bound at the first cycle (`ocp validate` binds nothing)
        udp_defaults.check();
      } catch (const std::invalid_argument& e) {
        ctx.config_error("udp", "IPv4 addresses and ports", e.what());
      }
      udp_.emplace(udp_defaults);
    }
  }

  /// Every datagram that arrived; nullopt when there is no link (UDP could not be bound: the
  /// reason in `fresh_error` once).
  std::optional<std::vector<std::vector<std::uint8_t>>> receive(std::string* fresh_error) {
    if (topic_) {
      std::vector<std::vector<std::uint8_t>> out;
      for (const msg::Datagram& d : rx_.take()) out.emplace_back(d.bytes().begin(), d.bytes().end());
      return out;
    }
    UdpEndpoint* udp = udp_->open(fresh_error);
    if (udp == nullptr) return std::nullopt;
    return udp->receive();
  }

  /// One datagram (after receive() found a link).
  void send(std::span<const std::uint8_t> bytes) {
    if (topic_) {
      msg::Datagram d;
      d.bytes().assign(bytes.begin(), bytes.end());
      tx_.publish(d);
      return;
    }
    std::string ignored;
    if (UdpEndpoint* udp = udp_->open(&ignored)) udp->send(bytes);
  }

 private:
  bool topic_;
  Input<msg::Datagram> rx_;
  Output<msg::Datagram> tx_;
  std::optional<LazyUdp> udp_;
};

}  // namespace ocp::mavlink
