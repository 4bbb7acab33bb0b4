// Case files: every catalogue case loads; --set overrides apply with their own source; bad input is an
// InputError naming file, line, key and value.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "compare/solver_registry.hpp"
#include "core/case.hpp"
#include "fv/fv_settings.hpp"
#include "tests/case_path.hpp"

using namespace masslab;

namespace {

using tests::write_case;

const char* kMinimal = R"(name = "t"
dim = 1
t_end = 1.0
[domain]
lo = [0.0]
hi = [1.0]
boundary = "periodic"
[initial]
profile = "sine"
[velocity]
field = "uniform"
params = { u = [1.0] }
)";

std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    // As masslab does: the common tables by the loader, each solver's table by its solver.
    std::visit([](const auto& c) { compare::validate_solver_tables(c); }, core::load_case(write_case(text), sets));
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("Every catalogue case loads and describes itself", "[unit][case]") {
  int count = 0;
  for (const auto& e : std::filesystem::directory_iterator(MASSLAB_CASES_DIR)) {
    if (e.path().extension() != ".toml") continue;
    INFO(e.path());
    const auto any = core::load_case(e.path().string());
    std::visit([&](const auto& c) {
      CHECK(c.name == e.path().stem().string());
      CHECK_FALSE(c.description.empty());
    }, any);
    ++count;
  }
  CHECK(count >= 7);
}

TEST_CASE("A command-line override (--set) replaces a key and is named as the source of its errors", "[unit][case]") {
  const auto c = std::get<core::Case<1>>(core::load_case(write_case(kMinimal), {"fv.scheme=ppm", "fv.cfl=0.25"}));
  core::CaseSource source = c.source;
  const auto fv = fv::read_fv_settings(c, source);  // [fv] is read by its own solver
  CHECK(fv.scheme == "ppm");
  CHECK(fv.cfl == 0.25);
  const std::string e = error_of(kMinimal, {"fv.cfl=-1"});
  CHECK_THAT(e, Catch::Contains("--set fv.cfl=-1") && Catch::Contains("fv.cfl = -1"));
}

TEST_CASE("Bad case input names file, line, key and value", "[unit][case]") {
  const std::string extra = std::string(kMinimal) + "[fv]\ncfl = 0.4\nschem = \"weno5z\"\n";
  CHECK_THAT(error_of(extra), Catch::Contains(".toml:15") && Catch::Contains("fv.schem") &&
                                  Catch::Contains("\"weno5z\"") && Catch::Contains("unknown key"));
  const std::string wrong_type = std::string(kMinimal) + "[fv]\ncells = \"many\"\n";
  CHECK_THAT(error_of(wrong_type), Catch::Contains("fv.cells") && Catch::Contains("many"));
  const std::string bad_param = std::string(kMinimal) + "";
  CHECK_THAT(error_of(std::string(kMinimal), {"initial.params.amplitud=2"}),
             Catch::Contains("initial.params.amplitud") && Catch::Contains("unknown parameter"));
  CHECK_THAT(error_of(std::string(kMinimal), {"velocity.params.u=[1.0, 2.0]"}), Catch::Contains("1 components"));
  CHECK_THAT(error_of("name = \"x\"\ndim = 4\nt_end = 1.0\n"), Catch::Contains("dim = 4"));
  CHECK_THAT(error_of("name = \"x\"\ndim = [1\n"), Catch::Contains("malformed TOML"));
}

TEST_CASE("An expression field's own potential must reproduce it and suit the dimension", "[unit][case]") {
  const std::string swirl = R"toml(name = "t"
dim = 2
t_end = 1.0
[domain]
lo = [0.0, 0.0]
hi = [1.0, 1.0]
boundary = "periodic"
[initial]
expr = "1"
[velocity]
expr = ["sin(_pi*x)^2*sin(2*_pi*y)*cos(_pi*t)", "-sin(_pi*y)^2*sin(2*_pi*x)*cos(_pi*t)"]
)toml";
  CHECK(error_of(swirl + "stream_function = \"sin(_pi*x)^2*sin(_pi*y)^2/_pi*cos(_pi*t)\"\n").empty());
  // Wrong sign: the field runs the other way.
  const auto wrong = error_of(swirl + "stream_function = \"-sin(_pi*x)^2*sin(_pi*y)^2/_pi*cos(_pi*t)\"\n");
  CHECK_THAT(wrong, Catch::Contains("velocity.stream_function") && Catch::Contains("does not give the velocity.expr"));
  // Right at t = 0 only: the check samples the middle and the end of the run as well.
  CHECK_THAT(error_of(swirl + "stream_function = \"sin(_pi*x)^2*sin(_pi*y)^2/_pi\"\n"),
             Catch::Contains("t = 0.5"));
  CHECK_THAT(error_of(swirl + "vector_potential = [\"0\", \"0\", \"0\"]\n"),
             Catch::Contains("velocity.vector_potential") && Catch::Contains("dim = 2 takes velocity.stream_function"));
  CHECK_THAT(error_of(swirl + "stream_function = \"x +\"\n"), Catch::Contains("malformed expression"));
  std::string catalogue = kMinimal;
  catalogue += "stream_function = \"x\"\n";
  CHECK_THAT(error_of(catalogue), Catch::Contains("goes with velocity.expr"));
}
