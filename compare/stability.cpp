// masslab stability: von Neumann limits |R(nu lambda(theta))| <= 1 and TVD bounds c_SSP / (1 + phi_max/2) of
// the schemes (fv/stability_limit.hpp, Harten 1983, Gottlieb, Shu & Tadmor 2001), measured with the FV
// solver's own Runge-Kutta step on a periodic grid: L2 growth by power iteration, new extrema on a square
// wave and random data.
#include "compare/stability.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>

#include "core/butcher_tableau.hpp"
#include "core/errors.hpp"
#include "fv/flux_divergence.hpp"
#include "fv/fused_runge_kutta.hpp"
#include "fv/lax_wendroff.hpp"
#include "fv/scheme.hpp"
#include "fv/stability_limit.hpp"
#include "fv/strong_difference.hpp"
#include "fv/strong_stability.hpp"

namespace masslab::compare {
namespace {

constexpr double kRescaleAbove = 1e100;  // the L2 experiment rescales the field beyond this norm

std::vector<std::string> default_integrators() {
  return {"euler", "ssprk2", "ssprk3", "rk4"};
}

// The periodic unit interval with u = 1 everywhere.
struct PeriodicLine {
  core::Grid<1> grid;
  core::Box<1> box;
  core::VelocityField<1> velocity;
  explicit PeriodicLine(int cells) : grid(core::Vec<1>(0.0), core::Vec<1>(1.0), {cells}) {
    box.lo = core::Vec<1>(0.0);
    box.hi = core::Vec<1>(1.0);
    box.boundary[0] = {core::Boundary::kPeriodic, core::Boundary::kPeriodic};
    velocity.u = [](const core::Vec<1>&, double) { return core::Vec<1>(1.0); };
    velocity.div = [](const core::Vec<1>&, double) { return 0.0; };
    velocity.uniform = true;
  }
};

std::vector<double> initial_data(InitialData kind, int cells) {
  std::vector<double> q(cells);
  std::mt19937_64 random(20261216);  // fixed seed: the same data on every run
  auto uniform = [&random] { return static_cast<double>(random() >> 11) * 0x1p-53; };
  for (int i = 0; i < cells; ++i) {
    const double x = (i + 0.5) / cells;
    switch (kind) {
      case InitialData::kRandom:
        q[i] = 2 * uniform() - 1;
        break;
      case InitialData::kSmooth:
        q[i] = std::exp(std::sin(2 * std::numbers::pi * x));
        break;
      case InitialData::kSquare:
        q[i] = (x > 0.25 && x < 0.75) ? 1.0 : 0.0;
        break;
      case InitialData::kRandomPositive:
        q[i] = uniform();
        break;
    }
  }
  if (kind == InitialData::kRandom || kind == InitialData::kSmooth) {
    double mean = 0;
    for (double v : q) mean += v / cells;
    for (double& v : q) v -= mean;
  }
  return q;
}

double l2_norm(const std::vector<double>& q) {
  double s = 0;
  for (double v : q) s += v * v;
  return std::sqrt(s);
}

// Runs `steps` steps at CFL number nu, handing the cells to `after_step(n, q)` after each; stops early when
// it returns false. Returns false when a value became non-finite.
bool run_steps(const std::string& scheme, const std::string& integrator, double nu, long steps, int cells,
               std::vector<double>& q,
               const std::function<bool(long, std::vector<double>&, bool&)>& after_step) {
  const PeriodicLine line(cells);
  fv::FluxDivergence<1> rhs(line.grid, line.box, line.velocity, fv::scheme_info(scheme), {});
  fv::FusedRungeKutta<1> rk(core::butcher_tableau(integrator), rhs);
  const double dt = nu / cells;
  rk.load(q, 0.0);
  for (long n = 1; n <= steps; ++n) {
    rk.step((n - 1) * dt, dt);
    if (!rk.finite()) return false;
    rk.store(q);
    bool reload = false;
    if (!after_step(n, q, reload)) break;
    if (reload) rk.load(q, 0.0);
  }
  return true;
}

bool stable_l2(const std::string& scheme, const std::string& integrator, double nu, long steps, int cells,
               InitialData data) {
  return l2_growth_per_step(scheme, integrator, nu, steps, cells, data) <= kGrowthTolerance;
}

// The scan a:b:step of `passes`, then bisection of the first failing bracket to kBisectionTolerance.
MeasuredLimit scan_limit(const StabilityOptions& o, const std::function<bool(double)>& passes) {
  MeasuredLimit m;
  const long points = static_cast<long>(std::floor((o.cfl_hi - o.cfl_lo) / o.cfl_step + 1e-9)) + 1;
  double good = 0;
  for (long k = 0; k < points; ++k) {
    const double nu = o.cfl_lo + k * o.cfl_step;
    if (passes(nu)) {
      good = nu;
      continue;
    }
    m.first_failure = nu;
    break;
  }
  if (!m.first_failure) {
    m.limit = good;
    m.above_range = true;
    return m;
  }
  if (good == 0) return m;  // fails at the first CFL number scanned
  double bad = *m.first_failure;
  while (bad - good > kBisectionTolerance * good) {
    const double mid = 0.5 * (good + bad);
    (passes(mid) ? good : bad) = mid;
  }
  m.limit = good;
  m.first_failure = bad;
  return m;
}

void check_options(const StabilityOptions& o) {
  auto fail = [](const std::string& key, const std::string& value, const std::string& why) {
    throw core::InputError("command line", key, value, why);
  };
  const std::string cfl = fmt::format("{}:{}:{}", o.cfl_lo, o.cfl_hi, o.cfl_step);
  if (!(std::isfinite(o.cfl_lo) && std::isfinite(o.cfl_hi) && std::isfinite(o.cfl_step) && o.cfl_lo > 0 &&
        o.cfl_hi >= o.cfl_lo && o.cfl_step > 0 && o.cfl_hi <= 100))
    fail("--cfl", cfl, "must be a:b:step with 0 < a <= b <= 100 and step > 0");
  if ((o.cfl_hi - o.cfl_lo) / o.cfl_step > 10000) fail("--cfl", cfl, "more than 10000 CFL numbers to scan");
  if (o.steps < 8 || o.steps > 1000000) fail("--steps", std::to_string(o.steps), "must be in 8..1000000");
  if (o.cells < 16 || o.cells > 65536) fail("--cells", std::to_string(o.cells), "must be in 16..65536");
  const auto known = fv::scheme_names();
  for (const auto& s : o.schemes)
    if (std::find(known.begin(), known.end(), s) == known.end())
      fail("--schemes", s, fmt::format("unknown scheme (known: {})", fmt::join(known, ", ")));
  for (const auto& i : o.integrators) {
    const auto names = core::butcher_tableau_names();
    if (std::find(names.begin(), names.end(), i) == names.end())
      fail("--integrators", i, fmt::format("unknown integrator (known: {})", fmt::join(names, ", ")));
  }
}

}  // namespace

namespace {

// The largest growth per step of the L2 norm over the last quarter of the steps that `run` takes from q
// (run(q, after_step) as run_steps, returning false when a value became non-finite).
template <class Run>
double l2_growth(std::vector<double> q, long steps, Run&& run) {
  const long last_quarter = steps - std::max(1L, steps / 4);
  double previous = l2_norm(q), worst = -1;
  const bool finite = run(q, [&](long n, std::vector<double>& v, bool& reload) {
        double norm = l2_norm(v);
        if (n > last_quarter) worst = std::max(worst, norm / previous - 1);
        if (norm > kRescaleAbove) {  // homogeneous of degree 1 (linear, or a limiter): rescaling is harmless
          for (double& x : v) x /= norm;
          norm = 1;
          reload = true;
        }
        previous = norm;
        return true;
      });
  return finite ? worst : std::numeric_limits<double>::infinity();
}

}  // namespace

double l2_growth_per_step(const std::string& scheme, const std::string& integrator, double nu, long steps,
                          int cells, InitialData data) {
  return l2_growth(initial_data(data, cells), steps, [&](std::vector<double>& q, const auto& after_step) {
    return run_steps(scheme, integrator, nu, steps, cells, q, after_step);
  });
}

double lax_wendroff_l2_growth_per_step(double nu, long steps, int cells, InitialData data) {
  return l2_growth(initial_data(data, cells), steps, [&](std::vector<double>& q, const auto& after_step) {
    std::vector<double> flux;
    for (long n = 1; n <= steps; ++n) {
      fv::lax_wendroff_step(q, nu, flux);
      for (double v : q)
        if (!std::isfinite(v)) return false;
      bool reload = false;  // the state is q itself
      if (!after_step(n, q, reload)) break;
    }
    return true;
  });
}

bool makes_new_extrema(const std::string& scheme, const std::string& integrator, double nu, long steps,
                       int cells, InitialData data) {
  std::vector<double> q = initial_data(data, cells);
  const double hi = *std::max_element(q.begin(), q.end()) + kExtremumTolerance;
  const double lo = *std::min_element(q.begin(), q.end()) - kExtremumTolerance;
  bool found = false;
  const bool finite =
      run_steps(scheme, integrator, nu, steps, cells, q, [&](long, std::vector<double>& v, bool&) {
        for (double x : v)
          if (!(x <= hi && x >= lo)) found = true;
        return !found;
      });
  return found || !finite;
}

StabilityStudy stability_study(const std::string& case_name, const StabilityOptions& options) {
  check_options(options);
  StabilityStudy study{case_name, options, {}, {}, {}};
  auto& o = study.options;
  if (o.schemes.empty()) o.schemes = fv::scheme_names();
  if (o.integrators.empty()) o.integrators = default_integrators();
  for (const auto& s : o.schemes)
    for (const auto& i : o.integrators) {
      const auto& t = core::butcher_tableau(i);
      FvStabilityRow r{s, i, fv::scheme_linear_cfl_limit(s, t), fv::tvd_cfl_limit(s, t), {}, {}, {}};
      if (o.experiments) {
        r.l2_random = scan_limit(
            o, [&](double nu) { return stable_l2(s, i, nu, o.steps, o.cells, InitialData::kRandom); });
        r.l2_smooth = scan_limit(
            o, [&](double nu) { return stable_l2(s, i, nu, o.steps, o.cells, InitialData::kSmooth); });
        if (r.tvd_bound > 0 || fv::tvd_cfl_limit(s, core::butcher_tableau("euler")) > 0)
          r.no_new_extrema = scan_limit(o, [&](double nu) {
            return !makes_new_extrema(s, i, nu, o.steps, o.cells, InitialData::kSquare) &&
                   !makes_new_extrema(s, i, nu, o.steps, o.cells, InitialData::kRandomPositive);
          });
      }
      study.fv.push_back(std::move(r));
    }
  for (const auto& d : fv::strong_difference_names())
    for (const auto& i : o.integrators)
      study.strong.push_back({d, i, fv::strong_cfl_limit("advective", d, core::butcher_tableau(i))});
  OneStepStabilityRow lw{"lax-wendroff", fv::lax_wendroff_cfl_limit(), {}, {}};
  if (o.experiments) {
    auto stable = [&](double nu, InitialData data) {
      return lax_wendroff_l2_growth_per_step(nu, o.steps, o.cells, data) <= kGrowthTolerance;
    };
    lw.l2_random = scan_limit(o, [&](double nu) { return stable(nu, InitialData::kRandom); });
    lw.l2_smooth = scan_limit(o, [&](double nu) { return stable(nu, InitialData::kSmooth); });
  }
  study.one_step.push_back(std::move(lw));
  return study;
}

}  // namespace masslab::compare
