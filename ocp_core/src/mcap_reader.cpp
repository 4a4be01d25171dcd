// The MCAP reader: the summary (through the Footer), indexed reads in log-time order over the
// chunks that overlap a time range, metadata and attachments by their indexes.
#include "mcap_records.hpp"

#include <algorithm>
#include <cstdio>
#include <queue>
#include <set>

namespace ocp {

using namespace mcap_internal;  // NOLINT(google-build-using-namespace): the private helpers

// =============================================================================================
// Reader

McapReader::~McapReader() = default;

namespace {

/// The magic and the Header record (profile and library). Returns the offset after the Header.
std::uint64_t read_header(const File& f, const std::string& path, std::string& profile,
                          std::string& library) {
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
    profile = c.str("profile");
    library = c.str("library");
  }
  const std::uint64_t header_end = kMagic.size() + kRecordHeader + header_len;
  return header_end;
}

/// The summary section against the Footer's summary CRC (0: none).
void check_summary_crc(const std::string& path, const std::vector<std::uint8_t>& summary,
                       const std::vector<std::uint8_t>& tail, std::uint32_t summary_crc,
                       std::uint64_t summary_start) {
  if (summary_crc != 0) {
    std::uint32_t crc = mcap_crc32(0, summary.data(), summary.size());
    crc = mcap_crc32(crc, tail.data(), kRecordHeader + 16);
    if (crc != summary_crc) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "summary CRC mismatch: the summary hashes to 0x%08x, the Footer says 0x%08x",
                    crc, summary_crc);
      throw McapError(path, summary_start, buf);
    }
  }
}

McapChunkIndex read_chunk_index(Cursor& c) {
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
  return ci;
}

void read_statistics(Cursor& c, McapStatistics& s) {
  s.message_count = c.u64("message_count");
  s.schema_count = c.u16("schema_count");
  s.channel_count = c.u32("channel_count");
  s.attachment_count = c.u32("attachment_count");
  s.metadata_count = c.u32("metadata_count");
  s.chunk_count = c.u32("chunk_count");
  s.message_start_time = c.u64("message_start_time");
  s.message_end_time = c.u64("message_end_time");
  s.channel_message_counts = c.u16_u64_map("channel_message_counts");
}

}  // namespace

McapReader::McapReader(const std::string& path) : file_(std::make_unique<File>(path)) {
  const File& f = *file_;
  const std::uint64_t header_end = read_header(f, path, profile_, library_);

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
  check_summary_crc(path, summary, tail, summary_crc, summary_start_);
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
        chunk_indexes_.push_back(read_chunk_index(c));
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
        read_statistics(c, statistics_);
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

/// Loads a chunk's selected index entries (sorted by time, then position) and, if any, its records.
std::unique_ptr<ChunkCursor> load_chunk(const File& f, const McapChunkIndex& ci, std::size_t order,
                                        const std::set<std::uint16_t>& wanted,
                                        const McapReadFilter& filter) {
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
}

/// The message a MessageIndex entry points at, checked against the entry.
MessageFields message_at(const File& f, const ChunkCursor* cur, const ChunkCursor::Entry& e) {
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
  return m;
}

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
      auto cur = load_chunk(f, *chunks[next_chunk], next_chunk, wanted, filter);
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
    const MessageFields m = message_at(f, cur, e);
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

}  // namespace ocp
