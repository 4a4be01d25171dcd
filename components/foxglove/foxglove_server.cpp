// The Foxglove WebSocket server (foxglove_server.hpp).
#include "foxglove_server.hpp"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <deque>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <stdexcept>
#include <thread>

namespace ocp::foxglove {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {
constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr std::uint8_t kOpMessageData = 0x01;
}  // namespace

struct Server::Impl {
  ServerOptions options;
  std::vector<Channel> channels;
  std::set<std::uint32_t> channel_ids;
  std::string server_info, advertise;
  asio::io_context ioc;
  tcp::acceptor acceptor{ioc};
  std::thread thread;
  std::atomic<std::uint64_t> clients{0}, connections{0}, sent{0}, dropped{0}, bad{0};

  struct Session;
  std::set<std::shared_ptr<Session>> sessions;  // the I/O thread's only

  struct Session : std::enable_shared_from_this<Session> {
    Impl* server;
    websocket::stream<beast::tcp_stream> ws;
    beast::flat_buffer buffer;
    std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id
    struct Frame {
      bool binary;
      std::string data;
    };
    std::deque<Frame> queue;
    std::size_t queued_bytes = 0;
    bool writing = false;
    bool open = false;

    Session(Impl* s, tcp::socket socket) : server(s), ws(std::move(socket)) {}

    void start() {
      ws.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
        res.set(beast::http::field::sec_websocket_protocol, kSubprotocol);
        res.set(beast::http::field::server, "ocp foxglove");
      }));
      ws.async_accept([self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
    }

    void on_accept(beast::error_code ec) {
      if (ec) return;
      open = true;
      server->sessions.insert(shared_from_this());
      ++server->clients;
      ++server->connections;
      send(false, server->server_info);
      send(false, server->advertise);
      read();
    }

    void read() {
      ws.async_read(buffer, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
    }

    void on_read(beast::error_code ec) {
      if (ec) {
        close();
        return;
      }
      if (ws.got_text()) handle(beast::buffers_to_string(buffer.data()));
      else ++server->bad;
      buffer.consume(buffer.size());
      read();
    }

    /// subscribe: {"op":"subscribe","subscriptions":[{"id":N,"channelId":C}]};
    /// unsubscribe: {"op":"unsubscribe","subscriptionIds":[N]}. Anything else is counted.
    void handle(const std::string& text) {
      const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
      if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
        ++server->bad;
        return;
      }
      const std::string op = j["op"];
      if (op == "subscribe" && j.contains("subscriptions") && j["subscriptions"].is_array()) {
        for (const auto& s : j["subscriptions"]) {
          if (!s.is_object() || !s.contains("id") || !s.contains("channelId") || !s["id"].is_number_unsigned() ||
              !s["channelId"].is_number_unsigned() || !server->channel_ids.count(s["channelId"].get<std::uint32_t>())) {
            ++server->bad;
            continue;
          }
          subscriptions[s["id"].get<std::uint32_t>()] = s["channelId"].get<std::uint32_t>();
        }
      } else if (op == "unsubscribe" && j.contains("subscriptionIds") && j["subscriptionIds"].is_array()) {
        for (const auto& id : j["subscriptionIds"])
          if (id.is_number_unsigned()) subscriptions.erase(id.get<std::uint32_t>());
      } else {
        ++server->bad;
      }
    }

    void send(bool binary, std::string data) {
      queued_bytes += data.size();
      queue.push_back({binary, std::move(data)});
      if (!writing) write();
    }

    void write() {
      if (queue.empty() || !open) {
        writing = false;
        return;
      }
      writing = true;
      ws.text(!queue.front().binary);
      ws.binary(queue.front().binary);
      ws.async_write(asio::buffer(queue.front().data), [self = shared_from_this()](beast::error_code ec, std::size_t) {
        self->queued_bytes -= self->queue.front().data.size();
        self->queue.pop_front();
        if (ec) {
          self->close();
          return;
        }
        self->write();
      });
    }

    void deliver(std::uint32_t channel, std::uint64_t log_time, const std::shared_ptr<const std::string>& payload) {
      for (const auto& [sub, ch] : subscriptions) {
        if (ch != channel) continue;
        if (queued_bytes + payload->size() + 13 > server->options.max_queued_bytes) {
          ++server->dropped;
          continue;
        }
        std::string f(13 + payload->size(), '\0');
        f[0] = static_cast<char>(kOpMessageData);
        for (int i = 0; i < 4; ++i) f[static_cast<std::size_t>(1 + i)] = static_cast<char>((sub >> (8 * i)) & 0xff);
        for (int i = 0; i < 8; ++i) f[static_cast<std::size_t>(5 + i)] = static_cast<char>((log_time >> (8 * i)) & 0xff);
        std::copy(payload->begin(), payload->end(), f.begin() + 13);
        ++server->sent;
        send(true, std::move(f));
      }
    }

    void close() {
      if (!open) return;
      open = false;
      --server->clients;
      beast::error_code ignored;
      beast::get_lowest_layer(ws).socket().close(ignored);
      server->sessions.erase(shared_from_this());
    }
  };

  void accept() {
    acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
      if (ec) return;  // closed: the server is stopping
      std::make_shared<Session>(this, std::move(socket))->start();
      accept();
    });
  }
};

Server::Server(ServerOptions options, std::vector<Channel> channels) : impl_(std::make_shared<Impl>()) {
  Impl& s = *impl_;
  s.options = std::move(options);
  s.channels = std::move(channels);
  nlohmann::json adv = {{"op", "advertise"}, {"channels", nlohmann::json::array()}};
  for (const Channel& c : s.channels) {
    s.channel_ids.insert(c.id);
    adv["channels"].push_back({{"id", c.id}, {"topic", c.topic}, {"encoding", c.encoding}, {"schemaName", c.schema_name},
                               {"schema", c.schema}, {"schemaEncoding", c.schema_encoding}});
  }
  s.advertise = adv.dump();
  std::random_device rd;
  s.server_info = nlohmann::json{{"op", "serverInfo"}, {"name", s.options.name}, {"capabilities", nlohmann::json::array()},
                                 {"supportedEncodings", nlohmann::json::array()}, {"metadata", nlohmann::json::object()},
                                 {"sessionId", std::to_string(rd())}}
                      .dump();
  beast::error_code ec;
  const auto address = asio::ip::make_address_v4(s.options.address, ec);
  if (ec) throw std::runtime_error("foxglove: '" + s.options.address + "' is not an IPv4 address");
  const tcp::endpoint at(address, s.options.port);
  s.acceptor.open(at.protocol(), ec);
  if (!ec) s.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(at, ec);
  if (!ec) s.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec)
    throw std::runtime_error("foxglove: cannot listen on " + s.options.address + ":" + std::to_string(s.options.port) + ": " +
                             ec.message());
  s.accept();
  s.thread = std::thread([impl = impl_.get()] { impl->ioc.run(); });
}

Server::~Server() {
  asio::post(impl_->ioc, [impl = impl_.get()] {
    beast::error_code ignored;
    impl->acceptor.close(ignored);
    for (auto session : std::set<std::shared_ptr<Impl::Session>>(impl->sessions)) session->close();
    impl->ioc.stop();
  });
  impl_->thread.join();
}

std::uint16_t Server::port() const { return impl_->acceptor.local_endpoint().port(); }

void Server::publish(std::uint32_t channel_id, std::uint64_t log_time_ns, const std::uint8_t* data, std::size_t size) {
  if (impl_->clients.load() == 0) return;  // nobody to send to: no copy, no hand-over
  auto payload = std::make_shared<const std::string>(reinterpret_cast<const char*>(data), size);
  asio::post(impl_->ioc, [impl = impl_.get(), channel_id, log_time_ns, payload] {
    for (const auto& session : impl->sessions) session->deliver(channel_id, log_time_ns, payload);
  });
}

ServerCounts Server::counts() const {
  return {impl_->clients.load(), impl_->connections.load(), impl_->sent.load(), impl_->dropped.load(), impl_->bad.load()};
}

}  // namespace ocp::foxglove
