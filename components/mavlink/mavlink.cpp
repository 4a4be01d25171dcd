// The MAVLink v2 codec (mavlink.hpp).
#include "mavlink.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace ocp::mavlink {

std::uint16_t crc_accumulate(std::uint8_t byte, std::uint16_t crc) {
  std::uint8_t tmp = byte ^ static_cast<std::uint8_t>(crc & 0xFF);
  tmp = static_cast<std::uint8_t>(tmp ^ (tmp << 4));
  return static_cast<std::uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}

std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  for (const std::uint8_t b : bytes) crc = crc_accumulate(b, crc);
  return crc;
}

int type_size(Type t) {
  switch (t) {
    case Type::kUint8: case Type::kInt8: case Type::kChar: return 1;
    case Type::kUint16: case Type::kInt16: return 2;
    case Type::kUint32: case Type::kInt32: case Type::kFloat: return 4;
    case Type::kUint64: case Type::kInt64: case Type::kDouble: return 8;
  }
  return 1;
}

const char* type_name(Type t) {
  switch (t) {
    case Type::kUint8: return "uint8_t";
    case Type::kInt8: return "int8_t";
    case Type::kUint16: return "uint16_t";
    case Type::kInt16: return "int16_t";
    case Type::kUint32: return "uint32_t";
    case Type::kInt32: return "int32_t";
    case Type::kUint64: return "uint64_t";
    case Type::kInt64: return "int64_t";
    case Type::kFloat: return "float";
    case Type::kDouble: return "double";
    case Type::kChar: return "char";
  }
  return "?";
}

Layout layout_of(const MessageDef& def) {
  Layout l;
  l.def = &def;
  std::vector<int> base, ext;
  for (int i = 0; i < static_cast<int>(def.fields.size()); ++i) (def.fields[static_cast<std::size_t>(i)].extension ? ext : base).push_back(i);
  std::stable_sort(base.begin(), base.end(), [&](int a, int b) {
    return type_size(def.fields[static_cast<std::size_t>(a)].type) > type_size(def.fields[static_cast<std::size_t>(b)].type);
  });
  l.wire_order = base;
  l.wire_order.insert(l.wire_order.end(), ext.begin(), ext.end());
  l.offset.assign(def.fields.size(), 0);
  int at = 0;
  for (const int i : l.wire_order) {
    l.offset[static_cast<std::size_t>(i)] = at;
    at += def.fields[static_cast<std::size_t>(i)].bytes();
    if (!def.fields[static_cast<std::size_t>(i)].extension) l.base_length = at;
  }
  l.length = at;
  for (const FieldDef& f : def.fields) {
    l.first_element.push_back(l.elements);
    l.elements += f.count();
  }
  auto text = [](const std::string& s, std::uint16_t crc) {
    for (const char c : s) crc = crc_accumulate(static_cast<std::uint8_t>(c), crc);
    return crc;
  };
  std::uint16_t crc = text(def.name + " ", 0xFFFF);
  for (const int i : base) {
    const FieldDef& f = def.fields[static_cast<std::size_t>(i)];
    crc = text(std::string(type_name(f.type)) + " ", crc);
    crc = text(f.name + " ", crc);
    if (f.array_length > 0) crc = crc_accumulate(static_cast<std::uint8_t>(f.array_length), crc);
  }
  l.crc_extra = static_cast<std::uint8_t>((crc & 0xFF) ^ (crc >> 8));
  return l;
}

namespace {

using enum Type;

FieldDef F(const char* name, Type t, int array = 0) { return {name, t, array, false}; }
FieldDef X(const char* name, Type t, int array = 0) { return {name, t, array, true}; }

// common.xml, the messages the bridge and the HIL link use, fields in definition order.
const std::vector<MessageDef>& definitions() {
  static const std::vector<MessageDef> defs = [] {
    std::vector<MessageDef> d;
    d.push_back({0, "HEARTBEAT", {F("type", kUint8), F("autopilot", kUint8), F("base_mode", kUint8), F("custom_mode", kUint32),
                                  F("system_status", kUint8), F("mavlink_version", kUint8)}});
    d.push_back({1, "SYS_STATUS", {F("onboard_control_sensors_present", kUint32), F("onboard_control_sensors_enabled", kUint32),
                                   F("onboard_control_sensors_health", kUint32), F("load", kUint16), F("voltage_battery", kUint16),
                                   F("current_battery", kInt16), F("battery_remaining", kInt8), F("drop_rate_comm", kUint16),
                                   F("errors_comm", kUint16), F("errors_count1", kUint16), F("errors_count2", kUint16),
                                   F("errors_count3", kUint16), F("errors_count4", kUint16),
                                   X("onboard_control_sensors_present_extended", kUint32), X("onboard_control_sensors_enabled_extended", kUint32),
                                   X("onboard_control_sensors_health_extended", kUint32)}});
    d.push_back({11, "SET_MODE", {F("target_system", kUint8), F("base_mode", kUint8), F("custom_mode", kUint32)}});
    d.push_back({24, "GPS_RAW_INT", {F("time_usec", kUint64), F("fix_type", kUint8), F("lat", kInt32), F("lon", kInt32), F("alt", kInt32),
                                     F("eph", kUint16), F("epv", kUint16), F("vel", kUint16), F("cog", kUint16), F("satellites_visible", kUint8),
                                     X("alt_ellipsoid", kInt32), X("h_acc", kUint32), X("v_acc", kUint32), X("vel_acc", kUint32),
                                     X("hdg_acc", kUint32), X("yaw", kUint16)}});
    d.push_back({29, "SCALED_PRESSURE", {F("time_boot_ms", kUint32), F("press_abs", kFloat), F("press_diff", kFloat), F("temperature", kInt16),
                                         X("temperature_press_diff", kInt16)}});
    d.push_back({30, "ATTITUDE", {F("time_boot_ms", kUint32), F("roll", kFloat), F("pitch", kFloat), F("yaw", kFloat), F("rollspeed", kFloat),
                                  F("pitchspeed", kFloat), F("yawspeed", kFloat)}});
    d.push_back({32, "LOCAL_POSITION_NED", {F("time_boot_ms", kUint32), F("x", kFloat), F("y", kFloat), F("z", kFloat), F("vx", kFloat),
                                            F("vy", kFloat), F("vz", kFloat)}});
    d.push_back({33, "GLOBAL_POSITION_INT", {F("time_boot_ms", kUint32), F("lat", kInt32), F("lon", kInt32), F("alt", kInt32),
                                             F("relative_alt", kInt32), F("vx", kInt16), F("vy", kInt16), F("vz", kInt16), F("hdg", kUint16)}});
    {
      MessageDef m{36, "SERVO_OUTPUT_RAW", {F("time_usec", kUint32), F("port", kUint8)}};
      for (int i = 1; i <= 16; ++i) {
        const std::string n = "servo" + std::to_string(i) + "_raw";
        m.fields.push_back({n, kUint16, 0, i > 8});
      }
      d.push_back(m);
    }
    d.push_back({73, "MISSION_ITEM_INT", {F("target_system", kUint8), F("target_component", kUint8), F("seq", kUint16), F("frame", kUint8),
                                          F("command", kUint16), F("current", kUint8), F("autocontinue", kUint8), F("param1", kFloat),
                                          F("param2", kFloat), F("param3", kFloat), F("param4", kFloat), F("x", kInt32), F("y", kInt32),
                                          F("z", kFloat), X("mission_type", kUint8)}});
    d.push_back({75, "COMMAND_INT", {F("target_system", kUint8), F("target_component", kUint8), F("frame", kUint8), F("command", kUint16),
                                     F("current", kUint8), F("autocontinue", kUint8), F("param1", kFloat), F("param2", kFloat),
                                     F("param3", kFloat), F("param4", kFloat), F("x", kInt32), F("y", kInt32), F("z", kFloat)}});
    d.push_back({76, "COMMAND_LONG", {F("target_system", kUint8), F("target_component", kUint8), F("command", kUint16), F("confirmation", kUint8),
                                      F("param1", kFloat), F("param2", kFloat), F("param3", kFloat), F("param4", kFloat), F("param5", kFloat),
                                      F("param6", kFloat), F("param7", kFloat)}});
    d.push_back({77, "COMMAND_ACK", {F("command", kUint16), F("result", kUint8), X("progress", kUint8), X("result_param2", kInt32),
                                     X("target_system", kUint8), X("target_component", kUint8)}});
    d.push_back({84, "SET_POSITION_TARGET_LOCAL_NED", {F("time_boot_ms", kUint32), F("target_system", kUint8), F("target_component", kUint8),
                                                       F("coordinate_frame", kUint8), F("type_mask", kUint16), F("x", kFloat), F("y", kFloat),
                                                       F("z", kFloat), F("vx", kFloat), F("vy", kFloat), F("vz", kFloat), F("afx", kFloat),
                                                       F("afy", kFloat), F("afz", kFloat), F("yaw", kFloat), F("yaw_rate", kFloat)}});
    d.push_back({85, "POSITION_TARGET_LOCAL_NED", {F("time_boot_ms", kUint32), F("coordinate_frame", kUint8), F("type_mask", kUint16),
                                                   F("x", kFloat), F("y", kFloat), F("z", kFloat), F("vx", kFloat), F("vy", kFloat),
                                                   F("vz", kFloat), F("afx", kFloat), F("afy", kFloat), F("afz", kFloat), F("yaw", kFloat),
                                                   F("yaw_rate", kFloat)}});
    d.push_back({93, "HIL_ACTUATOR_CONTROLS", {F("time_usec", kUint64), F("controls", kFloat, 16), F("mode", kUint8), F("flags", kUint64)}});
    d.push_back({105, "HIGHRES_IMU", {F("time_usec", kUint64), F("xacc", kFloat), F("yacc", kFloat), F("zacc", kFloat), F("xgyro", kFloat),
                                      F("ygyro", kFloat), F("zgyro", kFloat), F("xmag", kFloat), F("ymag", kFloat), F("zmag", kFloat),
                                      F("abs_pressure", kFloat), F("diff_pressure", kFloat), F("pressure_alt", kFloat),
                                      F("temperature", kFloat), F("fields_updated", kUint16), X("id", kUint8)}});
    d.push_back({107, "HIL_SENSOR", {F("time_usec", kUint64), F("xacc", kFloat), F("yacc", kFloat), F("zacc", kFloat), F("xgyro", kFloat),
                                     F("ygyro", kFloat), F("zgyro", kFloat), F("xmag", kFloat), F("ymag", kFloat), F("zmag", kFloat),
                                     F("abs_pressure", kFloat), F("diff_pressure", kFloat), F("pressure_alt", kFloat),
                                     F("temperature", kFloat), F("fields_updated", kUint32), X("id", kUint8)}});
    d.push_back({113, "HIL_GPS", {F("time_usec", kUint64), F("fix_type", kUint8), F("lat", kInt32), F("lon", kInt32), F("alt", kInt32),
                                  F("eph", kUint16), F("epv", kUint16), F("vel", kUint16), F("vn", kInt16), F("ve", kInt16), F("vd", kInt16),
                                  F("cog", kUint16), F("satellites_visible", kUint8), X("id", kUint8), X("yaw", kUint16)}});
    d.push_back({115, "HIL_STATE_QUATERNION", {F("time_usec", kUint64), F("attitude_quaternion", kFloat, 4), F("rollspeed", kFloat),
                                               F("pitchspeed", kFloat), F("yawspeed", kFloat), F("lat", kInt32), F("lon", kInt32),
                                               F("alt", kInt32), F("vx", kInt16), F("vy", kInt16), F("vz", kInt16), F("ind_airspeed", kUint16),
                                               F("true_airspeed", kUint16), F("xacc", kInt16), F("yacc", kInt16), F("zacc", kInt16)}});
    return d;
  }();
  return defs;
}

}  // namespace

const std::map<std::uint32_t, Layout>& dialect() {
  static const std::map<std::uint32_t, Layout> m = [] {
    std::map<std::uint32_t, Layout> out;
    for (const MessageDef& d : definitions()) out.emplace(d.id, layout_of(d));
    return out;
  }();
  return m;
}

const Layout* find(std::uint32_t id) {
  const auto it = dialect().find(id);
  return it == dialect().end() ? nullptr : &it->second;
}

const Layout* find(const std::string& name) {
  for (const auto& [id, l] : dialect())
    if (l.def->name == name) return &l;
  return nullptr;
}

// --- Message ----------------------------------------------------------------------------------

Message::Message(const Layout& layout) : layout_(&layout), values_(static_cast<std::size_t>(layout.elements), 0) {}

std::size_t Message::element(int field, int index) const {
  const FieldDef& f = layout_->def->fields.at(static_cast<std::size_t>(field));
  if (index < 0 || index >= f.count()) throw std::out_of_range("mavlink: " + layout_->def->name + "." + f.name + "[" + std::to_string(index) + "]");
  return static_cast<std::size_t>(layout_->first_element[static_cast<std::size_t>(field)] + index);
}

int Message::index_of(const std::string& field) const {
  const auto& fs = layout_->def->fields;
  for (int i = 0; i < static_cast<int>(fs.size()); ++i)
    if (fs[static_cast<std::size_t>(i)].name == field) return i;
  throw std::invalid_argument("mavlink: " + layout_->def->name + " has no field " + field);
}

namespace {

std::uint64_t mask_of(Type t) {
  const int bits = 8 * type_size(t);
  return bits == 64 ? ~0ull : ((1ull << bits) - 1);
}

}  // namespace

void Message::set_raw(int field, int index, std::uint64_t bits) {
  const FieldDef& f = layout_->def->fields.at(static_cast<std::size_t>(field));
  values_[element(field, index)] = bits & mask_of(f.type);
}

void Message::set(const std::string& field, double value, int index) {
  const int i = index_of(field);
  const Type t = layout_->def->fields[static_cast<std::size_t>(i)].type;
  if (t == kFloat) {
    const float v = static_cast<float>(value);
    std::uint32_t b;
    std::memcpy(&b, &v, 4);
    set_raw(i, index, b);
  } else if (t == kDouble) {
    std::uint64_t b;
    std::memcpy(&b, &value, 8);
    set_raw(i, index, b);
  } else if (t == kInt8 || t == kInt16 || t == kInt32 || t == kInt64) {
    set_int(field, static_cast<std::int64_t>(value), index);
  } else {
    set_uint(field, value <= 0.0 ? 0 : static_cast<std::uint64_t>(value), index);
  }
}

void Message::set_int(const std::string& field, std::int64_t value, int index) {
  set_raw(index_of(field), index, static_cast<std::uint64_t>(value));
}

void Message::set_uint(const std::string& field, std::uint64_t value, int index) { set_raw(index_of(field), index, value); }

std::uint64_t Message::get_uint(const std::string& field, int index) const {
  return values_[element(index_of(field), index)];
}

std::int64_t Message::get_int(const std::string& field, int index) const {
  const int i = index_of(field);
  const int bits = 8 * type_size(layout_->def->fields[static_cast<std::size_t>(i)].type);
  const std::uint64_t raw = values_[element(i, index)];
  if (bits == 64) return static_cast<std::int64_t>(raw);
  const std::uint64_t sign = 1ull << (bits - 1);
  return static_cast<std::int64_t>((raw ^ sign)) - static_cast<std::int64_t>(sign);
}

double Message::get(const std::string& field, int index) const {
  const int i = index_of(field);
  const Type t = layout_->def->fields[static_cast<std::size_t>(i)].type;
  const std::uint64_t raw = values_[element(i, index)];
  if (t == kFloat) {
    const auto b = static_cast<std::uint32_t>(raw);
    float v;
    std::memcpy(&v, &b, 4);
    return v;
  }
  if (t == kDouble) {
    double v;
    std::memcpy(&v, &raw, 8);
    return v;
  }
  if (t == kInt8 || t == kInt16 || t == kInt32 || t == kInt64) return static_cast<double>(get_int(field, index));
  return static_cast<double>(raw);
}

std::vector<std::uint8_t> Message::payload() const {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(layout_->length), 0);
  const auto& fs = layout_->def->fields;
  for (std::size_t i = 0; i < fs.size(); ++i) {
    const int size = type_size(fs[i].type);
    for (int e = 0; e < fs[i].count(); ++e) {
      const std::uint64_t v = values_[static_cast<std::size_t>(layout_->first_element[i] + e)];
      for (int b = 0; b < size; ++b)  // little-endian
        out[static_cast<std::size_t>(layout_->offset[i] + e * size + b)] = static_cast<std::uint8_t>(v >> (8 * b));
    }
  }
  return out;
}

Message Message::from_payload(const Layout& layout, std::span<const std::uint8_t> bytes) {
  Message m(layout);
  const auto& fs = layout.def->fields;
  for (std::size_t i = 0; i < fs.size(); ++i) {
    const int size = type_size(fs[i].type);
    for (int e = 0; e < fs[i].count(); ++e) {
      std::uint64_t v = 0;
      for (int b = 0; b < size; ++b) {
        const auto at = static_cast<std::size_t>(layout.offset[i] + e * size + b);
        if (at < bytes.size()) v |= static_cast<std::uint64_t>(bytes[at]) << (8 * b);  // beyond: zero-filled
      }
      m.values_[static_cast<std::size_t>(layout.first_element[i] + e)] = v;
    }
  }
  return m;
}

// --- Frames -----------------------------------------------------------------------------------

std::array<std::uint8_t, 6> signature(const SigningKey& key, std::span<const std::uint8_t> frame_to_timestamp) {
  std::array<std::uint8_t, 32> digest{};
  unsigned int n = 0;
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  const bool ok = ctx != nullptr && EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) == 1 &&
                  EVP_DigestUpdate(ctx, key.secret.data(), key.secret.size()) == 1 &&
                  EVP_DigestUpdate(ctx, frame_to_timestamp.data(), frame_to_timestamp.size()) == 1 &&
                  EVP_DigestFinal_ex(ctx, digest.data(), &n) == 1;
  EVP_MD_CTX_free(ctx);
  if (!ok) throw std::runtime_error("mavlink: SHA-256 failed (libcrypto)");
  std::array<std::uint8_t, 6> out{};
  std::copy_n(digest.begin(), 6, out.begin());
  return out;
}

std::vector<std::uint8_t> encode(const Message& m, const Header& h, const SigningKey* key, std::uint64_t timestamp) {
  std::vector<std::uint8_t> payload = m.payload();
  while (payload.size() > 1 && payload.back() == 0) payload.pop_back();  // truncation, the first byte kept
  std::vector<std::uint8_t> f;
  f.reserve(static_cast<std::size_t>(kHeaderLength) + payload.size() + 2 + kSignatureLength);
  const std::uint32_t id = m.id();
  const std::uint8_t incompat = static_cast<std::uint8_t>((h.incompat_flags & ~kIncompatSigned) | (key != nullptr ? kIncompatSigned : 0));
  f.insert(f.end(), {kStx, static_cast<std::uint8_t>(payload.size()), incompat, h.compat_flags, h.seq, h.sysid, h.compid,
                     static_cast<std::uint8_t>(id), static_cast<std::uint8_t>(id >> 8), static_cast<std::uint8_t>(id >> 16)});
  f.insert(f.end(), payload.begin(), payload.end());
  std::uint16_t crc = crc16(std::span<const std::uint8_t>(f).subspan(1));
  crc = crc_accumulate(m.layout().crc_extra, crc);
  f.push_back(static_cast<std::uint8_t>(crc));
  f.push_back(static_cast<std::uint8_t>(crc >> 8));
  if (key != nullptr) {
    f.push_back(key->link_id);
    for (int b = 0; b < 6; ++b) f.push_back(static_cast<std::uint8_t>(timestamp >> (8 * b)));
    const auto sig = signature(*key, f);
    f.insert(f.end(), sig.begin(), sig.end());
  }
  return f;
}

int Parser::try_frame(std::optional<Frame>* out) {
  const std::uint8_t* b = buffer_.data() + start_;
  const std::size_t avail = buffer_.size() - start_;
  if (b[0] != kStx) return -1;
  if (avail < 3) return 0;
  const std::uint8_t incompat = b[2];
  if ((incompat & ~kIncompatSigned) != 0) {  // a flag this implementation does not know: drop
    ++counts_.unknown_incompat;
    return -1;
  }
  const int len = b[1];
  const bool is_signed = (incompat & kIncompatSigned) != 0;
  const int total = kHeaderLength + len + 2 + (is_signed ? kSignatureLength : 0);
  if (avail < static_cast<std::size_t>(total)) return 0;
  const std::uint32_t id = b[7] | (static_cast<std::uint32_t>(b[8]) << 8) | (static_cast<std::uint32_t>(b[9]) << 16);
  const Layout* layout = find(id);
  if (layout == nullptr) {
    ++counts_.unknown_message;
    return -1;
  }
  std::uint16_t crc = crc16(std::span<const std::uint8_t>(b + 1, static_cast<std::size_t>(kHeaderLength - 1 + len)));
  crc = crc_accumulate(layout->crc_extra, crc);
  if ((b[kHeaderLength + len] | (b[kHeaderLength + len + 1] << 8)) != crc) {
    ++counts_.bad_crc;
    return -1;
  }
  Frame f{Header{b[4], b[5], b[6], incompat, b[3]},
          Message::from_payload(*layout, std::span<const std::uint8_t>(b + kHeaderLength, static_cast<std::size_t>(len))), is_signed, 0, 0};
  if (is_signed) {
    const int s = kHeaderLength + len + 2;
    f.link_id = b[s];
    for (int i = 0; i < 6; ++i) f.timestamp |= static_cast<std::uint64_t>(b[s + 1 + i]) << (8 * i);
    if (key_) {
      const auto sig = signature(*key_, std::span<const std::uint8_t>(b, static_cast<std::size_t>(s + 7)));
      if (!std::equal(sig.begin(), sig.end(), b + s + 7)) {
        ++counts_.bad_signature;
        return total;
      }
      auto& last = last_timestamp_[{f.header.sysid, f.header.compid, f.link_id}];
      if (f.timestamp <= last) {
        ++counts_.replayed;
        return total;
      }
      last = f.timestamp;
    }
  } else if (require_signed_) {
    ++counts_.unsigned_refused;
    return total;
  }
  ++counts_.frames;
  out->emplace(std::move(f));
  return total;
}

std::vector<Frame> Parser::feed(std::span<const std::uint8_t> bytes) {
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
  std::vector<Frame> out;
  while (start_ < buffer_.size()) {
    std::optional<Frame> f;
    const int r = try_frame(&f);
    if (r == 0) break;
    if (r < 0) {
      ++start_;
      ++counts_.skipped_bytes;
      continue;
    }
    start_ += static_cast<std::size_t>(r);
    if (f) out.push_back(std::move(*f));
  }
  if (start_ > 0 && (start_ >= 4096 || start_ == buffer_.size())) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start_));
    start_ = 0;
  }
  return out;
}

}  // namespace ocp::mavlink
