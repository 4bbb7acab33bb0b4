// Reading one table of a case file with strict validation: every key read is recorded with the place it was
// written (file:line, or the --set that overrode it), every key not read is rejected by finish(), and every
// error is an InputError naming file, line, key and value. The case loader reads the common tables with it,
// and each solver reads its own table ([fv], [strong], [sph]) with it (SolverTable).
#pragma once

#include <toml++/toml.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/errors.hpp"

namespace masslab::core {

struct SourceLocation {
  std::string where;  // "file:line" or "command line (--set key=value)"
  std::string text;   // the value as written
};

// Where each setting was written, so that a later check (a scheme name, a CFL limit) can still name the file,
// line, key and value.
class CaseSource {
 public:
  void record(const std::string& key, SourceLocation loc) { map_[key] = std::move(loc); }
  SourceLocation at(const std::string& key) const {
    auto it = map_.find(key);
    return it == map_.end() ? SourceLocation{file_, ""} : it->second;
  }
  void set_file(std::string f) { file_ = std::move(f); }
  const std::string& file() const { return file_; }
  // An InputError about a setting, at the place it was written.
  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    const auto loc = at(key);
    throw InputError(loc.where, key, loc.text, why);
  }

 private:
  std::string file_;
  std::map<std::string, SourceLocation> map_;
};

// The value as a user would write it: strings quoted, floats in their shortest round-trip form, one line.
std::string node_text(const toml::node& n);

// The file being read, the keys that --set overrode, and where read keys are recorded.
struct SettingsContext {
  std::string file;
  std::map<std::string, std::string> overridden;  // dotted key -> "command line (--set ...)"
  CaseSource* source;
};

// Reads one table; remembers which keys were read so finish() can reject the rest.
class SettingsReader {
 public:
  SettingsReader(const toml::table& t, std::string prefix, SettingsContext& ctx)
      : t_(t), prefix_(std::move(prefix)), ctx_(ctx) {}

  std::string key(const std::string& k) const { return prefix_.empty() ? k : prefix_ + "." + k; }
  std::string where(const std::string& k, const toml::node* n) const {
    auto it = ctx_.overridden.find(key(k));
    if (it != ctx_.overridden.end()) return it->second;
    if (n && n->source().begin.line > 0) return ctx_.file + ":" + std::to_string(n->source().begin.line);
    return ctx_.file;
  }
  [[noreturn]] void fail(const std::string& k, const std::string& why) const {
    const toml::node* n = t_.get(k);
    throw InputError(where(k, n), key(k), n ? node_text(*n) : "", why);
  }
  const toml::node* get(const std::string& k) {
    const toml::node* n = t_.get(k);
    if (!n) return nullptr;
    used_.insert(k);
    ctx_.source->record(key(k), {where(k, n), node_text(*n)});
    return n;
  }
  bool has(const std::string& k) const { return t_.get(k) != nullptr; }

  std::optional<double> number(const std::string& k) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    if (!n->is_number()) fail(k, "expected a number");
    const double v = *n->value<double>();
    if (!std::isfinite(v)) fail(k, "must be finite");
    return v;
  }
  double number(const std::string& k, double fallback) { return number(k).value_or(fallback); }
  double required_number(const std::string& k) {
    auto v = number(k);
    if (!v) fail(k, "required key is missing");
    return *v;
  }
  std::optional<long> integer(const std::string& k) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    if (!n->is_integer()) fail(k, "expected an integer");
    return *n->value<int64_t>();
  }
  std::optional<std::string> text(const std::string& k) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    if (!n->is_string()) fail(k, "expected a string");
    return *n->value<std::string>();
  }
  std::string text(const std::string& k, const std::string& fallback) { return text(k).value_or(fallback); }
  std::optional<bool> boolean(const std::string& k) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    if (!n->is_boolean()) fail(k, "expected true or false");
    return *n->value<bool>();
  }
  // A list of numbers, or one number broadcast to `size` entries.
  std::optional<std::vector<double>> numbers(const std::string& k, std::size_t size) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    if (n->is_number()) {
      if (!std::isfinite(*n->value<double>())) fail(k, "must be finite");
      return std::vector<double>(size, *n->value<double>());
    }
    const toml::array* a = n->as_array();
    if (!a) fail(k, "expected a number or a list of numbers");
    if (size && a->size() != size) fail(k, "expected " + std::to_string(size) + " values (one per axis)");
    std::vector<double> out;
    for (const auto& e : *a) {
      if (!e.is_number()) fail(k, "expected a list of numbers");
      out.push_back(*e.value<double>());
      if (!std::isfinite(out.back())) fail(k, "every value must be finite");
    }
    return out;
  }
  // Cell or particle counts: one positive integer, or one per axis, each in 1..2^24 (checked before
  // narrowing).
  std::optional<std::vector<int>> counts(const std::string& k, int dim) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    std::vector<std::int64_t> raw;
    if (n->is_integer())
      raw.assign(dim, *n->value<std::int64_t>());
    else if (const toml::array* a = n->as_array(); a && a->size() == static_cast<std::size_t>(dim)) {
      for (const auto& e : *a) {
        if (!e.is_integer()) fail(k, "expected a positive integer or one per axis");
        raw.push_back(*e.value<std::int64_t>());
      }
    } else {
      fail(k, "expected a positive integer or one per axis");
    }
    std::vector<int> out;
    for (std::int64_t v : raw) {
      if (v < 1 || v > (1 << 24)) fail(k, "each count must be in 1..16777216");
      out.push_back(static_cast<int>(v));
    }
    return out;
  }
  std::optional<SettingsReader> table(const std::string& k) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    if (!n->is_table()) fail(k, "expected a table");
    return SettingsReader(*n->as_table(), key(k), ctx_);
  }
  const toml::table& raw() const { return t_; }

  void finish() const {
    for (auto&& [k, v] : t_) {
      const std::string name(k.str());
      if (!used_.count(name)) throw InputError(where(name, &v), key(name), node_text(v), "unknown key");
    }
  }

 private:
  const toml::table& t_;
  std::string prefix_;
  SettingsContext& ctx_;
  std::set<std::string> used_;
};

// ARKODE's relative tolerance: below 1e-14 it asks for more than double precision gives (ARKODE fails with
// TOO_MUCH_ACC mid-run), at 1 or above it asks for nothing.
inline constexpr double kMinRtol = 1e-14;
inline void check_rtol(const SettingsReader& r, double rtol) {
  if (!(rtol >= kMinRtol && rtol < 1))
    r.fail("rtol",
           "must be in [1e-14, 1): a smaller relative tolerance asks for more digits than double "
           "precision holds");
}

// The time-step keys the solvers share: cfl (> 0), rtol (in [1e-14, 1)) and atol (> 0) of ARKODE.
inline void read_time_stepping(SettingsReader& r, double& cfl, double& rtol, double& atol) {
  cfl = r.number("cfl", cfl);
  if (!(cfl > 0)) r.fail("cfl", "the CFL number must be > 0");
  rtol = r.number("rtol", rtol);
  check_rtol(r, rtol);
  atol = r.number("atol", atol);
  if (!(atol > 0)) r.fail("atol", "must be > 0");
}

// The physical memory of this machine in bytes (sysconf _SC_PHYS_PAGES x _SC_PAGE_SIZE); 0 when unknown.
double physical_memory_bytes();

// Checked before anything is allocated: `items` cells, points or particles (`item`: "cell", "point",
// "particle") of at least `bytes_per_item` bytes each. Empty when they fit in the physical memory; otherwise
// why not, for an InputError ("1e+21 cells need at least 9.6e+13 GB (96 bytes per cell), more than the 25 GB
// of memory of this machine").
std::optional<std::string> memory_shortfall(double items, double bytes_per_item, const std::string& item);

// Refuses counts (cells, points, particles per axis) whose product of `bytes_per_item` exceeds the memory of the
// machine: an error at `table`.`key` in the case when the table sets it, else at the source of the default.
void check_memory(SettingsReader& r, CaseSource& source, const std::string& table, const std::string& key,
                  const std::vector<int>& counts, double bytes_per_item, const std::string& item);

// A run of more steps than this is refused as bad input before it starts, unless --max-steps raises it: the
// step count is estimated from t_end, the CFL number and the largest velocity of the case (a t_end of 1e20 or
// a CFL number of 1e-300 overflowed the step count).
inline constexpr double kDefaultMaxSteps = 1e8;

// A solver's own table of the case file ([fv], [strong], [sph] ...), kept raw by the case loader and read by
// the solver: SolverTable::reader() gives a SettingsReader over it (an empty table when the case has none),
// whose recorded locations stay valid as long as the SolverTable.
class SolverTable {
 public:
  SolverTable() = default;
  SolverTable(std::string name, std::shared_ptr<const toml::table> table, std::string file,
              std::map<std::string, std::string> overridden);
  const std::string& name() const { return name_; }
  bool present() const { return table_ != nullptr; }
  // A reader for table `name` (prefix of every key); the case's own source records where each key was
  // written.
  SettingsReader reader(CaseSource& source) const;
  // An InputError at the table itself ("unknown key" for a table no solver reads).
  [[noreturn]] void fail(const std::string& why) const;

 private:
  std::string name_, file_;
  std::shared_ptr<const toml::table> table_;
  std::shared_ptr<SettingsContext> context_;
};

}  // namespace masslab::core
