#pragma once
// tof::NameMap<V>: values by name, iterated in name order, with the parts of std::map's
// interface that the plugin interface's types use (a frame's channels, a stage's parameters).
// Like std::map, a reference or iterator to an element stays valid until that element is
// erased. It keeps its elements in a sorted std::list and finds them by a linear walk: a frame
// has tens of channels, a stage a few parameters, and lookups happen per frame, not per pixel.
// It exists so that tof/sensor/stage.h need not include <map> (see tof/core/function.h).
#include <initializer_list>
#include <list>
#include <stdexcept>
#include <string>
#include <utility>

namespace tof {

template <class V>
class NameMap {
  using List = std::list<std::pair<const std::string, V>>;

 public:
  using key_type = std::string;
  using mapped_type = V;
  using value_type = typename List::value_type;
  using iterator = typename List::iterator;
  using const_iterator = typename List::const_iterator;
  using size_type = typename List::size_type;

  NameMap() = default;
  NameMap(std::initializer_list<value_type> values) {
    for (const value_type& v : values) emplace(v.first, v.second);
  }

  iterator begin() { return items_.begin(); }
  iterator end() { return items_.end(); }
  const_iterator begin() const { return items_.begin(); }
  const_iterator end() const { return items_.end(); }
  size_type size() const { return items_.size(); }
  bool empty() const { return items_.empty(); }
  void clear() { items_.clear(); }

  iterator find(const std::string& name) {
    const iterator it = lower_bound(name);
    return it != end() && it->first == name ? it : end();
  }
  const_iterator find(const std::string& name) const {
    const_iterator it = lower_bound(name);
    return it != end() && it->first == name ? it : end();
  }
  size_type count(const std::string& name) const { return find(name) == end() ? 0 : 1; }
  bool contains(const std::string& name) const { return find(name) != end(); }

  // An existing element's value (default-made when absent).
  V& operator[](const std::string& name) { return emplace(name, V{}).first->second; }
  // Throws std::out_of_range when absent, as std::map::at does.
  V& at(const std::string& name) { return checked(find(name))->second; }
  const V& at(const std::string& name) const { return checked(find(name))->second; }

  // Adds `name` unless present; the element and whether it was added.
  template <class... Args>
  std::pair<iterator, bool> emplace(const std::string& name, Args&&... args) {
    const iterator it = lower_bound(name);
    if (it != end() && it->first == name) return {it, false};
    return {items_.emplace(it, name, V(std::forward<Args>(args)...)), true};
  }
  template <class T>
  std::pair<iterator, bool> insert_or_assign(const std::string& name, T&& value) {
    auto [it, added] = emplace(name, std::forward<T>(value));
    if (!added) it->second = std::forward<T>(value);
    return {it, added};
  }
  size_type erase(const std::string& name) {
    const iterator it = find(name);
    if (it == end()) return 0;
    items_.erase(it);
    return 1;
  }
  iterator erase(const_iterator it) { return items_.erase(it); }

  bool operator==(const NameMap& other) const { return items_ == other.items_; }

 private:
  iterator lower_bound(const std::string& name) {
    iterator it = items_.begin();
    while (it != items_.end() && it->first < name) ++it;
    return it;
  }
  const_iterator lower_bound(const std::string& name) const {
    const_iterator it = items_.begin();
    while (it != items_.end() && it->first < name) ++it;
    return it;
  }
  iterator checked(iterator it) {
    if (it == end()) throw std::out_of_range("NameMap::at: no such name");
    return it;
  }
  const_iterator checked(const_iterator it) const {
    if (it == end()) throw std::out_of_range("NameMap::at: no such name");
    return it;
  }

  List items_;
};

}  // namespace tof
