// Tests of the MAVLink v2 codec (mavlink.hpp): the checksum's check value, wire layouts, every
// message's round trip, truncation and zero-fill, unknown incompat flags, signing (verified,
// wrong key, replayed and older timestamps, unsigned refused), and a stream of garbage, cut and
// merged frames. The cross-check against node-mavlink (CRC_EXTRA table, decoding our frames,
// our decoding of its frames) is tests/mcap_js/mavlink_crosscheck.mjs, run by the last test.
#include "mavlink.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <unistd.h>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <string>

namespace ocp::mavlink {
namespace {

Message random_message(const Layout& l, std::mt19937_64& rng) {
  Message m(l);
  for (int i = 0; i < static_cast<int>(l.def->fields.size()); ++i)
    for (int e = 0; e < l.def->fields[static_cast<std::size_t>(i)].count(); ++e) {
      std::uint64_t v = rng();
      if (l.def->fields[static_cast<std::size_t>(i)].type == Type::kFloat) {
        const float f = std::uniform_real_distribution<float>(-1e4f, 1e4f)(rng);
        std::uint32_t b;
        std::memcpy(&b, &f, 4);
        v = b;
      }
      if (rng() % 4 == 0) v = 0;  // zeros inside and at the end: truncation
      m.set_raw(i, e, v);
    }
  return m;
}

TEST(MavlinkCodec, TheChecksumIsCrc16Mcrf4xx) {
  const std::string check = "123456789";
  EXPECT_EQ(crc16(std::span(reinterpret_cast<const std::uint8_t*>(check.data()), check.size())), 0x6F91);
}

TEST(MavlinkCodec, WireOrderSortsByTypeSizeAndKeepsExtensionsLast) {
  const Layout* hb = find("HEARTBEAT");
  ASSERT_NE(hb, nullptr);
  EXPECT_EQ(hb->length, 9);
  EXPECT_EQ(hb->offset[3], 0);  // custom_mode (uint32) first
  EXPECT_EQ(hb->offset[0], 4);  // then type, autopilot, base_mode, system_status, mavlink_version
  EXPECT_EQ(hb->offset[5], 8);
  EXPECT_EQ(hb->crc_extra, 50);
  const Layout* sys = find("SYS_STATUS");
  EXPECT_EQ(sys->base_length, 31);
  EXPECT_EQ(sys->length, 43);
  EXPECT_EQ(sys->offset[13], 31);  // the first extension right after the base fields
  const Layout* hil = find("HIL_ACTUATOR_CONTROLS");
  EXPECT_EQ(hil->length, 81);
  EXPECT_EQ(hil->offset[3], 8);    // flags (uint64) after time_usec
  EXPECT_EQ(hil->offset[1], 16);   // controls[16] floats
  EXPECT_EQ(hil->offset[2], 80);   // mode
  EXPECT_EQ(dialect().size(), 20u);
}

TEST(MavlinkCodec, EveryMessageRoundTripsSignedAndNot) {
  std::mt19937_64 rng(7);
  SigningKey key;
  for (std::size_t i = 0; i < key.secret.size(); ++i) key.secret[i] = static_cast<std::uint8_t>(3 * i + 1);
  key.link_id = 2;
  Parser plain, verifying(key);
  std::uint64_t timestamp = 1000;
  for (const auto& [id, layout] : dialect()) {
    for (int trial = 0; trial < 20; ++trial) {
      const Message m = random_message(layout, rng);
      const Header h{static_cast<std::uint8_t>(trial), 42, 191, 0, 0};
      const auto frame = encode(m, h);
      const auto got = plain.feed(frame);
      ASSERT_EQ(got.size(), 1u) << layout.def->name;
      EXPECT_TRUE(got[0].message == m) << layout.def->name;
      EXPECT_EQ(got[0].header.seq, trial);
      EXPECT_EQ(got[0].header.sysid, 42);
      EXPECT_EQ(got[0].header.compid, 191);
      const auto signed_frame = encode(m, h, &key, ++timestamp);
      const auto s = verifying.feed(signed_frame);
      ASSERT_EQ(s.size(), 1u) << layout.def->name;
      EXPECT_TRUE(s[0].is_signed);
      EXPECT_EQ(s[0].timestamp, timestamp);
      EXPECT_EQ(s[0].link_id, 2);
      EXPECT_TRUE(s[0].message == m);
    }
  }
  EXPECT_EQ(plain.counts().bad_crc + plain.counts().skipped_bytes, 0u);
  EXPECT_EQ(verifying.counts().bad_signature + verifying.counts().replayed, 0u);
}

TEST(MavlinkCodec, TrailingZerosAreTruncatedKeepingOneByteAndZeroFilledOnReceive) {
  Message hb(*find("HEARTBEAT"));
  auto frame = encode(hb, {});
  EXPECT_EQ(frame[1], 1);  // all zero: one byte kept
  EXPECT_EQ(frame.size(), static_cast<std::size_t>(kHeaderLength + 1 + 2));
  hb.set_uint("type", 1);  // offset 4: the payload ends there
  frame = encode(hb, {});
  EXPECT_EQ(frame[1], 5);
  Parser p;
  const auto got = p.feed(frame);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].message.get_uint("type"), 1u);
  EXPECT_EQ(got[0].message.get_uint("mavlink_version"), 0u);  // zero-filled
  // A longer payload than this dialect knows (a newer extension) is cut to what it knows.
  Message att(*find("ATTITUDE"));
  att.set("yawspeed", 0.5);
  auto longer = encode(att, {});
  const std::vector<std::uint8_t> extra{7, 7};
  const std::size_t payload_end = static_cast<std::size_t>(kHeaderLength + longer[1]);
  longer.insert(longer.begin() + static_cast<std::ptrdiff_t>(payload_end), extra.begin(), extra.end());
  longer[1] = static_cast<std::uint8_t>(longer[1] + 2);
  std::uint16_t crc = crc16(std::span<const std::uint8_t>(longer).subspan(1, payload_end + 2 - 1));
  crc = crc_accumulate(find("ATTITUDE")->crc_extra, crc);
  longer[payload_end + 2] = static_cast<std::uint8_t>(crc);
  longer[payload_end + 3] = static_cast<std::uint8_t>(crc >> 8);
  const auto cut = p.feed(longer);
  ASSERT_EQ(cut.size(), 1u);
  EXPECT_FLOAT_EQ(static_cast<float>(cut[0].message.get("yawspeed")), 0.5f);
}

TEST(MavlinkCodec, AFrameWithAnUnknownIncompatFlagIsDroppedAndTheNextOneRead) {
  Message hb(*find("HEARTBEAT"));
  hb.set_uint("custom_mode", 77);
  auto bad = encode(hb, {});
  bad[2] = 0x02;  // an incompat flag this implementation does not know (the CRC left valid)
  std::uint16_t crc = crc16(std::span<const std::uint8_t>(bad).subspan(1, bad.size() - 3));
  crc = crc_accumulate(find("HEARTBEAT")->crc_extra, crc);
  bad[bad.size() - 2] = static_cast<std::uint8_t>(crc);
  bad[bad.size() - 1] = static_cast<std::uint8_t>(crc >> 8);
  const auto good = encode(hb, {});
  std::vector<std::uint8_t> stream = bad;
  stream.insert(stream.end(), good.begin(), good.end());
  Parser p;
  const auto got = p.feed(stream);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].message.get_uint("custom_mode"), 77u);
  EXPECT_EQ(p.counts().unknown_incompat, 1u);
}

TEST(MavlinkCodec, SignedFramesAreVerifiedAndReplayedOrOlderOnesRefused) {
  SigningKey key, other;
  key.secret.fill(0x5a);
  other.secret.fill(0x5b);
  Message cmd(*find("COMMAND_LONG"));
  cmd.set_uint("command", 400);
  cmd.set("param1", 1.0);
  const Header h{1, 255, 190, 0, 0};
  const auto f1 = encode(cmd, h, &key, 5000);
  const auto f0 = encode(cmd, h, &key, 4000);
  const auto f2 = encode(cmd, h, &key, 6000);
  Parser p(key, true);
  EXPECT_EQ(p.feed(f1).size(), 1u);
  EXPECT_EQ(p.feed(f1).size(), 0u);  // the same frame again: a replay
  EXPECT_EQ(p.feed(f0).size(), 0u);  // older
  EXPECT_EQ(p.counts().replayed, 2u);
  EXPECT_EQ(p.feed(f2).size(), 1u);
  // Another link's stream has its own window.
  SigningKey link3 = key;
  link3.link_id = 3;
  EXPECT_EQ(p.feed(encode(cmd, h, &link3, 4500)).size(), 1u);
  // A wrong key, a flipped signature byte, an unsigned frame: refused.
  EXPECT_EQ(p.feed(encode(cmd, h, &other, 9000)).size(), 0u);
  auto flipped = encode(cmd, h, &key, 9100);
  flipped.back() ^= 1;
  EXPECT_EQ(p.feed(flipped).size(), 0u);
  EXPECT_EQ(p.counts().bad_signature, 2u);
  EXPECT_EQ(p.feed(encode(cmd, h)).size(), 0u);
  EXPECT_EQ(p.counts().unsigned_refused, 1u);
  // Without require_signed an unsigned frame passes, a signed one is still verified.
  Parser lax(key);
  EXPECT_EQ(lax.feed(encode(cmd, h)).size(), 1u);
  EXPECT_EQ(lax.feed(encode(cmd, h, &other, 1)).size(), 0u);
}

TEST(MavlinkCodec, GarbageCutAndMergedFramesNeverCrashAndResynchronise) {
  std::mt19937_64 rng(11);
  std::vector<std::vector<std::uint8_t>> frames;
  std::vector<Message> messages;
  std::vector<std::uint8_t> stream;
  std::vector<const Layout*> layouts;
  for (const auto& [id, l] : dialect()) layouts.push_back(&l);
  for (int i = 0; i < 2000; ++i) {
    const Layout& l = *layouts[rng() % layouts.size()];
    messages.push_back(random_message(l, rng));
    frames.push_back(encode(messages.back(), {static_cast<std::uint8_t>(i), 1, 1, 0, 0}));
    // Garbage between frames, with start bytes in it.
    const int junk = static_cast<int>(rng() % 12);
    for (int j = 0; j < junk; ++j) stream.push_back(rng() % 5 == 0 ? kStx : static_cast<std::uint8_t>(rng()));
    stream.insert(stream.end(), frames.back().begin(), frames.back().end());
  }
  // Fed in random pieces (split and merged datagrams).
  Parser p;
  std::vector<Frame> got;
  for (std::size_t at = 0; at < stream.size();) {
    const std::size_t n = std::min<std::size_t>(stream.size() - at, 1 + rng() % 300);
    for (Frame& f : p.feed(std::span<const std::uint8_t>(stream).subspan(at, n))) got.push_back(std::move(f));
    at += n;
  }
  // Every frame is recovered in order; garbage that happens to pass as a frame is vanishingly
  // rare (a 16-bit CRC with a known message id), and counted apart.
  std::size_t matched = 0;
  for (const Frame& f : got)
    if (matched < messages.size() && f.message == messages[matched]) ++matched;
  EXPECT_EQ(matched, messages.size());
  EXPECT_LE(got.size(), messages.size() + 2);
  EXPECT_GT(p.counts().skipped_bytes, 0u);
  // Pure noise, 1 MB: no crash, nothing much found.
  Parser q;
  std::vector<std::uint8_t> noise(1 << 20);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
  std::size_t found = 0;
  for (std::size_t at = 0; at < noise.size(); at += 1000) found += q.feed(std::span<const std::uint8_t>(noise).subspan(at, std::min<std::size_t>(1000, noise.size() - at))).size();
  EXPECT_LE(found, 2u);
}

std::string hex(const std::vector<std::uint8_t>& b) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (const std::uint8_t x : b) s += {d[x >> 4], d[x & 15]};
  return s;
}

std::vector<std::uint8_t> unhex(const std::string& s) {
  std::vector<std::uint8_t> b;
  for (std::size_t i = 0; i + 1 < s.size(); i += 2) b.push_back(static_cast<std::uint8_t>(std::stoi(s.substr(i, 2), nullptr, 16)));
  return b;
}

/// A field's elements as decimal text: integers exactly, floats as the shortest text that reads
/// back to the same float (what JavaScript's Number shows).
std::string element_text(const Message& m, int field, int index) {
  const FieldDef& f = m.layout().def->fields[static_cast<std::size_t>(field)];
  const std::uint64_t raw = m.raw(field, index);
  if (f.type == Type::kFloat) {
    const auto b = static_cast<std::uint32_t>(raw);
    float v;
    std::memcpy(&v, &b, 4);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", static_cast<double>(v));  // the exact double of the float
    return buf;
  }
  const int bits = 8 * type_size(f.type);
  const bool is_signed = f.type == Type::kInt8 || f.type == Type::kInt16 || f.type == Type::kInt32 || f.type == Type::kInt64;
  if (is_signed) {
    std::int64_t v = bits == 64 ? static_cast<std::int64_t>(raw)
                                : static_cast<std::int64_t>(raw ^ (1ull << (bits - 1))) - static_cast<std::int64_t>(1ull << (bits - 1));
    return std::to_string(v);
  }
  return std::to_string(raw);
}

// node-mavlink (tests/mcap_js, npm ci by scripts/mcap_js_setup.sh) checks our CRC_EXTRA table
// against its own, parses and verifies our frames of every message, and sends its own frames,
// which we decode. Skipped when node or the packages are missing, except under
// OCP_REQUIRE_INDEPENDENT_CHECKS=1 (CI), where that fails.
TEST(MavlinkCodec, NodeMavlinkAgreesOnCrcExtraFramesAndSignatures) {
  const std::string js_dir = std::string(OCP_SOURCE_DIR) + "/tests/mcap_js";
  const bool required = std::getenv("OCP_REQUIRE_INDEPENDENT_CHECKS") != nullptr && std::string(std::getenv("OCP_REQUIRE_INDEPENDENT_CHECKS")) == "1";
  if (std::system("command -v node >/dev/null 2>&1") != 0 || !std::ifstream(js_dir + "/node_modules/node-mavlink/package.json")) {
    if (required) FAIL() << "node or tests/mcap_js/node_modules/node-mavlink missing (scripts/mcap_js_setup.sh)";
    GTEST_SKIP() << "node or node-mavlink missing: run scripts/mcap_js_setup.sh";
  }
  SigningKey key;
  for (std::size_t i = 0; i < key.secret.size(); ++i) key.secret[i] = static_cast<std::uint8_t>(0x30 + i);
  key.link_id = 1;
  std::mt19937_64 rng(5);
  std::ostringstream in;
  in << "{\"key\":\"" << hex(std::vector<std::uint8_t>(key.secret.begin(), key.secret.end())) << "\",\"crc_extra\":{";
  bool first = true;
  for (const auto& [id, l] : dialect()) {
    in << (first ? "" : ",") << "\"" << id << "\":" << static_cast<int>(l.crc_extra);
    first = false;
  }
  in << "},\"frames\":[";
  first = true;
  std::uint64_t ts = 100;
  for (const auto& [id, l] : dialect())
    for (int trial = 0; trial < 4; ++trial) {
      const Message m = random_message(l, rng);
      const bool sign = trial % 2 == 1;
      const auto frame = encode(m, {static_cast<std::uint8_t>(trial), 1, 1, 0, 0}, sign ? &key : nullptr, ++ts);
      in << (first ? "" : ",") << "{\"hex\":\"" << hex(frame) << "\",\"id\":" << id << ",\"signed\":" << (sign ? "true" : "false")
         << ",\"values\":{";
      first = false;
      for (int f = 0; f < static_cast<int>(l.def->fields.size()); ++f) {
        const FieldDef& fd = l.def->fields[static_cast<std::size_t>(f)];
        in << (f ? "," : "") << "\"" << fd.name << "\":[";
        for (int e = 0; e < fd.count(); ++e) in << (e ? "," : "") << "\"" << element_text(m, f, e) << "\"";
        in << "]";
      }
      in << "}}";
    }
  in << "]}\n";
  char dir_template[] = "/tmp/ocp_mavlink_XXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  const std::string dir = dir_template;
  std::ofstream(dir + "/input.json") << in.str();
  const std::string cmd = "node '" + js_dir + "/mavlink_crosscheck.mjs' '" + dir + "/input.json' > '" + dir + "/node.txt' 2> '" + dir + "/node.err'";
  const int status = std::system(cmd.c_str());
  std::ifstream err_in(dir + "/node.err");
  const std::string err((std::istreambuf_iterator<char>(err_in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(status, 0) << err;
  std::printf("%s", err.c_str());
  // node-mavlink's frames: each decoded with the values it was given, the signed ones verified.
  Parser p(key);
  std::ifstream lines(dir + "/node.txt");
  int frames = 0, signed_frames = 0;
  for (std::string line; std::getline(lines, line);) {
    std::istringstream ls(line);
    std::string tag, frame_hex;
    std::uint32_t id = 0;
    int is_signed = 0;
    ls >> tag >> frame_hex >> id >> is_signed;
    ASSERT_EQ(tag, "FRAME");
    const auto got = p.feed(unhex(frame_hex));
    ASSERT_EQ(got.size(), 1u) << line;
    EXPECT_EQ(got[0].message.id(), id);
    EXPECT_EQ(got[0].is_signed, is_signed == 1);
    ++frames;
    signed_frames += got[0].is_signed;
    for (std::string kv; ls >> kv;) {
      const auto eq = kv.find('=');
      const std::string name = kv.substr(0, eq);
      std::istringstream vs(kv.substr(eq + 1));
      int index = 0;
      for (std::string v; std::getline(vs, v, ',');) {
        EXPECT_DOUBLE_EQ(got[0].message.get(name, index), std::stod(v)) << line << " " << name << "[" << index << "]";
        ++index;
      }
    }
  }
  EXPECT_EQ(frames, 8);
  EXPECT_EQ(signed_frames, 4);
  const ParserCounts& c = p.counts();
  EXPECT_EQ(c.bad_crc + c.unknown_message + c.bad_signature + c.replayed + c.skipped_bytes, 0u);
  std::system(("rm -rf '" + dir + "'").c_str());
}

}  // namespace
}  // namespace ocp::mavlink
