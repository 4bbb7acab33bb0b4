// Observed and fitted orders, and the four table formats.
#include "compare/convergence.hpp"

#include <fmt/format.h>
#include <gsl/gsl_fit.h>

#include <cmath>
#include <stdexcept>
#include <string_view>

#include "compare/json_writer.hpp"

namespace masslab::compare {

double observed_order(double e_coarse, double e_fine, double dx_coarse, double dx_fine) {
  return std::log(e_coarse / e_fine) / std::log(dx_coarse / dx_fine);
}

std::optional<double> fitted_order(const std::vector<double>& dx, const std::vector<double>& error) {
  if (dx.size() < 2 || dx.size() != error.size()) return std::nullopt;
  std::vector<double> lx, le;
  for (std::size_t i = 0; i < dx.size(); ++i) {
    if (!(error[i] > 0) || !std::isfinite(error[i])) return std::nullopt;
    lx.push_back(std::log(dx[i]));
    le.push_back(std::log(error[i]));
  }
  double c0, c1, cov00, cov01, cov11, sumsq;
  gsl_fit_linear(lx.data(), 1, le.data(), 1, lx.size(), &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
  return c1;
}

void compute_orders(ConvergenceTable& t) {
  std::vector<double> dx, e1, e2, ei;
  for (std::size_t k = 0; k < t.levels.size(); ++k) {
    Level& l = t.levels[k];
    dx.push_back(l.dx);
    e1.push_back(l.L1);
    e2.push_back(l.L2);
    ei.push_back(l.Linf);
    if (k == 0) continue;
    const Level& c = t.levels[k - 1];
    auto order = [&](double a, double b) -> std::optional<double> {
      if (!(a > 0) || !(b > 0)) return std::nullopt;
      return observed_order(a, b, c.dx, l.dx);
    };
    l.order_L1 = order(c.L1, l.L1);
    l.order_L2 = order(c.L2, l.L2);
    l.order_Linf = order(c.Linf, l.Linf);
  }
  t.fitted_L1 = fitted_order(dx, e1);
  t.fitted_L2 = fitted_order(dx, e2);
  t.fitted_Linf = fitted_order(dx, ei);
}

namespace {

std::string opt(const std::optional<double>& v, const char* fallback = "-") {
  return v ? fmt::format("{:.2f}", *v) : std::string(fallback);
}

std::string json(const ConvergenceTable& t) {
  JsonWriter w;
  w.begin_object().field("case", t.case_name).field("solver", t.solver).field("settings", t.settings);
  w.key("levels").begin_array();
  for (const auto& l : t.levels) {
    w.begin_object()
        .field("N", l.N)
        .field("dx", l.dx)
        .field("steps", l.steps)
        .field("L1", l.L1)
        .field("L2", l.L2)
        .field("Linf", l.Linf)
        .field("order_L1", l.order_L1)
        .field("order_L2", l.order_L2)
        .field("order_Linf", l.order_Linf)
        .field("mass_drift", l.mass_drift)
        .field("max_abs_mass_drift", l.max_abs_mass_drift)
        .field("wall_s", l.wall_s)
        .end_object();
  }
  w.end_array();
  w.key("fitted_order").begin_object();
  w.field("L1", t.fitted_L1).field("L2", t.fitted_L2).field("Linf", t.fitted_Linf).end_object();
  w.field("interrupted_at_N", t.interrupted_at ? std::optional<double>(*t.interrupted_at) : std::nullopt);
  w.end_object();
  return w.str() + "\n";
}

std::string csv(const ConvergenceTable& t) {
  std::string s = "N,dx,steps,L1,L2,Linf,order_L1,order_L2,order_Linf,mass_drift,max_abs_mass_drift,wall_s\n";
  auto o = [](const std::optional<double>& v) { return v ? fmt::format("{:.6g}", *v) : std::string(); };
  for (const auto& l : t.levels)
    s += fmt::format("{},{:.10g},{},{:.6e},{:.6e},{:.6e},{},{},{},{:.3e},{:.3e},{:.4g}\n", l.N, l.dx, l.steps, l.L1,
                     l.L2, l.Linf, o(l.order_L1), o(l.order_L2), o(l.order_Linf), l.mass_drift,
                     l.max_abs_mass_drift, l.wall_s);
  return s;
}

std::string markdown(const ConvergenceTable& t) {
  std::string s = fmt::format("Convergence of {} on {} ({})\n\n", t.solver, t.case_name, t.settings);
  s += "| N | dx | steps | L1 | order | L2 | order | Linf | order | mass drift | max abs drift | wall s |\n";
  s += "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const auto& l : t.levels)
    s += fmt::format("| {} | {:.4g} | {} | {:.3e} | {} | {:.3e} | {} | {:.3e} | {} | {:.1e} | {:.1e} | {:.3g} |\n",
                     l.N, l.dx, l.steps, l.L1, opt(l.order_L1), l.L2, opt(l.order_L2), l.Linf,
                     opt(l.order_Linf), l.mass_drift, l.max_abs_mass_drift, l.wall_s);
  s += fmt::format("\nFitted order (least squares over all levels): L1 {}, L2 {}, Linf {}\n",
                   opt(t.fitted_L1), opt(t.fitted_L2), opt(t.fitted_Linf));
  if (t.interrupted_at)
    s += fmt::format("\nInterrupted during N = {}: the levels above were measured, no finer one was run.\n",
                     *t.interrupted_at);
  return s;
}

// Text for a LaTeX caption: the ten special characters escaped ("dt ~ dx^1.6667" once stopped pdflatex with
// "Missing $ inserted").
std::string tex_escape(const std::string& in) {
  std::string s;
  for (char c : in) {
    switch (c) {
      case '_':
      case '%':
      case '&':
      case '#':
      case '$':
      case '{':
      case '}':
        s.push_back('\\');
        s.push_back(c);
        break;
      case '~':
        s += "\\textasciitilde{}";
        break;
      case '^':
        s += "\\textasciicircum{}";
        break;
      case '\\':
        s += "\\textbackslash{}";
        break;
      default:
        s.push_back(c);
    }
  }
  return s;
}

std::string tex_number(double v) {
  const std::string m = fmt::format("{:.2e}", v);
  const auto e = m.find('e');
  return fmt::format("${} \\times 10^{{{}}}$", m.substr(0, e), std::stoi(m.substr(e + 1)));
}

std::string tex(const ConvergenceTable& t) {
  std::string s = "\\begin{table}\n\\centering\n\\begin{tabular}{rrrrrrrr}\n\\hline\n";
  s += "$N$ & steps & $L_1$ & order & $L_2$ & order & $L_\\infty$ & order \\\\\n\\hline\n";
  for (const auto& l : t.levels)
    s += fmt::format("{} & {} & {} & {} & {} & {} & {} & {} \\\\\n", l.N, l.steps, tex_number(l.L1),
                     opt(l.order_L1, "--"), tex_number(l.L2), opt(l.order_L2, "--"), tex_number(l.Linf),
                     opt(l.order_Linf, "--"));
  s += "\\hline\n\\end{tabular}\n";
  s += fmt::format("\\caption{{{} on {} ({}); fitted $L_1$ order {}{}.}}\n\\end{{table}}\n",
                   tex_escape(t.solver), tex_escape(t.case_name), tex_escape(t.settings), opt(t.fitted_L1),
                   t.interrupted_at ? fmt::format("; interrupted during $N = {}$", *t.interrupted_at) : "");
  return s;
}

}  // namespace

std::string format_tables(const std::vector<ConvergenceTable>& tables, const std::string& format) {
  if (tables.size() == 1) return format_table(tables.front(), format);
  std::string out;
  if (format == "json") {
    out = "[\n";
    for (std::size_t k = 0; k < tables.size(); ++k) {
      std::string t = json(tables[k]);
      t.pop_back();  // the newline
      out += t + (k + 1 < tables.size() ? ",\n" : "\n");
    }
    return out + "]\n";
  }
  if (format == "csv") {
    for (std::size_t k = 0; k < tables.size(); ++k) {
      const std::string t = csv(tables[k]);
      std::size_t line = 0;
      for (std::size_t pos = 0; pos < t.size();) {
        const std::size_t end = t.find('\n', pos);
        if (line > 0 || k == 0) {
          out.append(line == 0 ? std::string_view("solver") : std::string_view(tables[k].solver));
          out.push_back(',');
          out.append(t, pos, end - pos + 1);
        }
        pos = end + 1;
        ++line;
      }
    }
    return out;
  }
  for (std::size_t k = 0; k < tables.size(); ++k) {
    if (k) out.push_back('\n');
    out += format_table(tables[k], format);
  }
  if (format != "md") return out;
  out += "\nL1 error against N (each method's native error)\n\n| N |";
  for (const auto& t : tables) out += fmt::format(" {} | order |", t.solver);
  out += "\n| ---: |";
  for (std::size_t k = 0; k < tables.size(); ++k) out += " ---: | ---: |";
  out += "\n";
  for (std::size_t i = 0; i < tables.front().levels.size(); ++i) {
    out += fmt::format("| {} |", tables.front().levels[i].N);
    for (const auto& t : tables)
      out += i < t.levels.size() ? fmt::format(" {:.3e} | {} |", t.levels[i].L1, opt(t.levels[i].order_L1))
                                 : std::string(" - | - |");
    out += "\n";
  }
  return out;
}

std::string format_table(const ConvergenceTable& t, const std::string& format) {
  if (format == "json") return json(t);
  if (format == "csv") return csv(t);
  if (format == "md") return markdown(t);
  if (format == "tex") return tex(t);
  throw std::invalid_argument("unknown table format '" + format + "' (known: md, csv, tex, json)");
}

}  // namespace masslab::compare
