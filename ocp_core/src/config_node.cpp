#include <ocp/config_node.hpp>

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unordered_set>

namespace ocp {

ConfigNode::ConfigNode(const ConfigNode&) = default;
ConfigNode::ConfigNode(ConfigNode&&) noexcept = default;
ConfigNode& ConfigNode::operator=(const ConfigNode&) = default;
ConfigNode& ConfigNode::operator=(ConfigNode&&) noexcept = default;
ConfigNode::~ConfigNode() = default;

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
void ConfigNode::append_new(std::string key, SourceLoc key_loc, ConfigNode value) {
  entries_.push_back(Entry{std::move(key), std::move(key_loc), std::move(value)});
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

// A descriptor is small; these bound what a hostile or broken file can cost. An alias expands
// in full (a "billion laughs" file of 400 bytes would become 10^9 values), so the values are
// counted as they are converted.
constexpr std::size_t kMaxValues = 200000;
// Nesting: a descriptor is a few levels deep; the converter recurses once per level.
constexpr std::size_t kMaxDepth = 64;
constexpr std::uintmax_t kMaxFileBytes = 16u << 20;

/// A quoted scalar whose closing quote never comes: yaml-cpp takes a double-quoted one to the end
/// of the file (the rest of the descriptor becomes its text), so it is refused where it opens.
/// `pos` is the opening quote's offset; escapes are skipped (\x in double quotes, '' in single).
bool unterminated_quote(const std::string& text, std::size_t pos) {
  if (pos >= text.size() || (text[pos] != '"' && text[pos] != '\'')) return false;
  const char q = text[pos];
  for (std::size_t i = pos + 1; i < text.size(); ++i) {
    if (q == '"' && text[i] == '\\') {
      ++i;
    } else if (text[i] == q) {
      if (q == '\'' && i + 1 < text.size() && text[i + 1] == '\'') {
        ++i;
        continue;
      }
      return false;
    }
  }
  return true;
}

struct Converter {
  std::shared_ptr<const std::string> file;
  const std::string* text = nullptr;
  std::size_t values = 0;
  std::vector<YAML::Node> path;  // the collections being converted, outermost first

  ConfigNode operator()(const YAML::Node& y) {
    const YAML::Mark m = y.Mark();
    SourceLoc loc{file, m.line + 1, m.column + 1};
    if (++values > kMaxValues)
      throw ConfigError(Diagnostic{loc, "", "a descriptor of at most " + std::to_string(kMaxValues) + " values",
                                   "more (YAML aliases expand in full)"});
    if (y.IsSequence() || y.IsMap()) {
      // An alias inside the node its anchor names (`&b [*b]`) makes the tree a cycle.
      for (const YAML::Node& outer : path)
        if (outer.is(y)) throw ConfigError(Diagnostic{loc, "", "aliases to nodes outside their own anchor", "an alias inside the node it names (a cycle)"});
      if (path.size() >= kMaxDepth)
        throw ConfigError(Diagnostic{loc, "", "at most " + std::to_string(kMaxDepth) + " levels of nesting", "more"});
    }
    struct Scope {
      std::vector<YAML::Node>& path;
      bool pushed;
      ~Scope() {
        if (pushed) path.pop_back();
      }
    } scope{path, y.IsSequence() || y.IsMap()};
    if (scope.pushed) path.push_back(y);
    switch (y.Type()) {
      case YAML::NodeType::Undefined:
      case YAML::NodeType::Null:
        return ConfigNode::null(loc);
      case YAML::NodeType::Scalar:
        // yaml-cpp tags plain scalars "?" and quoted ones "!".
        if (y.Tag() == "!" && text != nullptr && m.pos >= 0 && unterminated_quote(*text, static_cast<std::size_t>(m.pos)))
          throw ConfigError(Diagnostic{loc, "", "a closing quote", "a quoted string that runs to the end of the file"});
        return ConfigNode::scalar(y.Scalar(), loc, y.Tag() == "!");
      case YAML::NodeType::Sequence: {
        ConfigNode n = ConfigNode::sequence(loc);
        for (const auto& item : y) n.push_back((*this)(item));
        return n;
      }
      case YAML::NodeType::Map: {
        ConfigNode n = ConfigNode::map(loc);
        std::unordered_set<std::string> keys;
        for (const auto& kv : y) {
          const YAML::Mark km = kv.first.Mark();
          SourceLoc kloc{file, km.line + 1, km.column + 1};
          std::string key = kv.first.Scalar();
          if (!keys.insert(key).second) throw ConfigError(Diagnostic{kloc, key, "each key once in a map", "a duplicate key"});
          n.append_new(std::move(key), kloc, (*this)(kv.second));
        }
        return n;
      }
    }
    return ConfigNode::null(loc);
  }
};

}  // namespace

std::string ConfigNode::to_yaml() const {
  YAML::Emitter out;
  emit(out, *this);
  return std::string(out.c_str()) + "\n";
}

namespace {

/// Where each document of a stream starts, and where its root node does; the other events of
/// its content are ignored.
struct DocumentMarks final : YAML::EventHandler {
  std::vector<YAML::Mark> starts, roots;
  void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { root(mark); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { root(mark); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t, const std::string&) override { root(mark); }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override { root(mark); }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override { root(mark); }
  void OnMapEnd() override {}

 private:
  void root(const YAML::Mark& mark) {
    if (roots.size() < starts.size()) roots.push_back(mark);
  }
};

}  // namespace

ConfigNode parse_yaml_text(const std::string& text, const std::string& origin) {
  auto file = std::make_shared<const std::string>(origin);
  try {
    // A NUL byte ends C strings along the way (and yaml-cpp reports something else): refused
    // where it is.
    if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
      const std::size_t line_start = text.rfind('\n', nul);
      const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(nul), '\n'));
      const int column = static_cast<int>(nul - (line_start == std::string::npos ? 0 : line_start + 1)) + 1;
      throw ConfigError(Diagnostic{SourceLoc{file, line, column}, "", "text without NUL bytes", "a NUL byte"});
    }
    // At most two documents are looked at, by events (nothing built, no alias expanded):
    // YAML::LoadAll of yaml-cpp 0.7 loops for ever on a stray ',' at the top level, each round
    // adding a null document at the same place (fixed in later yaml-cpp releases).
    {
      std::istringstream in(text);
      YAML::Parser parser(in);
      DocumentMarks marks;
      const bool first = parser.HandleNextDocument(marks);
      const bool second = first && parser.HandleNextDocument(marks);
      if (second && marks.starts.size() == 2) {
        const YAML::Mark& a = marks.starts[0];
        const YAML::Mark& b = marks.starts[1];
        if (a.pos == b.pos) {
          throw ConfigError(Diagnostic{SourceLoc{file, b.line + 1, b.column + 1}, "", "valid YAML",
                                       "a syntax error (a token the parser cannot take here, e.g. a ',' outside [ ] or { })"});
        }
        // A second document would otherwise be dropped without a word.
        const YAML::Mark& at = marks.roots.size() == 2 ? marks.roots[1] : b;
        throw ConfigError(Diagnostic{SourceLoc{file, at.line + 1, at.column + 1}, "", "one YAML document", "a second one (after ---)"});
      }
    }
    Converter convert{file, &text};
    return convert(YAML::Load(text));
  } catch (const YAML::Exception& e) {
    SourceLoc loc{file, e.mark.line + 1, e.mark.column + 1};
    throw ConfigError(Diagnostic{loc, "", "valid YAML", "a syntax error (" + e.msg + ")"});
  }
}

ConfigNode parse_yaml_file(const std::string& path) {
  const SourceLoc where{std::make_shared<const std::string>(path), 0, 0};
  // Only a regular file of bounded size is read: a FIFO would block, a device never end.
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    throw ConfigError(Diagnostic{where, "", "a regular file", std::filesystem::is_directory(status) ? "a directory" : "a device, FIFO or socket"});
  if (!ec && std::filesystem::is_regular_file(status)) {
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (!ec && size > kMaxFileBytes)
      throw ConfigError(Diagnostic{where, "", "a descriptor of at most 16 MB", std::to_string(size) + " bytes"});
  }
  std::ifstream in(path);
  if (!in) {
    throw ConfigError(Diagnostic{where, "", "a readable file", "no such file or it cannot be read"});
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_yaml_text(ss.str(), path);
}

}  // namespace ocp
