// The Foxglove server's cost per message: publish() of a CDR sample to one subscribed client
// on loopback (a Boost.Beast client reading on its own thread), timed until the client has
// received every frame: the component's hand-over, the I/O thread's framing and write, the
// kernel's loopback. Payloads of a VehicleState (about 140 bytes) and of 4 KiB; an iteration is
// a batch of 20 000 messages.
#include "components/foxglove/foxglove_server.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

void PublishToOneClient(benchmark::State& state) {
  const auto size = static_cast<std::size_t>(state.range(0));
  ocp::foxglove::Server server({"127.0.0.1", 0, "bench", 256u << 20}, {{1, "/t", "cdr", "T", "struct T { double x; };", "omgidl"}});
  asio::io_context ioc;
  websocket::stream<tcp::socket> ws(ioc);
  tcp::resolver resolver(ioc);
  asio::connect(ws.next_layer(), resolver.resolve("127.0.0.1", std::to_string(server.port())));
  ws.set_option(websocket::stream_base::decorator(
      [](websocket::request_type& req) { req.set(beast::http::field::sec_websocket_protocol, "foxglove.websocket.v1"); }));
  ws.handshake("127.0.0.1", "/");
  beast::flat_buffer b;
  ws.read(b);  // serverInfo
  b.clear();
  ws.read(b);  // advertise
  b.clear();
  ws.text(true);
  ws.write(asio::buffer(std::string(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})")));
  const std::vector<std::uint8_t> payload(size, 0x5a);
  while (server.counts().messages_sent == 0) {  // the subscription is in once a probe is sent
    server.publish(1, 0, payload.data(), payload.size());
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::atomic<std::uint64_t> received{0};
  std::atomic<bool> stop{false};
  std::thread reader([&] {
    beast::flat_buffer buf;
    while (!stop.load()) {
      beast::error_code ec;
      ws.read(buf, ec);
      if (ec) return;
      buf.clear();
      ++received;
    }
  });
  // Each iteration: 20 000 messages published, timed until the client has them all (or they
  // were dropped: a full queue refuses, it does not block).
  constexpr std::uint64_t kBatch = 20000;
  std::uint64_t published = 0;
  for (auto _ : state) {
    const std::uint64_t target = server.counts().messages_sent + kBatch;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::uint64_t i = 0; i < kBatch; ++i) server.publish(1, published + i, payload.data(), payload.size());
    while (server.counts().messages_sent + server.counts().dropped < target) std::this_thread::yield();
    while (received.load() < server.counts().messages_sent) std::this_thread::yield();
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    published += kBatch;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(published));
  state.SetBytesProcessed(static_cast<std::int64_t>(published * size));
  state.counters["dropped"] = static_cast<double>(server.counts().dropped);
  stop = true;
  beast::error_code ignored;
  ws.next_layer().shutdown(tcp::socket::shutdown_both, ignored);
  reader.join();
}

BENCHMARK(PublishToOneClient)->Arg(140)->Arg(4096)->Iterations(5)->UseManualTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
