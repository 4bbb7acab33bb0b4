// VTK XML output (DESIGN.md section 6) read back by VTK's own readers (python3-vtk9, through read_vtk.py):
// .vti extent, origin, spacing, cell count, TimeValue and every cell value bit for bit at the cell VTK places
// it; .vtp points, vertex cells and point data; a .pvd whose two time steps each read as their dataset.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <omp.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "compare/output.hpp"
#include "compare/vtk_writer.hpp"
#include "core/grid.hpp"

#ifndef MASSLAB_SOURCE_DIR
#error "MASSLAB_SOURCE_DIR must be defined by the build"
#endif

namespace {

using masslab::compare::NamedField;
using masslab::compare::VtkEncoding;
using masslab::core::Grid;
using masslab::core::Index;
using masslab::core::Vec;

struct Command {
  int code;
  std::string out;  // stdout
  std::string err;  // stderr
};

std::filesystem::path scratch() {
  const auto dir = std::filesystem::temp_directory_path() / ("masslab_vtk_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

Command shell(const std::string& cmd) {
  const auto err_path = scratch() / "stderr.txt";
  const std::string full = cmd + " 2>'" + err_path.string() + "'";
  FILE* p = ::popen(full.c_str(), "r");
  REQUIRE(p);
  std::string out;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = ::pclose(p);
  std::ifstream e(err_path);
  std::stringstream es;
  es << e.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, es.str()};
}

// python3-vtk9 installs into the Debian interpreter's dist-packages, which a python3 earlier on PATH (pyenv,
// a venv) does not see: try $MASSLAB_PYTHON, python3 on PATH, /usr/bin/python3; none with vtk is a failure.
const std::string& python_with_vtk() {
  static const std::string found = [] {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("MASSLAB_PYTHON")) candidates.emplace_back(env);
    candidates.emplace_back("python3");
    candidates.emplace_back("/usr/bin/python3");
    for (const auto& c : candidates)
      if (shell("'" + c + "' -c 'import vtk'").code == 0) return c;
    return std::string();
  }();
  if (found.empty())
    FAIL(
        "no python3 that can `import vtk` (tried $MASSLAB_PYTHON, python3 on PATH, /usr/bin/python3): "
        "install the Debian package python3-vtk9 (apt-get install python3-vtk9)");
  return found;
}

struct Array {
  std::string kind, type, name;
  std::size_t tuples = 0;
  int components = 0;
  std::vector<std::uint64_t> bits;  // tuple-major
};

// What read_vtk.py printed: the first line of each key, plus arrays, centres, points, vertices and datasets.
struct VtkRead {
  std::map<std::string, std::vector<std::string>> items;
  std::vector<Array> arrays;
  std::vector<std::array<double, 3>> centres, points;
  std::vector<std::vector<long>> verts;
  std::vector<std::map<std::string, std::string>> datasets;

  const Array& array(const std::string& kind, const std::string& name) const {
    for (const auto& a : arrays)
      if (a.kind == kind && a.name == name) return a;
    FAIL("VTK read no " << kind << " array named " << name);
    return arrays.front();
  }
  std::vector<double> numbers(const std::string& key) const {
    const auto it = items.find(key);
    REQUIRE(it != items.end());
    std::vector<double> v;
    for (const auto& s : it->second) v.push_back(std::strtod(s.c_str(), nullptr));
    return v;
  }
  double number(const std::string& key) const {
    const auto v = numbers(key);
    REQUIRE(v.size() == 1);
    return v[0];
  }
};

VtkRead read_back(const std::filesystem::path& file) {
  const std::string script = std::string(MASSLAB_SOURCE_DIR) + "/tests/stress/read_vtk.py";
  const auto r = shell("'" + python_with_vtk() + "' '" + script + "' '" + file.string() + "'");
  INFO("read_vtk.py " << file << " exited " << r.code << "\nstderr:\n" << r.err << "\nstdout:\n" << r.out);
  REQUIRE(r.code == 0);
  VtkRead read;
  std::istringstream lines(r.out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "array") {
      Array a;
      ls >> a.kind >> a.tuples >> a.components >> a.type >> a.name;
      read.arrays.push_back(a);
    } else if (key == "value") {
      REQUIRE(!read.arrays.empty());
      std::size_t i = 0;
      int c = 0;
      std::string repr, hex;
      ls >> i >> c >> repr >> hex;
      const std::uint64_t b = std::stoull(hex, nullptr, 16);
      const double v = std::strtod(repr.c_str(), nullptr);
      // repr() is the shortest string that round-trips, so it must parse to the same bits (NaN aside).
      if (!std::isnan(v)) CHECK(std::bit_cast<std::uint64_t>(v) == b);
      read.arrays.back().bits.push_back(b);
      CHECK(read.arrays.back().bits.size() == i * read.arrays.back().components + c + 1);
    } else if (key == "centre" || key == "point") {
      std::array<double, 3> x{};
      if (key == "centre") {
        std::size_t id = 0;
        ls >> id;
        CHECK(id == read.centres.size());
      }
      for (double& xa : x) {
        std::string s;
        ls >> s;
        xa = std::strtod(s.c_str(), nullptr);
      }
      (key == "centre" ? read.centres : read.points).push_back(x);
    } else if (key == "vert") {
      std::vector<long> ids;
      long id = 0;
      while (ls >> id) ids.push_back(id);
      read.verts.push_back(ids);
    } else if (key == "dataset") {
      std::map<std::string, std::string> d;
      std::string k, v;
      ls >> v;
      d["element"] = v;
      while (ls >> k >> v) d[k] = v;
      read.datasets.push_back(d);
    } else if (!read.items.count(key)) {
      std::vector<std::string> tokens;
      std::string t;
      while (ls >> t) tokens.push_back(t);
      read.items[key] = tokens;
    }
  }
  return read;
}

std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}

// Values that catch a lossy round trip: 17 significant digits needed, negatives, -0.0, the smallest
// subnormal, a tiny normal, and (binary only, which keeps them) NaN and infinities.
std::vector<double> hard_values(std::size_t n, bool with_non_finite) {
  std::vector<double> v(n);
  for (std::size_t k = 0; k < n; ++k) v[k] = std::sin(static_cast<double>(k)) + static_cast<double>(k) * 1e-7;
  v[0] = 0.1;
  v[1] = -std::numeric_limits<double>::denorm_min();
  v[2] = 1e-300;
  v[3] = -0.0;
  v[4] = -1.0 / 3.0;
  v[5] = std::numeric_limits<double>::max();
  if (with_non_finite) {
    v[6] = std::numeric_limits<double>::quiet_NaN();
    v[7] = -std::numeric_limits<double>::infinity();
  }
  return v;
}

template <int D>
Grid<D> test_grid() {
  if constexpr (D == 2) {
    return Grid<2>(Vec<2>(-1.25, 0.5), Vec<2>(1.0, 2.0), Index<2>{5, 3});
  } else {
    return Grid<3>(Vec<3>(0.1, -2.0, 3.0), Vec<3>(0.9, -0.5, 3.7), Index<3>{4, 3, 2});
  }
}

template <int D>
void check_vti_round_trip(VtkEncoding encoding, const std::string& tag) {
  const Grid<D> grid = test_grid<D>();
  const std::size_t n = grid.interior_size();
  // "rho": hard values; "id": the cell's index, written in for_each_cell order, to find each value's cell.
  const std::vector<double> rho = hard_values(n, encoding != VtkEncoding::kAscii);
  std::vector<double> id, cx, cy, cz;
  grid.for_each_cell([&](const Index<D>& i) {
    double code = 0;
    for (int a = D - 1; a >= 0; --a) code = code * 10 + i[a];
    id.push_back(code);
    const Vec<D> c = grid.center(i);
    cx.push_back(c[0]);
    cy.push_back(c[1]);
    cz.push_back(D > 2 ? c[D - 1] : 0.0);
  });
  const double time = 0.1 + 0.2;  // 0.30000000000000004: needs all 17 digits
  const auto file = scratch() / fmt::format("field_{}d_{}.vti", D, tag);
  masslab::compare::write_file_atomic(
      file, masslab::compare::vti_document<D>(grid, {{"rho", rho}, {"id", id}}, time, encoding));
  const VtkRead r = read_back(file);

  CHECK(r.items.at("type") == std::vector<std::string>{"ImageData"});
  const auto dims = r.numbers("dimensions");
  const auto extent = r.numbers("extent");
  const auto origin = r.numbers("origin");
  const auto spacing = r.numbers("spacing");
  REQUIRE(dims.size() == 3);
  REQUIRE(extent.size() == 6);
  for (int a = 0; a < 3; ++a) {
    const int cells = a < D ? grid.cells(a) : 0;
    CHECK(dims[a] == cells + 1);  // point counts
    CHECK(extent[2 * a] == 0);
    CHECK(extent[2 * a + 1] == cells);
    CHECK(bits(origin[a]) == bits(a < D ? grid.lo()[a] : 0.0));
    CHECK(bits(spacing[a]) == bits(a < D ? grid.dx()[a] : 1.0));
  }
  CHECK(r.number("cells") == static_cast<double>(n));
  CHECK(bits(r.number("time")) == bits(time));

  const Array& t = r.array("field", "TimeValue");
  CHECK(t.tuples == 1);
  REQUIRE(t.bits.size() == 1);
  CHECK(t.bits[0] == bits(time));

  const Array& rho_read = r.array("cell", "rho");
  const Array& id_read = r.array("cell", "id");
  for (const Array* a : {&rho_read, &id_read}) {
    CHECK(a->type == "double");
    CHECK(a->components == 1);
    CHECK(a->tuples == n);
    REQUIRE(a->bits.size() == n);
  }
  REQUIRE(r.centres.size() == n);
  for (std::size_t k = 0; k < n; ++k) {
    INFO("cell " << k << " of " << n << ", written as id " << id[k]);
    // x fastest, as VTK numbers cells: the k-th written value sits in VTK's cell k, whose centre is the
    // grid's.
    CHECK(id_read.bits[k] == bits(id[k]));
    CHECK(rho_read.bits[k] == bits(rho[k]));
    CHECK(r.centres[k][0] == Approx(cx[k]).margin(1e-12));
    CHECK(r.centres[k][1] == Approx(cy[k]).margin(1e-12));
    CHECK(r.centres[k][2] == Approx(cz[k]).margin(1e-12));
  }
}

template <int D>
void check_vtp_round_trip(VtkEncoding encoding, const std::string& tag) {
  std::vector<Vec<D>> points;
  for (int j = 0; j < 5; ++j) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = std::sin(1.0 + j + 7 * a) * (a + 1) - 0.1 * j;
    points.push_back(x);
  }
  const std::vector<double> hard = hard_values(8, encoding == VtkEncoding::kBinary);
  const std::vector<double> rho5{hard[1], hard[2], hard[5], hard[6], hard[7]};  // subnormal .. (NaN, -inf)
  std::vector<double> mass{1e-3, 2.5e-3, -0.0, 0.1, 1.0 / 7.0};
  const double time = 1.0 / 3.0;
  const auto file = scratch() / fmt::format("particles_{}d_{}.vtp", D, tag);
  masslab::compare::write_file_atomic(
      file, masslab::compare::vtp_document<D>(points, {{"rho", rho5}, {"mass", mass}}, time, encoding));
  const VtkRead r = read_back(file);

  CHECK(r.items.at("type") == std::vector<std::string>{"PolyData"});
  CHECK(r.number("points") == 5);
  CHECK(r.number("verts") == 5);
  CHECK(r.number("cells") == 5);
  CHECK(bits(r.number("time")) == bits(time));
  REQUIRE(r.points.size() == 5);
  REQUIRE(r.verts.size() == 5);
  for (std::size_t j = 0; j < 5; ++j) {
    INFO("point " << j);
    for (int a = 0; a < 3; ++a) CHECK(bits(r.points[j][a]) == bits(a < D ? points[j][a] : 0.0));
    CHECK(r.verts[j] == std::vector<long>{static_cast<long>(j)});
  }
  const Array& rho_read = r.array("point", "rho");
  const Array& mass_read = r.array("point", "mass");
  REQUIRE(rho_read.bits.size() == 5);
  REQUIRE(mass_read.bits.size() == 5);
  for (std::size_t j = 0; j < 5; ++j) {
    CHECK(rho_read.bits[j] == bits(rho5[j]));
    CHECK(mass_read.bits[j] == bits(mass[j]));
  }
}

}  // namespace

TEST_CASE("2D and 3D cell fields written as .vti read back in VTK bit for bit, at the right cells",
          "[stress][vtk]") {
  SECTION("2D binary") {
    check_vti_round_trip<2>(VtkEncoding::kBinary, "binary");
  }
  SECTION("2D ascii") {
    check_vti_round_trip<2>(VtkEncoding::kAscii, "ascii");
  }
  SECTION("3D binary") {
    check_vti_round_trip<3>(VtkEncoding::kBinary, "binary");
  }
  SECTION("3D ascii") {
    check_vti_round_trip<3>(VtkEncoding::kAscii, "ascii");
  }
  SECTION("2D appended raw") {
    check_vti_round_trip<2>(VtkEncoding::kAppendedRaw, "appended");
  }
  SECTION("3D appended raw") {
    check_vti_round_trip<3>(VtkEncoding::kAppendedRaw, "appended");
  }
}

TEST_CASE("Particles written as .vtp read back in VTK with zero-padded points and one vertex each",
          "[stress][vtk]") {
  SECTION("2D binary") {
    check_vtp_round_trip<2>(VtkEncoding::kBinary, "binary");
  }
  SECTION("2D ascii") {
    check_vtp_round_trip<2>(VtkEncoding::kAscii, "ascii");
  }
  SECTION("3D binary") {
    check_vtp_round_trip<3>(VtkEncoding::kBinary, "binary");
  }
  SECTION("3D ascii") {
    check_vtp_round_trip<3>(VtkEncoding::kAscii, "ascii");
  }
}

TEST_CASE("A .pvd lists two time steps, each reading as its dataset with its TimeValue", "[stress][vtk]") {
  const Grid<2> grid = test_grid<2>();
  const std::size_t n = grid.interior_size();
  const auto dir = scratch() / "series";
  const std::vector<std::pair<double, std::string>> steps{{0.0, "fv_0000.vti"}, {0.1 + 0.2, "fv_0001.vti"}};
  for (const auto& [t, name] : steps)
    masslab::compare::write_file_atomic(
        dir / name, masslab::compare::vti_document<2>(grid, {{"rho", std::vector<double>(n, 1.0 + t)}}, t));
  masslab::compare::write_file_atomic(dir / "fv.pvd", masslab::compare::pvd_document(steps));
  const VtkRead r = read_back(dir / "fv.pvd");

  CHECK(r.items.at("type") == std::vector<std::string>{"Collection"});
  CHECK(r.number("datasets") == 2);
  REQUIRE(r.datasets.size() == 2);
  for (std::size_t s = 0; s < 2; ++s) {
    const auto& d = r.datasets[s];
    INFO("time step " << s);
    CHECK(d.at("element") == "DataSet");
    CHECK(bits(std::strtod(d.at("timestep").c_str(), nullptr)) == bits(steps[s].first));
    CHECK(bits(std::strtod(d.at("time").c_str(), nullptr)) == bits(steps[s].first));
    CHECK(d.at("file") == steps[s].second);
    CHECK(d.at("reads_as") == "vtkImageData");
    CHECK(d.at("cells") == std::to_string(n));
  }
}

TEST_CASE("VTK documents refuse a field whose length does not match the cells or points", "[stress][vtk]") {
  const Grid<2> grid = test_grid<2>();
  CHECK_THROWS_AS(
      masslab::compare::vti_document<2>(grid, {{"rho", std::vector<double>(grid.interior_size() - 1)}}, 0.0),
      std::invalid_argument);
  CHECK_THROWS_AS(masslab::compare::vtp_document<3>({Vec<3>::Zero()}, {{"rho", std::vector<double>(2)}}, 0.0),
                  std::invalid_argument);
}

TEST_CASE("A large binary field, encoded in pieces by several threads, decodes to its bytes", "[stress][vtk]") {
  // 72^3 cells: 2.99 MB of values, three whole base64 pieces of 786,432 bytes and a rest.
  Index<3> n;
  n.fill(72);
  const Grid<3> grid(Vec<3>::Zero(), Vec<3>::Ones(), n);
  const std::vector<double> values = hard_values(grid.interior_size(), true);
  const int threads = omp_get_max_threads();
  std::vector<std::string> docs;
  for (const int t : {1, 2}) {
    omp_set_num_threads(t);
    docs.push_back(masslab::compare::vti_document<3>(grid, {{"rho", values}}, 0.5, VtkEncoding::kBinary));
  }
  omp_set_num_threads(threads);
  CHECK(docs[0] == docs[1]);
  // The element's text: base64 of the UInt64 byte count, then the values.
  const std::string& doc = docs[0];
  const std::size_t tag = doc.find("Name=\"rho\" format=\"binary\">");
  REQUIRE(tag != std::string::npos);
  const std::size_t begin = doc.find_first_not_of(" \n", doc.find('>', tag) + 1);
  const std::size_t end = doc.find('\n', begin);
  const std::string text = doc.substr(begin, end - begin);
  REQUIRE(text.size() % 4 == 0);
  std::vector<unsigned char> bytes;
  auto sextet = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : (c == '/' ? 63 : -1);
  };
  long foreign = 0;  // characters outside the alphabet
  for (std::size_t i = 0; i < text.size(); i += 4) {
    std::uint32_t v = 0;
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      const int s = text[i + k] == '=' ? (++pad, 0) : sextet(text[i + k]);
      foreign += s < 0;
      v = v << 6 | static_cast<std::uint32_t>(s < 0 ? 0 : s);
    }
    for (int k = 0; k < 3 - pad; ++k) bytes.push_back(static_cast<unsigned char>(v >> (16 - 8 * k)));
  }
  CHECK(foreign == 0);
  const std::uint64_t count = values.size() * sizeof(double);
  REQUIRE(bytes.size() == sizeof count + count);
  CHECK(std::memcmp(bytes.data(), &count, sizeof count) == 0);
  CHECK(std::memcmp(bytes.data() + sizeof count, values.data(), count) == 0);
}
