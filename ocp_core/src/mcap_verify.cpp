// Checking and rescuing MCAP files: McapReader::verify walks the data section record by record
// and compares it with the summary; McapReader::recover scans a file without a usable summary
// (unfinished, truncated) and delivers what its complete records hold.
#include "mcap_records.hpp"

#include <algorithm>
#include <set>

namespace ocp {

using namespace mcap_internal;  // NOLINT(google-build-using-namespace): the private helpers

namespace {

/// One McapReader::verify() walk over the data section: the problems it finds and what it
/// counts, to compare with the summary.
struct Verifier {
  /// (log time, offset in the chunk's records) of each message, by channel.
  using Positions = std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>>;

  void problem(std::uint64_t off, const std::string& what) {
    problems.push_back("offset " + std::to_string(off) + ": " + what);
  }
  void data_section(std::uint64_t summary_start);
  void chunk(std::uint64_t off, std::uint64_t len, const RecordView& rv);
  Positions indexed_messages(std::uint64_t off, const McapChunkIndex* ci);
  void statistics(const McapStatistics& s, std::size_t schema_count, std::uint64_t summary_start);

  const File& f;
  const std::map<std::uint16_t, McapChannel>& channels;
  std::vector<std::string> problems;
  std::map<std::uint64_t, const McapChunkIndex*> by_offset;
  std::set<std::uint64_t> seen_chunks;
  std::map<std::uint16_t, std::uint64_t> counts;
  std::uint64_t messages = 0;
  std::uint64_t t_min = UINT64_MAX;
  std::uint64_t t_max = 0;
  std::uint32_t chunk_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t attachment_count = 0;
};

void Verifier::data_section(std::uint64_t summary_start) {
  // The data section, record by record, hashed as it goes (DataEnd holds the hash).
  std::uint64_t off = kMagic.size();
  std::uint32_t crc = mcap_crc32(0, kMagic.data(), kMagic.size());
  bool data_end = false;
  while (off < summary_start && !data_end) {
    std::array<std::uint8_t, kRecordHeader> hdr{};
    f.read_into(off, hdr.data(), kRecordHeader, "a record header");
    std::uint64_t len;
    std::memcpy(&len, hdr.data() + 1, 8);
    if (len > summary_start - off - kRecordHeader) {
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
      chunk(off, len, rv);
    }
    off += kRecordHeader + len;
  }
  if (!data_end) problem(off, "no DataEnd record before the summary");
}

/// A Chunk record: its messages (counted), its time range, its ChunkIndex and its MessageIndex
/// records.
void Verifier::chunk(std::uint64_t off, std::uint64_t len, const RecordView& rv) {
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
    if (channels.count(m.channel_id) == 0)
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
    const Positions indexed = indexed_messages(off, ci);
    if (indexed != scanned) problem(off, "the MessageIndex records do not list exactly the chunk's messages");
  }
}

/// The MessageIndex records of the chunk at `off`.
Verifier::Positions Verifier::indexed_messages(std::uint64_t off, const McapChunkIndex* ci) {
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
  return indexed;
}

/// The Statistics record against what the walk counted.
void Verifier::statistics(const McapStatistics& s, std::size_t schema_count,
                          std::uint64_t summary_start) {
  if (s.message_count != messages) problem(summary_start, "Statistics.message_count is wrong");
  if (s.chunk_count != chunk_count) problem(summary_start, "Statistics.chunk_count is wrong");
  if (s.channel_message_counts != counts)
    problem(summary_start, "Statistics.channel_message_counts is wrong");
  if (s.schema_count != schema_count) problem(summary_start, "Statistics.schema_count is wrong");
  if (s.channel_count != channels.size())
    problem(summary_start, "Statistics.channel_count is wrong");
  if (s.metadata_count != metadata_count)
    problem(summary_start, "Statistics.metadata_count is wrong");
  if (s.attachment_count != attachment_count)
    problem(summary_start, "Statistics.attachment_count is wrong");
  if (messages > 0 && (s.message_start_time != t_min || s.message_end_time != t_max))
    problem(summary_start, "Statistics time range is wrong");
}

/// One McapReader::recover() scan: what it found so far, and where its messages go.
struct Recovery {
  void deliver(const MessageFields& m);
  void chunk(const RecordView& rv, std::uint64_t off);
  bool record(const RecordView& rv, const std::vector<std::uint8_t>& content, std::uint64_t off,
              std::uint32_t crc);

  McapRecovery& r;
  const std::string& path;
  const std::function<void(const McapMessageView&)>& on_message;
};

void Recovery::deliver(const MessageFields& m) {
  auto ch = r.channels.find(m.channel_id);
  if (ch == r.channels.end()) {
    ++r.orphan_messages;
    return;
  }
  on_message(McapMessageView{&ch->second, m.sequence, m.log_time, m.publish_time, m.data, m.size});
  ++r.messages;
}

/// All or nothing per chunk: every record is checked before any message is delivered.
void Recovery::chunk(const RecordView& rv, std::uint64_t off) {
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
}

/// A complete record at `off`, into the recovery (`crc`: the data section's before it). True
/// when it ends the data section (DataEnd, Footer).
bool Recovery::record(const RecordView& rv, const std::vector<std::uint8_t>& content,
                      std::uint64_t off, std::uint32_t crc) {
  bool stop = false;
  try {
    switch (rv.op) {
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
        chunk(rv, off);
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
  return stop;
}

}  // namespace

std::vector<std::string> McapReader::verify() const {
  Verifier v{*file_, channels_};
  for (const McapChunkIndex& ci : chunk_indexes_) v.by_offset[ci.chunk_start_offset] = &ci;
  try {
    v.data_section(summary_start_);
    for (const auto& [o, ci] : v.by_offset)
      if (v.seen_chunks.count(o) == 0) v.problem(o, "a ChunkIndex points at no Chunk record");
    if (has_statistics_) v.statistics(statistics_, schemas_.size(), summary_start_);
  } catch (const McapError& e) {
    v.problems.emplace_back(e.what());
  }
  return v.problems;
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
  Recovery scan{r, path, on_message};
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
    const bool stop = scan.record(rv, content, off, crc);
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
