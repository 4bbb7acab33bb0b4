// Checkpoint bytes: raw values, the header, the payload checksum, and which header field differs.
#include "core/checkpoint.hpp"

#include <fmt/format.h>

#include <cstring>
#include <sstream>

namespace masslab::core {

namespace {

constexpr char kMagic[] = "MASSLABCKPT1";
constexpr std::size_t kMagicSize = sizeof(kMagic) - 1;
// Larger strings or arrays than this are taken as corruption, not allocated.
constexpr std::uint64_t kMaxLength = std::uint64_t{1} << 36;

void read_exact(std::istream& in, void* data, std::size_t n) {
  in.read(static_cast<char*>(data), static_cast<std::streamsize>(n));
  if (static_cast<std::size_t>(in.gcount()) != n) throw CheckpointError("truncated (ends inside a value)");
}

std::uint64_t get_length(std::istream& in, std::size_t element_size) {
  const std::uint64_t n = get_u64(in);
  if (n > kMaxLength / element_size) throw CheckpointError(fmt::format("corrupt (a length of {})", n));
  return n;
}

}  // namespace

std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t seed) {
  std::uint64_t h = seed;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

void put_u64(std::ostream& out, std::uint64_t v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}
void put_i64(std::ostream& out, std::int64_t v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}
void put_f64(std::ostream& out, double v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}
void put_string(std::ostream& out, const std::string& s) {
  put_u64(out, s.size());
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
}
void put_f64s(std::ostream& out, std::span<const double> v) {
  put_u64(out, v.size());
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size_bytes()));
}
void put_i64s(std::ostream& out, std::span<const long> v) {
  put_u64(out, v.size());
  for (long x : v) put_i64(out, x);
}

std::uint64_t get_u64(std::istream& in) {
  std::uint64_t v = 0;
  read_exact(in, &v, sizeof v);
  return v;
}
std::int64_t get_i64(std::istream& in) {
  std::int64_t v = 0;
  read_exact(in, &v, sizeof v);
  return v;
}
double get_f64(std::istream& in) {
  double v = 0;
  read_exact(in, &v, sizeof v);
  return v;
}
std::string get_string(std::istream& in) {
  std::string s(get_length(in, 1), '\0');
  read_exact(in, s.data(), s.size());
  return s;
}
std::vector<double> get_f64s(std::istream& in) {
  std::vector<double> v(get_length(in, sizeof(double)));
  read_exact(in, v.data(), v.size() * sizeof(double));
  return v;
}
std::vector<long> get_i64s(std::istream& in) {
  std::vector<long> v(get_length(in, sizeof(std::int64_t)));
  for (auto& x : v) x = get_i64(in);
  return v;
}
std::vector<double> get_f64s(std::istream& in, std::size_t count, const std::string& what) {
  std::vector<double> v = get_f64s(in);
  if (v.size() != count)
    throw CheckpointError(fmt::format("holds {} values of {}, the solver has {}", v.size(), what, count));
  return v;
}

void put_tag(std::ostream& out, const std::string& tag) {
  put_string(out, tag);
}
void expect_tag(std::istream& in, const std::string& tag) {
  std::string found;
  try {
    found = get_string(in);
  } catch (const CheckpointError&) {
    throw CheckpointError(fmt::format("truncated before the {} section", tag));
  }
  if (found != tag) throw CheckpointError(fmt::format("corrupt (expected the {} section)", tag));
}

std::string checkpoint_bytes(const CheckpointHeader& h, const std::string& payload) {
  std::ostringstream out(std::ios::binary);
  out.write(kMagic, kMagicSize);
  put_u64(out, CheckpointHeader::kFormatVersion);
  put_string(out, h.solver);
  put_i64(out, h.dim);
  put_i64s(out, h.grid_cells);
  put_i64(out, h.samples);
  put_string(out, h.settings);
  put_string(out, h.case_name);
  put_string(out, h.overrides);
  put_u64(out, h.case_fingerprint);
  put_string(out, payload);
  put_u64(out, fnv1a64(payload));
  return std::move(out).str();
}

CheckpointContents parse_checkpoint(const std::string& bytes) {
  if (bytes.size() < kMagicSize || std::memcmp(bytes.data(), kMagic, kMagicSize) != 0)
    throw CheckpointError("not a masslab checkpoint (no MASSLABCKPT1 magic at the start)");
  std::istringstream in(bytes.substr(kMagicSize), std::ios::binary);
  const std::uint64_t version = get_u64(in);
  if (version != CheckpointHeader::kFormatVersion)
    throw CheckpointError(fmt::format("format version {}, this masslab reads version {}", version,
                                      CheckpointHeader::kFormatVersion));
  CheckpointContents c;
  auto& h = c.header;
  h.solver = get_string(in);
  h.dim = static_cast<int>(get_i64(in));
  h.grid_cells = get_i64s(in);
  h.samples = get_i64(in);
  h.settings = get_string(in);
  h.case_name = get_string(in);
  h.overrides = get_string(in);
  h.case_fingerprint = get_u64(in);
  c.payload = get_string(in);
  const std::uint64_t sum = get_u64(in);
  if (sum != fnv1a64(c.payload)) throw CheckpointError("corrupt (the payload checksum does not match)");
  if (in.peek() != std::char_traits<char>::eof()) throw CheckpointError("corrupt (bytes after the checksum)");
  return c;
}

std::optional<std::string> header_difference(const CheckpointHeader& found, const CheckpointHeader& expected) {
  auto differs = [](const std::string& what, const auto& a, const auto& b) {
    return fmt::format("{}: {} in the checkpoint, {} in this run", what, a, b);
  };
  if (found.solver != expected.solver) return differs("solver", found.solver, expected.solver);
  if (found.dim != expected.dim) return differs("dim", found.dim, expected.dim);
  if (found.grid_cells != expected.grid_cells)
    return differs("grid", fmt::format("{}", fmt::join(found.grid_cells, "x")),
                   fmt::format("{}", fmt::join(expected.grid_cells, "x")));
  if (found.samples != expected.samples) return differs("samples", found.samples, expected.samples);
  if (found.settings != expected.settings)
    return differs("settings", fmt::format("'{}'", found.settings), fmt::format("'{}'", expected.settings));
  if (found.case_name != expected.case_name) return differs("case name", found.case_name, expected.case_name);
  if (found.overrides != expected.overrides)
    return differs("--set overrides", fmt::format("'{}'", found.overrides), fmt::format("'{}'", expected.overrides));
  if (found.case_fingerprint != expected.case_fingerprint)
    return fmt::format("case file contents: fingerprint {:016x} in the checkpoint, {:016x} in this run",
                       found.case_fingerprint, expected.case_fingerprint);
  return std::nullopt;
}

}  // namespace masslab::core
