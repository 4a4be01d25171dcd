// ocp.recorder.Recorder: records topics of a deployment into an MCAP file (docs/recording.md).
//
// Inputs: every topic matching the `topics` globs (serialized_port.hpp), whatever its type and
// whichever process writes it. Each sample is written with log time = publish time = its
// header stamp (logical time in lockstep runs), schema encoding omgidl with the type's
// self-contained IDL text, message encoding cdr with the bytes as on the wire. The first
// records after the header are a Metadata record "ocp.deployment" (name, seed, framework
// version, the descriptor as run) and the descriptor as an attachment.
#include <ocp/component.hpp>
#include <ocp/mcap.hpp>
#include <ocp/type_registry.hpp>

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ocp::io {
namespace {

struct RecorderParams {
  std::vector<std::string> topics{"*"};
  std::vector<std::string> exclude;
  std::string file;
  McapCompression compression = McapCompression::kNone;
  std::int64_t zstd_level = 1;
  std::int64_t chunk_size_kib = 256;
  double chunk_span_s = 1.0;
  McapSync sync = McapSync::kNone;
  double flush_period_s = 1.0;

  template <class V>
  void visit(V& v) {
    v("topics", topics, {.description = "topic globs (fnmatch; '*' matches every topic)"});
    v("exclude", exclude, {.description = "topic globs left out (e.g. /ocp/health, whose timings differ from run to run)"});
    v("file", file, {.description = "the MCAP file; relative paths are under the run's --out directory (or the working directory); "
                                    "\"\": <out>/<instance>.mcap"});
    v("compression", compression, {.choices = {"none", "zstd"}});
    v("zstd_level", zstd_level, {.min = 1.0, .max = 19.0});
    v("chunk_size_kib", chunk_size_kib, {.unit = "KiB", .min = 1.0, .max = 65536.0,
                                         .description = "a chunk closes at this uncompressed size: at most this much is lost if the recorder is killed"});
    v("chunk_span_s", chunk_span_s, {.unit = "s", .min = 0.0, .description = "... or when it would span more log time than this (0: no bound)"});
    v("sync", sync, {.description = "chunk: fdatasync after every chunk (survives power loss, not only a killed process)",
                     .choices = {"none", "chunk"}});
    v("flush_period_s", flush_period_s, {.unit = "s", .min = 0.0,
                                         .description = "closes the open chunk at least this often (run time: logical in lockstep, wall clock in real time); 0: only by size and span"});
  }
};

class Recorder final : public Component {
 public:
  explicit Recorder(ComponentContext& ctx)
      : ctx_(ctx),
        params_(ctx.params<RecorderParams>()),
        in_(ctx.serialized_inputs(params_.topics, {.exclude = params_.exclude})),
        messages_(ctx.counter("messages")),
        bytes_(ctx.counter("bytes")),
        chunks_(ctx.counter("chunks")),
        dropped_(ctx.counter("dropped")) {
    file_ = params_.file;
    options_.compression = params_.compression;
    options_.zstd_level = static_cast<int>(params_.zstd_level);
    options_.chunk_size_bytes = static_cast<std::size_t>(1024 * params_.chunk_size_kib);
    options_.chunk_span_ns = static_cast<std::uint64_t>(params_.chunk_span_s * 1e9);
    options_.sync = params_.sync;
    flush_period_ns_ = static_cast<TimeNs>(1e9 * params_.flush_period_s);
    // The file's directory must exist (the run's --out directory itself is made by the launcher):
    // found here, before anything starts, not as a warning and a run without its recording.
    const std::filesystem::path target = resolved_path();
    const std::filesystem::path dir = target.parent_path();
    std::error_code ec;
    if (!dir.empty() && dir != std::filesystem::path(ctx.output_dir()) && !std::filesystem::is_directory(dir, ec))
      ctx.config_error("file", "a file in an existing directory", "'" + target.string() + "' (no directory '" + dir.string() + "')");
    options_.profile = "ocp";
    options_.library = std::string("ocp ") + ComponentContext::framework_version();
    ctx.periodic("record", this, &Recorder::record,
                 {.default_rate_hz = 10.0, .description = "writes what arrived since the last run"});
  }

  /// Where the recording goes: relative paths under the run's --out directory.
  std::filesystem::path resolved_path() const {
    std::filesystem::path path = file_.empty() ? ctx_.name() + ".mcap" : file_;
    if (path.is_relative() && !ctx_.output_dir().empty()) path = std::filesystem::path(ctx_.output_dir()) / path;
    return path;
  }

  static std::string fmt_globs(const std::vector<std::string>& globs) {
    std::string out = "[";
    for (std::size_t i = 0; i < globs.size(); ++i) out += (i ? ", " : "") + globs[i];
    return out + "]";
  }

  void start() override {
    const std::string path = resolved_path().string();
    try {
      writer_.emplace(path, options_);
      std::map<std::string, std::string> meta{
          {"deployment", ctx_.deployment_name()},
          {"seed", std::to_string(ctx_.deployment_seed())},
          {"framework_version", ComponentContext::framework_version()},
          {"recorder", ctx_.name()},
          {"descriptor", ctx_.deployment_yaml()},
      };
      writer_->add_metadata("ocp.deployment", meta);
      writer_->add_attachment("descriptor.yaml", "application/yaml", 0, 0, ctx_.deployment_yaml());
      for (const std::string& topic : in_.topics()) {
        const std::string type = in_.type_of(topic);
        auto s = schemas_.find(type);
        if (s == schemas_.end()) {
          const TypeInfo* ti = TypeRegistry::instance().find(type);
          const std::uint16_t id = writer_->add_schema(type, "omgidl", ti != nullptr ? ti->idl_text : std::string());
          s = schemas_.emplace(type, id).first;
        }
        channels_[topic] = writer_->add_channel(topic, "cdr", s->second, {{"ocp.type", type}});
      }
      ctx_.log().info("recording {} topics to {}", channels_.size(), path);
      if (channels_.empty())
        ctx_.log().warn("record.topics {} matches no topic of this deployment: the recording will be empty",
                        fmt_globs(params_.topics));
    } catch (const std::exception& e) {
      writer_.reset();
      ctx_.report_anomaly(std::string("recorder: cannot write: ") + e.what());
    }
  }

  void stop() override {
    if (!writer_) return;
    record_pending();
    try {
      writer_->close();
    } catch (const std::exception& e) {
      ctx_.report_anomaly(std::string("recorder: closing the file failed: ") + e.what());
    }
    chunks_.set(writer_->statistics().chunk_count);
    ctx_.log().info("recorded {} messages ({} chunks) to {}", writer_->statistics().message_count,
                    writer_->statistics().chunk_count, writer_->path());
    writer_.reset();
  }

 private:
  void record(const Tick& tick) {
    record_pending();
    // Bound the loss of a killed recorder in time too, when messages come slowly.
    if (writer_ && flush_period_ns_ > 0 && tick.time_ns - last_flush_ns_ >= flush_period_ns_) {
      try {
        writer_->flush();
      } catch (const std::exception& e) {
        ctx_.report_anomaly(std::string("recorder: flush failed, recording stopped: ") + e.what());
        writer_.reset();
      }
      last_flush_ns_ = tick.time_ns;
    }
  }

  void record_pending() {
    std::vector<SerializedSample> samples = in_.take();
    dropped_.set(static_cast<std::int64_t>(in_.dropped()));
    if (!writer_) return;
    for (const SerializedSample& s : samples) {
      const auto it = channels_.find(s.topic);
      if (it == channels_.end()) continue;
      const auto t = static_cast<std::uint64_t>(s.stamp_ns < 0 ? 0 : s.stamp_ns);
      try {
        writer_->write(it->second, t, t, s.cdr.data(), s.cdr.size());
      } catch (const std::exception& e) {
        // The disk is full or gone: keep the run going, say so once, stop writing.
        ctx_.report_anomaly(std::string("recorder: write failed, recording stopped: ") + e.what());
        writer_.reset();
        return;
      }
      messages_.increment();
      bytes_.increment(static_cast<std::int64_t>(s.cdr.size()));
    }
    chunks_.set(writer_->statistics().chunk_count);
  }

  ComponentContext ctx_;
  RecorderParams params_;
  SerializedInputs in_;
  Counter messages_, bytes_, chunks_, dropped_;
  std::string file_;
  McapWriterOptions options_;
  std::optional<McapWriter> writer_;
  TimeNs flush_period_ns_ = 0, last_flush_ns_ = 0;
  std::map<std::string, std::uint16_t> schemas_;
  std::map<std::string, std::uint16_t> channels_;
};

}  // namespace
}  // namespace ocp::io

OCP_REGISTER_COMPONENT("ocp.recorder.Recorder", ocp::io::Recorder,
                       "records topics (globs) into an MCAP file: omgidl schemas, cdr messages, logical log time");
