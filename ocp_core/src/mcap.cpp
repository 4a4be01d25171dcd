// MCAP writer and reader. Record layouts follow the MCAP specification (major version 0); every
// multi-byte field is little endian, strings and byte fields carry a length prefix (u32, or u64
// for chunk records and attachment data), maps a u32 byte length before their entries.
#include <ocp/mcap.hpp>

#include <zstd.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstring>
#include <queue>
#include <set>

namespace ocp {

static_assert(std::endian::native == std::endian::little,
              "the MCAP code copies little-endian fields with memcpy");

namespace {

constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr std::size_t kRecordHeader = 9;                          // opcode + u64 length
constexpr std::size_t kFooterContent = 8 + 8 + 4;
constexpr std::size_t kFooterRecord = kRecordHeader + kFooterContent;
// A chunk this large is corruption, not data: refuse it before allocating.
constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{1} << 32;

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

std::string op_name(std::uint8_t op) {
  static const char* const names[] = {"",           "Header",     "Footer",          "Schema",
                                      "Channel",    "Message",    "Chunk",           "MessageIndex",
                                      "ChunkIndex", "Attachment", "AttachmentIndex", "Statistics",
                                      "Metadata",   "MetadataIndex", "SummaryOffset", "DataEnd"};
  if (op >= 1 && op <= 0x0F) return names[op];
  char buf[32];
  std::snprintf(buf, sizeof buf, "unknown opcode 0x%02x", op);
  return buf;
}

std::string errno_text() { return std::strerror(errno); }

// ---------------------------------------------------------------------------------------------
// CRC-32, slicing by 8: eight table lookups per 8 bytes instead of one per byte (the data
// section and every chunk are hashed once each, so this is on the writer's hot path).

struct CrcTables {
  std::uint32_t t[8][256];
  CrcTables() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xEDB88320U ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (int k = 1; k < 8; ++k)
      for (std::uint32_t i = 0; i < 256; ++i) t[k][i] = (t[k - 1][i] >> 8) ^ t[0][t[k - 1][i] & 0xFFU];
  }
};

const CrcTables& crc_tables() {
  static const CrcTables tables;
  return tables;
}

// ---------------------------------------------------------------------------------------------
// Writing records.

class Buf {
 public:
  std::vector<std::uint8_t>& bytes() { return b_; }
  const std::uint8_t* data() const { return b_.data(); }
  std::size_t size() const { return b_.size(); }
  void clear() { b_.clear(); }

  void raw(const void* p, std::size_t n) {
    const std::size_t at = b_.size();
    b_.resize(at + n);
    if (n > 0) std::memcpy(b_.data() + at, p, n);
  }
  template <class T>
  void put(T v) {
    raw(&v, sizeof v);
  }
  void u8(std::uint8_t v) { b_.push_back(v); }
  void u16(std::uint16_t v) { put(v); }
  void u32(std::uint32_t v) { put(v); }
  void u64(std::uint64_t v) { put(v); }
  void str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  void string_map(const std::map<std::string, std::string>& m) {
    std::size_t n = 0;
    for (const auto& [k, v] : m) n += 8 + k.size() + v.size();
    u32(static_cast<std::uint32_t>(n));
    for (const auto& [k, v] : m) {
      str(k);
      str(v);
    }
  }
  void u16_u64_map(const std::map<std::uint16_t, std::uint64_t>& m) {
    u32(static_cast<std::uint32_t>(m.size() * 10));
    for (const auto& [k, v] : m) {
      u16(k);
      u64(v);
    }
  }
  /// Starts a record: opcode and a length patched by end().
  std::size_t begin(Op op) {
    const std::size_t at = b_.size();
    u8(op);
    u64(0);
    return at;
  }
  /// Patches the record's length: the bytes after its header, plus `trailing` bytes the caller
  /// writes from another buffer (the chunk's records).
  void end(std::size_t at, std::uint64_t trailing = 0) {
    const std::uint64_t len = b_.size() - at - kRecordHeader + trailing;
    std::memcpy(b_.data() + at + 1, &len, sizeof len);
  }

 private:
  std::vector<std::uint8_t> b_;
};

// ---------------------------------------------------------------------------------------------
// Reading records: a bounds-checked cursor whose errors name the file and the absolute offset.

class Cursor {
 public:
  Cursor(const std::uint8_t* p, std::size_t n, const std::string& path, std::uint64_t base, std::string what)
      : p_(p), n_(n), path_(path), base_(base), what_(std::move(what)) {}

  std::size_t pos() const { return pos_; }
  std::size_t remaining() const { return n_ - pos_; }
  std::uint64_t offset() const { return base_ + pos_; }
  const std::uint8_t* here() const { return p_ + pos_; }

  [[noreturn]] void fail(const std::string& expected) const {
    throw McapError(path_, offset(), what_ + ": expected " + expected + ", " + std::to_string(remaining()) +
                                         " byte(s) left in it");
  }
  const std::uint8_t* take(std::uint64_t k, const char* field) {
    if (k > remaining()) fail(std::to_string(k) + " byte(s) of " + field);
    const std::uint8_t* q = p_ + pos_;
    pos_ += static_cast<std::size_t>(k);
    return q;
  }
  template <class T>
  T get(const char* field) {
    T v;
    std::memcpy(&v, take(sizeof v, field), sizeof v);
    return v;
  }
  std::uint8_t u8(const char* f) { return get<std::uint8_t>(f); }
  std::uint16_t u16(const char* f) { return get<std::uint16_t>(f); }
  std::uint32_t u32(const char* f) { return get<std::uint32_t>(f); }
  std::uint64_t u64(const char* f) { return get<std::uint64_t>(f); }
  std::string str(const char* f) {
    const std::uint32_t len = u32(f);
    const std::uint8_t* q = take(len, f);
    return std::string(reinterpret_cast<const char*>(q), len);
  }
  std::map<std::string, std::string> string_map(const char* f) {
    const std::uint32_t len = u32(f);
    Cursor sub(take(len, f), len, path_, offset() - len, what_ + " " + f);
    std::map<std::string, std::string> m;
    while (sub.remaining() > 0) {
      std::string k = sub.str("key");
      m[k] = sub.str("value");
    }
    return m;
  }
  std::map<std::uint16_t, std::uint64_t> u16_u64_map(const char* f) {
    const std::uint32_t len = u32(f);
    Cursor sub(take(len, f), len, path_, offset() - len, what_ + " " + f);
    std::map<std::uint16_t, std::uint64_t> m;
    while (sub.remaining() > 0) {
      const std::uint16_t k = sub.u16("key");
      m[k] = sub.u64("value");
    }
    return m;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
  const std::string& path_;
  std::uint64_t base_;
  std::string what_;
};

/// One record inside a buffer: its opcode, content and absolute offset of its first byte.
struct RecordView {
  std::uint8_t op = 0;
  const std::uint8_t* content = nullptr;
  std::size_t length = 0;
  std::uint64_t offset = 0;
};

/// Splits a buffer of records (a chunk's records, the summary, a message index block).
template <class F>
void for_each_record(const std::uint8_t* p, std::size_t n, const std::string& path, std::uint64_t base,
                     const std::string& where, F&& f) {
  std::size_t pos = 0;
  while (pos < n) {
    if (n - pos < kRecordHeader)
      throw McapError(path, base + pos, where + ": expected a record header (9 bytes), " +
                                            std::to_string(n - pos) + " byte(s) left");
    std::uint64_t len;
    std::memcpy(&len, p + pos + 1, sizeof len);
    if (len > n - pos - kRecordHeader)
      throw McapError(path, base + pos, where + ": " + op_name(p[pos]) + " record of " + std::to_string(len) +
                                            " bytes, only " + std::to_string(n - pos - kRecordHeader) + " left");
    f(RecordView{p[pos], p + pos + kRecordHeader, static_cast<std::size_t>(len), base + pos});
    pos += kRecordHeader + static_cast<std::size_t>(len);
  }
}

McapSchema parse_schema(const RecordView& r, const std::string& path) {
  Cursor c(r.content, r.length, path, r.offset + kRecordHeader, "Schema record");
  McapSchema s;
  s.id = c.u16("id");
  s.name = c.str("name");
  s.encoding = c.str("encoding");
  const std::uint32_t len = c.u32("data length");
  s.data.assign(reinterpret_cast<const char*>(c.take(len, "data")), len);
  return s;
}

McapChannel parse_channel(const RecordView& r, const std::string& path) {
  Cursor c(r.content, r.length, path, r.offset + kRecordHeader, "Channel record");
  McapChannel ch;
  ch.id = c.u16("id");
  ch.schema_id = c.u16("schema_id");
  ch.topic = c.str("topic");
  ch.message_encoding = c.str("message_encoding");
  ch.metadata = c.string_map("metadata");
  return ch;
}

McapMetadata parse_metadata(const RecordView& r, const std::string& path) {
  Cursor c(r.content, r.length, path, r.offset + kRecordHeader, "Metadata record");
  McapMetadata m;
  m.name = c.str("name");
  m.metadata = c.string_map("metadata");
  return m;
}

struct MessageFields {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

MessageFields parse_message(const RecordView& r, const std::string& path) {
  Cursor c(r.content, r.length, path, r.offset + kRecordHeader, "Message record");
  MessageFields m;
  m.channel_id = c.u16("channel_id");
  m.sequence = c.u32("sequence");
  m.log_time = c.u64("log_time");
  m.publish_time = c.u64("publish_time");
  m.data = c.here();
  m.size = c.remaining();
  return m;
}

struct ChunkFields {
  std::uint64_t start = 0;
  std::uint64_t end = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string compression;
  const std::uint8_t* records = nullptr;
  std::uint64_t records_size = 0;
};

ChunkFields parse_chunk_fields(const RecordView& r, const std::string& path) {
  Cursor c(r.content, r.length, path, r.offset + kRecordHeader, "Chunk record");
  ChunkFields f;
  f.start = c.u64("message_start_time");
  f.end = c.u64("message_end_time");
  f.uncompressed_size = c.u64("uncompressed_size");
  f.uncompressed_crc = c.u32("uncompressed_crc");
  f.compression = c.str("compression");
  f.records_size = c.u64("records length");
  f.records = c.take(f.records_size, "records");
  return f;
}

/// The chunk's records, decompressed and CRC-checked.
std::vector<std::uint8_t> chunk_records(const ChunkFields& f, const std::string& path, std::uint64_t offset) {
  if (f.uncompressed_size > kMaxChunkBytes)
    throw McapError(path, offset, "Chunk record: uncompressed_size " + std::to_string(f.uncompressed_size) +
                                      " is beyond any chunk this reader accepts (4 GiB)");
  std::vector<std::uint8_t> out;
  if (f.compression.empty()) {
    if (f.records_size != f.uncompressed_size)
      throw McapError(path, offset, "uncompressed Chunk record: expected " + std::to_string(f.uncompressed_size) +
                                        " bytes of records, found " + std::to_string(f.records_size));
    out.assign(f.records, f.records + f.records_size);
  } else if (f.compression == "zstd") {
    // The frame says how large it decompresses (our writer's frames do): check before allocating.
    const unsigned long long declared = ZSTD_getFrameContentSize(f.records, static_cast<std::size_t>(f.records_size));
    if (declared == ZSTD_CONTENTSIZE_ERROR)
      throw McapError(path, offset, "zstd Chunk record: the records are not a zstd frame");
    if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != f.uncompressed_size)
      throw McapError(path, offset, "zstd Chunk record: the frame holds " + std::to_string(declared) +
                                        " bytes, the chunk says " + std::to_string(f.uncompressed_size));
    out.resize(static_cast<std::size_t>(f.uncompressed_size));
    const std::size_t r = ZSTD_decompress(out.data(), out.size(), f.records, static_cast<std::size_t>(f.records_size));
    if (ZSTD_isError(r))
      throw McapError(path, offset, std::string("zstd Chunk record: decompression failed: ") + ZSTD_getErrorName(r));
    if (r != f.uncompressed_size)
      throw McapError(path, offset, "zstd Chunk record: expected " + std::to_string(f.uncompressed_size) +
                                        " bytes after decompression, found " + std::to_string(r));
  } else {
    throw McapError(path, offset, "Chunk record: compression '" + f.compression +
                                      "' is not supported (expected '' or 'zstd')");
  }
  if (f.uncompressed_crc != 0) {
    const std::uint32_t crc = mcap_crc32(0, out.data(), out.size());
    if (crc != f.uncompressed_crc) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "Chunk record: CRC mismatch, records hash to 0x%08x, the chunk says 0x%08x",
                    crc, f.uncompressed_crc);
      throw McapError(path, offset, buf);
    }
  }
  return out;
}

}  // namespace

// =============================================================================================

McapError::McapError(const std::string& path, std::uint64_t offset, const std::string& what)
    : std::runtime_error(path + ": offset " + std::to_string(offset) + ": " + what), path_(path), offset_(offset) {}

std::uint32_t mcap_crc32(std::uint32_t crc, const void* data, std::size_t size) {
  const auto& t = crc_tables().t;
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::uint32_t c = ~crc;
  while (size >= 8) {
    std::uint32_t lo;
    std::uint32_t hi;
    std::memcpy(&lo, p, 4);
    std::memcpy(&hi, p + 4, 4);
    lo ^= c;
    c = t[7][lo & 0xFFU] ^ t[6][(lo >> 8) & 0xFFU] ^ t[5][(lo >> 16) & 0xFFU] ^ t[4][lo >> 24] ^
        t[3][hi & 0xFFU] ^ t[2][(hi >> 8) & 0xFFU] ^ t[1][(hi >> 16) & 0xFFU] ^ t[0][hi >> 24];
    p += 8;
    size -= 8;
  }
  while (size-- > 0) c = t[0][(c ^ *p++) & 0xFFU] ^ (c >> 8);
  return ~c;
}

namespace {

// CRC combination: appending B to A multiplies crc(A)'s polynomial by x^(8 |B|) modulo the CRC
// polynomial, then adds crc(B). Polynomials are in the reflected form: bit 31 holds x^0.
std::uint32_t multiply_mod_p(std::uint32_t a, std::uint32_t b) {
  std::uint32_t product = 0;
  for (std::uint32_t bit = 1U << 31; bit != 0; bit >>= 1) {
    if (a & bit) product ^= b;
    b = (b & 1U) ? (b >> 1) ^ 0xEDB88320U : b >> 1;  // b *= x
  }
  return product;
}

/// x^(8 n) mod P, by squaring: powers[k] = x^(2^k).
std::uint32_t x_to_8n(std::uint64_t n) {
  static const auto powers = [] {
    std::array<std::uint32_t, 64> p{};
    p[0] = 1U << 30;  // x^1
    for (std::size_t k = 1; k < p.size(); ++k) p[k] = multiply_mod_p(p[k - 1], p[k - 1]);
    return p;
  }();
  std::uint32_t r = 1U << 31;  // x^0
  for (std::size_t k = 3; n != 0; n >>= 1, ++k)
    if (n & 1U) r = multiply_mod_p(powers[k % 64], r);
  return r;
}

}  // namespace

std::uint32_t mcap_crc32_combine(std::uint32_t crc_a, std::uint32_t crc_b, std::uint64_t size_b) {
  return multiply_mod_p(x_to_8n(size_b), crc_a) ^ crc_b;
}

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

    // One MessageIndex per channel in the chunk, right after it (what indexed readers seek to).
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

    // Uncompressed records were just hashed for the chunk's CRC: combine instead of hashing again.
    const std::int64_t records_crc = compression.empty() ? static_cast<std::int64_t>(crc) : kNoCrc;
    write_all({{out.data(), out.size()}, {records, records_size, records_crc},
               {message_indexes.data(), message_indexes.size()}},
              true);
    out.clear();
    sync_if(McapSync::kChunk);

    // Kept serialized (a quarter of the struct's memory): a long recording has many chunks.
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
    ++stats.chunk_count;
    durable += chunk_messages;
    chunk.clear();
    for (std::uint16_t ch : touched) index[ch].clear();
    touched.clear();
    chunk_messages = 0;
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
  group(kSchema, [&] {
    for (const McapSchema& x : w.schemas) {
      const std::size_t r = s.begin(kSchema);
      s.u16(x.id);
      s.str(x.name);
      s.str(x.encoding);
      s.str(x.data);
      s.end(r);
    }
  });
  group(kChannel, [&] {
    for (const McapChannel& x : w.channels) {
      const std::size_t r = s.begin(kChannel);
      s.u16(x.id);
      s.u16(x.schema_id);
      s.str(x.topic);
      s.str(x.message_encoding);
      s.string_map(x.metadata);
      s.end(r);
    }
  });
  group(kStatistics, [&] {
    const McapStatistics& st = w.stats;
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
  });
  group(kChunkIndex, [&] { s.raw(w.chunk_index_records.data(), w.chunk_index_records.size()); });
  group(kAttachmentIndex, [&] {
    for (const auto& x : w.attachment_indexes) {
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
  });
  group(kMetadataIndex, [&] {
    for (const auto& x : w.metadata_indexes) {
      const std::size_t r = s.begin(kMetadataIndex);
      s.u64(x.offset);
      s.u64(x.length);
      s.str(x.name);
      s.end(r);
    }
  });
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

// =============================================================================================
// Reader

struct McapReader::File {
  std::string path;
  int fd = -1;
  std::uint64_t size = 0;

  explicit File(const std::string& p) : path(p) {
    fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw McapError(p, 0, "cannot open the file: " + errno_text());
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
      ::close(fd);
      throw McapError(p, 0, "cannot stat the file: " + errno_text());
    }
    size = static_cast<std::uint64_t>(st.st_size);
  }
  ~File() {
    if (fd >= 0) ::close(fd);
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;

  void read_into(std::uint64_t off, std::uint8_t* dst, std::uint64_t n, const std::string& what) const {
    if (off > size || n > size - off)
      throw McapError(path, off, "expected " + std::to_string(n) + " bytes of " + what + ", the file ends at " +
                                     std::to_string(size));
    std::uint64_t done = 0;
    while (done < n) {
      const ssize_t r = ::pread(fd, dst + done, static_cast<std::size_t>(n - done), static_cast<off_t>(off + done));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) throw McapError(path, off + done, "read failed: " + (r < 0 ? errno_text() : "unexpected end of file"));
      done += static_cast<std::uint64_t>(r);
    }
  }
  std::vector<std::uint8_t> read(std::uint64_t off, std::uint64_t n, const std::string& what) const {
    if (off > size || n > size - off)
      throw McapError(path, off, "expected " + std::to_string(n) + " bytes of " + what + ", the file ends at " +
                                     std::to_string(size));
    std::vector<std::uint8_t> b(static_cast<std::size_t>(n));
    read_into(off, b.data(), n, what);
    return b;
  }
};

McapReader::~McapReader() = default;

McapReader::McapReader(const std::string& path) : file_(std::make_unique<File>(path)) {
  const File& f = *file_;
  const std::uint64_t min_size = kMagic.size() + kRecordHeader + 8 + kFooterRecord + kMagic.size();
  if (f.size < min_size)
    throw McapError(path, 0, "a file of " + std::to_string(f.size) + " bytes is too small for MCAP (at least " +
                                 std::to_string(min_size) + ": magic, Header, Footer, magic)");
  const auto head = f.read(0, kMagic.size() + kRecordHeader, "magic and Header");
  if (!std::equal(kMagic.begin(), kMagic.end(), head.begin()))
    throw McapError(path, 0, "expected the MCAP magic \\x89MCAP0\\r\\n: not an MCAP file (or another major version)");
  if (head[8] != kHeader)
    throw McapError(path, 8, "expected a Header record (opcode 0x01), found " + op_name(head[8]));
  std::uint64_t header_len;
  std::memcpy(&header_len, head.data() + 9, 8);
  const auto header = f.read(kMagic.size() + kRecordHeader, header_len, "the Header record");
  {
    Cursor c(header.data(), header.size(), path, kMagic.size() + kRecordHeader, "Header record");
    profile_ = c.str("profile");
    library_ = c.str("library");
  }
  const std::uint64_t header_end = kMagic.size() + kRecordHeader + header_len;

  const std::uint64_t footer_off = f.size - kMagic.size() - kFooterRecord;
  const auto tail = f.read(footer_off, kFooterRecord + kMagic.size(), "Footer and magic");
  if (!std::equal(kMagic.begin(), kMagic.end(), tail.begin() + kFooterRecord))
    throw McapError(path, f.size - kMagic.size(),
                    "expected the closing MCAP magic: the file is unfinished or truncated "
                    "(McapReader::recover reads its complete chunks)");
  if (tail[0] != kFooter)
    throw McapError(path, footer_off, "expected a Footer record (opcode 0x02), found " + op_name(tail[0]));
  Cursor fc(tail.data() + kRecordHeader, kFooterContent, path, footer_off + kRecordHeader, "Footer record");
  summary_start_ = fc.u64("summary_start");
  fc.u64("summary_offset_start");
  const std::uint32_t summary_crc = fc.u32("summary_crc");
  if (summary_start_ == 0)
    throw McapError(path, footer_off, "the Footer says there is no summary section: the file cannot be read by "
                                      "index (McapReader::recover scans it)");
  if (summary_start_ < header_end || summary_start_ > footer_off)
    throw McapError(path, footer_off, "Footer: summary_start " + std::to_string(summary_start_) +
                                          " is outside the file's data (" + std::to_string(header_end) + ".." +
                                          std::to_string(footer_off) + ")");

  const auto summary = f.read(summary_start_, footer_off - summary_start_, "the summary section");
  if (summary_crc != 0) {
    std::uint32_t crc = mcap_crc32(0, summary.data(), summary.size());
    crc = mcap_crc32(crc, tail.data(), kRecordHeader + 16);
    if (crc != summary_crc) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "summary CRC mismatch: the summary hashes to 0x%08x, the Footer says 0x%08x",
                    crc, summary_crc);
      throw McapError(path, summary_start_, buf);
    }
  }
  for_each_record(summary.data(), summary.size(), path, summary_start_, "summary section", [&](const RecordView& r) {
    Cursor c(r.content, r.length, path, r.offset + kRecordHeader, op_name(r.op) + " record");
    switch (r.op) {
      case kSchema: {
        McapSchema s = parse_schema(r, path);
        schemas_[s.id] = std::move(s);
        break;
      }
      case kChannel: {
        McapChannel ch = parse_channel(r, path);
        channels_[ch.id] = std::move(ch);
        break;
      }
      case kChunkIndex: {
        McapChunkIndex ci;
        ci.message_start_time = c.u64("message_start_time");
        ci.message_end_time = c.u64("message_end_time");
        ci.chunk_start_offset = c.u64("chunk_start_offset");
        ci.chunk_length = c.u64("chunk_length");
        ci.message_index_offsets = c.u16_u64_map("message_index_offsets");
        ci.message_index_length = c.u64("message_index_length");
        ci.compression = c.str("compression");
        ci.compressed_size = c.u64("compressed_size");
        ci.uncompressed_size = c.u64("uncompressed_size");
        chunk_indexes_.push_back(std::move(ci));
        break;
      }
      case kMetadataIndex: {
        const std::uint64_t off = c.u64("offset");
        metadata_indexes_.emplace_back(off, c.u64("length"));
        break;
      }
      case kAttachmentIndex: {
        const std::uint64_t off = c.u64("offset");
        attachment_indexes_.emplace_back(off, c.u64("length"));
        break;
      }
      case kStatistics: {
        if (has_statistics_) throw McapError(path, r.offset, "a second Statistics record in the summary");
        McapStatistics& s = statistics_;
        s.message_count = c.u64("message_count");
        s.schema_count = c.u16("schema_count");
        s.channel_count = c.u32("channel_count");
        s.attachment_count = c.u32("attachment_count");
        s.metadata_count = c.u32("metadata_count");
        s.chunk_count = c.u32("chunk_count");
        s.message_start_time = c.u64("message_start_time");
        s.message_end_time = c.u64("message_end_time");
        s.channel_message_counts = c.u16_u64_map("channel_message_counts");
        has_statistics_ = true;
        break;
      }
      case kHeader:
      case kFooter:
      case kMessage:
      case kChunk:
      case kMessageIndex:
      case kAttachment:
      case kMetadata:
      case kDataEnd:
        throw McapError(path, r.offset, "a " + op_name(r.op) + " record is not allowed in the summary section");
      default:
        break;  // SummaryOffset (the summary is read whole) and opcodes of later spec versions
    }
  });
}

const McapChannel* McapReader::find_channel(const std::string& topic) const {
  for (const auto& [id, ch] : channels_)
    if (ch.topic == topic) return &ch;
  return nullptr;
}

namespace {

struct ChunkCursor {
  struct Entry {
    std::uint64_t log_time;
    std::uint64_t offset;
    std::uint16_t channel;
  };
  std::size_t order = 0;  // position among the selected chunks (by start time): breaks ties
  std::uint64_t chunk_offset = 0;
  std::vector<Entry> entries;
  std::size_t next = 0;
  std::vector<std::uint8_t> records;
};

}  // namespace

std::uint64_t McapReader::read(const McapReadFilter& filter,
                               const std::function<void(const McapMessageView&)>& on_message) const {
  const File& f = *file_;
  std::set<std::uint16_t> wanted;
  for (const auto& [id, ch] : channels_)
    if (filter.topics.empty() || std::find(filter.topics.begin(), filter.topics.end(), ch.topic) != filter.topics.end())
      wanted.insert(id);
  if (wanted.empty() || filter.start_ns > filter.end_ns) return 0;

  std::vector<const McapChunkIndex*> chunks;
  for (const McapChunkIndex& ci : chunk_indexes_) {
    if (ci.message_start_time > filter.end_ns || ci.message_end_time < filter.start_ns) continue;
    bool any = ci.message_index_length == 0;  // without message indexes the chunk must be scanned
    for (const auto& [ch, off] : ci.message_index_offsets) any = any || wanted.count(ch) > 0;
    if (any) chunks.push_back(&ci);
  }
  std::stable_sort(chunks.begin(), chunks.end(), [](const McapChunkIndex* a, const McapChunkIndex* b) {
    return a->message_start_time < b->message_start_time;
  });

  // Loads a chunk's selected index entries (sorted by time, then position) and, if any, its records.
  auto load = [&](std::size_t order) {
    const McapChunkIndex& ci = *chunks[order];
    auto cur = std::make_unique<ChunkCursor>();
    cur->order = order;
    cur->chunk_offset = ci.chunk_start_offset;
    auto keep = [&](std::uint16_t ch, std::uint64_t t) {
      return wanted.count(ch) > 0 && t >= filter.start_ns && t <= filter.end_ns;
    };
    if (ci.message_index_length > 0) {
      std::uint64_t first = UINT64_MAX;
      for (const auto& [ch, off] : ci.message_index_offsets) first = std::min(first, off);
      const auto block = f.read(first, ci.message_index_length, "the chunk's MessageIndex records");
      for_each_record(block.data(), block.size(), f.path, first, "MessageIndex records", [&](const RecordView& r) {
        if (r.op != kMessageIndex) return;
        Cursor c(r.content, r.length, f.path, r.offset + kRecordHeader, "MessageIndex record");
        const std::uint16_t ch = c.u16("channel_id");
        const std::uint32_t bytes = c.u32("records length");
        Cursor e(c.take(bytes, "records"), bytes, f.path, c.offset() - bytes, "MessageIndex records");
        while (e.remaining() > 0) {
          const std::uint64_t t = e.u64("log_time");
          const std::uint64_t off = e.u64("offset");
          if (keep(ch, t)) cur->entries.push_back({t, off, ch});
        }
      });
    }
    if (!cur->entries.empty() || ci.message_index_length == 0) {
      const auto raw = f.read(ci.chunk_start_offset, ci.chunk_length, "the Chunk record the ChunkIndex points at");
      if (raw.size() < kRecordHeader || raw[0] != kChunk)
        throw McapError(f.path, ci.chunk_start_offset, "expected the Chunk record a ChunkIndex points at, found " +
                                                           (raw.empty() ? std::string("nothing") : op_name(raw[0])));
      RecordView rv{raw[0], raw.data() + kRecordHeader, raw.size() - kRecordHeader, ci.chunk_start_offset};
      cur->records = chunk_records(parse_chunk_fields(rv, f.path), f.path, ci.chunk_start_offset);
      if (ci.message_index_length == 0) {
        for_each_record(cur->records.data(), cur->records.size(), f.path, 0, "chunk records", [&](const RecordView& r) {
          if (r.op != kMessage) return;
          const MessageFields m = parse_message(r, f.path);
          if (keep(m.channel_id, m.log_time)) cur->entries.push_back({m.log_time, r.offset, m.channel_id});
        });
      }
    }
    std::stable_sort(cur->entries.begin(), cur->entries.end(),
                     [](const ChunkCursor::Entry& a, const ChunkCursor::Entry& b) {
                       return a.log_time != b.log_time ? a.log_time < b.log_time : a.offset < b.offset;
                     });
    return cur;
  };

  // A k-way merge over the chunks that overlap in time; a chunk is loaded only once the merge
  // reaches its start time and dropped when exhausted, so memory stays at the overlapping chunks.
  auto later = [](const ChunkCursor* a, const ChunkCursor* b) {
    const std::uint64_t ta = a->entries[a->next].log_time;
    const std::uint64_t tb = b->entries[b->next].log_time;
    return ta != tb ? ta > tb : a->order > b->order;
  };
  std::vector<std::unique_ptr<ChunkCursor>> owned(chunks.size());
  std::priority_queue<ChunkCursor*, std::vector<ChunkCursor*>, decltype(later)> heap(later);
  std::size_t next_chunk = 0;
  std::uint64_t delivered = 0;
  while (true) {
    if (next_chunk < chunks.size() &&
        (heap.empty() || chunks[next_chunk]->message_start_time <= heap.top()->entries[heap.top()->next].log_time)) {
      auto cur = load(next_chunk);
      if (!cur->entries.empty()) {
        heap.push(cur.get());
        owned[next_chunk] = std::move(cur);
      }
      ++next_chunk;
      continue;
    }
    if (heap.empty()) break;
    ChunkCursor* cur = heap.top();
    heap.pop();
    const ChunkCursor::Entry& e = cur->entries[cur->next++];
    if (e.offset >= cur->records.size() || cur->records.size() - e.offset < kRecordHeader)
      throw McapError(f.path, cur->chunk_offset, "MessageIndex entry points at offset " + std::to_string(e.offset) +
                                                     " beyond the chunk's " + std::to_string(cur->records.size()) +
                                                     " bytes of records");
    std::uint64_t len;
    std::memcpy(&len, cur->records.data() + e.offset + 1, 8);
    if (cur->records[e.offset] != kMessage || len > cur->records.size() - e.offset - kRecordHeader)
      throw McapError(f.path, cur->chunk_offset, "MessageIndex entry at chunk offset " + std::to_string(e.offset) +
                                                     " does not point at a complete Message record (found " +
                                                     op_name(cur->records[e.offset]) + ")");
    const MessageFields m = parse_message(
        RecordView{kMessage, cur->records.data() + e.offset + kRecordHeader, static_cast<std::size_t>(len), e.offset},
        f.path);
    if (m.log_time != e.log_time || m.channel_id != e.channel)
      throw McapError(f.path, cur->chunk_offset, "MessageIndex entry (channel " + std::to_string(e.channel) +
                                                     ", log time " + std::to_string(e.log_time) +
                                                     ") disagrees with the message at chunk offset " +
                                                     std::to_string(e.offset) + " (channel " +
                                                     std::to_string(m.channel_id) + ", log time " +
                                                     std::to_string(m.log_time) + ")");
    auto ch = channels_.find(m.channel_id);
    if (ch == channels_.end())
      throw McapError(f.path, cur->chunk_offset, "a message on channel " + std::to_string(m.channel_id) +
                                                     ", which the summary does not list");
    on_message(McapMessageView{&ch->second, m.sequence, m.log_time, m.publish_time, m.data, m.size});
    ++delivered;
    if (cur->next < cur->entries.size()) {
      heap.push(cur);
    } else {
      owned[cur->order].reset();
    }
  }
  return delivered;
}

std::vector<McapMetadata> McapReader::metadata() const {
  std::vector<McapMetadata> out;
  for (const auto& [off, len] : metadata_indexes_) {
    const auto raw = file_->read(off, len, "the Metadata record a MetadataIndex points at");
    if (raw.size() < kRecordHeader || raw[0] != kMetadata)
      throw McapError(file_->path, off, "expected the Metadata record a MetadataIndex points at");
    out.push_back(parse_metadata(RecordView{raw[0], raw.data() + kRecordHeader, raw.size() - kRecordHeader, off},
                                 file_->path));
  }
  return out;
}

std::vector<McapAttachment> McapReader::attachments() const {
  std::vector<McapAttachment> out;
  for (const auto& [off, len] : attachment_indexes_) {
    const auto raw = file_->read(off, len, "the Attachment record an AttachmentIndex points at");
    if (raw.size() < kRecordHeader || raw[0] != kAttachment)
      throw McapError(file_->path, off, "expected the Attachment record an AttachmentIndex points at");
    Cursor c(raw.data() + kRecordHeader, raw.size() - kRecordHeader, file_->path, off + kRecordHeader,
             "Attachment record");
    McapAttachment a;
    a.log_time_ns = c.u64("log_time");
    a.create_time_ns = c.u64("create_time");
    a.name = c.str("name");
    a.media_type = c.str("media_type");
    const std::uint64_t n = c.u64("data length");
    a.data.assign(reinterpret_cast<const char*>(c.take(n, "data")), static_cast<std::size_t>(n));
    const std::size_t covered = c.pos();
    const std::uint32_t crc = c.u32("crc");
    if (crc != 0 && crc != mcap_crc32(0, raw.data() + kRecordHeader, covered))
      throw McapError(file_->path, off, "Attachment '" + a.name + "': CRC mismatch");
    out.push_back(std::move(a));
  }
  return out;
}

std::vector<std::string> McapReader::verify() const {
  const File& f = *file_;
  std::vector<std::string> problems;
  auto problem = [&](std::uint64_t off, const std::string& what) {
    problems.push_back("offset " + std::to_string(off) + ": " + what);
  };
  std::map<std::uint64_t, const McapChunkIndex*> by_offset;
  for (const McapChunkIndex& ci : chunk_indexes_) by_offset[ci.chunk_start_offset] = &ci;
  std::set<std::uint64_t> seen_chunks;
  std::map<std::uint16_t, std::uint64_t> counts;
  std::uint64_t messages = 0;
  std::uint64_t t_min = UINT64_MAX;
  std::uint64_t t_max = 0;
  std::uint32_t chunk_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t attachment_count = 0;

  try {
    // The data section, record by record, hashed as it goes (DataEnd holds the hash).
    std::uint64_t off = kMagic.size();
    std::uint32_t crc = mcap_crc32(0, kMagic.data(), kMagic.size());
    bool data_end = false;
    while (off < summary_start_ && !data_end) {
      std::array<std::uint8_t, kRecordHeader> hdr{};
      f.read_into(off, hdr.data(), kRecordHeader, "a record header");
      std::uint64_t len;
      std::memcpy(&len, hdr.data() + 1, 8);
      if (len > summary_start_ - off - kRecordHeader) {
        problem(off, op_name(hdr[0]) + " record of " + std::to_string(len) + " bytes runs into the summary");
        break;
      }
      const auto content = f.read(off + kRecordHeader, len, op_name(hdr[0]) + " record");
      const RecordView rv{hdr[0], content.data(), content.size(), off};
      if (hdr[0] == kDataEnd) {
        Cursor c(content.data(), content.size(), f.path, off + kRecordHeader, "DataEnd record");
        const std::uint32_t want = c.u32("data_section_crc");
        if (want != 0 && want != crc) problem(off, "DataEnd: the data section's CRC does not match");
        data_end = true;
      } else {
        crc = mcap_crc32(crc, hdr.data(), hdr.size());
        crc = mcap_crc32(crc, content.data(), content.size());
      }
      if (hdr[0] == kMetadata) ++metadata_count;
      if (hdr[0] == kAttachment) ++attachment_count;
      if (hdr[0] == kChunk) {
        ++chunk_count;
        seen_chunks.insert(off);
        auto it = by_offset.find(off);
        const McapChunkIndex* ci = it == by_offset.end() ? nullptr : it->second;
        if (ci == nullptr) problem(off, "a Chunk record no ChunkIndex points at");
        const ChunkFields cf = parse_chunk_fields(rv, f.path);
        const auto records = chunk_records(cf, f.path, off);
        std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> scanned;
        std::uint64_t lo = UINT64_MAX;
        std::uint64_t hi = 0;
        for_each_record(records.data(), records.size(), f.path, 0, "chunk records", [&](const RecordView& r) {
          if (r.op != kMessage) return;
          const MessageFields m = parse_message(r, f.path);
          scanned[m.channel_id].emplace_back(m.log_time, r.offset);
          lo = std::min(lo, m.log_time);
          hi = std::max(hi, m.log_time);
          ++counts[m.channel_id];
          ++messages;
          t_min = std::min(t_min, m.log_time);
          t_max = std::max(t_max, m.log_time);
          if (channels_.count(m.channel_id) == 0)
            problem(off, "a message on channel " + std::to_string(m.channel_id) + ", which the summary does not list");
        });
        if (!scanned.empty() && (cf.start != lo || cf.end != hi))
          problem(off, "the chunk's time range does not match its messages'");
        if (ci != nullptr) {
          if (ci->chunk_length != kRecordHeader + len) problem(off, "ChunkIndex.chunk_length is wrong");
          if (ci->compression != cf.compression) problem(off, "ChunkIndex.compression is wrong");
          if (ci->compressed_size != cf.records_size) problem(off, "ChunkIndex.compressed_size is wrong");
          if (ci->uncompressed_size != cf.uncompressed_size) problem(off, "ChunkIndex.uncompressed_size is wrong");
          if (ci->message_start_time != cf.start || ci->message_end_time != cf.end)
            problem(off, "ChunkIndex time range differs from the chunk's");
          std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> indexed;
          if (ci->message_index_length > 0) {
            std::uint64_t first = UINT64_MAX;
            for (const auto& [ch, o] : ci->message_index_offsets) first = std::min(first, o);
            if (first != off + ci->chunk_length) problem(off, "the MessageIndex records do not follow the chunk");
            const auto block = f.read(first, ci->message_index_length, "MessageIndex records");
            for_each_record(block.data(), block.size(), f.path, first, "MessageIndex records", [&](const RecordView& r) {
              if (r.op != kMessageIndex) return;
              Cursor c(r.content, r.length, f.path, r.offset + kRecordHeader, "MessageIndex record");
              const std::uint16_t ch = c.u16("channel_id");
              auto mi = ci->message_index_offsets.find(ch);
              if (mi == ci->message_index_offsets.end() || mi->second != r.offset)
                problem(r.offset, "ChunkIndex.message_index_offsets does not point at channel " +
                                      std::to_string(ch) + "'s MessageIndex");
              const std::uint32_t bytes = c.u32("records length");
              Cursor e(c.take(bytes, "records"), bytes, f.path, c.offset() - bytes, "MessageIndex records");
              while (e.remaining() > 0) {
                const std::uint64_t t = e.u64("log_time");
                indexed[ch].emplace_back(t, e.u64("offset"));
              }
            });
          }
          if (indexed != scanned) problem(off, "the MessageIndex records do not list exactly the chunk's messages");
        }
      }
      off += kRecordHeader + len;
    }
    if (!data_end) problem(off, "no DataEnd record before the summary");
    for (const auto& [o, ci] : by_offset)
      if (seen_chunks.count(o) == 0) problem(o, "a ChunkIndex points at no Chunk record");
    if (has_statistics_) {
      const McapStatistics& s = statistics_;
      if (s.message_count != messages) problem(summary_start_, "Statistics.message_count is wrong");
      if (s.chunk_count != chunk_count) problem(summary_start_, "Statistics.chunk_count is wrong");
      if (s.channel_message_counts != counts) problem(summary_start_, "Statistics.channel_message_counts is wrong");
      if (s.schema_count != schemas_.size()) problem(summary_start_, "Statistics.schema_count is wrong");
      if (s.channel_count != channels_.size()) problem(summary_start_, "Statistics.channel_count is wrong");
      if (s.metadata_count != metadata_count) problem(summary_start_, "Statistics.metadata_count is wrong");
      if (s.attachment_count != attachment_count) problem(summary_start_, "Statistics.attachment_count is wrong");
      if (messages > 0 && (s.message_start_time != t_min || s.message_end_time != t_max))
        problem(summary_start_, "Statistics time range is wrong");
    }
  } catch (const McapError& e) {
    problems.emplace_back(e.what());
  }
  return problems;
}

McapRecovery McapReader::recover(const std::string& path,
                                 const std::function<void(const McapMessageView&)>& on_message) {
  File f(path);
  McapRecovery r;
  r.file_size = f.size;
  std::array<std::uint8_t, 8> magic{};
  if (f.size < kMagic.size()) throw McapError(path, 0, "expected the MCAP magic: the file has " + std::to_string(f.size) + " bytes");
  f.read_into(0, magic.data(), magic.size(), "magic");
  if (magic != kMagic) throw McapError(path, 0, "expected the MCAP magic \\x89MCAP0\\r\\n: not an MCAP file");

  std::uint64_t off = kMagic.size();
  std::uint32_t crc = mcap_crc32(0, kMagic.data(), kMagic.size());
  r.good_end_offset = off;
  auto deliver = [&](const MessageFields& m) {
    auto ch = r.channels.find(m.channel_id);
    if (ch == r.channels.end()) {
      ++r.orphan_messages;
      return;
    }
    on_message(McapMessageView{&ch->second, m.sequence, m.log_time, m.publish_time, m.data, m.size});
    ++r.messages;
  };
  std::vector<std::uint8_t> content;
  while (true) {
    const std::uint64_t left = f.size - off;
    if (left == 0) {
      r.stop_reason = "the file ends after the record ending at offset " + std::to_string(off) +
                      " without a DataEnd record: the writer did not close it";
      break;
    }
    if (left < kRecordHeader) {
      r.stop_reason = "the file ends inside the record header at offset " + std::to_string(off);
      break;
    }
    std::array<std::uint8_t, kRecordHeader> hdr{};
    f.read_into(off, hdr.data(), kRecordHeader, "a record header");
    std::uint64_t len;
    std::memcpy(&len, hdr.data() + 1, 8);
    if (len > left - kRecordHeader) {
      r.stop_reason = "the file ends " + std::to_string(left - kRecordHeader) + " bytes into the " + op_name(hdr[0]) +
                      " record at offset " + std::to_string(off) + " (" + std::to_string(len) + " bytes long)";
      break;
    }
    if (off == kMagic.size() && hdr[0] != kHeader)
      throw McapError(path, off, "expected a Header record (opcode 0x01) after the magic, found " + op_name(hdr[0]));
    content.resize(static_cast<std::size_t>(len));
    f.read_into(off + kRecordHeader, content.data(), len, op_name(hdr[0]) + " record");
    const RecordView rv{hdr[0], content.data(), content.size(), off};
    bool stop = false;
    try {
      switch (hdr[0]) {
        case kSchema: {
          McapSchema s = parse_schema(rv, path);
          r.schemas[s.id] = std::move(s);
          break;
        }
        case kChannel: {
          McapChannel ch = parse_channel(rv, path);
          r.channels[ch.id] = std::move(ch);
          break;
        }
        case kMessage:
          deliver(parse_message(rv, path));
          break;
        case kMetadata:
          r.metadata.push_back(parse_metadata(rv, path));
          break;
        case kChunk: {
          // All or nothing per chunk: every record is checked before any message is delivered.
          try {
            const auto records = chunk_records(parse_chunk_fields(rv, path), path, off);
            std::vector<RecordView> inner;
            for_each_record(records.data(), records.size(), path, 0, "the records of the chunk at offset " +
                            std::to_string(off), [&](const RecordView& x) {
              if (x.op == kMessage) parse_message(x, path);  // throws on a malformed one
              inner.push_back(x);
            });
            for (const RecordView& x : inner) {
              if (x.op == kSchema) {
                McapSchema s = parse_schema(x, path);
                r.schemas[s.id] = std::move(s);
              } else if (x.op == kChannel) {
                McapChannel ch = parse_channel(x, path);
                r.channels[ch.id] = std::move(ch);
              } else if (x.op == kMessage) {
                deliver(parse_message(x, path));
              }
            }
            ++r.chunks;
          } catch (const McapError& e) {
            ++r.corrupt_chunks;
            r.problems.emplace_back(e.what());
          }
          break;
        }
        case kDataEnd: {
          Cursor c(content.data(), content.size(), path, off + kRecordHeader, "DataEnd record");
          const std::uint32_t want = c.u32("data_section_crc");
          if (want != 0 && want != crc)
            r.problems.push_back(McapError(path, off, "DataEnd: the data section's CRC does not match").what());
          r.finished = true;
          r.stop_reason = "DataEnd at offset " + std::to_string(off) + ": the writer closed the file";
          stop = true;
          break;
        }
        case kFooter:
          r.finished = true;
          r.stop_reason = "Footer at offset " + std::to_string(off) + " (no DataEnd record)";
          stop = true;
          break;
        default:
          break;  // indexes (rebuilt by whoever rewrites the file), attachments, later opcodes
      }
    } catch (const McapError& e) {
      // A complete record that does not parse: its framing held, so skip it and go on.
      r.problems.emplace_back(e.what());
    }
    crc = mcap_crc32(crc, hdr.data(), hdr.size());
    crc = mcap_crc32(crc, content.data(), content.size());
    off += kRecordHeader + len;
    r.good_end_offset = off;
    if (stop) break;
  }
  r.lost_bytes = r.finished ? 0 : r.file_size - r.good_end_offset;
  return r;
}

}  // namespace ocp
