// The descriptor's tree: a file parsed, merged over the bases it extends (extends:), then the
// command line's --set overrides merged over it.
#include "deployment_internal.hpp"

#include <ocp/deployment.hpp>

#include <algorithm>
#include <filesystem>

namespace ocp {

using deployment_internal::kTopKeys;

namespace {

namespace fs = std::filesystem;

ConfigNode load_tree(const fs::path& path, const std::string& shown, std::vector<std::string>& chain,
                     Diagnostics& d) {
  std::error_code ec;  // a path it cannot resolve (a pipe, a missing file) is compared as given
  const fs::path resolved = fs::weakly_canonical(path, ec);
  const std::string canon = ec ? path.string() : resolved.string();
  if (std::find(chain.begin(), chain.end(), canon) != chain.end()) {
    d.add(SourceLoc{std::make_shared<const std::string>(shown), 0, 0}, "extends",
          "a chain of descriptors without cycles", "a cycle through " + shown);
    return ConfigNode();
  }
  ConfigNode tree;
  try {
    tree = parse_yaml_file(shown);
  } catch (const ConfigError& e) {
    d.add(e.diagnostic());
    return ConfigNode();
  }
  if (!tree.is_map()) {
    d.add(tree.loc(), "", "a descriptor (a map with the key 'deployment')", tree.describe());
    return ConfigNode();
  }
  const ConfigNode::Entry* ext = tree.find_entry("extends");
  if (ext == nullptr) return tree;
  if (!ext->value.is_scalar()) {
    d.add(ext->value.loc(), "extends", "the path of a base descriptor", ext->value.describe());
    return tree;
  }
  const fs::path base_path = path.parent_path() / ext->value.text();
  std::string base_shown = base_path.lexically_normal().string();
  if (!fs::exists(base_path)) {
    d.add(ext->value.loc(), "extends", "the path of a base descriptor (relative to this file)",
          "'" + ext->value.text() + "', which does not exist");
    return tree;
  }
  chain.push_back(canon);
  ConfigNode base = load_tree(base_path, base_shown, chain, d);
  chain.pop_back();
  if (!base.is_map()) return tree;
  ConfigNode own = tree;
  own.erase("extends");
  base.merge(own);
  return base;
}

}  // namespace

ConfigNode load_descriptor_tree(const std::string& path, const std::vector<std::string>& sets,
                                Diagnostics& d) {
  std::vector<std::string> chain;
  ConfigNode tree = load_tree(fs::path(path), path, chain, d);
  if (!tree.is_map()) return tree;
  for (const std::string& s : sets) {
    const std::string origin = "--set " + s;
    const SourceLoc loc{std::make_shared<const std::string>(origin), 0, 0};
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) {
      d.add(loc, "", "--set path=value", "no '=' or no path");
      continue;
    }
    std::string dotted = s.substr(0, eq);
    const std::string value = s.substr(eq + 1);
    const std::string first = dotted.substr(0, dotted.find('.'));
    if (std::find(kTopKeys.begin(), kTopKeys.end(), first) == kTopKeys.end())
      dotted = "components." + dotted;
    ConfigNode v;
    try {
      v = parse_yaml_text(value, origin);
    } catch (const ConfigError& e) {
      d.add(e.diagnostic());
      continue;
    }
    // Build {a: {b: {c: value}}} and merge it, so that maps are merged, not replaced.
    std::vector<std::string> parts;
    for (std::size_t start = 0;;) {
      const auto dot = dotted.find('.', start);
      parts.push_back(dotted.substr(start, dot == std::string::npos ? dot : dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    v.relocate(loc);
    ConfigNode nested = v;
    for (auto it = parts.rbegin(); it != parts.rend(); ++it) {
      ConfigNode m = ConfigNode::map(loc);
      m.set(*it, loc, nested);
      nested = m;
    }
    tree.merge(nested);
  }
  return tree;
}

}  // namespace ocp
