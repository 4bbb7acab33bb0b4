// Binary checkpoint helpers: raw little-endian-as-stored values (doubles as their 8 bytes, so a restart is bit
// for bit), length-prefixed strings and arrays, the header that names what a checkpoint belongs to (magic,
// format version, solver, dimension, grid counts, sample count, settings, case fingerprint), and FNV-1a 64.
#pragma once

#include <cstdint>
#include <istream>
#include <optional>
#include <ostream>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace masslab::core {

// A checkpoint that cannot be read: truncated, corrupt, or holding sizes the solver does not have.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// FNV-1a, 64 bits (Fowler, Noll, Vo): the checksum of a checkpoint's payload and the case fingerprint.
std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t seed = 14695981039346656037ull);

// Raw writes and reads; every read throws CheckpointError on a short stream.
void put_u64(std::ostream& out, std::uint64_t v);
void put_i64(std::ostream& out, std::int64_t v);
void put_f64(std::ostream& out, double v);
void put_string(std::ostream& out, const std::string& s);
void put_f64s(std::ostream& out, std::span<const double> v);
void put_i64s(std::ostream& out, std::span<const long> v);
std::uint64_t get_u64(std::istream& in);
std::int64_t get_i64(std::istream& in);
double get_f64(std::istream& in);
std::string get_string(std::istream& in);
std::vector<double> get_f64s(std::istream& in);
std::vector<long> get_i64s(std::istream& in);
// get_f64s that must hold exactly `count` values (`what` names them in the error).
std::vector<double> get_f64s(std::istream& in, std::size_t count, const std::string& what);
// A fixed tag before a section: a reader out of step with the writer fails here, naming the section.
void put_tag(std::ostream& out, const std::string& tag);
void expect_tag(std::istream& in, const std::string& tag);

// What a checkpoint belongs to. A restart compares every field with the run it is asked to continue.
struct CheckpointHeader {
  // 2: grid solvers save their carried rounding; 3: SPH its ln J at the last density evaluation.
  static constexpr std::uint64_t kFormatVersion = 3;
  std::string solver;               // registry name: fv, strong, sph
  int dim = 0;
  std::vector<long> grid_cells;     // the solver's own grid, per axis
  long samples = 0;                 // cells, points or particles
  std::string settings;             // Solver::settings()
  std::string case_name;
  std::string overrides;            // the --set overrides, in order
  std::uint64_t case_fingerprint = 0;  // fnv1a64 of the case file's bytes
};

// Header, payload and checksum as one string: "MASSLABCKPT1", version, header fields, payload length,
// payload, fnv1a64(payload).
std::string checkpoint_bytes(const CheckpointHeader& h, const std::string& payload);

struct CheckpointContents {
  CheckpointHeader header;
  std::string payload;
};
// Parses checkpoint_bytes' output; CheckpointError for a wrong magic, version, length or checksum.
CheckpointContents parse_checkpoint(const std::string& bytes);

// The first field in which `found` differs from `expected`, as "solver is sph in the checkpoint, fv in this
// run", or nothing.
std::optional<std::string> header_difference(const CheckpointHeader& found, const CheckpointHeader& expected);

}  // namespace masslab::core
