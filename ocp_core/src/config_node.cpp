#include <ocp/config_node.hpp>

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>

namespace ocp {

ConfigNode ConfigNode::scalar(std::string value, SourceLoc loc, bool quoted) {
  ConfigNode n;
  n.kind_ = Kind::kScalar;
  n.text_ = std::move(value);
  n.loc_ = std::move(loc);
  n.quoted_ = quoted;
  return n;
}
ConfigNode ConfigNode::sequence(SourceLoc loc) {
  ConfigNode n;
  n.kind_ = Kind::kSequence;
  n.loc_ = std::move(loc);
  return n;
}
ConfigNode ConfigNode::map(SourceLoc loc) {
  ConfigNode n;
  n.kind_ = Kind::kMap;
  n.loc_ = std::move(loc);
  return n;
}
ConfigNode ConfigNode::null(SourceLoc loc) {
  ConfigNode n;
  n.loc_ = std::move(loc);
  return n;
}

const ConfigNode::Entry* ConfigNode::find_entry(const std::string& key) const {
  for (const auto& e : entries_)
    if (e.key == key) return &e;
  return nullptr;
}
const ConfigNode* ConfigNode::find(const std::string& key) const {
  const Entry* e = find_entry(key);
  return e ? &e->value : nullptr;
}
ConfigNode* ConfigNode::find(const std::string& key) {
  for (auto& e : entries_)
    if (e.key == key) return &e.value;
  return nullptr;
}
void ConfigNode::set(const std::string& key, SourceLoc key_loc, ConfigNode value) {
  for (auto& e : entries_) {
    if (e.key == key) {
      e.key_loc = std::move(key_loc);
      e.value = std::move(value);
      return;
    }
  }
  entries_.push_back(Entry{key, std::move(key_loc), std::move(value)});
}
bool ConfigNode::erase(const std::string& key) {
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (it->key == key) {
      entries_.erase(it);
      return true;
    }
  }
  return false;
}

std::string ConfigNode::describe() const {
  switch (kind_) {
    case Kind::kNull:
      return "nothing";
    case Kind::kScalar:
      // A long value is cut (the error line stays readable), its length said.
      if (text_.size() > 80) return "'" + text_.substr(0, 60) + "...' (" + std::to_string(text_.size()) + " characters)";
      return "'" + text_ + "'";
    case Kind::kSequence:
      return "a list of " + std::to_string(items_.size());
    case Kind::kMap:
      return "a map";
  }
  return "?";
}

void ConfigNode::merge(const ConfigNode& over) {
  if (kind_ == Kind::kMap && over.kind_ == Kind::kMap) {
    for (const auto& e : over.entries_) {
      if (e.value.is_null()) {
        erase(e.key);
        continue;
      }
      ConfigNode* mine = find(e.key);
      if (mine != nullptr && mine->is_map() && e.value.is_map()) {
        mine->merge(e.value);
      } else {
        set(e.key, e.key_loc, e.value);
      }
    }
    return;
  }
  *this = over;
}

void ConfigNode::relocate(const SourceLoc& loc) {
  loc_ = loc;
  for (auto& i : items_) i.relocate(loc);
  for (auto& e : entries_) {
    e.key_loc = loc;
    e.value.relocate(loc);
  }
}

namespace {

void emit(YAML::Emitter& out, const ConfigNode& n) {
  switch (n.kind()) {
    case ConfigNode::Kind::kNull:
      out << YAML::Null;
      break;
    case ConfigNode::Kind::kScalar:
      if (n.quoted()) out << YAML::DoubleQuoted;
      out << n.text();
      break;
    case ConfigNode::Kind::kSequence: {
      bool flat = true;
      for (const auto& i : n.items()) flat = flat && i.is_scalar();
      if (flat) out << YAML::Flow;
      out << YAML::BeginSeq;
      for (const auto& i : n.items()) emit(out, i);
      out << YAML::EndSeq;
      break;
    }
    case ConfigNode::Kind::kMap:
      out << YAML::BeginMap;
      for (const auto& e : n.entries()) {
        out << YAML::Key << e.key << YAML::Value;
        emit(out, e.value);
      }
      out << YAML::EndMap;
      break;
  }
}

ConfigNode convert(const YAML::Node& y, const std::shared_ptr<const std::string>& file) {
  const YAML::Mark m = y.Mark();
  SourceLoc loc{file, m.line + 1, m.column + 1};
  switch (y.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      return ConfigNode::null(loc);
    case YAML::NodeType::Scalar:
      // yaml-cpp tags plain scalars "?" and quoted ones "!".
      return ConfigNode::scalar(y.Scalar(), loc, y.Tag() == "!");
    case YAML::NodeType::Sequence: {
      ConfigNode n = ConfigNode::sequence(loc);
      for (const auto& item : y) n.push_back(convert(item, file));
      return n;
    }
    case YAML::NodeType::Map: {
      ConfigNode n = ConfigNode::map(loc);
      for (const auto& kv : y) {
        const YAML::Mark km = kv.first.Mark();
        SourceLoc kloc{file, km.line + 1, km.column + 1};
        const std::string key = kv.first.Scalar();
        if (n.find(key) != nullptr) {
          throw ConfigError(Diagnostic{kloc, key, "each key once in a map", "a duplicate key"});
        }
        n.set(key, kloc, convert(kv.second, file));
      }
      return n;
    }
  }
  return ConfigNode::null(loc);
}

}  // namespace

std::string ConfigNode::to_yaml() const {
  YAML::Emitter out;
  emit(out, *this);
  return std::string(out.c_str()) + "\n";
}

ConfigNode parse_yaml_text(const std::string& text, const std::string& origin) {
  auto file = std::make_shared<const std::string>(origin);
  try {
    return convert(YAML::Load(text), file);
  } catch (const YAML::Exception& e) {
    SourceLoc loc{file, e.mark.line + 1, e.mark.column + 1};
    throw ConfigError(Diagnostic{loc, "", "valid YAML", "a syntax error (" + e.msg + ")"});
  }
}

ConfigNode parse_yaml_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw ConfigError(Diagnostic{SourceLoc{std::make_shared<const std::string>(path), 0, 0}, "",
                                 "a readable file", "no such file or it cannot be read"});
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_yaml_text(ss.str(), path);
}

}  // namespace ocp
