// A Foxglove WebSocket server (the "foxglove.websocket.v1" subprotocol, as Foxglove Studio and
// the @foxglove/ws-protocol client speak it): it advertises a fixed set of channels (topic,
// encoding, schema name, schema text and its encoding) to every client that connects, takes
// `subscribe` / `unsubscribe` requests, and sends each published message to the clients
// subscribed to its channel as a binary MessageData frame (opcode 0x01, subscription id u32 LE,
// log time u64 LE ns, payload). Middleware-free: Boost.Beast on Boost.Asio, nlohmann::json for
// the JSON control messages; one I/O thread of its own. The component ocp.io.Foxglove
// (foxglove_component.cpp) serves a deployment's topics with it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace ocp::foxglove {

struct Channel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding = "cdr";
  std::string schema_name;
  std::string schema;
  std::string schema_encoding = "omgidl";
};

struct ServerOptions {
  std::string address = "127.0.0.1";   // IPv4 to listen on (loopback by default)
  std::uint16_t port = 8765;           // 0: any free port (port() says which)
  std::string name = "ocp";            // serverInfo.name
  std::size_t max_queued_bytes = 16u << 20;  // per client; beyond it messages are dropped, counted
};

struct ServerCounts {
  std::uint64_t clients = 0;        // connected now
  std::uint64_t connections = 0;    // accepted so far
  std::uint64_t messages_sent = 0;  // MessageData frames queued to clients
  std::uint64_t dropped = 0;        // frames a slow client's full queue refused
  std::uint64_t bad_requests = 0;   // client messages that were not valid requests
};

class Server {
 public:
  /// Listens at once. Throws std::runtime_error when it cannot (a bad address, a port in use).
  Server(ServerOptions options, std::vector<Channel> channels);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::uint16_t port() const;
  /// Sends the message to every client subscribed to the channel; safe from any thread. The
  /// bytes are copied.
  void publish(std::uint32_t channel_id, std::uint64_t log_time_ns, const std::uint8_t* data, std::size_t size);
  ServerCounts counts() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace ocp::foxglove
