// The layout of summary.json and mass.csv (DESIGN section 6, docs/architecture.md "Outputs") through the real
// masslab executable: keys and JSON types per solver, L1 <= L2 <= Linf on a unit domain, mass.csv's columns,
// monotone t per solver from 0 to t_end, and the two files agreeing on M(0), M(t_end) and the drift.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#ifndef MASSLAB_EXECUTABLE
#error "MASSLAB_EXECUTABLE must be defined by the build"
#endif
#ifndef MASSLAB_CASES_DIR
#error "MASSLAB_CASES_DIR must be defined by the build"
#endif

namespace {

namespace fs = std::filesystem;

// A JSON value (RFC 8259): just enough of a reader to check a file's types, strict about its grammar, so that
// a NaN or inf written as a bare word, a trailing comma or a missing quote fails the test.
struct Json;
using JsonObject = std::map<std::string, Json>;
using JsonArray = std::vector<Json>;
struct Json {
  std::variant<std::nullptr_t, bool, double, std::string, std::shared_ptr<JsonArray>, std::shared_ptr<JsonObject>> v;
  bool is_number() const { return std::holds_alternative<double>(v); }
  bool is_string() const { return std::holds_alternative<std::string>(v); }
  bool is_bool() const { return std::holds_alternative<bool>(v); }
  bool is_object() const { return std::holds_alternative<std::shared_ptr<JsonObject>>(v); }
  bool is_array() const { return std::holds_alternative<std::shared_ptr<JsonArray>>(v); }
  double number() const { return std::get<double>(v); }
  const std::string& string() const { return std::get<std::string>(v); }
  const JsonObject& object() const { return *std::get<std::shared_ptr<JsonObject>>(v); }
  const JsonArray& array() const { return *std::get<std::shared_ptr<JsonArray>>(v); }
};

class JsonReader {
 public:
  explicit JsonReader(const std::string& text) : s_(text) {}
  Json document() {
    Json j = value();
    space();
    if (i_ != s_.size()) fail("text after the document");
    return j;
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error("JSON at byte " + std::to_string(i_) + ": " + why);
  }
  void space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r')) ++i_;
  }
  bool eat(char c) {
    space();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!eat(c)) fail(std::string("expected '") + c + "'");
  }
  bool word(const char* w) {
    const std::string t(w);
    if (s_.compare(i_, t.size(), t) != 0) return false;
    i_ += t.size();
    return true;
  }
  std::string string() {
    expect('"');
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      const unsigned char c = static_cast<unsigned char>(s_[i_++]);
      if (c < 0x20) fail("control character in a string");
      if (c != '\\') {
        out.push_back(static_cast<char>(c));
        continue;
      }
      if (i_ >= s_.size()) fail("unfinished escape");
      const char e = s_[i_++];
      if (e == 'u') {
        if (i_ + 4 > s_.size()) fail("short \\u escape");
        for (int k = 0; k < 4; ++k)
          if (!std::isxdigit(static_cast<unsigned char>(s_[i_ + k]))) fail("bad \\u escape");
        i_ += 4;
        out.push_back('?');
      } else if (std::string("\"\\/bfnrt").find(e) != std::string::npos) {
        out.push_back(e);
      } else {
        fail("bad escape");
      }
    }
    if (i_ >= s_.size()) fail("unterminated string");
    ++i_;
    return out;
  }
  double number() {
    // -? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)?
    const std::size_t start = i_;
    auto digits = [&] {
      const std::size_t d = i_;
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
      if (i_ == d) fail("expected a digit");
    };
    if (s_[i_] == '-') ++i_;
    if (i_ < s_.size() && s_[i_] == '0')
      ++i_;
    else
      digits();
    if (i_ < s_.size() && s_[i_] == '.') {
      ++i_;
      digits();
    }
    if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
      ++i_;
      if (i_ < s_.size() && (s_[i_] == '+' || s_[i_] == '-')) ++i_;
      digits();
    }
    return std::strtod(s_.substr(start, i_ - start).c_str(), nullptr);
  }
  Json value() {
    space();
    if (i_ >= s_.size()) fail("expected a value");
    const char c = s_[i_];
    if (c == '{') {
      ++i_;
      auto obj = std::make_shared<JsonObject>();
      if (!eat('}')) {
        do {
          space();
          const std::string key = string();
          expect(':');
          if (!obj->emplace(key, value()).second) fail("duplicate key " + key);
        } while (eat(','));
        expect('}');
      }
      return Json{obj};
    }
    if (c == '[') {
      ++i_;
      auto arr = std::make_shared<JsonArray>();
      if (!eat(']')) {
        do arr->push_back(value());
        while (eat(','));
        expect(']');
      }
      return Json{arr};
    }
    if (c == '"') return Json{string()};
    if (word("true")) return Json{true};
    if (word("false")) return Json{false};
    if (word("null")) return Json{nullptr};
    if (c == '-' || std::isdigit(static_cast<unsigned char>(c))) return Json{number()};
    fail(std::string("unexpected '") + c + "'");
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  REQUIRE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path scratch(const std::string& tag) {
  const auto dir = fs::temp_directory_path() / ("masslab_layout_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

// Runs masslab with the arguments through the shell (paths hold no quote); returns the exit status.
int masslab(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string("'") + MASSLAB_EXECUTABLE + "' " + args + " >'" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A small compressible_sine_1d: 32 cells, points and particles, so that the run takes a fraction of a second.
const std::string kSmall =
    std::string(MASSLAB_CASES_DIR) +
    "/compressible_sine_1d.toml --set 'fv.cells=[32]' --set 'strong.cells=[32]' --set 'sph.particles=[32]'";
constexpr double kTEnd = 0.5773502691896258;  // the case's t_end

// Keys DESIGN section 6 lists for every solver's object; cell_updates_per_s for fv only (the strong form
// counts point-stage updates, SPH pair interactions, each under its own *_per_s key).
const std::vector<std::string> kNumberKeys = {"L1",         "L2",  "Linf", "rel_L1", "rel_L2", "rel_Linf",
                                              "mass_drift", "min", "max",  "steps",  "wall_s", "history_s"};

struct MassRow {
  double t, mass, drift;
};

// mass.csv: the first four columns are t,solver,mass,mass_drift; every row has as many numbers as the header
// has columns; rows by solver.
std::map<std::string, std::vector<MassRow>> read_mass_csv(const fs::path& path) {
  std::ifstream in(path);
  REQUIRE(in);
  std::string header;
  REQUIRE(std::getline(in, header));
  CHECK(header.rfind("t,solver,mass,mass_drift", 0) == 0);
  const auto columns = static_cast<std::size_t>(std::count(header.begin(), header.end(), ',')) + 1;
  std::map<std::string, std::vector<MassRow>> rows;
  int line = 1;
  for (std::string text; std::getline(in, text);) {
    ++line;
    INFO("mass.csv:" << line << ": " << text);
    std::vector<std::string> cells;
    std::stringstream ss(text);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    REQUIRE(cells.size() == columns);
    std::vector<double> numbers;
    for (std::size_t k = 0; k < cells.size(); ++k) {
      if (k == 1) continue;
      char* end = nullptr;
      const double v = std::strtod(cells[k].c_str(), &end);
      CHECK((end != cells[k].c_str() && *end == '\0'));  // the whole cell is a number
      CHECK(std::isfinite(v));
      numbers.push_back(v);
    }
    rows[cells[1]].push_back({numbers[0], numbers[1], numbers[2]});
  }
  return rows;
}

// The checks of one output folder whose summary should hold exactly `solvers`.
void check_outputs(const fs::path& dir, const std::set<std::string>& solvers) {
  const Json summary = JsonReader(slurp(dir / "summary.json")).document();
  REQUIRE(summary.is_object());
  const auto& top = summary.object();
  REQUIRE(top.count("case"));
  CHECK(top.at("case").is_string());
  CHECK(top.at("case").string() == "compressible_sine_1d");
  REQUIRE(top.count("solvers"));
  REQUIRE(top.at("solvers").is_object());
  std::set<std::string> present;
  for (const auto& [name, entry] : top.at("solvers").object()) present.insert(name);
  CHECK(present == solvers);

  const auto mass = read_mass_csv(dir / "mass.csv");
  std::set<std::string> in_csv;
  for (const auto& [name, rows] : mass) in_csv.insert(name);
  CHECK(in_csv == solvers);

  for (const auto& [name, entry] : top.at("solvers").object()) {
    INFO("solver " << name);
    REQUIRE(entry.is_object());
    const auto& o = entry.object();
    auto number = [&](const std::string& key) {
      INFO("key " << key);
      REQUIRE(o.count(key));
      REQUIRE(o.at(key).is_number());
      CHECK(std::isfinite(o.at(key).number()));
      return o.at(key).number();
    };
    for (const auto& key : kNumberKeys) number(key);
    if (name == "fv") CHECK(number("cell_updates_per_s") > 0);
    // "cell-stage updates/s" names its rate "cell_stage_updates_per_s".
    REQUIRE(o.count("throughput_unit"));
    REQUIRE(o.at("throughput_unit").is_string());
    std::string unit = o.at("throughput_unit").string();
    REQUIRE(unit.ends_with("/s"));
    unit.resize(unit.size() - 2);
    std::replace(unit.begin(), unit.end(), ' ', '_');
    std::replace(unit.begin(), unit.end(), '-', '_');
    CHECK(number(unit + "_per_s") > 0);
    // On [0, 1] (measure 1), ||e||_1 <= ||e||_2 <= ||e||_inf (Hoelder); and a real error, not zero.
    CHECK(number("L1") > 0);
    CHECK(number("L1") <= number("L2") * (1 + 1e-12));
    CHECK(number("L2") <= number("Linf") * (1 + 1e-12));
    // rho0 = 1 + 0.5 sin(2 pi x) lies in [0.5, 1.5] and so does rho(t_end) = rho0: the relative norms are the
    // absolute ones over ||rho||, which lies in [0.5, 1.5] in every norm.
    for (const char* k : {"L1", "L2", "Linf"}) {
      const double ratio = number(k) / number(std::string("rel_") + k);
      CHECK(ratio >= 0.5);
      CHECK(ratio <= 1.5);
    }
    CHECK(number("min") <= number("max"));
    const double steps = number("steps");
    CHECK(steps >= 1);
    CHECK(steps == std::floor(steps));
    CHECK(number("wall_s") >= 0);
    CHECK(number("history_s") >= 0);
    REQUIRE(o.count("interrupted"));
    CHECK(o.at("interrupted").is_bool());

    // mass.csv for this solver: t from 0 to t_end, strictly increasing; M(0), M(t_end) and the final drift
    // as the summary states them (the CSV prints drift to 7 digits, the masses to 17).
    REQUIRE(mass.count(name));
    const auto& rows = mass.at(name);
    REQUIRE(rows.size() >= 2);
    CHECK(rows.front().t == 0.0);
    CHECK(rows.back().t == Approx(kTEnd).epsilon(1e-15));
    for (std::size_t k = 1; k < rows.size(); ++k) {
      INFO("row " << k << " of " << name);
      CHECK(rows[k].t > rows[k - 1].t);
    }
    CHECK(rows.front().mass == number("mass0"));
    CHECK(rows.back().mass == number("mass"));
    CHECK(rows.back().drift == Approx(number("mass_drift")).epsilon(1e-6).margin(1e-300));
    CHECK(rows.front().drift == 0.0);
  }
}

}  // namespace

TEST_CASE("masslab compare writes summary.json and mass.csv as DESIGN section 6 lays them out",
          "[stress][output]") {
  const auto dir = scratch("compare");
  const auto log = fs::temp_directory_path() / ("masslab_layout_compare_" + std::to_string(::getpid()) + ".log");
  const int code = masslab("compare " + kSmall + " --out " + dir.string(), log);
  INFO(slurp(log));
  REQUIRE(code == 0);
  check_outputs(dir, {"fv", "strong", "sph"});
  fs::remove_all(dir);
  fs::remove(log);
}

TEST_CASE("masslab run with one solver writes that solver alone, in the same layout", "[stress][output]") {
  for (const std::string solver : {"fv", "sph"}) {
    INFO(solver);
    const auto dir = scratch("run_" + solver);
    const auto log = fs::temp_directory_path() / ("masslab_layout_run_" + std::to_string(::getpid()) + ".log");
    const int code = masslab("run " + kSmall + " --solver " + solver + " --out " + dir.string(), log);
    INFO(slurp(log));
    REQUIRE(code == 0);
    check_outputs(dir, {solver});
    fs::remove_all(dir);
    fs::remove(log);
  }
}

TEST_CASE("The JSON reader of the layout test refuses what is not JSON", "[stress][output]") {
  // The reader is what the layout test stands on: it must fail on the mistakes a writer makes.
  for (const char* bad : {"{\"a\": nan}", "{\"a\": inf}", "{\"a\": 1,}", "{\"a\" 1}", "{\"a\": 01}", "[1 2]",
                          "{\"a\": \"x}", "{\"a\": 1} x", "{\"a\": 1, \"a\": 2}", "{\"a\": -}", "{\"a\": 1.}"}) {
    INFO(bad);
    const std::string text(bad);
    CHECK_THROWS(JsonReader(text).document());
  }
  const std::string good = "{\"a\": [1, -2.5e-3, true, null, \"s\\n\"], \"b\": {}}";
  const Json j = JsonReader(good).document();
  REQUIRE(j.is_object());
  CHECK(j.object().at("a").array().size() == 5);
  CHECK(j.object().at("a").array()[1].number() == -2.5e-3);
}

TEST_CASE("Pictures are SVG unless output.picture_format = \"png\"; an SVG slice draws up to 32 x 32 cells one "
          "by one, a larger one embeds a bitmap marked to scale without smoothing",
          "[stress][output]") {
  const std::string swirl = std::string(MASSLAB_CASES_DIR) + "/swirl_2d.toml --set t_end=0.01 --set 'output.snapshots=[0.01]' ";
  const auto log = fs::temp_directory_path() / ("masslab_layout_format_" + std::to_string(::getpid()) + ".log");
  const auto bad = scratch("format_bad");
  CHECK(masslab("run " + swirl + "--set output.picture_format=gif --out " + bad.string(), log) == 2);
  CHECK_THAT(slurp(log), Catch::Contains("output.picture_format = \"gif\": must be \"svg\" or \"png\""));
  CHECK_FALSE(fs::exists(bad));
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    WARN("gnuplot is not on PATH: no picture to check");
    return;
  }
  auto count = [](const std::string& text, const std::string& what) {
    long n = 0;
    for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
  };
  const auto small = scratch("format_small"), large = scratch("format_large"), png = scratch("format_png");
  REQUIRE(masslab("run " + swirl + "--set fv.cells=[24,24] --out " + small.string(), log) == 0);
  const std::string svg = slurp(small / "slices.svg");
  CHECK(count(svg, "<image") == 0);
  CHECK(count(svg, "<path") + count(svg, "<rect") + count(svg, "<polygon") >= 3 * 24 * 24);  // 3 panels
  CHECK(fs::exists(small / "mass_drift.svg"));
  CHECK_THAT(slurp(small / "report.md"), Catch::Contains("](slices.svg)") && Catch::Contains("](mass_drift.svg)"));
  REQUIRE(masslab("run " + swirl + "--set fv.cells=[40,40] --out " + large.string(), log) == 0);
  const std::string bitmap = slurp(large / "slices.svg");
  CHECK(count(bitmap, "<image") == 3);
  CHECK_THAT(bitmap, Catch::Contains("<style>image { image-rendering: pixelated; }</style>"));
  REQUIRE(masslab("run " + swirl + "--set fv.cells=[24,24] --set output.picture_format=png --out " + png.string(),
                  log) == 0);
  for (const char* name : {"slices.png", "mass_drift.png"}) CHECK(fs::exists(png / name));
  for (const auto& e : fs::directory_iterator(png)) CHECK(e.path().extension() != ".svg");
  CHECK_THAT(slurp(png / "report.md"), Catch::Contains("](slices.png)") && Catch::Contains("](mass_drift.png)"));
  for (const auto& d : {small, large, png}) fs::remove_all(d);
  fs::remove(log);
}

TEST_CASE("output.pictures = false writes the gnuplot scripts and no picture, and the report says so",
          "[stress][output]") {
  const auto dir = scratch("no_pictures");
  const auto log = fs::temp_directory_path() / ("masslab_layout_pictures_" + std::to_string(::getpid()) + ".log");
  const int code = masslab("run " + kSmall + " --set output.pictures=false --out " + dir.string(), log);
  INFO(slurp(log));
  REQUIRE(code == 0);
  check_outputs(dir, {"fv"});
  int scripts = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    CHECK(e.path().extension() != ".png");
    CHECK(e.path().extension() != ".svg");
    scripts += e.path().extension() == ".gp";
  }
  CHECK(scripts >= 2);  // profiles.gp and mass_drift.gp
  CHECK_THAT(slurp(dir / "report.md"), Catch::Contains("output.pictures = false"));
  fs::remove_all(dir);
  fs::remove(log);
}
