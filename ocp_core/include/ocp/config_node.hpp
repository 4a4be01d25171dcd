// A YAML document as a tree that remembers, for every node and every map key, the file, line
// and column it came from, so that an error found long after parsing (after `extends:` merging
// and `--set` overrides) still points at the text the user wrote.
#pragma once

#include <ocp/error.hpp>

#include <string>
#include <utility>
#include <vector>

namespace ocp {

struct ConfigEntry;

class ConfigNode {
 public:
  enum class Kind { kNull, kScalar, kSequence, kMap };

  ConfigNode() = default;
  // Defined where ConfigEntry is complete (config_node.cpp): a vector of an incomplete type may
  // be a member, but its copy and destruction need the complete type (clang checks it here).
  ConfigNode(const ConfigNode&);
  ConfigNode(ConfigNode&&) noexcept;
  ConfigNode& operator=(const ConfigNode&);
  ConfigNode& operator=(ConfigNode&&) noexcept;
  ~ConfigNode();
  static ConfigNode scalar(std::string value, SourceLoc loc, bool quoted = false);
  static ConfigNode sequence(SourceLoc loc);
  static ConfigNode map(SourceLoc loc);
  static ConfigNode null(SourceLoc loc);

  Kind kind() const { return kind_; }
  bool is_null() const { return kind_ == Kind::kNull; }
  bool is_scalar() const { return kind_ == Kind::kScalar; }
  bool is_sequence() const { return kind_ == Kind::kSequence; }
  bool is_map() const { return kind_ == Kind::kMap; }
  const SourceLoc& loc() const { return loc_; }

  /// Scalar text as written; quoted scalars are always strings.
  const std::string& text() const { return text_; }
  bool quoted() const { return quoted_; }

  // Sequences.
  const std::vector<ConfigNode>& items() const { return items_; }
  void push_back(ConfigNode n) { items_.push_back(std::move(n)); }

  // Maps keep their keys in document order, each with its own location.
  using Entry = ConfigEntry;
  const std::vector<Entry>& entries() const { return entries_; }
  const ConfigNode* find(const std::string& key) const;
  ConfigNode* find(const std::string& key);
  const Entry* find_entry(const std::string& key) const;
  /// Inserts or replaces; a replaced entry keeps its position.
  void set(const std::string& key, SourceLoc key_loc, ConfigNode value);
  /// Appends a key the caller knows is not there yet (the parser, which checks duplicates
  /// itself in constant time per key).
  void append_new(std::string key, SourceLoc key_loc, ConfigNode value);
  bool erase(const std::string& key);

  /// Human description for "found ...": "the number 5", "a map", "a list", "nothing".
  std::string describe() const;

  /// Merge `over` into this node: maps merge key by key (a null value deletes the key),
  /// anything else is replaced. This is what `extends:` and `--set` do.
  void merge(const ConfigNode& over);

  /// Gives this node and everything below it the location `loc` (values set on the command
  /// line are located at their --set argument).
  void relocate(const SourceLoc& loc);

  /// YAML text of the tree (block style), for the recorder's metadata and `ocp validate -p`.
  std::string to_yaml() const;

 private:
  Kind kind_ = Kind::kNull;
  SourceLoc loc_;
  std::string text_;
  bool quoted_ = false;
  std::vector<ConfigNode> items_;
  std::vector<ConfigEntry> entries_;
};

struct ConfigEntry {
  std::string key;
  SourceLoc key_loc;
  ConfigNode value;
};

/// Parses a YAML file (throws ConfigError with file:line:column on a syntax error).
ConfigNode parse_yaml_file(const std::string& path);
/// Parses YAML text; `origin` names it in locations.
ConfigNode parse_yaml_text(const std::string& text, const std::string& origin);

}  // namespace ocp
