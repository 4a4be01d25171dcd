#include <ocp/type_registry.hpp>

namespace ocp {

TypeRegistry& TypeRegistry::instance() {
  static TypeRegistry r;
  return r;
}

void TypeRegistry::add(TypeInfo info) { types_[info.name] = std::move(info); }

const TypeInfo* TypeRegistry::find(const std::string& name) const {
  auto it = types_.find(name);
  return it == types_.end() ? nullptr : &it->second;
}

std::vector<std::string> TypeRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : types_) out.push_back(k);
  return out;
}

}  // namespace ocp
