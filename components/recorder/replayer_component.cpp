// ocp.recorder.Replayer: publishes the messages of an MCAP recording on their topics (or remapped
// ones), standing in for the components that wrote them (docs/recording.md).
//
// The file is opened when the component is constructed, so its topics and types are known to
// the loader like any component's outputs: a deployment that replaces the simulator with a
// replayer of the simulator's topics is checked before anything starts (a missing file, a topic
// of a type this program does not link, are configuration errors).
//
// Timing: a message with log time L is published at the first run of the task at or after run
// time t = L - shift, with align: log_time (the default: shift = time_shift_s, so a lockstep
// recording replays at the logical times it was made), or t = L - L_first + time_shift_s with
// align: first_message (the window's first message at run time time_shift_s; for recordings
// made in real time). Its header stamp becomes the publication time; seq and source id stay as
// recorded, so readers order samples from several recorded writers the same way. For the same
// timing as the original lockstep run, run the task at the tick rate (the default 100 Hz).
// In realtime mode the run time advances with the wall clock (times clock.speed).
#include <ocp/component.hpp>
#include <ocp/mcap.hpp>
#include <ocp/type_registry.hpp>

#include <fnmatch.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp::io {
namespace {

struct RemapRow {
  std::string from;
  std::string to;
  template <class V>
  void visit(V& v) {
    v("from", from, {.required = true});
    v("to", to, {.required = true});
  }
};

struct ReplayerParams {
  enum class Align { kLogTime, kFirstMessage };
  std::vector<std::string> topics{"*"};
  double start_s = 0.0;
  double end_s = std::numeric_limits<double>::infinity();
  double time_shift_s = 0.0;
  Align align = Align::kLogTime;
  std::vector<RemapRow> remap;

  template <class V>
  void visit(V& v) {
    v("topics", topics, {.description = "recorded topics to publish (globs)"});
    v("start_s", start_s, {.unit = "s", .min = 0.0, .description = "window: messages with log time >= this"});
    v("end_s", end_s, {.unit = "s", .description = "window: messages with log time <= this"});
    v("time_shift_s", time_shift_s, {.unit = "s"});
    v("align", align, {.choices = {"log_time", "first_message"}});
    v("remap", remap, {.description = "topic remapping: {from: /sim/sensors, to: /replay/sensors}"});
  }
};

/// The log time of the first message of `topics` in [start, end] (for align: first_message):
/// read from the earliest chunks that hold one of them until one is found; `start` when there
/// is none.
std::uint64_t first_message_time(const McapReader& reader, const std::vector<std::string>& topics,
                                 std::uint64_t start, std::uint64_t end) {
  std::vector<std::uint16_t> ids;
  for (const auto& [id, ch] : reader.channels())
    if (std::find(topics.begin(), topics.end(), ch.topic) != topics.end()) ids.push_back(id);
  std::vector<const McapChunkIndex*> chunks;
  for (const McapChunkIndex& c : reader.chunk_indexes()) {
    const bool holds = std::any_of(ids.begin(), ids.end(), [&](std::uint16_t id) { return c.message_index_offsets.count(id) > 0; });
    if (holds && c.message_end_time >= start && c.message_start_time <= end) chunks.push_back(&c);
  }
  std::sort(chunks.begin(), chunks.end(), [](const auto* x, const auto* y) { return x->message_start_time < y->message_start_time; });
  std::uint64_t first = UINT64_MAX;
  for (const McapChunkIndex* c : chunks) {
    if (c->message_start_time > first) break;
    const McapReadFilter f{topics, std::max(c->message_start_time, start), std::min(c->message_end_time, end)};
    reader.read(f, [&](const McapMessageView& m) { first = std::min(first, m.log_time_ns); });
  }
  return first == UINT64_MAX ? start : first;
}

class Replayer final : public Component {
 public:
  explicit Replayer(ComponentContext& ctx) : ctx_(ctx), published_(ctx.counter("published")) {
    file_ = ctx.path_param("file", {.description = "the MCAP recording; relative to the descriptor that names it"});
    const auto p = ctx.params<ReplayerParams>();
    const double start_s = p.start_s, end_s = p.end_s;
    shift_ns_ = static_cast<std::int64_t>(std::llround(1e9 * p.time_shift_s));
    align_first_ = p.align == ReplayerParams::Align::kFirstMessage;
    std::map<std::string, std::string> remap;
    for (const RemapRow& r : p.remap) remap[r.from] = r.to;
    window_start_ = static_cast<std::uint64_t>(std::llround(start_s * 1e9));
    window_end_ = std::isfinite(end_s) ? static_cast<std::uint64_t>(std::llround(end_s * 1e9)) : UINT64_MAX;
    ctx.dynamic_outputs("one per recorded topic of `file` that `topics` selects (remapped by `remap`), of its recorded type");
    ctx.periodic("replay", this, &Replayer::replay, {.default_rate_hz = 100.0,
        .description = "publishes the messages due by now; run it at the tick rate for the original timing"});
    if (file_.empty()) return;  // the loader reports the missing parameter
    try {
      reader_ = std::make_unique<McapReader>(file_);
    } catch (const std::exception& e) {
      ctx.config_error("file", "a readable MCAP file", e.what());
      return;
    }
    declare_outputs(ctx, p.topics, remap);
    first_log_ns_ = first_message_time(*reader_, topics_, window_start_, window_end_);
  }

  void start() override {
    ctx_.log().info("replaying {} topics of {} (log time {} .. {} s)", topics_.size(), file_,
                    static_cast<double>(window_start_) * 1e-9,
                    window_end_ == UINT64_MAX ? std::numeric_limits<double>::infinity() : static_cast<double>(window_end_) * 1e-9);
  }

 private:
  /// One serialized output per recorded topic `globs` select (remapped), of its recorded type.
  void declare_outputs(ComponentContext& ctx, const std::vector<std::string>& globs,
                       const std::map<std::string, std::string>& remap) {
    for (const auto& [id, ch] : reader_->channels()) {
      const bool wanted = std::any_of(globs.begin(), globs.end(), [&](const std::string& g) {
        return fnmatch(g.c_str(), ch.topic.c_str(), 0) == 0;
      });
      if (!wanted) continue;
      const auto s = reader_->schemas().find(ch.schema_id);
      const std::string type = s != reader_->schemas().end() ? s->second.name : std::string();
      if (ch.message_encoding != "cdr" || TypeRegistry::instance().find(type) == nullptr) {
        ctx.config_error("topics", "recorded topics of IDL types this program links (cdr)",
                         ch.topic + " of type '" + type + "' (" + ch.message_encoding + ")");
        continue;
      }
      const auto r = remap.find(ch.topic);
      const std::string topic = r != remap.end() ? r->second : ch.topic;
      outputs_.emplace(ch.topic, ctx.serialized_output(topic, type));
      topics_.push_back(ch.topic);
    }
    for (const auto& [from, to] : remap)
      if (outputs_.find(from) == outputs_.end())
        ctx.config_error("remap", "a recorded topic that `topics` selects", "'" + from + "'");
    if (topics_.empty()) ctx.config_error("topics", "at least one recorded topic", "none matched in " + file_);
  }

  void replay(const Tick& tick) {
    if (!reader_ || topics_.empty() || done_) return;
    if (!run_start_) run_start_ = tick.time_ns;
    const std::int64_t run_t = tick.time_ns - *run_start_;
    // Log times due by now: L - base <= run_t.
    const std::int64_t base = align_first_ ? static_cast<std::int64_t>(first_log_ns_) - shift_ns_ : shift_ns_;
    const std::int64_t due = run_t + base;
    if (due < 0) return;
    const std::uint64_t upto = std::min<std::uint64_t>(static_cast<std::uint64_t>(due), window_end_);
    const std::uint64_t from = next_ns_ > window_start_ ? next_ns_ : window_start_;
    if (upto < from) return;
    McapReadFilter f{topics_, from, upto};
    try {
      reader_->read(f, [&](const McapMessageView& m) {
        auto it = outputs_.find(m.channel->topic);
        if (it == outputs_.end()) return;
        if (it->second.publish(std::vector<std::uint8_t>(m.data, m.data + m.size))) published_.increment();
        else ctx_.report_anomaly("replayer: a message of " + m.channel->topic + " does not decode as its type");
      });
    } catch (const McapError& e) {
      // A recording that cannot be read to its end is lost data, not a degraded run: the
      // component fails (the run's exit status says so) after publishing what came before.
      done_ = true;
      throw std::runtime_error("replayer: the recording cannot be read past log time " +
                               std::to_string(static_cast<double>(from) * 1e-9) + " s (" +
                               std::to_string(published_.value()) + " messages replayed before): " + e.what());
    }
    next_ns_ = upto + 1;
    if (upto >= window_end_ || upto >= reader_->statistics().message_end_time) done_ = true;
  }

  ComponentContext ctx_;
  Counter published_;
  std::string file_;
  std::unique_ptr<McapReader> reader_;
  std::map<std::string, SerializedOutput> outputs_;  // by recorded topic
  std::vector<std::string> topics_;
  std::uint64_t window_start_ = 0, window_end_ = UINT64_MAX, first_log_ns_ = 0, next_ns_ = 0;
  std::int64_t shift_ns_ = 0;
  bool align_first_ = false;
  bool done_ = false;
  std::optional<TimeNs> run_start_;
};

}  // namespace
}  // namespace ocp::io

OCP_REGISTER_COMPONENT("ocp.recorder.Replayer", ocp::io::Replayer,
                       "publishes an MCAP recording's topics in logical (or scaled wall-clock) time");
