// node_text and SolverTable.
#include "core/settings_reader.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <sstream>

namespace masslab::core {

// The value as a user would write it: strings quoted, floats in their shortest round-trip form.
std::string node_text(const toml::node& n) {
  if (n.is_string()) {
    std::string s(1, '"');
    const std::string text = *n.value<std::string>();
    for (unsigned char ch : text) {  // control characters escaped: messages stay on one line
      if (ch == '\n')
        s += "\\n";
      else if (ch < 0x20 || ch == 0x7f)
        s += fmt::format("\\x{:02x}", ch);
      else
        s.push_back(static_cast<char>(ch));
    }
    s.push_back('"');
    return s;
  }
  if (n.is_floating_point()) return fmt::format("{}", *n.value<double>());
  if (const toml::array* a = n.as_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < a->size(); ++i) s += (i ? ", " : "") + node_text((*a)[i]);
    return s + "]";
  }
  std::ostringstream os;
  n.visit([&](auto&& v) { os << v; });
  std::string s = os.str();
  std::replace(s.begin(), s.end(), '\n', ' ');  // messages stay on one line
  return s;
}

double physical_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
}

std::optional<std::string> memory_shortfall(double items, double bytes_per_item, const std::string& item) {
  const double memory = physical_memory_bytes();
  const double need = items * bytes_per_item;
  if (memory <= 0 || need <= memory) return std::nullopt;
  return fmt::format(
      "{:.3g} {}s need at least {:.3g} GB ({:g} bytes per {}), more than the {:.3g} GB of "
      "memory of this machine",
      items, item, need * 1e-9, bytes_per_item, item, memory * 1e-9);
}

void check_memory(SettingsReader& r, CaseSource& source, const std::string& table, const std::string& key,
                  const std::vector<int>& counts, double bytes_per_item, const std::string& item) {
  double n = 1;
  for (int k : counts) n *= k;
  if (const auto why = memory_shortfall(n, bytes_per_item, item)) {
    if (r.has(key)) r.fail(key, *why);
    std::string where = table;
    where.append(".").append(key);
    source.fail(where, *why);
  }
}

SolverTable::SolverTable(std::string name, std::shared_ptr<const toml::table> table, std::string file,
                         std::map<std::string, std::string> overridden)
    : name_(std::move(name)), file_(std::move(file)), table_(std::move(table)) {
  context_ = std::make_shared<SettingsContext>(SettingsContext{file_, std::move(overridden), nullptr});
}

SettingsReader SolverTable::reader(CaseSource& source) const {
  static const toml::table kEmpty;  // immutable: the table of a case that has none
  context_->source = &source;
  return SettingsReader(table_ ? *table_ : kEmpty, name_, *context_);
}

void SolverTable::fail(const std::string& why) const {
  const int line = table_ ? static_cast<int>(table_->source().begin.line) : 0;
  throw InputError(line > 0 ? fmt::format("{}:{}", file_, line) : file_, name_, "[" + name_ + "]", why);
}

}  // namespace masslab::core
