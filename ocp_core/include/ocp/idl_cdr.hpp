// Reading samples without their generated C++ type: the subset of IDL the project's message
// files use (modules, constants, structs of primitives, fixed arrays, bounded sequences and
// strings, nested structs) parsed from a type's self-contained IDL text, and a decoder of
// plain CDR (little endian, what Fast DDS 2.9 puts on the wire) into a tree of values.
// `ocp echo` prints samples of any registered type with it; the MCAP tools reuse it.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp::idl {

struct TypeRef;

struct Member {
  std::string name;
  std::shared_ptr<TypeRef> type;
  std::vector<std::uint32_t> dims;  ///< fixed array dimensions, outermost first
};

struct TypeRef {
  enum class Kind { kPrimitive, kString, kSequence, kStruct };
  Kind kind = Kind::kPrimitive;
  std::string name;                 ///< primitive ("double", "uint32"...) or struct name
  std::uint32_t bound = 0;          ///< strings and sequences; 0 = unbounded
  std::shared_ptr<TypeRef> element; ///< sequences
};

struct Struct {
  std::string name;                 ///< scoped: "ocp::msg::Header"
  std::vector<Member> members;
};

class Schema {
 public:
  /// Parses an IDL document; throws std::runtime_error naming the line on anything it does not
  /// understand.
  static Schema parse(const std::string& text);
  const Struct* find(const std::string& scoped_name) const;
  const std::map<std::string, Struct>& structs() const { return structs_; }

 private:
  std::map<std::string, Struct> structs_;
};

/// A decoded value: a scalar (kept as text, exactly as printed), a list or a map.
struct Value {
  // Defined in idl_cdr.cpp: a member vector of pairs holding the type being defined needs the
  // complete type for its special members (clang checks it at the class).
  Value();
  Value(const Value&);
  Value(Value&&) noexcept;
  Value& operator=(const Value&);
  Value& operator=(Value&&) noexcept;
  ~Value();
  enum class Kind { kScalar, kList, kMap };
  Kind kind = Kind::kScalar;
  std::string scalar;
  bool is_string = false;
  std::vector<Value> items;                             ///< lists
  std::vector<std::pair<std::string, Value>> fields;    ///< maps, in declaration order
};

/// Decodes one serialized payload (with its 4-byte encapsulation header) of struct `type`.
Value decode(const Schema& schema, const std::string& type, const std::uint8_t* data, std::size_t size);

/// YAML text of a value, `indent` spaces deep.
std::string to_yaml(const Value& v, int indent = 0);

}  // namespace ocp::idl
