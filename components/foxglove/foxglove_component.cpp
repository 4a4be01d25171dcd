// ocp.io.Foxglove: a live view of a running deployment in Foxglove (Studio, or any client of
// the Foxglove WebSocket protocol): every topic matching `topics` is advertised with its OMG
// IDL schema and CDR encoding, as the MCAP recordings carry them, and its samples are sent to
// the clients subscribed to it. The server (foxglove_server.hpp) listens on loopback by
// default. README.md has ports, parameters and health.
#include "foxglove_server.hpp"

#include <ocp/component.hpp>
#include <ocp/type_registry.hpp>

#include <exception>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ocp::foxglove {

struct FoxgloveParams {
  std::string address = "127.0.0.1";
  double port = 8765;
  std::vector<std::string> topics = {"*"};
  std::vector<std::string> exclude;

  template <class V>
  void visit(V& v) {
    v("address", address, {.description = "IPv4 address to listen on (loopback by default; 0.0.0.0: every interface)"});
    v("port", port, {.min = 0.0, .max = 65535.0, .description = "TCP port of the WebSocket server (0: any free port, logged)"});
    v("topics", topics, {.description = "topic globs to serve (fnmatch; '*' matches every topic)"});
    v("exclude", exclude, {.description = "topic globs left out"});
  }
};

class FoxgloveComponent final : public Component {
 public:
  explicit FoxgloveComponent(ComponentContext& ctx)
      : ctx_(ctx),
        params_(ctx.params<FoxgloveParams>()),
        in_(ctx.serialized_inputs(params_.topics, {.exclude = params_.exclude})),
        clients_(ctx.counter("clients")),
        sent_(ctx.counter("messages_sent")),
        dropped_(ctx.counter("dropped")),
        bad_(ctx.counter("bad_requests")) {
    if (params_.port != static_cast<double>(static_cast<std::uint16_t>(params_.port)))
      ctx.config_error("port", "a whole number from 0 to 65535", std::to_string(params_.port));
    ctx.periodic("serve", this, &FoxgloveComponent::serve,
                 {.default_rate_hz = 50.0, .description = "sends what arrived since the last run to the subscribed clients"});
  }

  void start() override {
    std::vector<Channel> channels;
    std::uint32_t id = 1;
    for (const std::string& topic : in_.topics()) {
      const std::string type = in_.type_of(topic);
      const TypeInfo* ti = TypeRegistry::instance().find(type);
      channels.push_back({id, topic, "cdr", type, ti != nullptr ? ti->idl_text : std::string(), "omgidl"});
      ids_[topic] = id++;
    }
    try {
      server_.emplace(ServerOptions{params_.address, static_cast<std::uint16_t>(params_.port), "ocp " + ctx_.deployment_name()},
                      std::move(channels));
      ctx_.log().info("foxglove: ws://{}:{} serves {} topics", params_.address, server_->port(), ids_.size());
    } catch (const std::exception& e) {
      ctx_.report_anomaly(e.what());
    }
  }

  void stop() override { server_.reset(); }

 private:
  void serve(const Tick&) {
    const std::vector<SerializedSample> samples = in_.take();
    if (!server_) return;
    for (const SerializedSample& s : samples) {
      const auto it = ids_.find(s.topic);
      if (it == ids_.end()) continue;
      server_->publish(it->second, static_cast<std::uint64_t>(s.stamp_ns < 0 ? 0 : s.stamp_ns), s.cdr.data(), s.cdr.size());
    }
    const ServerCounts c = server_->counts();
    clients_.set(static_cast<std::int64_t>(c.clients));
    sent_.set(static_cast<std::int64_t>(c.messages_sent));
    dropped_.set(static_cast<std::int64_t>(c.dropped));
    bad_.set(static_cast<std::int64_t>(c.bad_requests));
  }

  ComponentContext ctx_;
  FoxgloveParams params_;
  SerializedInputs in_;
  Counter clients_, sent_, dropped_, bad_;
  std::map<std::string, std::uint32_t> ids_;
  std::optional<Server> server_;
};

}  // namespace ocp::foxglove

OCP_REGISTER_COMPONENT("ocp.io.Foxglove", ocp::foxglove::FoxgloveComponent,
                       "a live view in Foxglove: serves topics (globs) over the Foxglove WebSocket protocol with "
                       "their OMG IDL schemas and CDR encoding, on loopback by default");
