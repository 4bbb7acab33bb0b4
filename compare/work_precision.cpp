// The work-precision sweep, its Pareto front, time-to-eps table and formats.
#include "compare/work_precision.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "compare/gnuplot.hpp"
#include "compare/json_writer.hpp"
#include "compare/measure.hpp"

namespace masslab::compare {

std::vector<double> work_precision_eps() {
  return {1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8};
}

namespace {

// A point is on the front when no other point is at least as fast and strictly more accurate, or strictly
// faster and at least as accurate.
void mark_pareto(std::vector<WorkPrecisionPoint>& points) {
  for (auto& p : points) {
    p.pareto = true;
    for (const auto& q : points)
      if ((q.wall_s <= p.wall_s && q.rel_L1 < p.rel_L1) || (q.wall_s < p.wall_s && q.rel_L1 <= p.rel_L1)) {
        p.pareto = false;
        break;
      }
  }
}

// The fastest point of `method` with rel_L1 <= eps, or nullptr.
const WorkPrecisionPoint* fastest_to(const WorkPrecisionStudy& s, const std::string& method, double eps) {
  const WorkPrecisionPoint* best = nullptr;
  for (const auto& p : s.points)
    if ((method.empty() || p.method == method) && p.rel_L1 <= eps && (!best || p.wall_s < best->wall_s))
      best = &p;
  return best;
}

}  // namespace

template <int D>
WorkPrecisionStudy work_precision(const std::function<core::Case<D>(const std::vector<std::string>&)>& load,
                                  const WorkPrecisionOptions& o) {
  WorkPrecisionStudy study;
  study.repeats = o.repeats;
  study.budget_s = o.budget_s;
  for (const SolverEntry* e : o.solvers) {
    std::vector<std::string> schemes;
    for (const auto& s : o.schemes)
      if (std::find(e->scheme_names().begin(), e->scheme_names().end(), s) != e->scheme_names().end())
        schemes.push_back(s);
    if (schemes.empty()) schemes.push_back("");  // the case's own
    const std::vector<std::string> integrators =
        o.integrators.empty() ? std::vector<std::string>{""} : o.integrators;
    for (const auto& scheme : schemes)
      for (const auto& integrator : integrators) {
        std::vector<std::string> sets;
        if (!scheme.empty()) sets.push_back(e->scheme_key() + "=" + scheme);
        if (!integrator.empty()) sets.push_back(e->integrator_key() + "=" + integrator);
        const core::Case<D> base = load(sets);
        study.case_name = base.name;
        std::string method;
        StudyLevels<D> levels(*e, base, o.dt_power);
        const core::Case<D> c = levels.level_case();
        for (std::size_t level = 0; level < o.levels.size(); ++level) {
          const int n = o.levels[level];
          MeasureOptions<D> mo = levels.options(n);
          mo.stop_requested = o.stop_requested;
          mo.stop_during_setup = static_cast<bool>(o.stop_requested);
          WorkPrecisionPoint p;
          p.solver = e->name();
          p.N = n;
          p.wall_s = std::numeric_limits<double>::infinity();
          for (int k = 0; k < o.repeats; ++k) {
            const auto start = std::chrono::steady_clock::now();
            const SolverReport r = measure(*e, c, mo);
            // The settings line names scheme, integrator and CFL; its first two parts name the method.
            const auto cut = r.settings.find(", CFL");
            const std::string named = cut == std::string::npos ? r.settings : r.settings.substr(0, cut);
            if (r.interrupted) {  // stopped in its set-up (no settings line yet) or while stepping
              study.interrupted_at = fmt::format("{} N = {}",
                                                 !method.empty()  ? method
                                                 : !named.empty() ? named
                                                                  : e->name(),
                                                 n);
              mark_pareto(study.points);
              return study;
            }
            const double wall =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            p.wall_s = std::min(p.wall_s, wall);
            p.rel_L1 = r.norms.rel_L1;
            p.L1 = r.norms.L1;
            p.steps = r.steps;
            if (method.empty()) {
              method = named;
              study.methods.push_back(method);
            }
            if (wall > o.budget_s) break;  // a repeat over the budget is not repeated
          }
          p.method = method;
          study.points.push_back(p);
          if (o.progress)
            o.progress(fmt::format("{} N={}: rel L1 {:.3e} in {:.3g} s", method, n, p.rel_L1, p.wall_s));
          if (p.wall_s > o.budget_s) {
            if (level + 1 < o.levels.size())
              study.stopped_by_budget.push_back(fmt::format("{} after N = {}", method, n));
            break;
          }
        }
      }
  }
  mark_pareto(study.points);
  return study;
}

std::string work_precision_markdown(const WorkPrecisionStudy& s) {
  std::string md = fmt::format(
      "Work precision on {}: relative L1 at t_end against the wall time of the whole run "
      "(set-up, exact averages, stepping, norms), fastest of {} repeats\n\n",
      s.case_name, s.repeats);
  md += "| method | N | steps | rel L1 | wall s | Pareto |\n| --- | ---: | ---: | ---: | ---: | :---: |\n";
  for (const auto& p : s.points)
    md += fmt::format("| {} | {} | {} | {:.3e} | {:.3g} | {} |\n", p.method, p.N, p.steps, p.rel_L1, p.wall_s,
                      p.pareto ? "yes" : "");
  std::vector<const WorkPrecisionPoint*> front;
  for (const auto& p : s.points)
    if (p.pareto) front.push_back(&p);
  std::sort(front.begin(), front.end(), [](auto* a, auto* b) { return a->wall_s < b->wall_s; });
  md += "\nPareto front (fastest first: each point is more accurate than every faster one):\n\n";
  for (const auto* p : front)
    md += fmt::format("- {} at N = {}: rel L1 {:.3e} in {:.3g} s\n", p->method, p->N, p->rel_L1, p->wall_s);
  md += "\nTime to reach rel L1 <= eps (s; - : not reached at these levels)\n\n| method |";
  for (double e : work_precision_eps()) md += fmt::format(" {:.0e} |", e);
  md += "\n| --- |";
  for (std::size_t k = 0; k < work_precision_eps().size(); ++k) md += " ---: |";
  md += "\n";
  for (const auto& m : s.methods) {
    md += "| " + m + " |";
    for (double e : work_precision_eps()) {
      const auto* p = fastest_to(s, m, e);
      md += p ? fmt::format(" {:.3g} (N={}) |", p->wall_s, p->N) : std::string(" - |");
    }
    md += "\n";
  }
  md += "| **fastest** |";
  for (double e : work_precision_eps()) {
    const auto* p = fastest_to(s, "", e);
    md += p ? fmt::format(" {} |", p->method) : std::string(" - |");
  }
  md += "\n";
  if (!s.stopped_by_budget.empty())
    md += fmt::format("\nStopped by --budget-s {:g}: {}\n", s.budget_s, fmt::join(s.stopped_by_budget, "; "));
  if (!s.interrupted_at.empty())
    md +=
        fmt::format("\nInterrupted during {}: the points above were measured, nothing after them was run.\n",
                    s.interrupted_at);
  return md;
}

std::string work_precision_csv(const WorkPrecisionStudy& s) {
  std::string csv = "method,solver,N,steps,L1,rel_L1,wall_s,pareto\n";
  for (const auto& p : s.points)
    csv += fmt::format("\"{}\",{},{},{},{:.6e},{:.6e},{:.6g},{}\n", p.method, p.solver, p.N, p.steps, p.L1,
                       p.rel_L1, p.wall_s, p.pareto ? 1 : 0);
  return csv;
}

std::string work_precision_json(const WorkPrecisionStudy& s) {
  JsonWriter w;
  w.begin_object().field("case", s.case_name).field("repeats", s.repeats).field("budget_s", s.budget_s);
  w.key("points").begin_array();
  for (const auto& p : s.points)
    w.begin_object()
        .field("method", p.method)
        .field("solver", p.solver)
        .field("N", p.N)
        .field("steps", p.steps)
        .field("L1", p.L1)
        .field("rel_L1", p.rel_L1)
        .field("wall_s", p.wall_s)
        .field("pareto", p.pareto)
        .end_object();
  w.end_array().key("time_to_eps").begin_array();
  for (double e : work_precision_eps()) {
    w.begin_object().field("eps", e);
    const auto* best = fastest_to(s, "", e);
    w.field("fastest_method", best ? best->method : std::string());
    w.key("by_method").begin_object();
    for (const auto& m : s.methods) {
      const auto* p = fastest_to(s, m, e);
      w.field(m, p ? std::optional<double>(p->wall_s) : std::nullopt);
    }
    w.end_object().end_object();
  }
  w.end_array();
  w.field("interrupted_at", s.interrupted_at.empty() ? std::optional<std::string>() : s.interrupted_at);
  w.end_object();
  return w.str() + "\n";
}

std::string work_precision_gnuplot(const WorkPrecisionStudy& s, PictureFormat format) {
  // The data inline, one block per method and one for the front (sorted by time): no CSV parsing in gnuplot.
  std::string data, curves;
  for (std::size_t m = 0; m < s.methods.size(); ++m) {
    data += fmt::format("$m{} << EOD\n", m);
    for (const auto& p : s.points)
      if (p.method == s.methods[m]) data += fmt::format("{:.6g} {:.6e}\n", p.wall_s, p.rel_L1);
    data += "EOD\n";
    curves += fmt::format("{}$m{} using 1:2 with linespoints lw 2 pt 7 title {}", curves.empty() ? "" : ", ",
                          m, gnuplot_quote(s.methods[m]));
  }
  std::vector<const WorkPrecisionPoint*> front;
  for (const auto& p : s.points)
    if (p.pareto) front.push_back(&p);
  std::sort(front.begin(), front.end(), [](auto* a, auto* b) { return a->wall_s < b->wall_s; });
  data += "$front << EOD\n";
  for (const auto* p : front) data += fmt::format("{:.6g} {:.6e}\n", p->wall_s, p->rel_L1);
  data += "EOD\n";
  return fmt::format(
      "{}set output {}\n{}"
      "set logscale xy\nset format y '%.0e'\nset grid\nset key outside right\n"
      "set xlabel 'wall time of the whole run (s)'\nset ylabel 'relative L1 error'\n"
      "set title {}\nplot {}, $front using 1:2 with lines lw 4 lc 'black' dt 3 title 'Pareto front'\n",
      picture_terminal(format, 1100, 700), gnuplot_quote(gnuplot_temporary("work_precision", format)), data,
      gnuplot_quote(s.case_name + ": error against run time (fastest of " + std::to_string(s.repeats) +
                    " repeats)"),
      curves);
}

template WorkPrecisionStudy work_precision<1>(
    const std::function<core::Case<1>(const std::vector<std::string>&)>&, const WorkPrecisionOptions&);
template WorkPrecisionStudy work_precision<2>(
    const std::function<core::Case<2>(const std::vector<std::string>&)>&, const WorkPrecisionOptions&);
template WorkPrecisionStudy work_precision<3>(
    const std::function<core::Case<3>(const std::vector<std::string>&)>&, const WorkPrecisionOptions&);

}  // namespace masslab::compare
