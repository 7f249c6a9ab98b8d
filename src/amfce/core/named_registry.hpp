// The mechanics every registry by name shares (controllers, segment types, fault types): entries
// with a `name`, added at start-up under a lock after the common checks and the registry's own,
// looked up from any thread; the pointers find() returns stay valid for the life of the program
// (a deque never moves its entries). No I/O.
#pragma once

#include <deque>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace amfce {

/// A registrable name: non-empty, of [a-z0-9_] only (a key in parameter and scenario files).
inline bool isRegistrableName(std::string_view name) {
  if (name.empty()) return false;
  for (const char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

template <class Entry>
class NamedRegistry {
 public:
  /// Adds `e` unless its name is not registrable or taken, or `check(e)` throws (its own rules);
  /// `what` names the entry in the message, e.g. "segment type 'spiral'". Throws
  /// std::invalid_argument "<what>: <rule>".
  template <class Check>
  void add(Entry e, const std::string& what, Check&& check) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!isRegistrableName(e.name)) throw std::invalid_argument(what + ": a name must be non-empty and of [a-z0-9_] only");
    for (const Entry& x : entries_)
      if (x.name == e.name) throw std::invalid_argument(what + ": already registered");
    check(e);
    entries_.push_back(std::move(e));
  }

  /// The entry named `name`, or nullptr.
  const Entry* find(std::string_view name) const {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const Entry& x : entries_)
      if (x.name == name) return &x;
    return nullptr;
  }

  /// Names in registration order.
  std::vector<std::string> names() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> v;
    for (const Entry& x : entries_) v.push_back(x.name);
    return v;
  }

  /// f(entry) for each entry in registration order, under the lock (f must not register).
  template <class F>
  void forEach(F&& f) const {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const Entry& x : entries_) f(x);
  }

 private:
  mutable std::mutex mutex_;
  std::deque<Entry> entries_;
};

}  // namespace amfce
