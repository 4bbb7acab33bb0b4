// The benchmark modes of issue 10 through the real masslab executable: the lines and summary files of
// `bench --throughput` (triad, divider), `--throughput --loaded` (rounds and ratio) and `--scaling` (table
// and fitted exponent) parse, their numbers agree with each other, the busy loop is gone afterwards, and the
// OpenMP wait policy defaults to passive unless the user chose. Formats and consistency only: no timing is
// asserted.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/case_path.hpp"
#include "tests/masslab_command.hpp"

namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const auto dir = fs::temp_directory_path() / ("masslab_bench_modes_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The number after "KEY": in a JSON text (a number, not null), or nothing.
std::optional<double> json_number(const std::string& json, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\": (-?[0-9][0-9.eE+-]*)"))) return std::nullopt;
  return std::stod(m[1].str());
}

// Sets an environment variable for one scope (nullptr: unset), and puts the old value back.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value)
      ::setenv(name, value, 1);
    else
      ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_)
      ::setenv(name_.c_str(), old_->c_str(), 1);
    else
      ::unsetenv(name_.c_str());
  }

 private:
  std::string name_;
  std::optional<std::string> old_;
};

const std::string kCase = masslab::tests::case_path("gaussian_3d");

// `bench gaussian_3d --throughput` on 16^3 cells, 3 steps, one repeat, with `sets` (" --set KEY=VALUE ..."),
// writing into dir.
masslab::tests::CommandResult bench_throughput(const fs::path& dir, const std::string& sets = "") {
  return masslab::tests::masslab_command(
      "bench " + kCase + " --throughput --set fv.cells=16" + sets + " --steps 3 --repeats 1 --out " + dir.string(),
      dir);
}

}  // namespace

TEST_CASE("bench --throughput prints the triad bandwidth and the kernel's fraction of it",
          "[stress][bench]") {
  const auto dir = scratch("triad");
  const auto r = bench_throughput(dir);
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  std::smatch m;
  REQUIRE(std::regex_search(
      r.out, m,
      std::regex("([0-9.]+) GB/s: ([0-9.]+) of the triad's ([0-9.]+) GB/s \\(a = b \\+ s c, "
                 "3 x ([0-9]+) MiB, ([0-9]+) threads?, best of ([0-9]+)\\)")));
  const double kernel = std::stod(m[1].str()), fraction = std::stod(m[2].str()),
               triad = std::stod(m[3].str());
  CHECK(triad > 0);
  CHECK(std::stod(m[4].str()) >= 64);  // arrays much larger than a cache
  CHECK(fraction == Approx(kernel / triad).margin(0.01 + 0.06 * fraction));  // printed rounded
  const std::string json = read(dir / "summary.json");
  const auto gb = json_number(json, "memory_traffic_GB_per_s_estimate");
  const auto t = json_number(json, "triad_GB_per_s");
  const auto f = json_number(json, "fraction_of_triad");
  REQUIRE(gb);
  REQUIRE(t);
  REQUIRE(f);
  CHECK(*t == Approx(triad).epsilon(0.06));
  CHECK(*f == Approx(*gb / *t).epsilon(1e-12));
}

TEST_CASE(
    "bench --throughput measures the divider for a scheme that divides, and WENO5-Z runs below its roof",
    "[stress][bench]") {
  const auto dir = scratch("divider");
  const auto r = bench_throughput(dir, " --set fv.scheme=weno5z");
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  std::smatch m;
  REQUIRE(std::regex_search(
      r.out, m,
      std::regex("divisions ([0-9.]+) per cell-stage \\(([0-9]+) a face\\), ([0-9.e+]+) a second: "
                 "([0-9.]+) of the divider's ([0-9.e+]+) \\(a = a / b in L1, ([0-9]+) "
                 "threads?, best of 5\\), a roof of ([0-9.e+]+) cell-stage updates/s")));
  const double per_cell_stage = std::stod(m[1].str()), per_face = std::stod(m[2].str());
  // Three faces a cell, and a face row recomputed at each block's lower side.
  CHECK(per_cell_stage >= 3 * per_face);
  CHECK(per_cell_stage <= 6 * per_face);
  const std::string json = read(dir / "summary.json");
  const auto d = json_number(json, "divisions_per_cell_stage");
  const auto rate = json_number(json, "division_rate_per_s");
  const auto f = json_number(json, "fraction_of_division_rate");
  const auto roof = json_number(json, "division_roof_cell_stage_updates_per_s");
  const auto updates = json_number(json, "cell_stage_updates_per_s");
  REQUIRE(d);
  REQUIRE(rate);
  REQUIRE(f);
  REQUIRE(roof);
  REQUIRE(updates);
  CHECK(*d == Approx(per_cell_stage).epsilon(0.01));
  CHECK(*rate > 0);
  CHECK(*f == Approx(*updates * *d / *rate).epsilon(1e-12));
  CHECK(*roof == Approx(*rate / *d).epsilon(1e-12));
  // No kernel divides faster than the divider alone: a fraction above 1 means the count of divisions is
  // wrong.
  CHECK(*f > 0);
  CHECK(*f <= 1.0);

  // Donor divides nowhere: no divider line, no rate.
  const auto donor = bench_throughput(dir, " --set fv.scheme=donor");
  INFO(donor.out << donor.err);
  REQUIRE(donor.code == 0);
  CHECK(donor.out.find("divider") == std::string::npos);
  const std::string donor_json = read(dir / "summary.json");
  CHECK(json_number(donor_json, "divisions_per_cell_stage") == 0.0);
  CHECK(!json_number(donor_json, "division_rate_per_s"));
}

TEST_CASE("bench --throughput --loaded prints every round and the ratio, and leaves no busy loop behind",
          "[stress][bench]") {
  const auto dir = scratch("loaded");
  const auto r =
      masslab::tests::masslab_command("bench " + kCase +
                                          " --throughput --loaded --rounds 3 --set fv.cells=16 --steps 3 "
                                          "--repeats 1 --budget-s 120 --out " +
                                          dir.string(),
                                      dir);
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  const std::regex round("round ([0-9]+): 1 thread ([0-9.e-]+) s, 2 threads ([0-9.e-]+) s, ratio ([0-9.]+)");
  std::vector<double> ratios;
  for (std::sregex_iterator it(r.out.begin(), r.out.end(), round), end; it != end; ++it) {
    const double t1 = std::stod((*it)[2].str()), t2 = std::stod((*it)[3].str()),
                 ratio = std::stod((*it)[4].str());
    CHECK(std::stoi((*it)[1].str()) == static_cast<int>(ratios.size()) + 1);
    CHECK(t1 > 0);
    CHECK(ratio == Approx(t2 / t1).epsilon(0.02).margin(0.002));
    ratios.push_back(ratio);
  }
  REQUIRE(ratios.size() == 3);
  std::smatch m;
  REQUIRE(std::regex_search(r.out, m,
                            std::regex("loaded ratio t2/t1: median ([0-9.]+), worst ([0-9.]+) of 3 rounds")));
  std::sort(ratios.begin(), ratios.end());
  CHECK(std::stod(m[1].str()) == Approx(ratios[1]).margin(1e-3));
  CHECK(std::stod(m[2].str()) == Approx(ratios[2]).margin(1e-3));
  const std::string json = read(dir / "summary.json");
  const auto worst = json_number(json, "ratio_max");
  const auto pid = json_number(json, "busy_pid");
  REQUIRE(worst);
  REQUIRE(pid);
  CHECK(*worst == Approx(ratios[2]).margin(1e-3));
  // The child was killed and reaped before masslab exited: no such process is left.
  REQUIRE(*pid > 0);
  CHECK(::kill(static_cast<pid_t>(*pid), 0) == -1);
  CHECK(errno == ESRCH);
}

TEST_CASE("bench --scaling prints a row per level and the least-squares exponent of those rows",
          "[stress][bench]") {
  for (const std::string solver : {"fv", "sph"}) {
    const auto dir = scratch("scaling_" + solver);
    const auto r = masslab::tests::masslab_command(
        "bench " + kCase + " --solver " + solver +
            " --scaling --levels 12,16,20 --steps 2 --repeats 1 --out " + dir.string(),
        dir);
    INFO(solver << "\n" << r.out << r.err);
    REQUIRE(r.code == 0);
    const std::regex row(
        "\\| ([0-9]+) \\| ([0-9.e+]+) \\| ([0-9.e+-]+) \\| ([0-9]+) \\| [0-9.e+-]+ \\| ([0-9.e+-]+) \\|");
    std::vector<double> x, y, count, step;
    for (std::sregex_iterator it(r.out.begin(), r.out.end(), row), end; it != end; ++it) {
      const int n = std::stoi((*it)[1].str());
      CHECK(std::stod((*it)[2].str()) == Approx(std::pow(n, 3)).epsilon(1e-3));
      x.push_back(std::log(std::pow(n, 3)));
      y.push_back(std::log(std::stod((*it)[3].str())));
      count.push_back(std::pow(n, 3));
      step.push_back(std::stod((*it)[3].str()));
      // The per-cell (per-particle) time of the row: its time per step over its count, in ns.
      CHECK(std::stod((*it)[5].str()) == Approx(1e9 * step.back() / count.back()).epsilon(2e-3));
    }
    REQUIRE(x.size() == 3);
    double mx = 0, my = 0, sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < x.size(); ++i) mx += x[i] / 3, my += y[i] / 3;
    for (std::size_t i = 0; i < x.size(); ++i)
      sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx);
    std::smatch m;
    REQUIRE(std::regex_search(
        r.out, m, std::regex("fitted exponent (-?[0-9.]+) \\+- ([0-9.]+) \\(t_step ~ (cells|particles)")));
    CHECK(m[3].str() == (solver == "sph" ? "particles" : "cells"));
    CHECK(std::stod(m[1].str()) == Approx(sxy / sxx).margin(2e-3));  // rows printed to 5 digits
    const std::string json = read(dir / "scaling.json");
    const auto p = json_number(json, "exponent");
    REQUIRE(p);
    CHECK(*p == Approx(std::stod(m[1].str())).margin(1e-3));
    CHECK(read(dir / "scaling.csv").rfind("N,count,step_s,steps,level_s\n", 0) == 0);
    // The cost model a + b count, least squares weighted by 1/t^2, against the same fit of the printed rows.
    double sw = 0, swx = 0, swy = 0, swxx = 0, swxy = 0;
    for (std::size_t i = 0; i < count.size(); ++i) {
      const double w = 1 / (step[i] * step[i]);
      sw += w, swx += w * count[i], swy += w * step[i], swxx += w * count[i] * count[i];
      swxy += w * count[i] * step[i];
    }
    const double b = (sw * swxy - swx * swy) / (sw * swxx - swx * swx), a = (swy - b * swx) / sw;
    std::smatch model;
    REQUIRE(
        std::regex_search(r.out, model,
                          std::regex("cost model t_step = a \\+ b (cells|particles): a = (-?[0-9.e+-]+) us a "
                                     "step, b = (-?[0-9.e+-]+) ns a (cell|particle)")));
    CHECK(1e-9 * std::stod(model[3].str()) == Approx(b).epsilon(1e-2));
    CHECK(1e-6 * std::stod(model[2].str()) == Approx(a).margin(1e-2 * step.back()));
    const auto fixed = json_number(json, "fixed_s_per_step"), per = json_number(json, "s_per_unit_and_step");
    REQUIRE(fixed);
    REQUIRE(per);
    CHECK(*per == Approx(1e-9 * std::stod(model[3].str())).epsilon(1e-3));
    CHECK(*fixed == Approx(1e-6 * std::stod(model[2].str())).margin(1e-9 + 1e-3 * std::abs(*fixed)));
  }
}

TEST_CASE("bench modes refuse what they cannot measure with one line naming the option", "[stress][bench]") {
  const auto dir = scratch("refusals");
  const auto loaded =
      masslab::tests::masslab_command("bench " + kCase + " --loaded --out " + dir.string(), dir);
  CHECK(loaded.code == 2);
  CHECK(loaded.err == "masslab: error: command line: --loaded = (missing): needs --throughput\n");
  const auto one =
      masslab::tests::masslab_command("bench " + kCase + " --scaling --levels 16 --out " + dir.string(), dir);
  CHECK(one.code == 2);
  CHECK(one.err == "masslab: error: command line: --levels = 16: --scaling needs two levels or more\n");
  const auto rounds = masslab::tests::masslab_command(
      "bench " + kCase + " --throughput --loaded --rounds 0 --out " + dir.string(), dir);
  CHECK(rounds.code == 2);
  CHECK(rounds.err == "masslab: error: command line: --rounds = 0: must be in 1..1000\n");
}

TEST_CASE("OpenMP waits passively unless the user set OMP_WAIT_POLICY or GOMP_SPINCOUNT", "[stress][bench]") {
  const auto dir = scratch("policy");
  const ScopedEnv display("OMP_DISPLAY_ENV", "verbose");
  const std::string args = "cases --dir " + std::string(MASSLAB_CASES_DIR);
  {
    const ScopedEnv policy("OMP_WAIT_POLICY", nullptr), spin("GOMP_SPINCOUNT", nullptr);
    const auto r = masslab::tests::masslab_command(args, dir);
    REQUIRE(r.code == 0);
    if (r.err.find("OPENMP DISPLAY ENVIRONMENT") == std::string::npos) {
      WARN("the OpenMP runtime is not libgomp: its settings cannot be read");
      return;
    }
    // libgomp shows its settings once per start: one start, passive from the beginning (the constructor of
    // libmasslab_openmp_policy.so ran before libgomp's), not a spinning start (300000) executed again.
    const auto begin = r.err.find("OPENMP DISPLAY ENVIRONMENT BEGIN");
    CHECK(r.err.find("OPENMP DISPLAY ENVIRONMENT BEGIN", begin + 1) == std::string::npos);
    CHECK(r.err.find("GOMP_SPINCOUNT = '0'") != std::string::npos);
    CHECK(r.err.find("GOMP_SPINCOUNT = '300000'") == std::string::npos);
  }
  {
    const ScopedEnv policy("OMP_WAIT_POLICY", "active"), spin("GOMP_SPINCOUNT", nullptr);
    const auto r = masslab::tests::masslab_command(args, dir);
    REQUIRE(r.code == 0);
    CHECK(r.err.find("OMP_WAIT_POLICY = 'ACTIVE'") != std::string::npos);
    CHECK(r.err.find("GOMP_SPINCOUNT = '0'") == std::string::npos);
  }
  {
    const ScopedEnv policy("OMP_WAIT_POLICY", nullptr), spin("GOMP_SPINCOUNT", "1234");
    const auto r = masslab::tests::masslab_command(args, dir);
    REQUIRE(r.code == 0);
    CHECK(r.err.find("GOMP_SPINCOUNT = '1234'") != std::string::npos);
    CHECK(r.err.find("GOMP_SPINCOUNT = '0'") == std::string::npos);
  }
}
