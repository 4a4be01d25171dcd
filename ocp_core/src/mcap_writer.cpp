// The MCAP writer: records are appended to the open chunk, which is compressed and written with
// its message indexes when it is full (or spans chunk_span_ns); close() writes the summary.
#include "mcap_records.hpp"

#include <zstd.h>

#include <sys/uio.h>

#include <algorithm>
#include <stdexcept>

namespace ocp {

using namespace mcap_internal;  // NOLINT(google-build-using-namespace): the private helpers

// =============================================================================================
// Writer

struct McapWriter::Impl {
  struct IndexEntry {
    std::uint64_t log_time;
    std::uint64_t offset;
  };
  struct MetadataIndex {
    std::uint64_t offset;
    std::uint64_t length;
    std::string name;
  };
  struct AttachmentIndex {
    std::uint64_t offset;
    std::uint64_t length;
    std::uint64_t log_time;
    std::uint64_t create_time;
    std::uint64_t data_size;
    std::string name;
    std::string media_type;
  };

  std::string path;
  McapWriterOptions opt;
  int fd = -1;
  bool closed = false;
  bool failed = false;
  std::uint64_t offset = 0;    // bytes written so far
  std::uint32_t data_crc = 0;  // over every byte written before DataEnd

  Buf chunk;                   // the open chunk's records, uncompressed
  std::uint64_t chunk_start = 0;
  std::uint64_t chunk_end = 0;
  std::uint64_t chunk_messages = 0;
  std::vector<std::vector<IndexEntry>> index;  // by channel id: the open chunk's message index
  std::vector<std::uint16_t> touched;          // channels with messages in the open chunk
  std::vector<std::uint32_t> next_sequence;    // by channel id

  std::vector<McapSchema> schemas;
  std::vector<McapChannel> channels;
  Buf chunk_index_records;     // the summary's ChunkIndex records, serialized as chunks close
  std::vector<MetadataIndex> metadata_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  McapStatistics stats;
  std::uint64_t durable = 0;

  Buf out;                     // record bytes on their way to the file
  Buf message_indexes;
  std::vector<std::uint8_t> compressed;
  ZSTD_CCtx* cctx = nullptr;

  ~Impl() {
    if (cctx != nullptr) ZSTD_freeCCtx(cctx);
    if (fd >= 0) ::close(fd);
  }

  void check_open(const char* what) const {
    if (closed) throw std::logic_error("McapWriter::" + std::string(what) + ": " + path + " is already closed");
    if (failed) throw McapError(path, offset, std::string(what) + ": an earlier write to this file failed");
  }

  /// Writes the pieces with as few system calls as the kernel allows; afterwards they are the
  /// kernel's, so a killed process no longer loses them.
  /// A piece to write; `crc` its CRC when the caller already has it (kNoCrc: hash it here).
  struct Piece {
    const std::uint8_t* data;
    std::size_t size;
    std::int64_t crc = kNoCrc;
  };
  static constexpr std::int64_t kNoCrc = -1;

  void write_all(std::initializer_list<Piece> pieces, bool data_section) {
    std::array<iovec, 4> iov{};
    int n = 0;
    for (const Piece& p : pieces) {
      if (p.size == 0) continue;
      if (data_section) {
        data_crc = p.crc == kNoCrc ? mcap_crc32(data_crc, p.data, p.size)
                                   : mcap_crc32_combine(data_crc, static_cast<std::uint32_t>(p.crc), p.size);
      }
      iov[static_cast<std::size_t>(n++)] = iovec{const_cast<std::uint8_t*>(p.data), p.size};
    }
    int first = 0;
    while (first < n) {
      const ssize_t w = ::writev(fd, iov.data() + first, n - first);
      if (w < 0) {
        if (errno == EINTR) continue;
        failed = true;
        throw McapError(path, offset, "write failed: " + errno_text());
      }
      auto left = static_cast<std::size_t>(w);
      offset += left;
      while (first < n && left >= iov[static_cast<std::size_t>(first)].iov_len) left -= iov[static_cast<std::size_t>(first++)].iov_len;
      if (first < n) {
        auto& v = iov[static_cast<std::size_t>(first)];
        v.iov_base = static_cast<std::uint8_t*>(v.iov_base) + left;
        v.iov_len -= left;
      }
    }
  }

  void sync_if(McapSync when) {
    if (opt.sync == when && ::fdatasync(fd) != 0) {
      failed = true;
      throw McapError(path, offset, "fdatasync failed: " + errno_text());
    }
  }

  void write_out() {
    write_all({{out.data(), out.size()}}, true);
    out.clear();
  }

  void close_chunk() {
    if (chunk_messages == 0) return;
    const std::uint32_t crc = mcap_crc32(0, chunk.data(), chunk.size());
    const std::uint8_t* records = chunk.data();
    std::size_t records_size = chunk.size();
    std::string compression;
    if (opt.compression == McapCompression::kZstd) {
      if (cctx == nullptr) cctx = ZSTD_createCCtx();
      compressed.resize(ZSTD_compressBound(chunk.size()));
      const std::size_t r = ZSTD_compressCCtx(cctx, compressed.data(), compressed.size(), chunk.data(), chunk.size(),
                                              opt.zstd_level);
      if (ZSTD_isError(r)) {
        failed = true;
        throw McapError(path, offset, std::string("zstd compression failed: ") + ZSTD_getErrorName(r));
      }
      records = compressed.data();
      records_size = r;
      compression = "zstd";
    }

    McapChunkIndex ci;
    ci.message_start_time = chunk_start;
    ci.message_end_time = chunk_end;
    ci.chunk_start_offset = offset;
    ci.compression = compression;
    ci.compressed_size = records_size;
    ci.uncompressed_size = chunk.size();

    out.clear();
    const std::size_t at = out.begin(kChunk);
    out.u64(chunk_start);
    out.u64(chunk_end);
    out.u64(chunk.size());
    out.u32(crc);
    out.str(compression);
    out.u64(records_size);
    out.end(at, records_size);
    ci.chunk_length = out.size() + records_size;

    build_message_indexes(ci);

    // Uncompressed records were just hashed for the chunk's CRC: combine instead of hashing again.
    const std::int64_t records_crc = compression.empty() ? static_cast<std::int64_t>(crc) : kNoCrc;
    write_all({{out.data(), out.size()}, {records, records_size, records_crc},
               {message_indexes.data(), message_indexes.size()}},
              true);
    out.clear();
    sync_if(McapSync::kChunk);

    keep_chunk_index(ci);
    ++stats.chunk_count;
    durable += chunk_messages;
    chunk.clear();
    for (std::uint16_t ch : touched) index[ch].clear();
    touched.clear();
    chunk_messages = 0;
  }

  /// One MessageIndex per channel in the chunk, right after it (what indexed readers seek to).
  void build_message_indexes(McapChunkIndex& ci) {
    message_indexes.clear();
    std::sort(touched.begin(), touched.end());
    for (std::uint16_t ch : touched) {
      ci.message_index_offsets[ch] = ci.chunk_start_offset + ci.chunk_length + message_indexes.size();
      const auto& entries = index[ch];
      const std::size_t mi = message_indexes.begin(kMessageIndex);
      message_indexes.u16(ch);
      message_indexes.u32(static_cast<std::uint32_t>(entries.size() * 16));
      for (const IndexEntry& e : entries) {
        message_indexes.u64(e.log_time);
        message_indexes.u64(e.offset);
      }
      message_indexes.end(mi);
    }
    ci.message_index_length = message_indexes.size();
  }

  /// Kept serialized (a quarter of the struct's memory): a long recording has many chunks.
  void keep_chunk_index(const McapChunkIndex& ci) {
    Buf& s = chunk_index_records;
    const std::size_t r = s.begin(kChunkIndex);
    s.u64(ci.message_start_time);
    s.u64(ci.message_end_time);
    s.u64(ci.chunk_start_offset);
    s.u64(ci.chunk_length);
    s.u16_u64_map(ci.message_index_offsets);
    s.u64(ci.message_index_length);
    s.str(ci.compression);
    s.u64(ci.compressed_size);
    s.u64(ci.uncompressed_size);
    s.end(r);
  }

  // The summary's groups of records (McapWriter::close).
  void summary_schemas(Buf& s) const {
    for (const McapSchema& x : schemas) {
      const std::size_t r = s.begin(kSchema);
      s.u16(x.id);
      s.str(x.name);
      s.str(x.encoding);
      s.str(x.data);
      s.end(r);
    }
  }

  void summary_channels(Buf& s) const {
    for (const McapChannel& x : channels) {
      const std::size_t r = s.begin(kChannel);
      s.u16(x.id);
      s.u16(x.schema_id);
      s.str(x.topic);
      s.str(x.message_encoding);
      s.string_map(x.metadata);
      s.end(r);
    }
  }

  void summary_statistics(Buf& s) const {
    const McapStatistics& st = stats;
    const std::size_t r = s.begin(kStatistics);
    s.u64(st.message_count);
    s.u16(st.schema_count);
    s.u32(st.channel_count);
    s.u32(st.attachment_count);
    s.u32(st.metadata_count);
    s.u32(st.chunk_count);
    s.u64(st.message_start_time);
    s.u64(st.message_end_time);
    s.u16_u64_map(st.channel_message_counts);
    s.end(r);
  }

  void summary_attachment_indexes(Buf& s) const {
    for (const auto& x : attachment_indexes) {
      const std::size_t r = s.begin(kAttachmentIndex);
      s.u64(x.offset);
      s.u64(x.length);
      s.u64(x.log_time);
      s.u64(x.create_time);
      s.u64(x.data_size);
      s.str(x.name);
      s.str(x.media_type);
      s.end(r);
    }
  }

  void summary_metadata_indexes(Buf& s) const {
    for (const auto& x : metadata_indexes) {
      const std::size_t r = s.begin(kMetadataIndex);
      s.u64(x.offset);
      s.u64(x.length);
      s.str(x.name);
      s.end(r);
    }
  }
};

McapWriter::McapWriter(const std::string& path, McapWriterOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.path = path;
  w.opt = std::move(options);
  if (w.opt.chunk_size_bytes == 0) throw std::invalid_argument("McapWriterOptions::chunk_size_bytes must be > 0");
  if (w.opt.compression == McapCompression::kZstd &&
      (w.opt.zstd_level < ZSTD_minCLevel() || w.opt.zstd_level > ZSTD_maxCLevel()))
    throw std::invalid_argument("McapWriterOptions::zstd_level " + std::to_string(w.opt.zstd_level) +
                                " is outside zstd's range");
  w.fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (w.fd < 0) throw McapError(path, 0, "cannot create the file: " + errno_text());
  w.index.resize(1);
  w.next_sequence.resize(1);
  w.out.raw(kMagic.data(), kMagic.size());
  const std::size_t at = w.out.begin(kHeader);
  w.out.str(w.opt.profile);
  w.out.str(w.opt.library);
  w.out.end(at);
  w.write_out();
}

McapWriter::~McapWriter() {
  try {
    if (impl_ && !impl_->closed && !impl_->failed) close();
  } catch (...) {
    // A destructor must not throw; close() reports the same failure to a caller who asks.
  }
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  Impl& w = *impl_;
  w.check_open("add_schema");
  if (w.schemas.size() >= 0xFFFF) throw std::length_error("McapWriter::add_schema: 65535 schemas at most");
  McapSchema s{static_cast<std::uint16_t>(w.schemas.size() + 1), name, encoding, data};
  const std::size_t at = w.out.begin(kSchema);
  w.out.u16(s.id);
  w.out.str(s.name);
  w.out.str(s.encoding);
  w.out.str(s.data);
  w.out.end(at);
  w.write_out();
  w.schemas.push_back(std::move(s));
  w.stats.schema_count = static_cast<std::uint16_t>(w.schemas.size());
  return w.schemas.back().id;
}

std::uint16_t McapWriter::add_channel(const std::string& topic, const std::string& message_encoding,
                                      std::uint16_t schema_id, const std::map<std::string, std::string>& metadata) {
  Impl& w = *impl_;
  w.check_open("add_channel");
  if (schema_id > w.schemas.size())
    throw std::invalid_argument("McapWriter::add_channel(" + topic + "): unknown schema id " + std::to_string(schema_id));
  if (w.channels.size() >= 0xFFFF) throw std::length_error("McapWriter::add_channel: 65535 channels at most");
  McapChannel c{static_cast<std::uint16_t>(w.channels.size() + 1), schema_id, topic, message_encoding, metadata};
  const std::size_t at = w.out.begin(kChannel);
  w.out.u16(c.id);
  w.out.u16(c.schema_id);
  w.out.str(c.topic);
  w.out.str(c.message_encoding);
  w.out.string_map(c.metadata);
  w.out.end(at);
  w.write_out();
  w.channels.push_back(std::move(c));
  w.index.emplace_back();
  w.next_sequence.push_back(0);
  w.stats.channel_count = static_cast<std::uint32_t>(w.channels.size());
  return w.channels.back().id;
}

void McapWriter::write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                       const void* data, std::size_t size) {
  Impl& w = *impl_;
  w.check_open("write");
  if (channel_id == 0 || channel_id > w.channels.size())
    throw std::invalid_argument("McapWriter::write: unknown channel id " + std::to_string(channel_id) + " (" +
                                w.path + ")");
  if (w.chunk_messages > 0 && w.opt.chunk_span_ns > 0) {
    const std::uint64_t lo = std::min(w.chunk_start, log_time_ns);
    const std::uint64_t hi = std::max(w.chunk_end, log_time_ns);
    if (hi - lo > w.opt.chunk_span_ns) w.close_chunk();
  }
  auto& entries = w.index[channel_id];
  if (entries.empty()) w.touched.push_back(channel_id);
  entries.push_back({log_time_ns, w.chunk.size()});

  const std::size_t at = w.chunk.begin(kMessage);
  w.chunk.u16(channel_id);
  w.chunk.u32(w.next_sequence[channel_id]++);
  w.chunk.u64(log_time_ns);
  w.chunk.u64(publish_time_ns);
  w.chunk.raw(data, size);
  w.chunk.end(at);

  if (w.chunk_messages == 0) {
    w.chunk_start = w.chunk_end = log_time_ns;
  } else {
    w.chunk_start = std::min(w.chunk_start, log_time_ns);
    w.chunk_end = std::max(w.chunk_end, log_time_ns);
  }
  ++w.chunk_messages;

  McapStatistics& s = w.stats;
  if (s.message_count == 0) {
    s.message_start_time = s.message_end_time = log_time_ns;
  } else {
    s.message_start_time = std::min(s.message_start_time, log_time_ns);
    s.message_end_time = std::max(s.message_end_time, log_time_ns);
  }
  ++s.message_count;
  ++s.channel_message_counts[channel_id];

  if (w.chunk.size() >= w.opt.chunk_size_bytes) w.close_chunk();
}

void McapWriter::add_metadata(const std::string& name, const std::map<std::string, std::string>& metadata) {
  Impl& w = *impl_;
  w.check_open("add_metadata");
  const std::uint64_t offset = w.offset;
  const std::size_t at = w.out.begin(kMetadata);
  w.out.str(name);
  w.out.string_map(metadata);
  w.out.end(at);
  const std::uint64_t length = w.out.size();
  w.write_out();
  w.metadata_indexes.push_back({offset, length, name});
  ++w.stats.metadata_count;
}

void McapWriter::add_attachment(const std::string& name, const std::string& media_type, std::uint64_t log_time_ns,
                                std::uint64_t create_time_ns, const std::string& data) {
  Impl& w = *impl_;
  w.check_open("add_attachment");
  const std::uint64_t offset = w.offset;
  const std::size_t at = w.out.begin(kAttachment);
  w.out.u64(log_time_ns);
  w.out.u64(create_time_ns);
  w.out.str(name);
  w.out.str(media_type);
  w.out.u64(data.size());
  w.out.raw(data.data(), data.size());
  // The CRC covers every field before it in the record's content.
  w.out.u32(mcap_crc32(0, w.out.data() + at + kRecordHeader, w.out.size() - at - kRecordHeader));
  w.out.end(at);
  const std::uint64_t length = w.out.size();
  w.write_out();
  w.attachment_indexes.push_back({offset, length, log_time_ns, create_time_ns, data.size(), name, media_type});
  ++w.stats.attachment_count;
}

void McapWriter::flush() {
  impl_->check_open("flush");
  impl_->close_chunk();
}

void McapWriter::close() {
  Impl& w = *impl_;
  if (w.closed) return;
  w.check_open("close");
  w.close_chunk();

  w.out.clear();
  std::size_t at = w.out.begin(kDataEnd);
  w.out.u32(w.data_crc);
  w.out.end(at);
  w.write_out();

  // The summary: each group of records once, then where each group starts (SummaryOffset).
  const std::uint64_t summary_start = w.offset;
  Buf& s = w.out;
  s.clear();
  struct Group {
    std::uint8_t op;
    std::uint64_t start;
    std::uint64_t length;
  };
  std::vector<Group> groups;
  auto group = [&](Op op, auto&& fill) {
    const std::size_t begin = s.size();
    fill();
    if (s.size() > begin) groups.push_back({op, summary_start + begin, s.size() - begin});
  };
  group(kSchema, [&] { w.summary_schemas(s); });
  group(kChannel, [&] { w.summary_channels(s); });
  group(kStatistics, [&] { w.summary_statistics(s); });
  group(kChunkIndex, [&] { s.raw(w.chunk_index_records.data(), w.chunk_index_records.size()); });
  group(kAttachmentIndex, [&] { w.summary_attachment_indexes(s); });
  group(kMetadataIndex, [&] { w.summary_metadata_indexes(s); });
  const std::uint64_t summary_offset_start = summary_start + s.size();
  for (const Group& g : groups) {
    const std::size_t r = s.begin(kSummaryOffset);
    s.u8(g.op);
    s.u64(g.start);
    s.u64(g.length);
    s.end(r);
  }
  at = s.begin(kFooter);
  s.u64(summary_start);
  s.u64(summary_offset_start);
  s.end(at, 4);
  // The summary CRC covers the summary, the summary offsets and the footer up to the CRC itself.
  s.u32(mcap_crc32(0, s.data(), s.size()));
  s.raw(kMagic.data(), kMagic.size());
  w.write_all({{s.data(), s.size()}}, false);
  s.clear();
  w.sync_if(McapSync::kChunk);
  if (::close(w.fd) != 0) {
    w.fd = -1;
    w.failed = true;
    throw McapError(w.path, w.offset, "close failed: " + errno_text());
  }
  w.fd = -1;
  w.closed = true;
}

const McapStatistics& McapWriter::statistics() const { return impl_->stats; }
std::uint64_t McapWriter::durable_message_count() const { return impl_->durable; }
std::size_t McapWriter::open_chunk_bytes() const { return impl_->chunk.size(); }
const std::string& McapWriter::path() const { return impl_->path; }

}  // namespace ocp
