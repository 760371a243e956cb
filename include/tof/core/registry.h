#pragma once
// Named entries of one kind: the stages, materials, renderers and output formats are each one
// of these, with one rule for a name given twice: it is an error naming the kind, whoever adds
// it (a built-in, a plugin), so that nothing silently replaces a built-in. A redefinition that
// is meant (a Python stage defined again in a notebook) says so with replace().
#include <stdexcept>
#include <string>
#include <vector>

#include "tof/core/name_map.h"

namespace tof {

template <class Entry>
class Registry {
 public:
  // `kind` names an entry in messages: "stage", "material", "renderer", "output format".
  explicit Registry(std::string kind) : kind_(std::move(kind)) {}

  // Adds `entry` as `name`; std::logic_error ("stage 'x' is registered twice") if it is there.
  Entry& add(const std::string& name, Entry entry) {
    if (entries_.count(name)) throw std::logic_error(kind_ + " '" + name + "' is registered twice");
    order_.push_back(name);
    return entries_.emplace(name, std::move(entry)).first->second;
  }
  // Adds `entry` as `name`, or replaces the one there.
  Entry& replace(const std::string& name, Entry entry) {
    if (!entries_.count(name)) return add(name, std::move(entry));
    return entries_.at(name) = std::move(entry);
  }
  const Entry* find(const std::string& name) const {
    auto it = entries_.find(name);
    return it == entries_.end() ? nullptr : &it->second;
  }
  // The entry, or std::logic_error ("no renderer 'x'"): for names already checked.
  const Entry& at(const std::string& name) const {
    if (const Entry* e = find(name)) return *e;
    throw std::logic_error("no " + kind_ + " '" + name + "'");
  }
  bool has(const std::string& name) const { return entries_.count(name) > 0; }
  // Sorted by name.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& [name, entry] : entries_) out.push_back(name);
    return out;
  }
  // In the order they were added (what --help lists first comes first).
  const std::vector<std::string>& names_in_order() const { return order_; }
  const std::string& kind() const { return kind_; }

 private:
  std::string kind_;
  NameMap<Entry> entries_;  // tens of entries, looked up while a scene is built
  std::vector<std::string> order_;
};

}  // namespace tof
