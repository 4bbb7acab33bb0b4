// The scaling sweep of `masslab bench --scaling`: time per step at each level, and the fitted exponent.
#include "compare/bench_scaling.hpp"

#include <fmt/format.h>
#include <gsl/gsl_fit.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "compare/json_writer.hpp"
#include "compare/output.hpp"
#include "core/errors.hpp"

namespace masslab::compare {

std::string resolution_key(const SolverEntry& e) {
  const std::string& scheme = e.scheme_key();  // "fv.scheme": the solver's table comes first
  const std::string table = scheme.substr(0, scheme.find('.'));
  return table + (e.name() == "sph" ? ".particles" : ".cells");
}

std::optional<std::pair<double, double>> log_log_slope(const std::vector<double>& x,
                                                       const std::vector<double>& y) {
  if (x.size() < 2 || x.size() != y.size()) return std::nullopt;
  std::vector<double> lx, ly;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > 0 && y[i] > 0 && std::isfinite(x[i]) && std::isfinite(y[i]))) return std::nullopt;
    lx.push_back(std::log(x[i]));
    ly.push_back(std::log(y[i]));
  }
  double c0 = 0, c1 = 0, cov00 = 0, cov01 = 0, cov11 = 0, sumsq = 0;
  gsl_fit_linear(lx.data(), 1, ly.data(), 1, lx.size(), &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
  return std::pair{c1, std::sqrt(cov11)};
}

std::optional<std::pair<double, double>> relative_linear_fit(const std::vector<double>& x,
                                                             const std::vector<double>& y) {
  if (x.size() < 2 || x.size() != y.size()) return std::nullopt;
  std::vector<double> w;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(y[i] > 0 && std::isfinite(x[i]) && std::isfinite(y[i]))) return std::nullopt;
    w.push_back(1.0 / (y[i] * y[i]));
  }
  double c0 = 0, c1 = 0, cov00 = 0, cov01 = 0, cov11 = 0, chisq = 0;
  gsl_fit_wlinear(x.data(), 1, w.data(), 1, y.data(), 1, x.size(), &c0, &c1, &cov00, &cov01, &cov11, &chisq);
  return std::pair{c0, c1};
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

struct Done {};     // thrown from the step hook once the timed steps are taken
struct Stopped {};  // thrown from the step hook on Ctrl-C

}  // namespace

template <int D>
ScalingStudy scaling_study(const SolverEntry& e,
                           const std::function<core::Case<D>(const std::vector<std::string>&)>& load,
                           const ScalingOptions& o) {
  if (o.levels.size() < 2)
    throw core::InputError("command line", "--levels", fmt::format("{}", fmt::join(o.levels, ",")),
                           "--scaling needs two levels or more");
  ScalingStudy s;
  s.solver = e.name();
  s.unit = e.name() == "sph" ? "particles" : "cells";
  s.threads = omp_get_max_threads();
  s.dim = D;
  s.budget_s = o.budget_s;
  // Every level's case first, checked by the solver: a level whose memory does not fit (core::check_memory)
  // is refused before the first one runs.
  const std::string key = resolution_key(e);
  std::vector<core::Case<D>> cases;
  for (int n : o.levels) {
    cases.push_back(load({fmt::format("{}={}", key, n)}));
    e.validate(cases.back());
  }
  s.case_name = cases.front().name;
  const long wanted =
      1 + o.steps * o.repeats;  // one warm-up step (first touch of the arrays), then the windows
  for (std::size_t i = 0; i < cases.size() && !s.interrupted; ++i) {
    const int n = o.levels[i];
    const double count = std::pow(static_cast<double>(n), D);
    if (!s.levels.empty()) {
      const double predicted = s.levels.back().level_s * count / s.levels.back().count;
      if (predicted > o.budget_s) {
        s.stopped_by_budget =
            fmt::format("before N = {} (predicted {:.3g} s, over --budget-s {:g})", n, predicted, o.budget_s);
        break;
      }
    }
    const auto start = Clock::now();
    std::vector<Clock::time_point> ends;  // the end of every step
    ends.reserve(static_cast<std::size_t>(wanted));
    core::SolverOptions so;
    so.on_step = [&](double) {
      ends.push_back(Clock::now());
      if (o.stop && o.stop()) throw Stopped{};
      if (static_cast<long>(ends.size()) >= wanted) throw Done{};
    };
    // A solver that takes several steps in one pass (SPH particles under summation density) ends one after the
    // warm-up step and one after every window, as a run takes its steps between outputs: each window is one
    // pass, and its ends are the times of the pass's ends.
    so.wants_state = [&](double, long steps) { return (steps - 1) % o.steps == 0; };
    const auto solver = e.make(cases[i], so);
    if (s.settings.empty()) s.settings = solver->settings();
    try {
      solver->advance_to(cases[i].t_end);
    } catch (const Done&) {
    } catch (const Stopped&) {
      s.interrupted = true;
    }
    ScalingLevel l;
    l.N = n;
    l.count = count;
    l.level_s = seconds(start, Clock::now());
    const long timed = static_cast<long>(ends.size()) - 1;
    if (timed < 1) {
      if (s.interrupted) break;
      cases[i].source.fail(
          "t_end",
          fmt::format("N = {} reaches t_end in {} step: --scaling times two or more", n, ends.size()));
    }
    l.steps = std::min(o.steps, timed);
    l.step_s = std::numeric_limits<double>::infinity();
    for (long w = 0; (w + 1) * l.steps <= timed; ++w)
      l.step_s = std::min(l.step_s, seconds(ends[w * l.steps], ends[(w + 1) * l.steps]) / l.steps);
    s.levels.push_back(l);
    if (o.progress)
      o.progress(
          fmt::format("{} N={}: {:.4g} s per step ({:.4g} s the level)", s.solver, n, l.step_s, l.level_s));
    if (l.level_s > o.budget_s && i + 1 < cases.size()) {
      s.stopped_by_budget =
          fmt::format("after N = {} ({:.3g} s, over --budget-s {:g})", n, l.level_s, o.budget_s);
      break;
    }
  }
  std::vector<double> x, y;
  for (const auto& l : s.levels) x.push_back(l.count), y.push_back(l.step_s);
  if (const auto fit = log_log_slope(x, y)) {
    s.exponent = fit->first;
    if (x.size() >= 3) s.exponent_stderr = fit->second;
  }
  if (const auto model = relative_linear_fit(x, y)) {
    s.fixed_s = model->first;
    s.per_unit_s = model->second;
  }
  return s;
}

template <int D>
ScalingStudy scaling_study(const SolverEntry& e, const std::string& case_file,
                           const std::vector<std::string>& sets, double max_steps, const ScalingOptions& o) {
  return scaling_study<D>(
      e,
      [&](const std::vector<std::string>& extra) {
        std::vector<std::string> all = sets;
        all.insert(all.end(), extra.begin(), extra.end());
        return std::get<core::Case<D>>(core::load_case(case_file, all, max_steps));
      },
      o);
}

void write_scaling_outputs(const ScalingStudy& s, const std::filesystem::path& dir) {
  write_file_atomic(dir / "scaling.json", scaling_json(s));
  write_file_atomic(dir / "scaling.csv", scaling_csv(s));
}

std::string scaling_text(const ScalingStudy& s) {
  std::string out =
      fmt::format("Scaling of {} on {} ({}, {} thread{}): wall time per step against {}\n", s.solver,
                  s.case_name, s.settings, s.threads, s.threads == 1 ? "" : "s", s.unit);
  const std::string one = s.unit == "particles" ? "particle" : "cell";
  out += fmt::format(
      "| N | {} | s per step | steps timed | s the level | ns per {} and step |\n"
      "| ---: | ---: | ---: | ---: | ---: | ---: |\n",
      s.unit, one);
  for (const auto& l : s.levels)
    out += fmt::format("| {} | {:.4g} | {:.4e} | {} | {:.3g} | {:.4g} |\n", l.N, l.count, l.step_s, l.steps,
                       l.level_s, 1e9 * l.step_s / l.count);
  if (s.exponent)
    out += fmt::format(
        "fitted exponent {:.3f}{} (t_step ~ {}^p, log-log least squares over {} levels; target "
        "1.00 +- 0.05)\n",
        *s.exponent, s.exponent_stderr ? fmt::format(" +- {:.3f}", *s.exponent_stderr) : "", s.unit,
        s.levels.size());
  else
    out += "fitted exponent: needs two levels timed\n";
  if (s.fixed_s && s.per_unit_s)
    out += fmt::format(
        "cost model t_step = a + b {0}: a = {1:.4g} us a step, b = {2:.4g} ns a {3} (least squares weighted by "
        "1/t_step^2)\n",
        s.unit, 1e6 * *s.fixed_s, 1e9 * *s.per_unit_s, one);
  if (!s.stopped_by_budget.empty()) out += "stopped by the budget " + s.stopped_by_budget + "\n";
  if (s.interrupted) out += "interrupted: the levels above were measured\n";
  return out;
}

std::string scaling_json(const ScalingStudy& s) {
  JsonWriter w;
  w.begin_object().field("case", s.case_name).key("scaling").begin_object();
  w.field("solver", s.solver).field("settings", s.settings).field("unit", s.unit).field("dim", s.dim);
  w.field("threads", s.threads).field("budget_s", s.budget_s).key("levels").begin_array();
  for (const auto& l : s.levels)
    w.begin_object()
        .field("N", l.N)
        .field("count", l.count)
        .field("step_s", l.step_s)
        .field("steps", l.steps)
        .field("level_s", l.level_s)
        .end_object();
  w.end_array().field("exponent", s.exponent).field("exponent_stderr", s.exponent_stderr);
  w.field("fixed_s_per_step", s.fixed_s).field("s_per_unit_and_step", s.per_unit_s);
  w.field("stopped_by_budget", s.stopped_by_budget).field("interrupted", s.interrupted);
  w.end_object().end_object();
  return w.str() + "\n";
}

std::string scaling_csv(const ScalingStudy& s) {
  std::string out = "N,count,step_s,steps,level_s\n";
  for (const auto& l : s.levels)
    out += fmt::format("{},{:.17g},{:.6e},{},{:.6e}\n", l.N, l.count, l.step_s, l.steps, l.level_s);
  return out;
}

template ScalingStudy scaling_study<1>(const SolverEntry&, const std::string&,
                                       const std::vector<std::string>&, double, const ScalingOptions&);
template ScalingStudy scaling_study<2>(const SolverEntry&, const std::string&,
                                       const std::vector<std::string>&, double, const ScalingOptions&);
template ScalingStudy scaling_study<3>(const SolverEntry&, const std::string&,
                                       const std::vector<std::string>&, double, const ScalingOptions&);
template ScalingStudy scaling_study<1>(const SolverEntry&,
                                       const std::function<core::Case<1>(const std::vector<std::string>&)>&,
                                       const ScalingOptions&);
template ScalingStudy scaling_study<2>(const SolverEntry&,
                                       const std::function<core::Case<2>(const std::vector<std::string>&)>&,
                                       const ScalingOptions&);
template ScalingStudy scaling_study<3>(const SolverEntry&,
                                       const std::function<core::Case<3>(const std::vector<std::string>&)>&,
                                       const ScalingOptions&);

}  // namespace masslab::compare
