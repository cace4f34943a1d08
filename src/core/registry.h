// A registry of named entries, in the order they were registered: the one list of an axis
// (backbones, context modules, strategy presets, ...) that help texts, validation, error
// messages, benchmarks and test loops all read, so a new entry is one registration and no list
// elsewhere can fall out of step with it.
#pragma once

#include <deque>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/strings.h"

namespace nco {

/// `Entry` has a `std::string name`. Entries are kept in a deque, so references to them stay
/// valid while later ones are added.
template <class Entry>
class NamedRegistry {
 public:
  /// `kind` names an entry in messages ("backbone"); `how_to_register` is what the message for an
  /// empty registry tells the programmer (a program that never registered the built-ins).
  NamedRegistry(std::string kind, std::string how_to_register)
      : kind_(std::move(kind)), how_to_register_(std::move(how_to_register)) {}

  /// Adds `entry`; a second entry of the same name is a programming error (std::logic_error).
  const Entry& add(Entry entry) {
    if (entry.name.empty()) throw std::logic_error("a " + kind_ + " needs a name");
    if (find(entry.name)) throw std::logic_error(kind_ + " '" + entry.name + "' is registered twice");
    entries_.push_back(std::move(entry));
    return entries_.back();
  }

  /// The entry of `name`, or nullptr.
  const Entry* find(const std::string& name) const {
    for (const auto& e : entries_) {
      if (e.name == name) return &e;
    }
    return nullptr;
  }

  /// The entry of `name`. Throws ConfigError naming every registered entry and the nearest one.
  const Entry& at(const std::string& name) const {
    if (const Entry* e = find(name)) return *e;
    if (entries_.empty()) throw std::logic_error("no " + kind_ + " is registered in this program: " + how_to_register_);
    const auto known = names();
    throw ConfigError("unknown " + kind_ + " '" + name + "': expected one of " + join(known, ", ") +
                      did_you_mean(name, known));
  }

  /// Every name, in registration order (the order help lists them in).
  std::vector<std::string> names() const {
    require_registered();
    std::vector<std::string> out;
    for (const auto& e : entries_) out.push_back(e.name);
    return out;
  }

  const std::deque<Entry>& entries() const {
    require_registered();
    return entries_;
  }

  bool empty() const { return entries_.empty(); }
  const std::string& kind() const { return kind_; }

 private:
  void require_registered() const {
    if (entries_.empty()) throw std::logic_error("no " + kind_ + " is registered in this program: " + how_to_register_);
  }

  std::string kind_, how_to_register_;
  std::deque<Entry> entries_;
};

}  // namespace nco
