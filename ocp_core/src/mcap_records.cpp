// MCAP records: the opcodes' names, the parsers of the records the reader decodes, chunk
// decompression with its checks, and CRC-32 (the records' hash) with its combination.
#include "mcap_records.hpp"

#include <zstd.h>

#include <cstdio>

namespace ocp {

namespace {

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

}  // namespace

namespace mcap_internal {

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

}  // namespace mcap_internal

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

}  // namespace ocp
