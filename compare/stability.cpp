// masslab stability: von Neumann limits |R(nu lambda(theta))| <= 1 and TVD bounds c_SSP / (1 + phi_max/2) of
// the schemes (fv/stability_limit.hpp, Harten 1983, Gottlieb, Shu & Tadmor 2001), measured with the FV
// solver's own Runge-Kutta step on a periodic grid: L2 growth by power iteration, new extrema on a square
// wave and random data.
#include "compare/stability.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

#include "compare/gnuplot.hpp"
#include "compare/json_writer.hpp"
#include "compare/output.hpp"
#include "core/butcher_tableau.hpp"
#include "core/errors.hpp"
#include "fv/flux_divergence.hpp"
#include "fv/fused_runge_kutta.hpp"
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

std::string limit_text(const MeasuredLimit& m) {
  if (!m.limit) return "unstable";
  return fmt::format("{}{:.4f}", m.above_range ? ">=" : "", *m.limit);
}

std::string number_text(double v) {
  return std::isinf(v) ? std::string("inf") : fmt::format("{:.4f}", v);
}

// A distinct linear counterpart and the schemes that share it, named for the picture's key: the names joined,
// or "plm-* (Fromm)" for several PLM limiters (all share Fromm's stencil).
struct LinearFamily {
  fv::LinearFaceStencil stencil;
  std::vector<std::string> schemes;
  std::string label() const {
    const bool plm = std::all_of(schemes.begin(), schemes.end(),
                                 [](const std::string& n) { return n.rfind("plm-", 0) == 0; });
    return plm && schemes.size() > 1 ? std::string("plm-* (Fromm)")
                                     : fmt::format("{}", fmt::join(schemes, ", "));
  }
};

std::vector<LinearFamily> linear_families(const std::vector<std::string>& schemes) {
  std::vector<LinearFamily> out;
  for (const auto& s : schemes) {
    const auto st = fv::linear_counterpart(s);
    auto same = [&](const LinearFamily& f) {
      return f.stencil.first == st.first && f.stencil.weights == st.weights;
    };
    auto it = std::find_if(out.begin(), out.end(), same);
    if (it == out.end())
      out.push_back({st, {s}});
    else
      it->schemes.push_back(s);
  }
  return out;
}

// Marching squares of f(z) = |R(z)| - 1 on a grid of the rectangle [x0, x1] x [y0, y1]: the segments of the
// zero contour, as gnuplot blocks of two points separated by blank lines.
std::string region_boundary(const core::ButcherTableau& t, double x0, double x1, double y0, double y1) {
  constexpr int nx = 360, ny = 400;
  std::vector<double> f((nx + 1) * (ny + 1));
  auto at = [&](int i, int j) -> double& { return f[j * (nx + 1) + i]; };
  const double hx = (x1 - x0) / nx, hy = (y1 - y0) / ny;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i)
      at(i, j) = std::abs(core::stability_function(t, {x0 + i * hx, y0 + j * hy})) - 1;
  std::string out;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const std::array<std::array<int, 2>, 4> corner = {{{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j + 1}}};
      std::vector<std::complex<double>> cross;
      for (int e = 0; e < 4; ++e) {
        const auto [ia, ja] = corner[e];
        const auto [ib, jb] = corner[(e + 1) % 4];
        const double fa = at(ia, ja), fb = at(ib, jb);
        if ((fa < 0) == (fb < 0)) continue;
        const double s = fa / (fa - fb);
        cross.emplace_back(x0 + (ia + s * (ib - ia)) * hx, y0 + (ja + s * (jb - ja)) * hy);
      }
      for (std::size_t k = 0; k + 1 < cross.size(); k += 2)
        out += fmt::format("{:.6g} {:.6g}\n{:.6g} {:.6g}\n\n", cross[k].real(), cross[k].imag(),
                           cross[k + 1].real(), cross[k + 1].imag());
    }
  return out;
}

}  // namespace

double l2_growth_per_step(const std::string& scheme, const std::string& integrator, double nu, long steps,
                          int cells, InitialData data) {
  std::vector<double> q = initial_data(data, cells);
  const long last_quarter = steps - std::max(1L, steps / 4);
  double previous = l2_norm(q), worst = -1;
  const bool finite =
      run_steps(scheme, integrator, nu, steps, cells, q, [&](long n, std::vector<double>& v, bool& reload) {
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
  StabilityStudy study{case_name, options, {}, {}};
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
  return study;
}

std::string stability_markdown(const StabilityStudy& s) {
  const auto& o = s.options;
  std::string md = fmt::format("# {}: CFL stability limits\n\n", s.case_name);
  md += fmt::format(
      "Finite volumes, u = 1 on a periodic grid of {} cells, {} steps per CFL number, scan {}:{}:{} then "
      "bisection to {:g}%. Linear limit: von Neumann limit of the scheme's linear counterpart. Measured: "
      "largest "
      "CFL number whose L2 norm does not grow (growth per step over the last quarter <= {:g}) on zero-mean "
      "random "
      "data, and on smooth data exp(sin 2 pi x). TVD bound: c_SSP / (1 + phi_max / 2) (Harten 1983; "
      "Gottlieb, Shu "
      "& Tadmor 2001); no new extrema: largest CFL number with max and min of a square wave and of random "
      "data "
      "kept within {:g} of the initial ones; first new: the smallest CFL number seen to make one. The L2 "
      "columns "
      "compare with the linear limit only for linear schemes (donor, plm-fromm, upwind5); the limiters, PPM "
      "and WENO "
      "are nonlinear: a compressive limiter (superbee) raises the L2 norm of random data at small CFL "
      "numbers while "
      "staying TVD, and limiting can keep a scheme bounded where its linear counterpart grows.\n\n",
      o.cells, o.steps, o.cfl_lo, o.cfl_hi, o.cfl_step, 100 * kBisectionTolerance, kGrowthTolerance,
      kExtremumTolerance);
  md +=
      "| scheme | integrator | linear limit | measured (random) | rel. diff | measured (smooth) | TVD bound "
      "| "
      "no new extrema | first new |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : s.fv) {
    std::string rel = "-";
    if (r.l2_random.limit && r.linear_limit > 0 && std::isfinite(r.linear_limit) && !r.l2_random.above_range)
      rel = fmt::format("{:+.2f}%", 100 * (*r.l2_random.limit / r.linear_limit - 1));
    std::string ext = "-", first = "-";
    if (r.no_new_extrema) {
      ext = limit_text(*r.no_new_extrema);
      if (r.no_new_extrema->first_failure) first = fmt::format("{:.4f}", *r.no_new_extrema->first_failure);
    }
    const bool measured = o.experiments;
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", r.scheme, r.integrator,
                      number_text(r.linear_limit), measured ? limit_text(r.l2_random) : "-", rel,
                      measured ? limit_text(r.l2_smooth) : "-",
                      r.tvd_bound > 0 ? number_text(r.tvd_bound) : "-", ext, first);
  }
  md +=
      "\nStrong form (advective and conservative are one operator at constant u): linear limits\n\n"
      "| difference | integrator | linear limit |\n|---|---|---|\n";
  for (const auto& r : s.strong)
    md += fmt::format("| {} | {} | {} |\n", r.difference, r.integrator, number_text(r.linear_limit));
  return md;
}

std::string stability_json(const StabilityStudy& s) {
  auto limit = [](JsonWriter& w, const std::string& key, const MeasuredLimit& m) {
    w.key(key).begin_object().field("limit", m.limit).field("first_failure", m.first_failure);
    w.field("above_range", m.above_range).end_object();
  };
  JsonWriter w;
  w.begin_object().field("case", s.case_name);
  w.key("options").begin_object().field("cfl_lo", s.options.cfl_lo).field("cfl_hi", s.options.cfl_hi);
  w.field("cfl_step", s.options.cfl_step).field("steps", s.options.steps).field("cells", s.options.cells);
  w.field("growth_tolerance", kGrowthTolerance).field("extremum_tolerance", kExtremumTolerance).end_object();
  w.key("fv").begin_array();
  for (const auto& r : s.fv) {
    w.begin_object().field("scheme", r.scheme).field("integrator", r.integrator);
    w.field("linear_limit", r.linear_limit).field("tvd_bound", r.tvd_bound);
    if (s.options.experiments) {
      limit(w, "measured_random", r.l2_random);
      limit(w, "measured_smooth", r.l2_smooth);
      if (r.no_new_extrema) limit(w, "no_new_extrema", *r.no_new_extrema);
    }
    w.end_object();
  }
  w.end_array().key("strong").begin_array();
  for (const auto& r : s.strong)
    w.begin_object()
        .field("difference", r.difference)
        .field("integrator", r.integrator)
        .field("linear_limit", r.linear_limit)
        .end_object();
  w.end_array().end_object();
  return w.str() + "\n";
}

std::string stability_gnuplot(const StabilityStudy& s, const std::filesystem::path& dir) {
  const auto families = linear_families(s.options.schemes);
  const int panels = static_cast<int>(s.options.integrators.size());
  const int columns = panels > 1 ? 2 : 1, rows = (panels + columns - 1) / columns;
  std::string script = fmt::format(
      "set terminal pngcairo size {},{} noenhanced font ',9'\nset output {}\nset multiplot layout {},{} "
      "title {}\n"
      "set size ratio -1\nset grid\nset xlabel 'Re z'\nset ylabel 'Im z'\nset key below vertical\n"
      "set xrange [-3.5:1]\nset yrange [-3.2:3.2]\n",
      560 * columns, 600 * rows, gnuplot_quote(gnuplot_temporary("stability")), rows, columns,
      gnuplot_quote(s.case_name + ": |R(z)| <= 1 and the scaled spectra nu* lambda(theta)"));
  for (const auto& name : s.options.integrators) {
    const auto& t = core::butcher_tableau(name);
    std::string data = region_boundary(t, -3.6, 1.1, -3.3, 3.3);  // index 0; segments end in a blank line
    std::string plot = fmt::format("plot {} index 0 with lines lw 2 lc rgb 'black' title '|R| = 1'",
                                   gnuplot_quote(fmt::format("stability_{}.dat", name)));
    int index = 1;
    for (const auto& f : families) {
      const double nu = fv::linear_cfl_limit(f.stencil, t);
      if (!(nu > 0 && std::isfinite(nu))) continue;
      data += "\n";  // two blank lines: the next index
      for (int k = 0; k <= 512; ++k) {
        const auto z = nu * fv::semi_discrete_symbol(f.stencil, 2 * std::numbers::pi * k / 512);
        data += fmt::format("{:.6g} {:.6g}\n", z.real(), z.imag());
      }
      data += "\n";
      plot += fmt::format(", '' index {} with lines lw 1.5 title {}", index++,
                          gnuplot_quote(fmt::format("{} (nu* {:.3f})", f.label(), nu)));
    }
    write_file_atomic(dir / fmt::format("stability_{}.dat", name), data);
    script += fmt::format("set title {}\n{}\n", gnuplot_quote(name), plot);
  }
  return script + "unset multiplot\n";
}

}  // namespace masslab::compare
