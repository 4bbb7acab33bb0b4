// The weak form conserves mass to round-off whatever the scheme and integrator: |drift| <= C * steps * eps on
// every periodic case (issue 2, acceptance 5), and below 1e-11 on the compressible case (acceptance 4).
#include <catch2/catch.hpp>
#include <filesystem>
#include <limits>

#include "compare/measure.hpp"
#include "fv/fv_solver.hpp"
#include "core/butcher_tableau.hpp"
#include "fv/scheme.hpp"
#include "fv/stability_limit.hpp"
#include "tests/case_path.hpp"
#include "tests/thresholds.hpp"

using namespace masslab;

namespace {

std::vector<std::string> periodic_cases() {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(MASSLAB_CASES_DIR)) {
    if (e.path().extension() != ".toml") continue;
    const auto any = core::load_case(e.path().string());
    const bool periodic = std::visit([](const auto& c) { return c.box.all_periodic(); }, any);
    const bool one_d = any.index() == 0;
    if (periodic && one_d) names.push_back(e.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

TEST_CASE("Every scheme and integrator conserves mass within 100 steps eps on every periodic case",
          "[verification][conservation]") {
  const auto cases = periodic_cases();
  REQUIRE(cases.size() >= 6);
  const double eps = std::numeric_limits<double>::epsilon();
  for (const auto& name : cases) {
    for (const auto& scheme : fv::scheme_names()) {
      for (const std::string integrator : {"euler", "ssprk2", "ssprk3", "rk4", "arkode"}) {
        INFO(name << " " << scheme << " " << integrator);
        // Short runs on 64 cells at CFL 0.2: euler with high-order schemes is linearly unstable, and
        // conservation must hold regardless, so the stability check is waived.
        auto c = tests::load(name, {"fv.cells=64", "fv.scheme=" + scheme, "fv.integrator=" + integrator,
                                    "fv.cfl=0.2", "fv.allow_unstable=true"});
        c.t_end = std::min(c.t_end, 0.5);
        const auto r = compare::run_solver("fv", c, false);
        const double bound = tests::kConservationC * static_cast<double>(std::max(r.steps, 1L)) * eps;
        CHECK(std::abs(r.mass_drift) <= bound);
        if (name == "compressible_sine_1d") CHECK(std::abs(r.mass_drift) < tests::kCompressibleMassDrift);
      }
    }
  }
}

TEST_CASE(
    "Mass drift stays below 1e-11 on the compressible case at full time for every scheme and integrator",
    "[verification][conservation][compressible]") {
  for (const auto& scheme : fv::scheme_names()) {
    for (const std::string integrator : {"euler", "ssprk2", "ssprk3", "rk4", "arkode"}) {
      INFO(scheme << " " << integrator);
      const auto c = tests::load("compressible_sine_1d",
                                 {"fv.cells=256", "fv.scheme=" + scheme, "fv.integrator=" + integrator,
                                  "fv.cfl=0.3", "fv.allow_unstable=true", "fv.check_finite=false"});
      const auto r = compare::run_solver("fv", c, false);
      CHECK(std::abs(r.mass_drift) < tests::kCompressibleMassDrift);
    }
  }
}

TEST_CASE(
    "On an open domain mass plus outflow is conserved within 100 steps eps for every scheme and integrator",
    "[verification][conservation][open]") {
  const double eps = std::numeric_limits<double>::epsilon();
  for (const auto& scheme : fv::scheme_names()) {
    for (const std::string integrator : {"euler", "ssprk2", "ssprk3", "rk4", "arkode"}) {
      INFO(scheme << " " << integrator);
      const auto c =
          tests::load("expansion_1d", {"fv.cells=64", "fv.scheme=" + scheme, "fv.integrator=" + integrator,
                                       "fv.cfl=0.2", "fv.allow_unstable=true"});
      const auto r = compare::run_solver("fv", c, false);
      CHECK(r.open_domain);
      CHECK(r.outflow > 0.1);  // a real test: a sizeable part of the mass leaves
      CHECK(std::abs(r.mass_balance) <= tests::kConservationC * static_cast<double>(r.steps) * eps);
    }
  }
}

TEST_CASE("On an open 3D domain mass plus outflow is conserved within 100 steps eps, through every side",
          "[verification][conservation][open]") {
  // expansion_3d: u = a (x - x0) > 0 everywhere, so mass leaves through the upper x, y and z sides and enters
  // through the lower ones. Both row sweeps: the one of smooth fields (every row computed) and, with a flux
  // floor, the one that chooses per face row (fv/flux_divergence.cpp).
  const double eps = std::numeric_limits<double>::epsilon();
  for (const std::string scheme : {"donor", "plm-mc", "weno5z"}) {
    for (const std::string floor : {"0", "1e-14"}) {
      INFO(scheme << " zero_below " << floor);
      const auto c = tests::load<3>("expansion_3d", {"fv.cells=[12,10,8]", "fv.scheme=" + scheme, "t_end=0.25",
                                                  "fv.zero_below=" + floor, "output.snapshots=[0.0]"});
      const auto r = compare::run_solver("fv", c, false);
      CHECK(r.open_domain);
      CHECK(std::abs(r.outflow) > 0.05 * r.mass0);  // a real test: a sizeable net flow through the sides
      CHECK(std::abs(r.mass_balance) <= tests::kConservationC * static_cast<double>(r.steps) * eps);
    }
  }
}

TEST_CASE(
    "Over 100 periods of square_1d every stable scheme and integrator keeps the mass drift below 1e-13",
    "[verification][conservation][long]") {
  // 50,000 steps: a systematic loss of one rounding per step (SSPRK3's weights summed to 1 - 2^-54) shows as
  // -3e-12, while unbiased rounding stays near 1e-15. On superbee's plateau at exactly 1 the increments below
  // half an ulp were absorbed while the tiny values next to it took theirs exactly, a bias of rounding itself
  // (+1.6e-13 with minmod and forward Euler, +1.2e-13 with superbee and SSPRK2); the compensated update keeps
  // them (measured: at most 1.5e-14 over every combination here).
  for (const auto& scheme : fv::scheme_names()) {
    for (const std::string integrator : {"euler", "ssprk2", "ssprk3", "rk4"}) {
      if (fv::max_stable_cfl(scheme, core::butcher_tableau(integrator)) < 0.4)
        continue;  // linearly unstable at CFL 0.4: ppm, weno5 and upwind5 with euler or ssprk2, fromm with euler
      INFO(scheme << " " << integrator);
      auto c = tests::load("square_1d", {"fv.cells=200", "fv.scheme=" + scheme, "fv.integrator=" + integrator,
                                         "fv.cfl=0.4", "t_end=200", "output.snapshots=[0.0]"});
      const auto r = compare::run_solver("fv", c, false);
      CHECK(r.steps == 50000);
      CHECK(std::abs(r.mass_drift) <= tests::kLongRunMassDrift);
    }
  }
}
