// The per-simulation registry of component types.
#include <granframe/registry.hpp>

namespace granframe {

void Registry::add(ComponentInfo info) {
  if (auto it = types_.find(info.type); it != types_.end())
    throw std::runtime_error("component type '" + info.type + "' is provided twice (by '" +
                             it->second.plugin + "' and '" + info.plugin + "')");
  std::string key = info.type;
  types_.emplace(std::move(key), std::move(info));
}

const ComponentInfo* Registry::find(const std::string& type) const {
  auto it = types_.find(type);
  return it == types_.end() ? nullptr : &it->second;
}

std::vector<const ComponentInfo*> Registry::of_kind(Kind k) const {
  std::vector<const ComponentInfo*> out;
  for (auto& [_, info] : types_) if (info.kind == k) out.push_back(&info);
  return out;
}

std::vector<const ComponentInfo*> Registry::all() const {
  std::vector<const ComponentInfo*> out;
  for (auto& [_, info] : types_) out.push_back(&info);
  return out;
}

}  // namespace granframe
