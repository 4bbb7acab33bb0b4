// Case files: toml++ parsing with strict validation (every key read or rejected) and --set overrides.
#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/case.hpp"
#include "core/settings_reader.hpp"

namespace masslab::core {
namespace {

Params to_params(SettingsReader& parent, const std::string& k) {
  Params p(parent.key(k) + ".", "");
  auto r = parent.table(k);
  if (!r) return Params(parent.key(k) + ".", parent.where(k, nullptr));
  for (auto&& [key, v] : r->raw()) {
    const std::string name(key.str());
    const toml::node* n = r->get(name);
    Params::Entry e{0.0, r->where(name, n), node_text(v)};
    if (v.is_number()) {
      e.value = *v.value<double>();
      if (!std::isfinite(*v.value<double>()))
        throw InputError(e.where, r->key(name), e.text, "must be finite");
    } else if (v.is_string())
      e.value = *v.value<std::string>();
    else if (const toml::array* a = v.as_array()) {
      std::vector<double> xs;
      for (const auto& x : *a) {
        if (!x.is_number()) throw InputError(e.where, r->key(name), e.text, "expected a list of numbers");
        xs.push_back(*x.value<double>());
        if (!std::isfinite(xs.back()))
          throw InputError(e.where, r->key(name), e.text, "every value must be finite");
      }
      e.value = xs;
    } else {
      throw InputError(e.where, r->key(name), e.text, "expected a number, a list of numbers or a string");
    }
    p.set(name, e);
  }
  return p;
}

Boundary parse_boundary(SettingsReader& r, const std::string& k, const std::string& s) {
  if (s == "periodic") return Boundary::kPeriodic;
  if (s == "inflow") return Boundary::kInflow;
  if (s == "outflow") return Boundary::kOutflow;
  if (s == "inflow-outflow") return Boundary::kInflowOutflow;
  if (s == "wall") return Boundary::kWall;
  r.fail(k, "unknown boundary '" + s + "' (known: periodic, inflow, outflow, inflow-outflow, wall)");
}

template <int D>
std::array<std::array<Boundary, 2>, D> read_boundaries(SettingsReader& r) {
  std::array<std::array<Boundary, 2>, D> b;
  const toml::node* n = r.get("boundary");
  if (!n) r.fail("boundary", "required key is missing");
  auto one = [&](const toml::node& e, int axis) {
    if (e.is_string()) {
      const Boundary kind = parse_boundary(r, "boundary", *e.value<std::string>());
      b[axis] = {kind, kind};
    } else if (const toml::array* pair = e.as_array();
               pair && pair->size() == 2 && (*pair)[0].is_string() && (*pair)[1].is_string()) {
      b[axis] = {parse_boundary(r, "boundary", *(*pair)[0].value<std::string>()),
                 parse_boundary(r, "boundary", *(*pair)[1].value<std::string>())};
    } else {
      r.fail("boundary", "expected a boundary name, or per axis a name or [lo-side, hi-side]");
    }
  };
  if (n->is_string()) {
    for (int a = 0; a < D; ++a) one(*n, a);
  } else if (const toml::array* arr = n->as_array()) {
    if (arr->size() != static_cast<std::size_t>(D)) r.fail("boundary", "expected one entry per axis");
    for (int a = 0; a < D; ++a) one((*arr)[a], a);
  } else {
    r.fail("boundary", "expected a string or a list per axis");
  }
  for (int a = 0; a < D; ++a)
    if ((b[a][0] == Boundary::kPeriodic) != (b[a][1] == Boundary::kPeriodic))
      r.fail("boundary", "periodic must be set on both sides of an axis");
  return b;
}

// Cell centres of a lattice over the box, per axis 64 (1D), 32 (2D) or 16 (3D): where the initial density and
// the velocity are checked to be finite up front, and where the speed bound of the step-count estimate comes
// from.
template <int D>
std::vector<Vec<D>> probe_points(const Box<D>& box) {
  constexpr int n = D == 1 ? 64 : (D == 2 ? 32 : 16);
  int total = 1;
  for (int a = 0; a < D; ++a) total *= n;
  std::vector<Vec<D>> points;
  points.reserve(static_cast<std::size_t>(total));
  for (int k = 0; k < total; ++k) {
    Vec<D> x;
    for (int a = 0, rest = k; a < D; ++a, rest /= n)
      x[a] = box.lo[a] + (rest % n + 0.5) * (box.hi[a] - box.lo[a]) / n;
    points.push_back(x);
  }
  return points;
}

template <int D>
std::string point_text(const Vec<D>& x) {
  std::string s = "(";
  for (int a = 0; a < D; ++a) s += fmt::format("{}{:.6g}", a ? ", " : "", x[a]);
  return s + ")";
}

// rho0 must be finite: an expression that divides by zero or a catalogue profile with degenerate parameters
// would otherwise start the run with NaN cell averages and fail at step 1 as a numerical error.
template <int D>
void check_initial_density(const Case<D>& c, const SettingsReader& ini) {
  const std::string key = ini.has("expr") ? "expr" : "profile";
  for (const auto& x : probe_points(c.box)) {
    const double v = c.rho0.value(x);
    if (!std::isfinite(v))
      ini.fail(key,
               fmt::format("the initial density is {} at x = {}: it must be finite everywhere in the domain",
                           v, point_text(x)));
  }
}

// The velocity must be finite on the probe lattice at several times in [0, t_end]; the largest |u_a| and |u|
// seen there bound the step count (check_step_count).
template <int D>
void check_velocity(Case<D>& c, const SettingsReader& vel) {
  const std::string key = vel.has("expr") ? "expr" : "field";
  const int times = c.velocity.steady ? 1 : 9;
  const auto points = probe_points(c.box);
  c.speed_bound.fill(0.0);
  c.speed_norm_bound = 0.0;
  for (int k = 0; k < times; ++k) {
    const double t = times == 1 ? 0.0 : c.t_end * k / (times - 1);
    for (const auto& x : points) {
      const Vec<D> u = c.velocity.u(x, t);
      if (!u.allFinite())
        vel.fail(key,
                 fmt::format("the velocity is {} at x = {}, t = {:g}: it must be finite everywhere in the "
                             "domain up to t_end",
                             point_text(Vec<D>(u)), point_text(x), t));
      for (int a = 0; a < D; ++a) c.speed_bound[a] = std::max(c.speed_bound[a], std::abs(u[a]));
      c.speed_norm_bound = std::max(c.speed_norm_bound, u.norm());
    }
  }
}

template <int D>
Case<D> build_case(const std::shared_ptr<const toml::table>& root, SettingsReader& top, SettingsContext& ctx,
                   const std::string& name, const std::string& description, double t_end) {
  Case<D> c{name, description, t_end, {}, {}, {}, ExactSolution<D>({}, {}, {}), {}, {}, {}, {}, {}, {}};
  c.source = *ctx.source;

  // [domain]
  auto dom = top.table("domain");
  if (!dom) top.fail("domain", "required table is missing");
  const auto lo = dom->numbers("lo", D), hi = dom->numbers("hi", D);
  if (!lo) dom->fail("lo", "required key is missing");
  if (!hi) dom->fail("hi", "required key is missing");
  for (int a = 0; a < D; ++a) {
    c.box.lo[a] = (*lo)[a];
    c.box.hi[a] = (*hi)[a];
    if (!(c.box.hi[a] > c.box.lo[a])) dom->fail("hi", "must exceed domain.lo on every axis");
    if (!std::isfinite(c.box.hi[a] - c.box.lo[a]))
      dom->fail("hi", "domain.hi - domain.lo overflows a double: the domain must have a finite size");
  }
  c.box.boundary = read_boundaries<D>(*dom);
  c.inflow_value = dom->number("inflow_value");
  dom->finish();

  // [initial]
  auto ini = top.table("initial");
  if (!ini) top.fail("initial", "required table is missing");
  const std::string where_ini = ini->where("profile", ini->raw().get("profile"));
  if (ini->has("profile") == ini->has("expr"))
    ini->fail("profile", "give exactly one of initial.profile and initial.expr");
  if (auto expr = ini->text("expr")) {
    c.rho0 = make_expression_profile<D>(*expr, ini->where("expr", ini->raw().get("expr")));
  } else {
    const std::string pname = *ini->text("profile");
    Params params = to_params(*ini, "params");
    c.rho0 = make_profile<D>(pname, params, where_ini);
  }
  ini->finish();
  check_initial_density(c, *ini);

  // [velocity]
  auto vel = top.table("velocity");
  if (!vel) top.fail("velocity", "required table is missing");
  if (vel->has("field") == vel->has("expr"))
    vel->fail("field", "give exactly one of velocity.field and velocity.expr");
  // A string or a list of strings: expressions in x, y, z, t.
  auto expressions = [&](const std::string& key) {
    const toml::node* n = vel->get(key);
    std::vector<std::string> out;
    if (n->is_string())
      out.push_back(*n->value<std::string>());
    else if (const toml::array* a = n->as_array()) {
      for (const auto& e : *a) {
        if (!e.is_string()) vel->fail(key, "expected a list of strings");
        out.push_back(*e.value<std::string>());
      }
    } else {
      vel->fail(key, "expected a string or a list of strings");
    }
    return out;
  };
  const char* potential_key = vel->has("stream_function") ? "stream_function" : "vector_potential";
  const bool has_potential = vel->has("stream_function") || vel->has("vector_potential");
  if (has_potential && !vel->has("expr"))
    vel->fail(potential_key, "goes with velocity.expr (catalogue fields carry their own potential)");
  if (vel->has("stream_function") && vel->has("vector_potential"))
    vel->fail("vector_potential",
              "give one of velocity.stream_function (2D) and velocity.vector_potential (3D)");
  if (vel->has("expr")) {
    c.velocity =
        make_expression_velocity<D>(expressions("expr"), c.box, vel->where("expr", vel->raw().get("expr")));
    if (auto div = vel->text("div")) {
      if (has_potential) vel->fail("div", "a field with a potential is divergence-free: drop velocity.div");
      attach_expression_divergence<D>(c.velocity, *div, c.box, c.t_end, vel->where("div", vel->raw().get("div")));
    }
    if (has_potential) {
      if ((D == 2) != (std::string(potential_key) == "stream_function") || D == 1)
        vel->fail(potential_key, D == 3 ? "dim = 3 takes velocity.vector_potential"
                                        : (D == 2 ? "dim = 2 takes velocity.stream_function"
                                                  : "a potential belongs to dim = 2 or 3"));
      attach_expression_potential<D>(c.velocity, expressions(potential_key), c.box, c.t_end,
                                     vel->where(potential_key, vel->raw().get(potential_key)));
    }
  } else {
    if (vel->has("div")) vel->fail("div", "goes with velocity.expr (catalogue fields know their divergence)");
    const std::string vname = *vel->text("field");
    Params params = to_params(*vel, "params");
    c.velocity = make_velocity<D>(vname, params, vel->where("field", vel->raw().get("field")));
  }
  vel->finish();
  check_velocity(c, *vel);

  // [exact]
  auto method = ExactSolution<D>::Path::kClosedFormIfKnown;
  c.quadrature.adaptive = (D == 1) && c.rho0.discontinuous;
  c.quadrature.points = c.rho0.discontinuous ? 16 : 8;
  // An expression's smoothness is unknown: every cell checks its rule and a cell cut by a jump gets more.
  c.quadrature.error_controlled = c.rho0.name == "expr";
  if (auto ex = top.table("exact")) {
    const std::string m = ex->text("method", "auto");
    if (m == "characteristics")
      method = ExactSolution<D>::Path::kCharacteristics;
    else if (m != "auto")
      ex->fail("method", "expected \"auto\" (closed form where known) or \"characteristics\"");
    if (auto q = ex->integer("quadrature")) {
      if (*q < 1 || *q > 64) ex->fail("quadrature", "Gauss-Legendre points per axis must be in 1..64");
      c.quadrature.points = static_cast<int>(*q);
      c.quadrature.traced_points = static_cast<int>(*q);
      c.quadrature.error_controlled = false;  // the rule asked for, exactly
    }
    if (auto ad = ex->boolean("adaptive")) {
      if (*ad && D != 1) ex->fail("adaptive", "adaptive quadrature is one-dimensional only");
      c.quadrature.adaptive = *ad;
    }
    ex->finish();
  }
  c.exact = ExactSolution<D>(c.box, c.rho0, c.velocity, method);
  try {
    c.exact.check_traceable(c.t_end);
  } catch (const TraceError& e) {
    const std::string key = vel->has("expr") ? "expr" : "field";
    vel->fail(key, fmt::format("has no exact solution: {}", e.what()));
  }

  // The default resolution: [fv].cells (read by the FV solver too, which checks it the same way).
  c.default_cells.assign(D, 100);
  if (const toml::node* fv = top.raw().get("fv"); fv && fv->is_table()) {
    CaseSource scratch;
    SettingsContext peek{ctx.file, ctx.overridden, &scratch};
    SettingsReader r(*fv->as_table(), "fv", peek);
    if (auto cells = r.counts("cells", D)) c.default_cells = *cells;
  }

  // [output]
  c.output.dir = "results/" + name;
  ctx.source->record("output.dir", {ctx.file + " (default: results/<name>)", "\"" + c.output.dir + "\""});
  c.output.snapshots = {0.0, t_end};
  if (auto out = top.table("output")) {
    c.output.dir = out->text("dir", c.output.dir);
    if (c.output.dir.empty()) out->fail("dir", "must name a folder");
    for (unsigned char ch : c.output.dir)
      if (ch < 0x20 || ch == 0x7f) out->fail("dir", "holds a control character");
    if (auto s = out->numbers("snapshots", 0)) {
      for (double t : *s)
        if (t < 0 || t > t_end) out->fail("snapshots", "every snapshot time must lie in [0, t_end]");
      c.output.snapshots = *s;
    }
    if (auto pictures = out->boolean("pictures")) c.output.pictures = *pictures;
    if (auto format = out->text("picture_format")) {
      if (*format == "svg")
        c.output.picture_format = PictureFormat::kSvg;
      else if (*format == "png")
        c.output.picture_format = PictureFormat::kPng;
      else
        out->fail("picture_format", "must be \"svg\" or \"png\"");
    }
    out->finish();
  }
  // Solver tables: every other top-level table, kept raw for its solver.
  static const std::set<std::string> kCommon = {"name",    "description", "dim",   "t_end", "domain",
                                                "initial", "velocity",    "exact", "output"};
  for (auto&& [k, v] : top.raw()) {
    const std::string key(k.str());
    if (kCommon.count(key) || !v.is_table()) continue;
    top.get(key);
    // Aliasing the parsed root keeps the table's source positions (a copy of a toml::table loses its lines).
    c.solver_tables.emplace(key, SolverTable(key, std::shared_ptr<const toml::table>(root, v.as_table()),
                                             ctx.file, ctx.overridden));
  }
  top.finish();
  c.source = *ctx.source;
  return c;
}

// Control characters as C escapes, so that a message stays on one line.
std::string escaped(const std::string& s) {
  std::string out;
  for (unsigned char ch : s) {
    if (ch == '\n')
      out += "\\n";
    else if (ch == '\t')
      out += "\\t";
    else if (ch == '\r')
      out += "\\r";
    else if (ch < 0x20 || ch == 0x7f)
      out += fmt::format("\\x{:02x}", ch);
    else
      out.push_back(static_cast<char>(ch));
  }
  return out;
}

void apply_override(toml::table& root, const std::string& item, SettingsContext& ctx) {
  for (unsigned char ch : item)
    if (ch < 0x20 || ch == 0x7f)
      throw InputError("command line", "--set", escaped(item),
                       "holds a control character (a newline?): one --set is one key=value on one line");
  const auto eq = item.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("command line", "--set", item, "expected key=value, e.g. --set fv.scheme=ppm");
  const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    parsed.insert_or_assign("v", value);  // a bare word is a string
  }
  toml::table* t = &root;
  std::size_t start = 0;
  for (std::size_t dot; (dot = key.find('.', start)) != std::string::npos; start = dot + 1) {
    const std::string part = key.substr(start, dot - start);
    if (!t->contains(part)) t->insert_or_assign(part, toml::table{});
    t = (*t)[part].as_table();
    if (!t)
      throw InputError("command line (--set " + item + ")", key, value, "'" + part + "' is not a table");
  }
  t->insert_or_assign(key.substr(start), *parsed.get("v"));
  ctx.overridden[key] = ctx.file + " (command line: --set " + item + ")";
}

// The case name names the output folder results/<name> and the report's files: letters, digits, '_', '-' and
// '.', not starting with '.', so that no name reaches outside results/ ("../x", "a/b", ".hidden").
void check_case_name(SettingsReader& top, const std::string& name) {
  const bool ok =
      !name.empty() && name.size() <= 200 && name[0] != '.' &&
      std::all_of(name.begin(), name.end(), [](char ch) {
        return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.';
      });
  if (!ok)
    top.fail(
        "name",
        "a case name may hold only letters, digits, '_', '-' and '.', not start with '.', and be at most 200 "
        "characters (it names the output folder results/<name>)");
}

toml::table parse_file(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (std::filesystem::is_directory(status))
    throw InputError(path, "", "", "is a directory, not a case file (give a .toml file)");
  if (!std::filesystem::is_regular_file(status))
    throw InputError(path, "", "",
                     std::filesystem::exists(status) ? "cannot open case file (not a regular file)"
                                                     : "cannot open case file (no such file)");
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw InputError(path + ":" + std::to_string(e.source().begin.line), "", "",
                     "malformed TOML: " + std::string(e.description()));
  }
}

// The case from a parsed file: overrides, then the common keys, then Case<dim>.
AnyCase build_any_case(std::shared_ptr<toml::table> root_ptr, const std::string& path,
                       const std::vector<std::string>& overrides, double max_steps) {
  toml::table& root = *root_ptr;
  CaseSource source;
  source.set_file(path);
  SettingsContext ctx{path, {}, &source};
  for (const auto& o : overrides) apply_override(root, o, ctx);
  SettingsReader top(root, "", ctx);
  const auto name = top.text("name");
  if (!name) top.fail("name", "required key is missing");
  check_case_name(top, *name);
  const std::string description = top.text("description", "");
  const auto dim = top.integer("dim");
  if (!dim) top.fail("dim", "required key is missing");
  if (*dim < 1 || *dim > 3) top.fail("dim", "must be 1, 2 or 3");
  const double t_end = top.required_number("t_end");
  if (!(t_end > 0)) top.fail("t_end", "must be > 0");
  AnyCase any = [&]() -> AnyCase {
    switch (*dim) {
      case 1:
        return build_case<1>(root_ptr, top, ctx, *name, description, t_end);
      case 2:
        return build_case<2>(root_ptr, top, ctx, *name, description, t_end);
      default:
        return build_case<3>(root_ptr, top, ctx, *name, description, t_end);
    }
  }();
  std::visit([&](auto& c) { c.max_steps = max_steps; }, any);
  return any;
}

}  // namespace

AnyCase load_case(const std::string& path, const std::vector<std::string>& overrides, double max_steps) {
  return build_any_case(std::make_shared<toml::table>(parse_file(path)), path, overrides, max_steps);
}

AnyCase load_case_text(std::string_view text, const std::string& path, const std::vector<std::string>& overrides,
                       double max_steps) {
  std::shared_ptr<toml::table> root;
  try {
    root = std::make_shared<toml::table>(toml::parse(text, path));
  } catch (const toml::parse_error& e) {
    throw InputError(path + ":" + std::to_string(e.source().begin.line), "", "",
                     "malformed TOML: " + std::string(e.description()));
  }
  return build_any_case(std::move(root), path, overrides, max_steps);
}

template <int D>
double grid_signal_rate(const Case<D>& c, const std::vector<int>& cells) {
  double rate = 0.0;
  for (int a = 0; a < D && a < static_cast<int>(cells.size()); ++a)
    rate += c.speed_bound[a] * cells[a] / c.box.length(a);
  return rate;
}

template <int D>
void check_step_count(const Case<D>& c, const CaseSource& source, const std::string& table,
                      const std::string& integrator, double cfl, double rate) {
  const bool adaptive = integrator == "arkode";
  const std::string cfl_key = table + (adaptive ? ".integrator" : ".cfl");
  if (adaptive) cfl = 2.0;
  const double steps = c.t_end * rate / cfl;
  if (!(steps > c.max_steps)) return;
  const SourceLocation t = source.at("t_end"), k = source.at(cfl_key);
  throw InputError(
      t.where, "t_end", t.text.empty() ? fmt::format("{}", c.t_end) : t.text,
      fmt::format("with {} = {} ({}) the run would take about {:.3g} time steps, more than the limit "
                  "{:.3g} (--max-steps raises it)",
                  cfl_key, k.text.empty() ? fmt::format("{}", cfl) : k.text, k.where, steps, c.max_steps));
}

#define MASSLAB_INSTANTIATE(D)                                                             \
  template double grid_signal_rate<D>(const Case<D>&, const std::vector<int>&);            \
  template void check_step_count<D>(const Case<D>&, const CaseSource&, const std::string&, \
                                    const std::string&, double, double);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE

std::pair<std::string, std::string> case_summary(const std::string& path) {
  const toml::table root = parse_file(path);
  return {root["name"].value_or(std::string()), root["description"].value_or(std::string())};
}

}  // namespace masslab::core
