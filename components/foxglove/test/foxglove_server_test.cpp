// The Foxglove WebSocket server against a client written here with Boost.Beast: the handshake
// with the protocol's subprotocol, serverInfo and advertise on connect, subscribe / unsubscribe,
// MessageData frames byte for byte, bad requests counted, a client that does not read has its
// excess dropped, not queued without bound. The test with an independent client
// (@foxglove/ws-protocol) is tests/foxglove_test.cpp.
#include "components/foxglove/foxglove_server.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

namespace ocp::foxglove {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

struct Client {
  asio::io_context ioc;
  websocket::stream<tcp::socket> ws{ioc};
  std::string subprotocol;
  explicit Client(std::uint16_t port) {
    tcp::resolver resolver(ioc);
    asio::connect(ws.next_layer(), resolver.resolve("127.0.0.1", std::to_string(port)));
    ws.set_option(websocket::stream_base::decorator([](websocket::request_type& req) {
      req.set(beast::http::field::sec_websocket_protocol, "foxglove.websocket.v1");
    }));
    websocket::response_type res;
    ws.handshake(res, "127.0.0.1", "/");
    subprotocol = std::string(res[beast::http::field::sec_websocket_protocol]);
  }
  std::pair<bool, std::string> read() {
    beast::flat_buffer b;
    ws.read(b);
    return {ws.got_binary(), beast::buffers_to_string(b.data())};
  }
  void send(const nlohmann::json& j) {
    ws.text(true);
    ws.write(asio::buffer(j.dump()));
  }
};

std::vector<Channel> two_channels() {
  return {{1, "/sim/state", "cdr", "ocp::msg::VehicleState", "module ocp { module msg { struct VehicleState { double x_m; }; }; };", "omgidl"},
          {2, "/target/truth", "cdr", "ocp::msg::TargetState", "module ocp { module msg { struct TargetState { double a; }; }; };", "omgidl"}};
}

bool wait_for(const std::function<bool()>& f) {
  for (int i = 0; i < 400; ++i) {
    if (f()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

TEST(FoxgloveServer, AdvertisesSubscribesAndSendsMessageDataFrames) {
  Server server({"127.0.0.1", 0, "test"}, two_channels());
  ASSERT_NE(server.port(), 0);
  Client c(server.port());
  EXPECT_EQ(c.subprotocol, "foxglove.websocket.v1");
  const auto info = nlohmann::json::parse(c.read().second);
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "test");
  const auto adv = nlohmann::json::parse(c.read().second);
  ASSERT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"].size(), 2u);
  EXPECT_EQ(adv["channels"][0]["topic"], "/sim/state");
  EXPECT_EQ(adv["channels"][0]["encoding"], "cdr");
  EXPECT_EQ(adv["channels"][0]["schemaName"], "ocp::msg::VehicleState");
  EXPECT_EQ(adv["channels"][0]["schemaEncoding"], "omgidl");
  EXPECT_NE(adv["channels"][0]["schema"].get<std::string>().find("struct VehicleState"), std::string::npos);
  ASSERT_TRUE(wait_for([&] { return server.counts().clients == 1; }));

  c.send({{"op", "subscribe"}, {"subscriptions", {{{"id", 7}, {"channelId", 2}}, {{"id", 9}, {"channelId", 1}}}}});
  ASSERT_TRUE(wait_for([&] {
    server.publish(1, 0, nullptr, 0);  // probing until the subscription is in: frames counted
    return server.counts().messages_sent > 0;
  }));
  // Drain the probes, then one message per channel, in order.
  const std::uint8_t payload[] = {0x00, 0x01, 0x00, 0x00, 0xde, 0xad};
  server.publish(2, 0x0102030405060708ULL, payload, sizeof payload);
  for (;;) {
    const auto [binary, f] = c.read();
    ASSERT_TRUE(binary);
    ASSERT_GE(f.size(), 13u);
    ASSERT_EQ(static_cast<std::uint8_t>(f[0]), 0x01);
    const std::uint32_t sub = static_cast<std::uint8_t>(f[1]) | static_cast<std::uint8_t>(f[2]) << 8;
    if (sub == 9) continue;  // a probe
    EXPECT_EQ(sub, 7u);
    EXPECT_EQ(f.substr(1, 4), std::string("\x07\x00\x00\x00", 4));
    EXPECT_EQ(f.substr(5, 8), std::string("\x08\x07\x06\x05\x04\x03\x02\x01", 8));
    EXPECT_EQ(f.substr(13), std::string(reinterpret_cast<const char*>(payload), sizeof payload));
    break;
  }
  // Unsubscribed from channel 2: its next message does not come, channel 1's does.
  c.send({{"op", "unsubscribe"}, {"subscriptionIds", {7}}});
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  server.publish(2, 1, payload, sizeof payload);
  server.publish(1, 2, payload, 2);
  const auto [binary, f] = c.read();
  ASSERT_TRUE(binary);
  EXPECT_EQ(static_cast<std::uint8_t>(f[1]), 9u);
  EXPECT_EQ(f.size(), 15u);
  // Bad requests: not JSON, an unknown op, a subscription to a channel that does not exist.
  c.ws.text(true);
  c.ws.write(asio::buffer(std::string("{nope")));
  c.send({{"op", "fly"}});
  c.send({{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", 99}}}}});
  EXPECT_TRUE(wait_for([&] { return server.counts().bad_requests == 3; })) << server.counts().bad_requests;
}

TEST(FoxgloveServer, AClientThatDoesNotReadHasItsExcessDroppedAndCounted) {
  Server server({"127.0.0.1", 0, "test", 1u << 20}, two_channels());
  Client c(server.port());
  c.read();
  c.read();
  c.send({{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", 1}}}}});
  const std::string big(64 * 1024, 'x');
  ASSERT_TRUE(wait_for([&] {
    server.publish(1, 0, reinterpret_cast<const std::uint8_t*>(big.data()), big.size());
    return server.counts().messages_sent > 0;
  }));
  for (int i = 0; i < 2000; ++i) server.publish(1, 0, reinterpret_cast<const std::uint8_t*>(big.data()), big.size());
  EXPECT_TRUE(wait_for([&] { return server.counts().dropped > 0; }));
  EXPECT_LT(server.counts().messages_sent, 2000u);
}

TEST(FoxgloveServer, ABadAddressOrAPortInUseIsAClearError) {
  EXPECT_THROW(Server({"localhost:1", 0, "x"}, {}), std::runtime_error);
  Server first({"127.0.0.1", 0, "x"}, {});
  try {
    Server second({"127.0.0.1", first.port(), "x"}, {});
    FAIL() << "two servers on one port";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot listen on 127.0.0.1:" + std::to_string(first.port())), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ocp::foxglove
