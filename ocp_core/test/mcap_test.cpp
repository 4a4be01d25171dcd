// The MCAP writer and reader. Oracles: a CDR encoder driven by each registered type's IDL text
// whose output Fast DDS's generated code must re-serialize byte for byte (so the payloads are
// exactly what Fast DDS puts on the wire) and whose values idl_cdr must decode back; the file's
// own indexes checked against a linear scan (McapReader::verify); truncations at known offsets
// against the chunk boundaries the index reports; a real writer process killed with SIGKILL;
// and the official TypeScript reader (@mcap/core + @foxglove/omgidl-serialization).
#include "mcap_test_payload.hpp"

#include <ocp/idl_cdr.hpp>
#include <ocp/mcap.hpp>
#include <ocp/type_registry.hpp>

#include <fastdds/rtps/common/SerializedPayload.h>

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

extern char** environ;

namespace ocp {

/// Test names and failure messages say "none" / "zstd", not the enum's bytes.
inline void PrintTo(McapCompression c, std::ostream* os) { *os << (c == McapCompression::kZstd ? "zstd" : "none"); }

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

/// A folder of its own per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "ocp_mcap_" + std::to_string(::getpid()) + "_" + info->test_suite_name() + "_" + info->name();
    std::replace(name.begin(), name.end(), '/', '_');
    dir_ = fs::temp_directory_path() / name;
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

 private:
  fs::path dir_;
};

Bytes read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const Bytes& b, std::size_t n) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(n));
}

// ---------------------------------------------------------------------------------------------
// Samples of every registered type with pseudo-random field values.

/// Encodes pseudo-random values of an IDL struct as plain little-endian CDR (Fast DDS 2.9's
/// encoding) and records the same values as the idl::Value that idl_cdr should decode.
class SampleGen {
 public:
  SampleGen(const idl::Schema& schema, std::uint64_t seed) : schema_(schema), rng_(seed) {}

  std::pair<Bytes, idl::Value> sample(const std::string& type) {
    b_ = {0x00, 0x01, 0x00, 0x00};  // encapsulation: CDR, little endian
    idl::Value v = structure(type);
    return {b_, v};
  }

 private:
  void align(std::size_t a) {
    while ((b_.size() - 4) % a != 0) b_.push_back(0);
  }
  template <class T>
  void put(T v) {
    align(sizeof v);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    b_.insert(b_.end(), p, p + sizeof v);
  }
  static idl::Value scalar(std::string s, bool is_string = false) {
    idl::Value v;
    v.scalar = std::move(s);
    v.is_string = is_string;
    return v;
  }
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng_() % n); }

  double real() {
    switch (below(5)) {
      case 0: return 0.0;
      case 1: return static_cast<double>(static_cast<std::int32_t>(rng_()));
      case 2: return std::uniform_real_distribution<double>(-1e3, 1e3)(rng_);
      default: {
        const double mag = std::pow(10.0, std::uniform_real_distribution<double>(-300, 300)(rng_));
        return (rng_() & 1U) ? -mag : mag;
      }
    }
  }

  idl::Value primitive(const std::string& name) {
    char buf[40];
    if (name == "double") {
      const double d = real();
      put(d);
      std::snprintf(buf, sizeof buf, "%.17g", d);
    } else if (name == "float") {
      const auto f = static_cast<float>(std::uniform_real_distribution<double>(-1e6, 1e6)(rng_));
      put(f);
      std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(f));
    } else if (name == "boolean") {
      const std::uint8_t x = rng_() & 1U;
      put(x);
      return scalar(x ? "true" : "false");
    } else if (name == "octet" || name == "uint8") {
      const auto x = static_cast<std::uint8_t>(rng_());
      put(x);
      std::snprintf(buf, sizeof buf, "%u", x);
    } else if (name == "char" || name == "int8") {
      const auto x = static_cast<std::int8_t>(rng_());
      put(x);
      std::snprintf(buf, sizeof buf, "%d", x);
    } else if (name == "int16") {
      const auto x = static_cast<std::int16_t>(rng_());
      put(x);
      std::snprintf(buf, sizeof buf, "%d", x);
    } else if (name == "uint16") {
      const auto x = static_cast<std::uint16_t>(rng_());
      put(x);
      std::snprintf(buf, sizeof buf, "%u", x);
    } else if (name == "int32") {
      const auto x = static_cast<std::int32_t>(rng_());
      put(x);
      std::snprintf(buf, sizeof buf, "%" PRId32, x);
    } else if (name == "uint32") {
      const auto x = static_cast<std::uint32_t>(rng_());
      put(x);
      std::snprintf(buf, sizeof buf, "%" PRIu32, x);
    } else if (name == "int64") {
      const auto x = static_cast<std::int64_t>(rng_());
      put(x);
      std::snprintf(buf, sizeof buf, "%" PRId64, x);
    } else if (name == "uint64") {
      const std::uint64_t x = rng_();
      put(x);
      std::snprintf(buf, sizeof buf, "%" PRIu64, x);
    } else {
      ADD_FAILURE() << "SampleGen: no generator for primitive " << name;
      return scalar("?");
    }
    return scalar(buf);
  }

  idl::Value value(const idl::TypeRef& t) {
    switch (t.kind) {
      case idl::TypeRef::Kind::kPrimitive:
        return primitive(t.name);
      case idl::TypeRef::Kind::kString: {
        // Printable ASCII including the characters JSON and YAML must escape.
        static const std::string alphabet = "abcXYZ019 _-\"\\/:{}[],.";
        const std::size_t n = below(std::min<std::size_t>(t.bound == 0 ? 16 : t.bound, 16) + 1);
        std::string s;
        for (std::size_t i = 0; i < n; ++i) s += alphabet[below(alphabet.size())];
        put(static_cast<std::uint32_t>(s.size() + 1));
        b_.insert(b_.end(), s.begin(), s.end());
        b_.push_back(0);
        return scalar(s, true);
      }
      case idl::TypeRef::Kind::kSequence: {
        const std::size_t n = below(std::min<std::size_t>(t.bound == 0 ? 8 : t.bound, 8) + 1);
        put(static_cast<std::uint32_t>(n));
        idl::Value list;
        list.kind = idl::Value::Kind::kList;
        for (std::size_t i = 0; i < n; ++i) list.items.push_back(value(*t.element));
        return list;
      }
      case idl::TypeRef::Kind::kStruct:
        return structure(t.name);
    }
    return {};
  }

  idl::Value member(const idl::Member& m, std::size_t d) {
    if (d == m.dims.size()) return value(*m.type);
    idl::Value list;
    list.kind = idl::Value::Kind::kList;
    for (std::uint32_t i = 0; i < m.dims[d]; ++i) list.items.push_back(member(m, d + 1));
    return list;
  }

  idl::Value structure(const std::string& name) {
    const idl::Struct* s = schema_.find(name);
    EXPECT_NE(s, nullptr) << name;
    idl::Value v;
    v.kind = idl::Value::Kind::kMap;
    if (s == nullptr) return v;
    for (const idl::Member& m : s->members) v.fields.emplace_back(m.name, member(m, 0));
    return v;
  }

  const idl::Schema& schema_;
  std::mt19937_64 rng_;
  Bytes b_;
};

/// Fast DDS's own bytes for a payload: deserialized into the generated type, serialized again.
Bytes fastdds_reserialize(const TypeInfo& ti, const Bytes& cdr) {
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> ts(ti.make_type_support());
  eprosima::fastrtps::rtps::SerializedPayload_t in(static_cast<std::uint32_t>(cdr.size()));
  std::copy(cdr.begin(), cdr.end(), in.data);
  in.length = static_cast<std::uint32_t>(cdr.size());
  void* sample = ts->createData();
  Bytes out;
  if (ts->deserialize(&in, sample)) {
    eprosima::fastrtps::rtps::SerializedPayload_t payload(ts->getSerializedSizeProvider(sample)());
    if (ts->serialize(sample, &payload)) out.assign(payload.data, payload.data + payload.length);
  }
  ts->deleteData(sample);
  return out;
}

struct Sample {
  std::string type;
  std::string topic;
  Bytes cdr;
  idl::Value value;
  std::uint64_t log_time = 0;
};

/// `per_type` samples of every registered type, log times interleaved across types.
std::vector<Sample> every_type_samples(int per_type) {
  std::vector<Sample> out;
  const auto names = TypeRegistry::instance().names();
  std::uint64_t seed = 1;
  for (int k = 0; k < per_type; ++k) {
    for (const std::string& name : names) {
      const TypeInfo& ti = *TypeRegistry::instance().find(name);
      const idl::Schema schema = idl::Schema::parse(ti.idl_text);
      auto [cdr, value] = SampleGen(schema, seed++).sample(name);
      std::string topic = "/test/" + name.substr(name.rfind(':') + 1);
      out.push_back({name, topic, std::move(cdr), std::move(value), 1'000'000'000ULL + out.size() * 1'000'000ULL});
    }
  }
  return out;
}

std::string yaml(const idl::Value& v) { return idl::to_yaml(v); }

// ---------------------------------------------------------------------------------------------

TEST(McapCrc32, MatchesTheStandardCheckValueAndChains) {
  const char* text = "123456789";
  EXPECT_EQ(mcap_crc32(0, text, 9), 0xCBF43926U);  // the CRC-32/ISO-HDLC check value
  EXPECT_EQ(mcap_crc32(mcap_crc32(0, text, 4), text + 4, 5), 0xCBF43926U);
  EXPECT_EQ(mcap_crc32(0, nullptr, 0), 0U);
  // Slicing by 8 against the bit-by-bit definition, every length and alignment up to 40 bytes.
  std::mt19937 rng(7);
  Bytes data(64);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  for (std::size_t start = 0; start < 8; ++start) {
    for (std::size_t n = 0; n <= 40; ++n) {
      std::uint32_t c = 0xFFFFFFFFU;
      for (std::size_t i = start; i < start + n; ++i) {
        c ^= data[i];
        for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xEDB88320U ^ (c >> 1) : c >> 1;
      }
      EXPECT_EQ(mcap_crc32(0, data.data() + start, n), ~c) << start << " " << n;
    }
  }
}

TEST(McapCrc32, CombineEqualsHashingTheConcatenation) {
  std::mt19937 rng(9);
  Bytes data(5000);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  for (std::size_t split : {0, 1, 7, 8, 100, 1024, 4095, 5000}) {
    const std::uint32_t a = mcap_crc32(0, data.data(), split);
    const std::uint32_t b = mcap_crc32(0, data.data() + split, data.size() - split);
    EXPECT_EQ(mcap_crc32_combine(a, b, data.size() - split), mcap_crc32(0, data.data(), data.size())) << split;
  }
}

TEST(McapSamples, GeneratedPayloadsAreWhatFastDdsSerializes) {
  // The oracle behind every test below: Fast DDS's generated code turns the generated bytes
  // back into exactly the same bytes, and idl_cdr decodes them to the generated values.
  const auto samples = every_type_samples(3);
  ASSERT_GE(samples.size(), 3 * TypeRegistry::instance().names().size());
  for (const Sample& s : samples) {
    const TypeInfo& ti = *TypeRegistry::instance().find(s.type);
    EXPECT_EQ(fastdds_reserialize(ti, s.cdr), s.cdr) << s.type;
    const idl::Schema schema = idl::Schema::parse(ti.idl_text);
    EXPECT_EQ(yaml(idl::decode(schema, s.type, s.cdr.data(), s.cdr.size())), yaml(s.value)) << s.type;
  }
}

/// Writes samples, one schema per type, one channel per topic; returns the channel ids by topic.
std::map<std::string, std::uint16_t> write_samples(McapWriter& w, const std::vector<Sample>& samples) {
  std::map<std::string, std::uint16_t> schema_ids;
  std::map<std::string, std::uint16_t> channel_ids;
  for (const Sample& s : samples) {
    if (!schema_ids.count(s.type))
      schema_ids[s.type] = w.add_schema(s.type, "omgidl", TypeRegistry::instance().find(s.type)->idl_text);
    if (!channel_ids.count(s.topic))
      channel_ids[s.topic] = w.add_channel(s.topic, "cdr", schema_ids[s.type], {{"type", s.type}});
    w.write(channel_ids[s.topic], s.log_time, s.log_time + 17, s.cdr);
  }
  return channel_ids;
}

class McapRoundTrip : public ::testing::TestWithParam<McapCompression> {};

TEST_P(McapRoundTrip, EveryRegisteredTypeReadsBackEqualAndDecodes) {
  TempDir tmp;
  const std::string path = tmp.path("every_type.mcap");
  const auto samples = every_type_samples(4);
  McapWriterOptions opt;
  opt.compression = GetParam();
  opt.chunk_size_bytes = 4096;  // several chunks
  {
    McapWriter w(path, opt);
    write_samples(w, samples);
    w.add_metadata("run", {{"seed", "1"}, {"version", "test"}});
    w.close();
    EXPECT_EQ(w.statistics().message_count, samples.size());
    EXPECT_EQ(w.durable_message_count(), samples.size());
  }

  McapReader r(path);
  EXPECT_TRUE(r.verify().empty()) << ::testing::PrintToString(r.verify());
  EXPECT_GT(r.chunk_indexes().size(), 1U);
  for (const McapChunkIndex& ci : r.chunk_indexes())
    EXPECT_EQ(ci.compression, GetParam() == McapCompression::kZstd ? "zstd" : "");
  ASSERT_EQ(r.schemas().size(), TypeRegistry::instance().names().size());
  for (const auto& [id, s] : r.schemas()) {
    EXPECT_EQ(s.encoding, "omgidl");
    EXPECT_EQ(s.data, TypeRegistry::instance().find(s.name)->idl_text) << s.name;
  }
  std::map<std::string, std::vector<const Sample*>> by_topic;
  for (const Sample& s : samples) by_topic[s.topic].push_back(&s);

  std::size_t n = 0;
  std::uint64_t last_time = 0;
  r.read([&](const McapMessageView& m) {
    ASSERT_NE(m.channel, nullptr);
    const auto& list = by_topic[m.channel->topic];
    ASSERT_LT(m.sequence, list.size()) << m.channel->topic;
    const Sample& s = *list[m.sequence];
    EXPECT_EQ(m.channel->message_encoding, "cdr");
    EXPECT_EQ(m.log_time_ns, s.log_time);
    EXPECT_EQ(m.publish_time_ns, s.log_time + 17);
    EXPECT_GE(m.log_time_ns, last_time);
    last_time = m.log_time_ns;
    ASSERT_EQ(Bytes(m.data, m.data + m.size), s.cdr) << s.topic;
    const McapSchema& schema = r.schemas().at(m.channel->schema_id);
    EXPECT_EQ(schema.name, s.type);
    EXPECT_EQ(yaml(idl::decode(idl::Schema::parse(schema.data), schema.name, m.data, m.size)), yaml(s.value));
    ++n;
  });
  EXPECT_EQ(n, samples.size());
  ASSERT_EQ(r.metadata().size(), 1U);
  EXPECT_EQ(r.metadata()[0].name, "run");
  EXPECT_EQ(r.metadata()[0].metadata.at("seed"), "1");
}

INSTANTIATE_TEST_SUITE_P(Mcap, McapRoundTrip,
                         ::testing::Values(McapCompression::kNone, McapCompression::kZstd),
                         [](const auto& info) { return info.param == McapCompression::kZstd ? "zstd" : "none"; });

// ---------------------------------------------------------------------------------------------
// Chunks and indexes

struct Written {
  std::uint16_t channel;
  std::uint64_t log_time;
  Bytes data;
};

/// Three topics at 100, 50 and 10 Hz for `seconds`, payloads of 60..260 bytes.
std::vector<Written> three_topics(McapWriter& w, double seconds) {
  const std::uint16_t s = w.add_schema("test::Blob", "omgidl", "module test { struct Blob { octet b; }; };");
  const std::uint16_t a = w.add_channel("/a", "cdr", s);
  const std::uint16_t b = w.add_channel("/b", "cdr", s);
  const std::uint16_t c = w.add_channel("/c", "cdr", s);
  std::vector<Written> out;
  std::mt19937 rng(3);
  for (std::uint64_t tick = 0; tick < static_cast<std::uint64_t>(seconds * 100); ++tick) {
    const std::uint64_t t = tick * 10'000'000ULL;
    for (std::uint16_t ch : {a, b, c}) {
      if ((ch == b && tick % 2 != 0) || (ch == c && tick % 10 != 0)) continue;
      Bytes d(60 + rng() % 200);  // compressible, like telemetry: mostly regular, some noise
      for (std::size_t i = 0; i < d.size(); ++i)
        d[i] = static_cast<std::uint8_t>(i % 8 == 0 ? rng() : (i + tick) & 0x3FU);
      w.write(ch, t, t, d);
      out.push_back({ch, t, std::move(d)});
    }
  }
  return out;
}

TEST(McapChunks, ChunksCloseAtTheSizeBoundAndEveryIndexMatchesAScan) {
  TempDir tmp;
  const std::string path = tmp.path("chunks.mcap");
  McapWriterOptions opt;
  opt.chunk_size_bytes = 8192;
  opt.chunk_span_ns = 0;
  McapWriter w(path, opt);
  const auto written = three_topics(w, 10.0);
  w.close();

  McapReader r(path);
  EXPECT_TRUE(r.verify().empty()) << ::testing::PrintToString(r.verify());
  ASSERT_GT(r.chunk_indexes().size(), 10U);
  ASSERT_TRUE(r.has_statistics());
  EXPECT_EQ(r.statistics().message_count, written.size());
  EXPECT_EQ(r.statistics().chunk_count, r.chunk_indexes().size());
  EXPECT_EQ(r.statistics().message_start_time, 0U);
  EXPECT_EQ(r.statistics().message_end_time, written.back().log_time);
  const std::size_t largest_record = 9 + 22 + 260;
  for (std::size_t i = 0; i < r.chunk_indexes().size(); ++i) {
    const McapChunkIndex& ci = r.chunk_indexes()[i];
    EXPECT_LT(ci.uncompressed_size, opt.chunk_size_bytes + largest_record);
    if (i + 1 < r.chunk_indexes().size()) {
      EXPECT_GE(ci.uncompressed_size, opt.chunk_size_bytes);
    }
    EXPECT_EQ(ci.compressed_size, ci.uncompressed_size);
    if (i > 0) {
      const McapChunkIndex& prev = r.chunk_indexes()[i - 1];
      EXPECT_EQ(ci.chunk_start_offset, prev.chunk_start_offset + prev.chunk_length + prev.message_index_length);
    }
  }
}

TEST(McapChunks, ChunksCloseAtTheLogTimeSpanBound) {
  TempDir tmp;
  const std::string path = tmp.path("span.mcap");
  McapWriterOptions opt;
  opt.chunk_span_ns = 100'000'000;  // 0.1 s
  McapWriter w(path, opt);
  three_topics(w, 2.0);
  w.close();
  McapReader r(path);
  EXPECT_TRUE(r.verify().empty());
  // 200 ticks 10 ms apart; a chunk takes 11 of them (its span reaches exactly 0.1 s): 19 chunks.
  EXPECT_EQ(r.chunk_indexes().size(), 19U);
  for (const McapChunkIndex& ci : r.chunk_indexes())
    EXPECT_LE(ci.message_end_time - ci.message_start_time, opt.chunk_span_ns);
}

TEST(McapChunks, FlushClosesTheOpenChunkAndAnEmptyFileIsValid) {
  TempDir tmp;
  const std::string path = tmp.path("flush.mcap");
  McapWriter w(path);
  const std::uint16_t s = w.add_schema("test::Blob", "omgidl", "module test { struct Blob { octet b; }; };");
  const std::uint16_t c = w.add_channel("/a", "cdr", s);
  const std::uint8_t byte = 1;
  w.write(c, 5, 5, &byte, 1);
  EXPECT_EQ(w.durable_message_count(), 0U);
  EXPECT_GT(w.open_chunk_bytes(), 0U);
  w.flush();
  EXPECT_EQ(w.durable_message_count(), 1U);
  EXPECT_EQ(w.open_chunk_bytes(), 0U);
  w.flush();  // nothing open: no empty chunk
  w.close();
  w.close();  // idempotent
  McapReader r(path);
  EXPECT_EQ(r.chunk_indexes().size(), 1U);
  EXPECT_TRUE(r.verify().empty());

  const std::string empty = tmp.path("empty.mcap");
  McapWriter(empty).close();
  McapReader e(empty);
  EXPECT_TRUE(e.verify().empty());
  EXPECT_EQ(e.read([](const McapMessageView&) {}), 0U);
  EXPECT_EQ(e.statistics().message_count, 0U);
}

TEST(McapChunks, CompressionShrinksTelemetryAndKeepsEveryMessage) {
  TempDir tmp;
  std::map<McapCompression, std::vector<Bytes>> got;
  std::map<McapCompression, std::uintmax_t> size;
  for (McapCompression c : {McapCompression::kNone, McapCompression::kZstd}) {
    const std::string path = tmp.path(c == McapCompression::kZstd ? "z.mcap" : "n.mcap");
    McapWriterOptions opt;
    opt.compression = c;
    McapWriter w(path, opt);
    three_topics(w, 20.0);
    w.close();
    McapReader r(path);
    EXPECT_TRUE(r.verify().empty());
    r.read([&](const McapMessageView& m) { got[c].emplace_back(m.data, m.data + m.size); });
    size[c] = fs::file_size(path);
  }
  EXPECT_EQ(got[McapCompression::kNone], got[McapCompression::kZstd]);
  EXPECT_LT(size[McapCompression::kZstd] * 2, size[McapCompression::kNone]);
}

TEST(McapChunks, AMessageLargerThanAChunkGetsAChunkOfItsOwn) {
  TempDir tmp;
  const std::string path = tmp.path("big.mcap");
  McapWriterOptions opt;
  opt.chunk_size_bytes = 1024;
  opt.compression = McapCompression::kZstd;
  McapWriter w(path, opt);
  const std::uint16_t c = w.add_channel("/big", "cdr", 0);
  Bytes big(1 << 20);
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<std::uint8_t>(i * 2654435761U >> 24);
  const Bytes small(10, 7);
  w.write(c, 1, 1, small);
  w.write(c, 2, 2, big);
  w.write(c, 3, 3, small);
  w.close();
  McapReader r(path);
  EXPECT_TRUE(r.verify().empty());
  EXPECT_EQ(r.chunk_indexes().size(), 2U);  // [small, big] closes at the size bound; [small]
  std::vector<Bytes> got;
  r.read([&](const McapMessageView& m) { got.emplace_back(m.data, m.data + m.size); });
  ASSERT_EQ(got.size(), 3U);
  EXPECT_EQ(got[1], big);
}

TEST(McapChunks, MetadataAndAttachmentsAreIndexed) {
  TempDir tmp;
  const std::string path = tmp.path("meta.mcap");
  McapWriter w(path);
  w.add_metadata("descriptor", {{"text", "deployment: x\ncomponents: {}\n"}, {"path", "d.yaml"}});
  w.add_metadata("build", {{"version", "0.1.0"}, {"seeds", "1,2,3"}});
  w.add_attachment("d.yaml", "application/yaml", 10, 20, "deployment: x\n");
  w.close();
  McapReader r(path);
  EXPECT_TRUE(r.verify().empty()) << ::testing::PrintToString(r.verify());
  const auto md = r.metadata();
  ASSERT_EQ(md.size(), 2U);
  EXPECT_EQ(md[0].name, "descriptor");
  EXPECT_EQ(md[0].metadata.at("text"), "deployment: x\ncomponents: {}\n");
  EXPECT_EQ(md[1].metadata.at("seeds"), "1,2,3");
  const auto at = r.attachments();
  ASSERT_EQ(at.size(), 1U);
  EXPECT_EQ(at[0].name, "d.yaml");
  EXPECT_EQ(at[0].media_type, "application/yaml");
  EXPECT_EQ(at[0].log_time_ns, 10U);
  EXPECT_EQ(at[0].create_time_ns, 20U);
  EXPECT_EQ(at[0].data, "deployment: x\n");
  EXPECT_EQ(r.statistics().metadata_count, 2U);
  EXPECT_EQ(r.statistics().attachment_count, 1U);
}

// ---------------------------------------------------------------------------------------------
// Seeking by time and topic

TEST(McapSeek, TimeRangeAndTopicFilterDeliverExactlyTheirMessagesInTimeOrder) {
  TempDir tmp;
  const std::string path = tmp.path("seek.mcap");
  McapWriterOptions opt;
  opt.chunk_size_bytes = 2048;
  McapWriter w(path, opt);
  const auto written = three_topics(w, 5.0);
  w.close();
  McapReader r(path);
  const std::uint16_t a = r.find_channel("/a")->id;
  const std::uint16_t c = r.find_channel("/c")->id;
  ASSERT_EQ(r.find_channel("/nope"), nullptr);

  McapReadFilter f;
  f.topics = {"/a", "/c"};
  f.start_ns = 1'230'000'000;  // exactly on a message: inclusive
  f.end_ns = 3'400'000'000;
  std::vector<std::pair<std::uint16_t, std::uint64_t>> expected;
  for (const Written& x : written)
    if ((x.channel == a || x.channel == c) && x.log_time >= f.start_ns && x.log_time <= f.end_ns)
      expected.emplace_back(x.channel, x.log_time);
  std::vector<std::pair<std::uint16_t, std::uint64_t>> got;
  EXPECT_EQ(r.read(f, [&](const McapMessageView& m) { got.emplace_back(m.channel->id, m.log_time_ns); }),
            expected.size());
  EXPECT_EQ(got, expected);

  f.topics = {"/nope"};
  EXPECT_EQ(r.read(f, [](const McapMessageView&) {}), 0U);
  f.topics = {};
  f.start_ns = 10'000'000'000;
  f.end_ns = UINT64_MAX;
  EXPECT_EQ(r.read(f, [](const McapMessageView&) {}), 0U);
}

/// Flips one byte of the records of chunk `i` (an uncompressed file): its CRC no longer matches.
void corrupt_chunk(const std::string& path, const McapChunkIndex& ci) {
  Bytes b = read_bytes(path);
  const std::size_t records_start = ci.chunk_start_offset + ci.chunk_length - ci.compressed_size;
  b[records_start + ci.compressed_size / 2] ^= 0x40;
  write_bytes(path, b, b.size());
}

TEST(McapSeek, ASeekReadsOnlyTheChunksItNeeds) {
  // Chunks outside the time range, or holding none of the topics, are corrupted: a reader that
  // opened them would throw on their CRC.
  TempDir tmp;
  const std::string path = tmp.path("skip.mcap");
  McapWriterOptions opt;
  opt.chunk_size_bytes = 2048;
  McapWriter w(path, opt);
  const std::uint16_t s = w.add_schema("test::Blob", "omgidl", "module test { struct Blob { octet b; }; };");
  const std::uint16_t a = w.add_channel("/a", "cdr", s);
  const std::uint16_t b = w.add_channel("/b", "cdr", s);
  const Bytes d(300, 1);
  for (std::uint64_t i = 0; i < 100; ++i) w.write(i < 50 ? a : b, i * 1000, i * 1000, d);  // /a, then /b
  w.close();
  const std::vector<McapChunkIndex> chunks = McapReader(path).chunk_indexes();
  ASSERT_GT(chunks.size(), 6U);
  corrupt_chunk(path, chunks.front());
  corrupt_chunk(path, chunks.back());  // /b only

  McapReader r(path);
  McapReadFilter f;
  f.start_ns = chunks[1].message_start_time;
  f.end_ns = chunks[3].message_end_time;
  f.topics = {"/a"};
  std::uint64_t n = 0;
  EXPECT_NO_THROW(n = r.read(f, [](const McapMessageView&) {}));
  EXPECT_GT(n, 0U);
  f.start_ns = chunks[1].message_start_time;
  f.end_ns = UINT64_MAX;
  EXPECT_NO_THROW(r.read(f, [](const McapMessageView&) {}));
  f.topics = {};
  EXPECT_THROW(r.read(f, [](const McapMessageView&) {}), McapError);  // now the last chunk is needed
}

TEST(McapSeek, OverlappingChunksAreMergedInLogTimeOrder) {
  TempDir tmp;
  const std::string path = tmp.path("overlap.mcap");
  McapWriterOptions opt;
  opt.chunk_size_bytes = 512;
  opt.chunk_span_ns = 0;
  McapWriter w(path, opt);
  const std::uint16_t c1 = w.add_channel("/late", "cdr", 0);
  const std::uint16_t c2 = w.add_channel("/early", "cdr", 0);
  std::vector<std::uint64_t> times;
  std::mt19937 rng(11);
  for (int i = 0; i < 400; ++i) {
    // Out of order by up to 50 ms (a late topic), all distinct.
    const std::uint64_t t = static_cast<std::uint64_t>(i) * 1'000'000ULL * 1000 + rng() % 50'000'000ULL;
    w.write(i % 2 ? c1 : c2, t, t, Bytes(40, static_cast<std::uint8_t>(i)));
    times.push_back(t);
  }
  w.close();
  McapReader r(path);
  EXPECT_TRUE(r.verify().empty());
  std::vector<std::uint64_t> got;
  r.read([&](const McapMessageView& m) { got.push_back(m.log_time_ns); });
  std::sort(times.begin(), times.end());
  EXPECT_EQ(got, times);
}

// ---------------------------------------------------------------------------------------------
// Corruption and errors

TEST(McapCorruption, AChunkWithABadCrcIsReportedWithItsOffset) {
  TempDir tmp;
  const std::string path = tmp.path("crc.mcap");
  McapWriterOptions opt;
  opt.chunk_size_bytes = 2048;
  {
    McapWriter w(path, opt);
    three_topics(w, 1.0);
  }  // the destructor closes
  const McapChunkIndex bad = McapReader(path).chunk_indexes().at(2);
  corrupt_chunk(path, bad);
  McapReader r(path);  // the summary is intact
  try {
    r.read([](const McapMessageView&) {});
    FAIL() << "read() accepted a chunk with a bad CRC";
  } catch (const McapError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_EQ(e.offset(), bad.chunk_start_offset);
    EXPECT_NE(std::string(e.what()).find("CRC mismatch"), std::string::npos) << e.what();
  }
  const auto problems = r.verify();
  EXPECT_FALSE(problems.empty());
  std::uint64_t n = 0;
  const McapRecovery rec = McapReader::recover(path, [&](const McapMessageView&) { ++n; });
  EXPECT_EQ(rec.corrupt_chunks, 1U);
  EXPECT_EQ(rec.chunks, McapReader(path).chunk_indexes().size() - 1);
  EXPECT_TRUE(rec.finished);
  ASSERT_FALSE(rec.problems.empty());
  EXPECT_NE(rec.problems[0].find("offset " + std::to_string(bad.chunk_start_offset)), std::string::npos);
  // DataEnd's CRC covers the data section: the flipped byte shows there too.
  EXPECT_NE(rec.problems.back().find("data section's CRC"), std::string::npos);
}

TEST(McapCorruption, ABadSummaryCrcOrMagicIsAClearError) {
  TempDir tmp;
  const std::string path = tmp.path("summary.mcap");
  {
    McapWriter w(path);
    three_topics(w, 0.5);
  }
  const Bytes good = read_bytes(path);
  auto expect_error = [&](const Bytes& b, const std::string& needle) {
    write_bytes(path, b, b.size());
    try {
      McapReader r(path);
      ADD_FAILURE() << "opened a corrupt file; expected: " << needle;
    } catch (const McapError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind(path + ": offset ", 0), 0U) << e.what();
    }
  };
  Bytes b = good;
  b[b.size() - 8 - 29 - 20] ^= 1;  // a byte of the summary offsets
  expect_error(b, "summary CRC mismatch");
  b = good;
  b[0] = 'X';
  expect_error(b, "not an MCAP file");
  b = good;
  b.back() = 0;
  expect_error(b, "unfinished or truncated");
  expect_error(Bytes(good.begin(), good.begin() + 20), "too small");
  try {
    McapReader r(tmp.path("missing.mcap"));
    ADD_FAILURE();
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

TEST(McapCorruption, EverySingleBitFlipIsDetectedAndRecoveryNeverCrashes) {
  // Every byte of the file is covered by a CRC (the data section's, a chunk's, the summary's)
  // or checked as magic, so one flipped bit anywhere makes the reader throw or verify() complain.
  TempDir tmp;
  for (McapCompression comp : {McapCompression::kNone, McapCompression::kZstd}) {
    const std::string path = tmp.path("flip.mcap");
    McapWriterOptions opt;
    opt.chunk_size_bytes = 512;
    opt.compression = comp;
    {
      McapWriter w(path, opt);
      const std::uint16_t s = w.add_schema("test::Blob", "omgidl", "module test { struct Blob { octet b; }; };");
      const std::uint16_t a = w.add_channel("/a", "cdr", s, {{"k", "v"}});
      const std::uint16_t b = w.add_channel("/b", "cdr", s);
      for (std::uint64_t i = 0; i < 24; ++i) w.write(i % 3 ? a : b, i * 100, i * 100 + 1, Bytes(40, static_cast<std::uint8_t>(i)));
      w.add_metadata("m", {{"x", "y"}});
      w.add_attachment("att", "text/plain", 1, 2, "hello");
      w.close();
    }
    const Bytes good = read_bytes(path);
    const std::string flipped = tmp.path("flipped.mcap");
    write_bytes(flipped, good, good.size());
    const int fd = ::open(flipped.c_str(), O_WRONLY);
    ASSERT_GE(fd, 0);
    auto put = [&](std::size_t i, std::uint8_t v) {
      ASSERT_EQ(::pwrite(fd, &v, 1, static_cast<off_t>(i)), 1);
    };
    std::size_t undetected = 0;
    for (std::size_t i = 0; i < good.size(); ++i) {
      if (i > 0) put(i - 1, good[i - 1]);
      put(i, static_cast<std::uint8_t>(good[i] ^ (1U << (i % 8))));
      bool detected = false;
      try {
        McapReader r(flipped);
        r.read([](const McapMessageView&) {});
        r.metadata();
        r.attachments();
        detected = !r.verify().empty();
      } catch (const McapError&) {
        detected = true;
      }
      if (!detected && ++undetected < 5) ADD_FAILURE() << "a flipped bit at offset " << i << " went unnoticed";
      try {
        McapReader::recover(flipped, [](const McapMessageView&) {});
      } catch (const McapError&) {
        EXPECT_LE(i, 8U) << "recover() threw for a flip outside the magic and the Header's opcode";
      }
    }
    ::close(fd);
    EXPECT_EQ(undetected, 0U);
  }
}

TEST(McapWriterApi, MisuseThrowsWithWhatWasWrong) {
  TempDir tmp;
  McapWriter w(tmp.path("api.mcap"));
  const std::uint8_t x = 0;
  EXPECT_THROW(w.write(1, 0, 0, &x, 1), std::invalid_argument);
  EXPECT_THROW(w.add_channel("/a", "cdr", 3), std::invalid_argument);
  const std::uint16_t c = w.add_channel("/a", "cdr", 0);
  EXPECT_EQ(c, 1);
  w.close();
  EXPECT_THROW(w.write(c, 0, 0, &x, 1), std::logic_error);
  EXPECT_THROW(McapWriter(tmp.path("no/such/dir/x.mcap")), McapError);
  McapWriterOptions bad;
  bad.compression = McapCompression::kZstd;
  bad.zstd_level = 99;
  EXPECT_THROW(McapWriter(tmp.path("lvl.mcap"), bad), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Recovery

TEST(McapRecovery, TruncatedAnywhereRecoversExactlyTheChunksBeforeTheCut) {
  TempDir tmp;
  const std::string path = tmp.path("full.mcap");
  for (McapCompression comp : {McapCompression::kNone, McapCompression::kZstd}) {
    McapWriterOptions opt;
    opt.chunk_size_bytes = 2048;
    opt.compression = comp;
    std::vector<Written> written;
    {
      McapWriter w(path, opt);
      written = three_topics(w, 2.0);
      w.add_metadata("run", {{"k", "v"}});
      w.close();
    }
    const Bytes full = read_bytes(path);
    McapReader idx(path);
    const auto chunks = idx.chunk_indexes();
    ASSERT_GT(chunks.size(), 5U);
    // Messages in the chunks that end at or before each cut (chunks are in file order).
    auto complete_before = [&](std::uint64_t cut) {
      std::uint64_t n = 0;
      std::size_t k = 0;
      for (const McapChunkIndex& ci : chunks) {
        if (ci.chunk_start_offset + ci.chunk_length > cut) break;
        ++k;
      }
      // The first k chunks hold the first messages written, in order.
      std::uint64_t bytes = 0;
      for (std::size_t i = 0; i < k; ++i) bytes += chunks[i].uncompressed_size;
      std::uint64_t acc = 0;
      for (const Written& x : written) {
        acc += 9 + 22 + x.data.size();
        if (acc > bytes) break;
        ++n;
      }
      return n;
    };
    std::vector<std::uint64_t> cuts;
    for (std::uint64_t c = 0; c < full.size(); c += 97) cuts.push_back(c);
    for (const McapChunkIndex& ci : chunks)
      for (std::int64_t d : {-1, 0, 1})
        cuts.push_back(static_cast<std::uint64_t>(static_cast<std::int64_t>(ci.chunk_start_offset + ci.chunk_length) + d));
    cuts.push_back(full.size() - 1);
    const std::string cut_path = tmp.path("cut.mcap");
    for (std::uint64_t cut : cuts) {
      write_bytes(cut_path, full, cut);
      if (cut < 8) {
        EXPECT_THROW(McapReader::recover(cut_path, [](const McapMessageView&) {}), McapError) << cut;
        continue;
      }
      EXPECT_THROW(McapReader{cut_path}, McapError) << cut;
      std::uint64_t seq = 0;
      const McapRecovery rec = McapReader::recover(cut_path, [&](const McapMessageView& m) {
        ASSERT_LT(seq, written.size());
        const Written& x = written[seq++];
        ASSERT_EQ(m.channel->id, x.channel);
        ASSERT_EQ(m.log_time_ns, x.log_time);
        ASSERT_EQ(Bytes(m.data, m.data + m.size), x.data);
      });
      EXPECT_EQ(rec.messages, seq);
      EXPECT_EQ(rec.messages, complete_before(cut)) << "cut at " << cut;
      EXPECT_EQ(rec.corrupt_chunks, 0U);
      EXPECT_EQ(rec.file_size, cut);
      EXPECT_LE(rec.good_end_offset, cut);
      EXPECT_EQ(rec.lost_bytes, rec.finished ? 0 : cut - rec.good_end_offset);
      EXPECT_FALSE(rec.stop_reason.empty());
      // What was lost is at most one chunk with its message indexes, or the summary.
      if (!rec.finished && cut < chunks.back().chunk_start_offset) {
        EXPECT_LT(rec.lost_bytes, opt.chunk_size_bytes + 2048) << rec.stop_reason;
      }
    }
    // The whole file: finished, nothing lost, the metadata seen on the way.
    const McapRecovery all = McapReader::recover(path, [](const McapMessageView&) {});
    EXPECT_TRUE(all.finished);
    EXPECT_EQ(all.messages, written.size());
    EXPECT_EQ(all.lost_bytes, 0U);
    EXPECT_TRUE(all.problems.empty()) << ::testing::PrintToString(all.problems);
    ASSERT_EQ(all.metadata.size(), 1U);
    EXPECT_EQ(all.schemas.size(), 1U);
    EXPECT_EQ(all.channels.size(), 3U);
  }
}

/// Starts a program with its stdout on a pipe; returns the pid and the read end.
std::pair<pid_t, FILE*> spawn(const std::vector<std::string>& args) {
  int fds[2];
  if (::pipe(fds) != 0) return {-1, nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    return {-1, nullptr};
  }
  return {pid, ::fdopen(fds[0], "r")};
}

TEST(McapRecovery, SigkilledWriterLosesAtMostItsOpenChunk) {
  TempDir tmp;
  for (const char* comp : {"none", "zstd"}) {
    const std::string path = tmp.path(std::string("killed_") + comp + ".mcap");
    const std::size_t chunk_bytes = 16384;
    auto [pid, out] = spawn({OCP_MCAP_CRASH_WRITER, path, std::to_string(chunk_bytes), comp, "30"});
    ASSERT_GT(pid, 0) << "cannot start " << OCP_MCAP_CRASH_WRITER;
    // Wait until 20 chunks are durable, then kill it in the middle of the next one.
    unsigned long long durable = 0;
    int lines = 0;
    char line[64];
    while (lines < 20 && std::fgets(line, sizeof line, out) != nullptr) {
      if (std::sscanf(line, "durable %llu", &durable) == 1) ++lines;
    }
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    std::fclose(out);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the writer exited by itself: " << status;
    ASSERT_EQ(lines, 20);

    EXPECT_THROW(McapReader{path}, McapError);
    std::uint64_t seq = 0;
    const McapRecovery rec = McapReader::recover(path, [&](const McapMessageView& m) {
      ASSERT_EQ(m.sequence, seq);
      ASSERT_EQ(m.log_time_ns, test::crash_log_time(seq));
      ASSERT_EQ(Bytes(m.data, m.data + m.size), test::crash_payload(seq));
      ++seq;
    });
    EXPECT_FALSE(rec.finished);
    EXPECT_EQ(rec.corrupt_chunks, 0U);
    EXPECT_EQ(rec.messages, seq);
    EXPECT_GE(rec.messages, durable) << rec.stop_reason;  // every message reported durable is back
    ASSERT_EQ(rec.metadata.size(), 1U);
    EXPECT_EQ(rec.metadata[0].metadata.at("chunk_bytes"), std::to_string(chunk_bytes));
    // Lost on disk: at most a chunk cut short in the middle of its write.
    EXPECT_LT(rec.lost_bytes, chunk_bytes + 1024) << rec.stop_reason;
    // Lost in memory: the open chunk, fewer than chunk_bytes of records (>= 100-byte messages).
    std::printf("[          ] %s: %llu messages durable when killed, %llu recovered, %llu bytes cut off (%s)\n",
                comp, durable, static_cast<unsigned long long>(rec.messages),
                static_cast<unsigned long long>(rec.lost_bytes), rec.stop_reason.c_str());
  }
}

// ---------------------------------------------------------------------------------------------
// The official TypeScript reader

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (unsigned char ch : s) {
    if (ch == '"' || ch == '\\') {
      o += '\\';
      o += static_cast<char>(ch);
    } else if (ch < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", ch);
      o += buf;
    } else {
      o += static_cast<char>(ch);
    }
  }
  return o + "\"";
}

/// Scalars stay text (exactly as idl_cdr prints them): the script compares them by the type it
/// decoded (number, bigint, boolean or string).
void to_json(const idl::Value& v, std::string& o) {
  switch (v.kind) {
    case idl::Value::Kind::kScalar:
      o += json_string(v.scalar);
      break;
    case idl::Value::Kind::kList:
      o += '[';
      for (std::size_t i = 0; i < v.items.size(); ++i) {
        if (i) o += ',';
        to_json(v.items[i], o);
      }
      o += ']';
      break;
    case idl::Value::Kind::kMap:
      o += '{';
      for (std::size_t i = 0; i < v.fields.size(); ++i) {
        if (i) o += ',';
        o += json_string(v.fields[i].first) + ':';
        to_json(v.fields[i].second, o);
      }
      o += '}';
      break;
  }
}

std::string run(const std::string& cmd, int* status) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  *status = ::pclose(p);
  return out;
}

class McapJsCrossCheck : public ::testing::TestWithParam<McapCompression> {};

TEST_P(McapJsCrossCheck, OfficialReaderOpensSeeksAndDecodesEveryMessageLikeCpp) {
  const std::string node = OCP_NODE_EXECUTABLE;
  if (node.empty() || ::access(node.c_str(), X_OK) != 0) {
    // CI (OCP_REQUIRE_INDEPENDENT_CHECKS=1, .ci/run) does not let the one independent check of
    // the recordings vanish: there it is a failure.
    const char* require = std::getenv("OCP_REQUIRE_INDEPENDENT_CHECKS");
    if (require != nullptr && std::string(require) == "1")
      FAIL() << "node not found, and OCP_REQUIRE_INDEPENDENT_CHECKS=1: the cross-check against @mcap/core must run";
    GTEST_SKIP() << "node not found: the cross-check against @mcap/core and @foxglove/omgidl-serialization "
                    "is skipped (install Node.js >= 18 to run it)";
  }
  const std::string js_dir = std::string(OCP_SOURCE_DIR) + "/tests/mcap_js";
  ASSERT_TRUE(fs::exists(js_dir + "/node_modules/@mcap/core"))
      << js_dir << "/node_modules is missing: run scripts/mcap_js_setup.sh (scripts/test.sh does)";

  TempDir tmp;
  const std::string path = tmp.path("crosscheck.mcap");
  McapWriterOptions opt;
  opt.compression = GetParam();
  opt.chunk_size_bytes = 2048;
  {
    McapWriter w(path, opt);
    write_samples(w, every_type_samples(6));
    w.add_metadata("run", {{"seed", "1"}});
    w.close();
  }
  // The expected values: what the C++ reader and idl_cdr make of the file.
  McapReader r(path);
  std::string expected = "{\"messages\":[";
  std::uint64_t n = 0;
  r.read([&](const McapMessageView& m) {
    const McapSchema& s = r.schemas().at(m.channel->schema_id);
    if (n++) expected += ",\n";
    expected += "{\"topic\":" + json_string(m.channel->topic) + ",\"sequence\":" + std::to_string(m.sequence) +
                ",\"log_time\":\"" + std::to_string(m.log_time_ns) + "\",\"publish_time\":\"" +
                std::to_string(m.publish_time_ns) + "\",\"schema\":" + json_string(s.name) + ",\"value\":";
    to_json(idl::decode(idl::Schema::parse(s.data), s.name, m.data, m.size), expected);
    expected += '}';
  });
  expected += "]}\n";
  const std::string expected_path = tmp.path("expected.json");
  std::ofstream(expected_path) << expected;

  int status = -1;
  const std::string out =
      run("'" + node + "' '" + js_dir + "/crosscheck.mjs' '" + path + "' '" + expected_path + "' 2>&1", &status);
  std::printf("[          ] %s", out.c_str());
  ASSERT_EQ(status, 0) << out;
  EXPECT_NE(out.find("\"ok\":true"), std::string::npos) << out;
  EXPECT_NE(out.find("\"messages\":" + std::to_string(n) + ","), std::string::npos) << out;

  // The comparison is not vacuous: one changed field value makes the script fail and name it.
  const std::string key = "\"stamp_ns\":\"";
  const std::size_t at = expected.find(key);
  ASSERT_NE(at, std::string::npos);
  const std::size_t begin = at + key.size();
  expected.replace(begin, expected.find('"', begin) - begin, "12345");
  std::ofstream(expected_path) << expected;
  const std::string bad =
      run("'" + node + "' '" + js_dir + "/crosscheck.mjs' '" + path + "' '" + expected_path + "' 2>&1", &status);
  EXPECT_NE(status, 0) << bad;
  EXPECT_NE(bad.find(".header.stamp_ns: C++ decoded \\\"12345\\\""), std::string::npos) << bad;
}

INSTANTIATE_TEST_SUITE_P(Mcap, McapJsCrossCheck,
                         ::testing::Values(McapCompression::kNone, McapCompression::kZstd),
                         [](const auto& info) { return info.param == McapCompression::kZstd ? "zstd" : "none"; });

}  // namespace
}  // namespace ocp
