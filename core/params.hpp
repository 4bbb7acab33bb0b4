// Named parameters of a catalogue entry (profile or velocity field), each remembering where it was written.
// The catalogue reads what it knows; finish() rejects whatever is left, so a misspelt parameter is an error.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/errors.hpp"

namespace masslab::core {

class Params {
 public:
  using Value = std::variant<double, std::vector<double>, std::string>;
  struct Entry {
    Value value;
    std::string where;  // "file:line"
    std::string text;   // the value as written, for messages
  };

  Params() = default;
  Params(std::string key_prefix, std::string where) : prefix_(std::move(key_prefix)), where_(std::move(where)) {}
  void set(const std::string& key, Entry e) { entries_[key] = std::move(e); }
  bool has(const std::string& key) const { return entries_.count(key) > 0; }

  double number(const std::string& key, std::optional<double> fallback = std::nullopt);
  // A scalar or a list; a scalar is broadcast to `size` entries.
  std::vector<double> numbers(const std::string& key, std::size_t size,
                              std::optional<std::vector<double>> fallback = std::nullopt);
  std::string text(const std::string& key, std::optional<std::string> fallback = std::nullopt);
  // Throws InputError for any parameter not read.
  void finish() const;
  // An error about a parameter that was read.
  [[noreturn]] void fail(const std::string& key, const std::string& why) const;
  const std::string& where() const { return where_; }

 private:
  const Entry* find(const std::string& key) const;
  std::string prefix_, where_;
  std::map<std::string, Entry> entries_;
  mutable std::map<std::string, bool> used_;
};

}  // namespace masslab::core
