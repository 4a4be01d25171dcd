#include <ocp/idl_cdr.hpp>

#include <cctype>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <functional>
#include <sstream>

namespace ocp::idl {

Value::Value() = default;
Value::Value(const Value&) = default;
Value::Value(Value&&) noexcept = default;
Value& Value::operator=(const Value&) = default;
Value& Value::operator=(Value&&) noexcept = default;
Value::~Value() = default;

namespace {

struct Token {
  std::string text;
  int line = 0;
};

std::vector<Token> tokenize(const std::string& text) {
  std::vector<Token> out;
  int line = 1;
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '/') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '*') {
      i += 2;
      while (i + 1 < text.size() && !(text[i] == '*' && text[i + 1] == '/')) line += text[i++] == '\n';
      i += 2;
    } else if (c == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i;
      while (j < text.size() && (std::isalnum(static_cast<unsigned char>(text[j])) || text[j] == '_')) ++j;
      out.push_back({text.substr(i, j - i), line});
      i = j;
    } else if (c == ':' && i + 1 < text.size() && text[i + 1] == ':') {
      out.push_back({"::", line});
      i += 2;
    } else {
      out.push_back({std::string(1, c), line});
      ++i;
    }
  }
  return out;
}

const std::map<std::string, std::pair<std::string, int>>& primitives() {
  // name -> (canonical name, size in bytes)
  static const std::map<std::string, std::pair<std::string, int>> p = {
      {"boolean", {"boolean", 1}}, {"octet", {"octet", 1}},   {"char", {"char", 1}},
      {"int8", {"int8", 1}},       {"uint8", {"uint8", 1}},   {"int16", {"int16", 2}},
      {"uint16", {"uint16", 2}},   {"short", {"int16", 2}},   {"int32", {"int32", 4}},
      {"uint32", {"uint32", 4}},   {"long", {"int32", 4}},    {"int64", {"int64", 8}},
      {"uint64", {"uint64", 8}},   {"float", {"float", 4}},   {"double", {"double", 8}}};
  return p;
}

class Parser {
 public:
  explicit Parser(const std::string& text) : toks_(tokenize(text)) {}

  std::map<std::string, Struct> parse() {
    while (pos_ < toks_.size()) declaration();
    return structs_;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    const int line = pos_ < toks_.size() ? toks_[pos_].line : (toks_.empty() ? 0 : toks_.back().line);
    throw std::runtime_error("IDL line " + std::to_string(line) + ": " + what);
  }
  const std::string& peek() const {
    static const std::string end;
    return pos_ < toks_.size() ? toks_[pos_].text : end;
  }
  std::string next() {
    if (pos_ >= toks_.size()) fail("unexpected end");
    return toks_[pos_++].text;
  }
  void expect(const std::string& t) {
    if (next() != t) {
      --pos_;
      fail("expected '" + t + "', found '" + peek() + "'");
    }
  }
  std::string scope() const {
    std::string s;
    for (const auto& m : modules_) s += m + "::";
    return s;
  }

  std::uint32_t number() {
    const std::string t = next();
    if (auto it = constants_.find(t); it != constants_.end()) return it->second;
    if (auto it = constants_.find(scope() + t); it != constants_.end()) return it->second;
    try {
      return static_cast<std::uint32_t>(std::stoull(t, nullptr, 0));
    } catch (...) {
      --pos_;
      fail("expected a number or a constant, found '" + t + "'");
    }
  }

  std::shared_ptr<TypeRef> type() {
    auto t = std::make_shared<TypeRef>();
    std::string name = next();
    if (name == "unsigned") {
      const std::string n2 = next();
      if (n2 == "short") name = "uint16";
      else if (n2 == "long" && peek() == "long") { next(); name = "uint64"; }
      else if (n2 == "long") name = "uint32";
      else fail("unsupported type unsigned " + n2);
    } else if (name == "long" && peek() == "long") {
      next();
      name = "int64";
    }
    if (name == "string") {
      t->kind = TypeRef::Kind::kString;
      if (peek() == "<") {
        next();
        t->bound = number();
        expect(">");
      }
      return t;
    }
    if (name == "sequence") {
      t->kind = TypeRef::Kind::kSequence;
      expect("<");
      t->element = type();
      if (peek() == ",") {
        next();
        t->bound = number();
      }
      expect(">");
      return t;
    }
    if (auto it = primitives().find(name); it != primitives().end()) {
      t->kind = TypeRef::Kind::kPrimitive;
      t->name = it->second.first;
      return t;
    }
    while (peek() == "::") {
      next();
      name += "::" + next();
    }
    t->kind = TypeRef::Kind::kStruct;
    if (structs_.count(scope() + name)) t->name = scope() + name;
    else if (structs_.count(name)) t->name = name;
    else fail("unknown type '" + name + "'");
    return t;
  }

  void declaration() {
    const std::string t = next();
    if (t == ";") return;
    if (t == "}") {
      if (modules_.empty()) fail("unbalanced '}'");
      modules_.pop_back();
      if (peek() == ";") next();
      return;
    }
    if (t == "module") {
      modules_.push_back(next());
      expect("{");
      return;
    }
    if (t == "const") {
      type();
      const std::string name = next();
      expect("=");
      const std::string text = next();
      std::uint64_t v = 0;
      try {
        v = std::stoull(text, nullptr, 0);
      } catch (const std::logic_error&) {  // not a number, or out of range
        --pos_;
        fail("expected a number, found '" + text + "'");
      }
      expect(";");
      constants_[scope() + name] = static_cast<std::uint32_t>(std::min<std::uint64_t>(v, UINT32_MAX));
      constants_[name] = constants_[scope() + name];
      return;
    }
    if (t == "struct") {
      Struct s;
      s.name = scope() + next();
      expect("{");
      while (peek() != "}") {
        Member m;
        m.type = type();
        m.name = next();
        while (peek() == "[") {
          next();
          m.dims.push_back(number());
          expect("]");
        }
        expect(";");
        s.members.push_back(std::move(m));
      }
      expect("}");
      expect(";");
      structs_[s.name] = std::move(s);
      return;
    }
    --pos_;
    fail("unsupported declaration '" + t + "'");
  }

  std::vector<Token> toks_;
  std::size_t pos_ = 0;
  std::vector<std::string> modules_;
  std::map<std::string, std::uint32_t> constants_;
  std::map<std::string, Struct> structs_;
};

class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : d_(data), n_(size) {
    if (size < 4) throw std::runtime_error("payload shorter than its encapsulation header");
    if (data[1] != 0x01) throw std::runtime_error("only little-endian plain CDR is supported");
    pos_ = 4;
  }
  void align(std::size_t a) {
    const std::size_t rel = pos_ - 4;
    pos_ = 4 + ((rel + a - 1) / a) * a;
  }
  const std::uint8_t* take(std::size_t k) {
    if (pos_ + k > n_) throw std::runtime_error("payload too short");
    const std::uint8_t* p = d_ + pos_;
    pos_ += k;
    return p;
  }
  template <class T>
  T get() {
    align(sizeof(T));
    T v;
    std::memcpy(&v, take(sizeof(T)), sizeof(T));
    return v;
  }

 private:
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t pos_ = 0;
};

Value scalar(std::string s, bool is_string = false) {
  Value v;
  v.scalar = std::move(s);
  v.is_string = is_string;
  return v;
}

Value primitive(const std::string& name, Reader& r) {
  char buf[40];
  if (name == "double") {
    std::snprintf(buf, sizeof buf, "%.17g", r.get<double>());
  } else if (name == "float") {
    std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(r.get<float>()));
  } else if (name == "boolean") {
    return scalar(r.get<std::uint8_t>() ? "true" : "false");
  } else if (name == "octet" || name == "uint8") {
    std::snprintf(buf, sizeof buf, "%u", r.get<std::uint8_t>());
  } else if (name == "char" || name == "int8") {
    std::snprintf(buf, sizeof buf, "%d", r.get<std::int8_t>());
  } else if (name == "int16") {
    std::snprintf(buf, sizeof buf, "%d", r.get<std::int16_t>());
  } else if (name == "uint16") {
    std::snprintf(buf, sizeof buf, "%u", r.get<std::uint16_t>());
  } else if (name == "int32") {
    std::snprintf(buf, sizeof buf, "%" PRId32, r.get<std::int32_t>());
  } else if (name == "uint32") {
    std::snprintf(buf, sizeof buf, "%" PRIu32, r.get<std::uint32_t>());
  } else if (name == "int64") {
    std::snprintf(buf, sizeof buf, "%" PRId64, r.get<std::int64_t>());
  } else {
    std::snprintf(buf, sizeof buf, "%" PRIu64, r.get<std::uint64_t>());
  }
  return scalar(buf);
}

Value value_of(const Schema& s, const TypeRef& t, Reader& r);

Value struct_of(const Schema& s, const std::string& name, Reader& r) {
  const Struct* st = s.find(name);
  if (st == nullptr) throw std::runtime_error("unknown struct " + name);
  Value v;
  v.kind = Value::Kind::kMap;
  for (const Member& m : st->members) {
    std::function<Value(std::size_t)> dims = [&](std::size_t d) -> Value {
      if (d == m.dims.size()) return value_of(s, *m.type, r);
      Value list;
      list.kind = Value::Kind::kList;
      for (std::uint32_t i = 0; i < m.dims[d]; ++i) list.items.push_back(dims(d + 1));
      return list;
    };
    v.fields.emplace_back(m.name, dims(0));
  }
  return v;
}

Value value_of(const Schema& s, const TypeRef& t, Reader& r) {
  switch (t.kind) {
    case TypeRef::Kind::kPrimitive:
      return primitive(t.name, r);
    case TypeRef::Kind::kString: {
      const auto len = r.get<std::uint32_t>();
      const std::uint8_t* p = r.take(len);
      return scalar(std::string(reinterpret_cast<const char*>(p), len > 0 ? len - 1 : 0), true);
    }
    case TypeRef::Kind::kSequence: {
      const auto len = r.get<std::uint32_t>();
      if (t.bound > 0 && len > t.bound) throw std::runtime_error("sequence longer than its bound");
      Value list;
      list.kind = Value::Kind::kList;
      for (std::uint32_t i = 0; i < len; ++i) list.items.push_back(value_of(s, *t.element, r));
      return list;
    }
    case TypeRef::Kind::kStruct:
      return struct_of(s, t.name, r);
  }
  return {};
}

bool flat(const Value& v) {
  for (const auto& i : v.items)
    if (i.kind != Value::Kind::kScalar) return false;
  return true;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

void emit(const Value& v, int indent, std::ostringstream& o);

void emit_inline_or_block(const Value& v, int indent, std::ostringstream& o) {
  if (v.kind == Value::Kind::kScalar) {
    o << ' ' << (v.is_string ? quoted(v.scalar) : v.scalar) << '\n';
  } else if (v.kind == Value::Kind::kList && (v.items.empty() || flat(v))) {
    o << " [";
    for (std::size_t i = 0; i < v.items.size(); ++i)
      o << (i ? ", " : "") << (v.items[i].is_string ? quoted(v.items[i].scalar) : v.items[i].scalar);
    o << "]\n";
  } else {
    o << '\n';
    emit(v, indent + 2, o);
  }
}

void emit(const Value& v, int indent, std::ostringstream& o) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  if (v.kind == Value::Kind::kMap) {
    for (const auto& [k, f] : v.fields) {
      o << pad << k << ':';
      emit_inline_or_block(f, indent, o);
    }
  } else if (v.kind == Value::Kind::kList) {
    for (const auto& i : v.items) {
      if (i.kind == Value::Kind::kMap) {
        // "- " then the map's first field on the same line, the others aligned under it.
        std::ostringstream inner;
        emit(i, indent + 2, inner);
        std::string text = inner.str();
        if (text.size() >= static_cast<std::size_t>(indent + 2)) text.replace(static_cast<std::size_t>(indent), 2, "- ");
        o << text;
      } else {
        o << pad << '-';
        emit_inline_or_block(i, indent, o);
      }
    }
  } else {
    o << pad << (v.is_string ? quoted(v.scalar) : v.scalar) << '\n';
  }
}

}  // namespace

Schema Schema::parse(const std::string& text) {
  Schema s;
  s.structs_ = Parser(text).parse();
  return s;
}

const Struct* Schema::find(const std::string& name) const {
  auto it = structs_.find(name);
  return it == structs_.end() ? nullptr : &it->second;
}

Value decode(const Schema& schema, const std::string& type, const std::uint8_t* data, std::size_t size) {
  Reader r(data, size);
  return struct_of(schema, type, r);
}

std::string to_yaml(const Value& v, int indent) {
  std::ostringstream o;
  emit(v, indent, o);
  return o.str();
}

}  // namespace ocp::idl
