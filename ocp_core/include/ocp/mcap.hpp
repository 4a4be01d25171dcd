// A small MCAP writer and reader (https://mcap.dev/spec, major version 0): what the recorder,
// the replayer and `ocp compare` build on. No C++ MCAP library is packaged by Debian, so this
// one is ours; it is tested against the official TypeScript reader (tests/mcap_js/).
//
// What the writer produces (docs/recording.md has the why):
//
//   <magic><Header>
//   { Schema | Channel | Metadata | Attachment }   written outside chunks, as soon as added
//   { <Chunk> <MessageIndex per channel in it> }   messages, in chunks of `chunk_size_bytes`
//   <DataEnd crc of everything before it>
//   <summary: Schemas, Channels, Statistics, ChunkIndexes, AttachmentIndexes, MetadataIndexes>
//   <SummaryOffset per summary group> <Footer summary crc> <magic>
//
// Schema encoding "omgidl" carries the type's self-contained IDL text (TypeRegistry's
// idl_text), message encoding "cdr" the payload exactly as Fast DDS serializes it (with its
// 4-byte encapsulation header); neither is interpreted here, any encoding can be written.
//
// Crash safety: a chunk and its message indexes go to the kernel (one writev) the moment the
// chunk closes, so a writer killed with SIGKILL loses at most the chunk it had open: less than
// `chunk_size_bytes` of message records plus the message being written, at most
// `chunk_span_ns` of log time, and nothing written before the owner's last flush(). Schemas,
// channels, metadata and attachments are written at once. `McapReader::recover` reads every
// complete chunk of such a file back.
//
// Times are nanoseconds (MCAP's uint64). Not thread-safe: one writer per thread, like a file.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp {

/// A malformed, truncated or unreadable file, or an I/O failure: names the file, the byte
/// offset and what was expected there.
class McapError : public std::runtime_error {
 public:
  McapError(const std::string& path, std::uint64_t offset, const std::string& what);
  const std::string& path() const { return path_; }
  std::uint64_t offset() const { return offset_; }

 private:
  std::string path_;
  std::uint64_t offset_;
};

/// CRC-32 (IEEE 802.3, reflected, the one MCAP and zlib use). Chains like zlib's crc32():
/// mcap_crc32(mcap_crc32(0, a), b) == mcap_crc32(0, a + b).
std::uint32_t mcap_crc32(std::uint32_t crc, const void* data, std::size_t size);
/// The CRC of A followed by B from crc(A), crc(B) and B's length, without reading B again
/// (what zlib's crc32_combine computes): the writer hashes an uncompressed chunk's records once.
std::uint32_t mcap_crc32_combine(std::uint32_t crc_a, std::uint32_t crc_b, std::uint64_t size_b);

enum class McapCompression { kNone, kZstd };

/// When the writer asks the kernel to put data on the disk itself (fdatasync).
enum class McapSync {
  kNone,   ///< never: a killed process loses nothing the kernel has (survives SIGKILL, not power loss)
  kChunk,  ///< after every chunk and at close: also survives an OS crash or power loss
};

struct McapWriterOptions {
  /// A chunk closes once its uncompressed records reach this size (the crash-loss bound).
  std::size_t chunk_size_bytes = 256 * 1024;
  /// ... or before a message would make it span more than this much log time; 0 = no bound.
  std::uint64_t chunk_span_ns = 1'000'000'000;
  McapCompression compression = McapCompression::kNone;
  int zstd_level = 1;          ///< 1 (fastest) .. 19; level 1 already shrinks telemetry well
  McapSync sync = McapSync::kNone;
  std::string profile;         ///< Header.profile; "" = no well-known profile
  std::string library = "ocp-mcap 0.1";
};

/// Counts the writer keeps for the Statistics record (and for its owner's health counters).
struct McapStatistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;  ///< 0 when there is no message
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

class McapWriter {
 public:
  /// Creates (truncates) `path` and writes the magic and Header. Throws McapError.
  McapWriter(const std::string& path, McapWriterOptions options = {});
  /// Closes the file if close() was not called; errors are swallowed here (call close()).
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Returns the new schema's id (1, 2, ...). `data` is bytes (for "omgidl": the IDL text).
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  /// Returns the new channel's id (1, 2, ...). `schema_id` 0 = no schema.
  std::uint16_t add_channel(const std::string& topic, const std::string& message_encoding,
                            std::uint16_t schema_id, const std::map<std::string, std::string>& metadata = {});
  /// Appends a message to the open chunk; its sequence number counts per channel from 0.
  /// Throws std::invalid_argument for an unknown channel, McapError when the file cannot be written.
  void write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
             const void* data, std::size_t size);
  void write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
             std::span<const std::uint8_t> data) {
    write(channel_id, log_time_ns, publish_time_ns, data.data(), data.size());
  }
  /// A Metadata record (e.g. the resolved descriptor, the version, the seeds), indexed.
  void add_metadata(const std::string& name, const std::map<std::string, std::string>& metadata);
  /// An Attachment record (a file carried along, e.g. the descriptor as written), indexed.
  void add_attachment(const std::string& name, const std::string& media_type, std::uint64_t log_time_ns,
                      std::uint64_t create_time_ns, const std::string& data);
  /// Closes the open chunk now (if it holds a message): the recorder's periodic task calls this
  /// to bound the loss in wall-clock time when messages arrive slowly.
  void flush();
  /// Closes the chunk, writes DataEnd, the summary and the footer. Idempotent; throws McapError.
  void close();

  const McapStatistics& statistics() const;
  /// Messages already handed to the kernel in closed chunks: what a SIGKILL cannot take away.
  std::uint64_t durable_message_count() const;
  /// Uncompressed bytes in the open chunk: what a SIGKILL now would lose.
  std::size_t open_chunk_bytes() const;
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct McapSchema {
  std::uint16_t id = 0;
  std::string name;      ///< "ocp::msg::SensorReport"
  std::string encoding;  ///< "omgidl"
  std::string data;      ///< bytes: the IDL text
};

struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  ///< "cdr"
  std::map<std::string, std::string> metadata;
};

/// One message, valid only during the callback that receives it.
struct McapMessageView {
  const McapChannel* channel = nullptr;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

struct McapChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct McapMetadata {
  std::string name;
  std::map<std::string, std::string> metadata;
};

struct McapAttachment {
  std::string name;
  std::string media_type;
  std::uint64_t log_time_ns = 0;
  std::uint64_t create_time_ns = 0;
  std::string data;
};

/// Which messages McapReader::read delivers: log time in [start_ns, end_ns] (inclusive, like
/// @mcap/core), on the listed topics (empty = every topic).
struct McapReadFilter {
  std::vector<std::string> topics;
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = UINT64_MAX;
};

/// What McapReader::recover found in a file that may be truncated or unfinished.
struct McapRecovery {
  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, McapChannel> channels;
  std::vector<McapMetadata> metadata;
  std::uint64_t messages = 0;        ///< delivered to the callback
  std::uint64_t chunks = 0;          ///< complete chunks whose CRC matched
  std::uint64_t corrupt_chunks = 0;  ///< complete chunks skipped: CRC mismatch or bad contents
  std::uint64_t orphan_messages = 0; ///< skipped: their channel record was never seen
  std::uint64_t file_size = 0;
  /// End of the last complete record of the data section: bytes after it were lost.
  std::uint64_t good_end_offset = 0;
  std::uint64_t lost_bytes = 0;      ///< file_size - good_end_offset for an unfinished file, else 0
  bool finished = false;             ///< DataEnd reached: the writer closed the file
  std::string stop_reason;           ///< why the scan stopped, with the offset
  std::vector<std::string> problems; ///< corrupt chunks and records skipped, with offsets
};

/// Indexed reading through the summary: the footer points at the summary, the chunk indexes
/// select chunks by time, the message indexes select messages by channel within a chunk.
class McapReader {
 public:
  /// Opens `path` and reads its summary. Throws McapError (also for a file without a summary:
  /// an unfinished recording; McapReader::recover reads those).
  explicit McapReader(const std::string& path);
  ~McapReader();
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;

  const std::map<std::uint16_t, McapSchema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, McapChannel>& channels() const { return channels_; }
  const std::vector<McapChunkIndex>& chunk_indexes() const { return chunk_indexes_; }
  const McapStatistics& statistics() const { return statistics_; }
  bool has_statistics() const { return has_statistics_; }
  const std::string& profile() const { return profile_; }
  const std::string& library() const { return library_; }
  const McapChannel* find_channel(const std::string& topic) const;

  /// Delivers the filter's messages in log-time order (ties: file order), reading only the
  /// chunks that overlap the time range; chunk CRCs are checked. Returns the number delivered.
  std::uint64_t read(const McapReadFilter& filter, const std::function<void(const McapMessageView&)>& on_message) const;
  std::uint64_t read(const std::function<void(const McapMessageView&)>& on_message) const {
    return read(McapReadFilter{}, on_message);
  }
  std::vector<McapMetadata> metadata() const;
  std::vector<McapAttachment> attachments() const;

  /// Checks the whole file against its indexes: data-section CRC, every chunk's CRC and size,
  /// every message index entry against the chunk's records (and no message unindexed), chunk
  /// time ranges and the statistics. Returns one line per problem; empty = consistent.
  std::vector<std::string> verify() const;

  /// Scans a possibly truncated or unfinished file from the start, without its summary, and
  /// delivers every message of every complete chunk whose CRC matches (and messages outside
  /// chunks), in file order. Throws McapError only when the file is not MCAP at all.
  static McapRecovery recover(const std::string& path, const std::function<void(const McapMessageView&)>& on_message);

 private:
  struct File;
  std::unique_ptr<File> file_;
  std::string profile_;
  std::string library_;
  std::map<std::uint16_t, McapSchema> schemas_;
  std::map<std::uint16_t, McapChannel> channels_;
  std::vector<McapChunkIndex> chunk_indexes_;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> metadata_indexes_;    ///< offset, length
  std::vector<std::pair<std::uint64_t, std::uint64_t>> attachment_indexes_;  ///< offset, length
  McapStatistics statistics_;
  bool has_statistics_ = false;
  std::uint64_t summary_start_ = 0;
};

}  // namespace ocp
