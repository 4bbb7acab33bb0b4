// node_text and SolverTable.
#include "core/settings_reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <sstream>

namespace masslab::core {

// The value as a user would write it: strings quoted, floats in their shortest round-trip form.
std::string node_text(const toml::node& n) {
  if (n.is_string()) {
    std::string s(1, '"');
    s.append(*n.value<std::string>());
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
