// The report of masslab stability: the table (Markdown), the JSON record, and the picture of the stability
// regions |R(z)| <= 1 (marching squares of |R| - 1 on a grid of the complex plane) with the scaled spectra
// nu* lambda(theta) of the schemes' linear counterparts (Hairer & Wanner 1996, ch. IV.2).
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <numbers>

#include "compare/gnuplot.hpp"
#include "compare/json_writer.hpp"
#include "compare/output.hpp"
#include "compare/stability.hpp"
#include "core/butcher_tableau.hpp"
#include "fv/stability_limit.hpp"

namespace masslab::compare {
namespace {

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
  md +=
      "\nOne-step scheme (the time step inside the flux, no Runge-Kutta integrator; not in the FV menu)\n\n"
      "| scheme | linear limit | measured, random data | measured, smooth data |\n|---|---|---|---|\n";
  for (const auto& r : s.one_step)
    md += fmt::format("| {} | {} | {} | {} |\n", r.scheme, number_text(r.linear_limit),
                      s.options.experiments ? limit_text(r.l2_random) : "-",
                      s.options.experiments ? limit_text(r.l2_smooth) : "-");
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
  w.end_array().key("one_step").begin_array();
  for (const auto& r : s.one_step) {
    w.begin_object().field("scheme", r.scheme).field("linear_limit", r.linear_limit);
    if (s.options.experiments) {
      limit(w, "measured_random", r.l2_random);
      limit(w, "measured_smooth", r.l2_smooth);
    }
    w.end_object();
  }
  w.end_array().end_object();
  return w.str() + "\n";
}

std::string stability_gnuplot(const StabilityStudy& s, const std::filesystem::path& dir) {
  const auto families = linear_families(s.options.schemes);
  const int panels = static_cast<int>(s.options.integrators.size());
  const int columns = panels > 1 ? 2 : 1, rows = (panels + columns - 1) / columns;
  std::string script = picture_terminal(PictureFormat::kPng, 560 * columns, 600 * rows, ",9") + fmt::format(
      "set output {}\nset multiplot layout {},{} "
      "title {}\n"
      "set size ratio -1\nset grid\nset xlabel 'Re z'\nset ylabel 'Im z'\nset key below vertical\n"
      "set xrange [-3.5:1]\nset yrange [-3.2:3.2]\n",
      gnuplot_quote(gnuplot_temporary("stability", PictureFormat::kPng)), rows, columns,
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
