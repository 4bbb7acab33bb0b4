// Params: typed access with location-aware errors.
#include "core/params.hpp"

#include <optional>

namespace masslab::core {

const Params::Entry* Params::find(const std::string& key) const {
  auto it = entries_.find(key);
  if (it == entries_.end()) return nullptr;
  used_[key] = true;
  return &it->second;
}

void Params::fail(const std::string& key, const std::string& why) const {
  auto it = entries_.find(key);
  if (it == entries_.end()) throw InputError(where_, prefix_ + key, "", why);
  throw InputError(it->second.where, prefix_ + key, it->second.text, why);
}

double Params::number(const std::string& key, std::optional<double> fallback) {
  const Entry* e = find(key);
  if (!e) {
    if (fallback) return *fallback;
    fail(key, "required parameter is missing");
  }
  if (auto d = std::get_if<double>(&e->value)) return *d;
  fail(key, "expected a number");
}

std::vector<double> Params::numbers(const std::string& key, std::size_t size,
                                    std::optional<std::vector<double>> fallback) {
  const Entry* e = find(key);
  if (!e) {
    if (fallback) return *fallback;
    fail(key, "required parameter is missing");
  }
  if (auto d = std::get_if<double>(&e->value)) return std::vector<double>(size, *d);
  if (auto v = std::get_if<std::vector<double>>(&e->value)) {
    if (v->size() != size) fail(key, "expected " + std::to_string(size) + " components");
    return *v;
  }
  fail(key, "expected a number or a list of numbers");
}

std::string Params::text(const std::string& key, std::optional<std::string> fallback) {
  const Entry* e = find(key);
  if (!e) {
    if (fallback) return *fallback;
    fail(key, "required parameter is missing");
  }
  if (auto s = std::get_if<std::string>(&e->value)) return *s;
  fail(key, "expected a string");
}

void Params::finish() const {
  for (const auto& [key, e] : entries_)
    if (!used_.count(key)) throw InputError(e.where, prefix_ + key, e.text, "unknown parameter");
}

}  // namespace masslab::core
