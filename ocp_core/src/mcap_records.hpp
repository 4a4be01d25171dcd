// MCAP writer and reader. Record layouts follow the MCAP specification (major version 0); every
// multi-byte field is little endian, strings and byte fields carry a length prefix (u32, or u64
// for chunk records and attachment data), maps a u32 byte length before their entries.
//
// The MCAP code's private declarations, shared by its files:
//   mcap_records.hpp/.cpp  opcodes, encoding (Buf) and decoding (Cursor, the record parsers)
//                          of records, chunk decompression, CRC-32
//   mcap_writer.cpp        McapWriter
//   mcap_reader.cpp        McapReader: the summary, indexed reads, metadata and attachments
//   mcap_verify.cpp        McapReader::verify and McapReader::recover
#pragma once

#include <ocp/mcap.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

namespace ocp {

static_assert(std::endian::native == std::endian::little,
              "the MCAP code copies little-endian fields with memcpy");

namespace mcap_internal {

inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
inline constexpr std::size_t kRecordHeader = 9;  // opcode + u64 length
inline constexpr std::size_t kFooterContent = 8 + 8 + 4;
inline constexpr std::size_t kFooterRecord = kRecordHeader + kFooterContent;
// A chunk this large is corruption, not data: refuse it before allocating.
inline constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{1} << 32;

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

std::string op_name(std::uint8_t op);
std::string errno_text();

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

McapSchema parse_schema(const RecordView& r, const std::string& path);
McapChannel parse_channel(const RecordView& r, const std::string& path);
McapMetadata parse_metadata(const RecordView& r, const std::string& path);

struct MessageFields {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

MessageFields parse_message(const RecordView& r, const std::string& path);

struct ChunkFields {
  std::uint64_t start = 0;
  std::uint64_t end = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string compression;
  const std::uint8_t* records = nullptr;
  std::uint64_t records_size = 0;
};

ChunkFields parse_chunk_fields(const RecordView& r, const std::string& path);
std::vector<std::uint8_t> chunk_records(const ChunkFields& f, const std::string& path,
                                        std::uint64_t offset);

/// The file a reader reads, by offset (McapReader::File is this).
struct File {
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

}  // namespace mcap_internal

struct McapReader::File : mcap_internal::File {
  using mcap_internal::File::File;
};

}  // namespace ocp
