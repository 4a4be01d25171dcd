// A MAVLink v2 codec (middleware-free: std and libcrypto's SHA-256). No Debian package carries
// MAVLink, so the protocol is written here from its specification (mavlink.io, "Serialization",
// "Message Signing"), checked against an independent implementation (node-mavlink, tests):
//
//  - frames: 0xFD, payload length, incompat and compat flags, sequence, system and component
//    id, 24-bit message id, payload, CRC-16/MCRF4XX over everything after 0xFD and the
//    message's CRC_EXTRA, then 13 signature bytes when incompat flag 0x01 is set;
//  - payloads in wire order (fields sorted by type size, largest first, stable; extension
//    fields after, in definition order), trailing zero bytes truncated on send (the first byte
//    kept) and zero-filled on receive;
//  - CRC_EXTRA computed from the definitions by the protocol's rule, never typed in;
//  - signing: SHA-256(secret key, header, payload, CRC, link id, 48-bit timestamp), the first
//    6 bytes; a frame whose timestamp is not newer than the last one accepted from its
//    (system, component, link) is refused;
//  - a streaming parser that resynchronises after garbage, and handles frames split across or
//    merged into datagrams.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <vector>

namespace ocp::mavlink {

/// CRC-16/MCRF4XX (the MAVLink "X.25" checksum): init 0xFFFF, reflected polynomial 0x8408.
std::uint16_t crc_accumulate(std::uint8_t byte, std::uint16_t crc);
std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0xFFFF);

enum class Type : std::uint8_t { kUint8, kInt8, kUint16, kInt16, kUint32, kInt32, kUint64, kInt64, kFloat, kDouble, kChar };
int type_size(Type t);
/// The C type name of the definitions ("uint8_t", "float", ...), as CRC_EXTRA hashes it.
const char* type_name(Type t);

struct FieldDef {
  std::string name;
  Type type;
  int array_length = 0;     ///< 0: a scalar
  bool extension = false;   ///< after <extensions/>: not in CRC_EXTRA, not sorted
  int count() const { return array_length > 0 ? array_length : 1; }
  int bytes() const { return type_size(type) * count(); }
};

struct MessageDef {
  std::uint32_t id = 0;
  std::string name;
  std::vector<FieldDef> fields;  ///< in definition order
};

/// A message's layout on the wire, computed once from its definition.
struct Layout {
  const MessageDef* def = nullptr;
  std::vector<int> wire_order;   ///< indices into def->fields
  std::vector<int> offset;       ///< byte offset of each field (definition index)
  int base_length = 0;           ///< bytes of the non-extension fields (MAVLink 1 length)
  int length = 0;                ///< with the extensions
  std::uint8_t crc_extra = 0;
  std::vector<int> first_element; ///< each field's first element in Message's flat value list
  int elements = 0;
};

/// The protocol's CRC_EXTRA: CRC over "NAME ", then per non-extension field in wire order its
/// type name and " ", its name and " ", and for an array its length as one byte; the low byte
/// of the CRC xor the high byte.
Layout layout_of(const MessageDef& def);

/// The definitions this project uses (common.xml), and their layouts by id.
const std::map<std::uint32_t, Layout>& dialect();
const Layout* find(std::uint32_t id);
const Layout* find(const std::string& name);

/// A message's values: per field (definition order) its elements as raw bit patterns of the
/// field's type (integers two's complement, floats their IEEE bits), so every value round
/// trips exactly.
class Message {
 public:
  explicit Message(const Layout& layout);
  const Layout& layout() const { return *layout_; }
  std::uint32_t id() const { return layout_->def->id; }

  void set(const std::string& field, double value, int index = 0);
  void set_int(const std::string& field, std::int64_t value, int index = 0);
  void set_uint(const std::string& field, std::uint64_t value, int index = 0);
  double get(const std::string& field, int index = 0) const;
  std::int64_t get_int(const std::string& field, int index = 0) const;
  std::uint64_t get_uint(const std::string& field, int index = 0) const;
  /// Raw access by definition index (tests, generic tools).
  std::uint64_t raw(int field, int index) const { return values_[element(field, index)]; }
  void set_raw(int field, int index, std::uint64_t bits);

  /// The payload in wire order, every field (before truncation).
  std::vector<std::uint8_t> payload() const;
  /// From a payload of up to layout().length bytes (shorter: zero-filled).
  static Message from_payload(const Layout& layout, std::span<const std::uint8_t> bytes);
  bool operator==(const Message& o) const { return layout_ == o.layout_ && values_ == o.values_; }

 private:
  int index_of(const std::string& field) const;
  std::size_t element(int field, int index) const;
  const Layout* layout_;
  std::vector<std::uint64_t> values_;  // every field's elements, flat (one allocation a message)
};

constexpr std::uint8_t kStx = 0xFD;
constexpr std::uint8_t kIncompatSigned = 0x01;
constexpr int kHeaderLength = 10;     ///< STX to the message id
constexpr int kSignatureLength = 13;  ///< link id, 6-byte timestamp, 6-byte signature

struct SigningKey {
  std::array<std::uint8_t, 32> secret{};
  std::uint8_t link_id = 0;
};

struct Header {
  std::uint8_t seq = 0, sysid = 0, compid = 0;
  std::uint8_t incompat_flags = 0, compat_flags = 0;
};

/// One frame. `key`: sign it with this key at `timestamp` (10 us units since 2015-01-01, the
/// protocol's clock; strictly increasing per link).
std::vector<std::uint8_t> encode(const Message& m, const Header& h, const SigningKey* key = nullptr, std::uint64_t timestamp = 0);

/// The 6 signature bytes of a frame's first `signed_length` bytes (header to link id and
/// timestamp).
std::array<std::uint8_t, 6> signature(const SigningKey& key, std::span<const std::uint8_t> frame_to_timestamp);

struct Frame {
  Header header;
  Message message;
  bool is_signed = false;
  std::uint8_t link_id = 0;
  std::uint64_t timestamp = 0;
};

struct ParserCounts {
  std::uint64_t frames = 0, bad_crc = 0, unknown_message = 0, unknown_incompat = 0, bad_signature = 0,
                replayed = 0, unsigned_refused = 0, skipped_bytes = 0;
};

/// A streaming parser: feed it bytes as they come (datagrams split or merged anyhow), take the
/// frames. Bytes that begin no valid frame are skipped one at a time, so it resynchronises at the
/// next 0xFD that begins a valid frame.
class Parser {
 public:
  /// `key`: verify signed frames (and with `require_signed`, refuse unsigned ones).
  explicit Parser(std::optional<SigningKey> key = std::nullopt, bool require_signed = false)
      : key_(key), require_signed_(require_signed) {}

  std::vector<Frame> feed(std::span<const std::uint8_t> bytes);
  const ParserCounts& counts() const { return counts_; }

 private:
  /// 0: need more bytes; > 0: the frame's length (good or not, see `out`); < 0: not a frame here.
  int try_frame(std::optional<Frame>* out);

  std::optional<SigningKey> key_;
  bool require_signed_;
  std::vector<std::uint8_t> buffer_;
  std::size_t start_ = 0;
  std::map<std::tuple<std::uint8_t, std::uint8_t, std::uint8_t>, std::uint64_t> last_timestamp_;
  ParserCounts counts_;
};

}  // namespace ocp::mavlink
