// Output files, each written atomically; pictures through compare/gnuplot (no shell).
#include "compare/output.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <future>
#include <map>
#include <stdexcept>

#include "compare/gnuplot.hpp"
#include "compare/json_writer.hpp"
#include "compare/vtk_writer.hpp"

namespace masslab::compare {

void write_file_atomic(const std::filesystem::path& path, const std::string& content) {
  write_file_atomic(path, [&content](std::ostream& out) { out << content; });
}

void write_file_atomic(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  const std::filesystem::path tmp = path.string() + fmt::format(".tmp{}", static_cast<long>(::getpid()));
  {
    std::ofstream f(tmp, std::ios::binary);
    write(f);
    f.close();
    if (!f) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw std::runtime_error("cannot write " + path.string());
    }
  }
  std::filesystem::rename(tmp, path);
}

namespace {

void norms_fields(JsonWriter& w, const ErrorNorms& n) {
  w.field("L1", n.L1).field("L2", n.L2).field("Linf", n.Linf);
  w.field("rel_L1", n.rel_L1).field("rel_L2", n.rel_L2).field("rel_Linf", n.rel_Linf);
}

// "cell-stage updates" -> "cell_stage_updates_per_s"
std::string rate_key(const std::string& unit) {
  std::string k;
  for (char ch : unit) k += (ch == ' ' || ch == '-') ? '_' : ch;
  return k + "_per_s";
}

// The throughput as the report prints it: "2.0e+08 cell-stage updates/s".
std::string throughput_text(const SolverReport& r) {
  return fmt::format("{:.3g} {}/s", r.throughput, r.work_unit);
}

}  // namespace

std::string summary_json(const std::string& case_name, const std::vector<SolverReport>& reports,
                         const std::vector<int>& reference_cells) {
  JsonWriter w;
  w.begin_object().field("case", case_name);
  if (!reference_cells.empty()) {
    w.key("reference_grid").begin_array();
    for (int n : reference_cells) w.value(n);
    w.end_array();
  }
  w.key("solvers").begin_object();
  for (const auto& r : reports) {
    w.key(r.solver).begin_object();
    w.field("settings", r.settings).field("native_samples", r.native_kind);
    w.field("norms_measured_as", "cell averages on the solver's own grid against exact cell averages");
    norms_fields(w, r.norms);
    w.field("mass_drift", r.mass_drift).field("max_abs_mass_drift", r.max_abs_mass_drift).field("mass0", r.mass0).field("mass", r.mass);
    if (r.open_domain) w.field("outflow", r.outflow).field("mass_balance", r.mass_balance);
    w.field("min", r.min)
        .field("max", r.max)
        .field("steps", r.steps)
        .field("stage_evaluations", r.stage_evaluations);
    w.key("grid").begin_array();
    for (int n : r.grid_cells) w.value(n);
    w.end_array();
    w.field("samples", r.samples).field("wall_s", r.wall_s).field("history_s", r.history_s);
    w.field("throughput_unit", r.work_unit + "/s");
    w.field(rate_key(r.work_unit), r.throughput);
    if (r.ranks > 1)  // the totals above are over the ranks; per rank, for scaling
      w.field("ranks", r.ranks).field(rate_key(r.work_unit) + "_per_rank", r.throughput / r.ranks);
    if (r.work_unit == "cell-stage updates")
      w.field("cell_updates_per_s", r.wall_s > 0 ? static_cast<double>(r.cells) * r.steps / r.wall_s : 0.0);
    if (const auto per_step = particle_steps_per_s(r)) w.field("particle_steps_per_s", *per_step);
    for (const auto& e : r.extras) w.field(e.key, e.value);
    if (!r.cfl_regime.empty()) w.field("cfl_regime", r.cfl_regime);
    if (r.native_norms) {
      w.key("native").begin_object().field("measured_as", r.native_kind + " against exact point values");
      norms_fields(w, *r.native_norms);
      w.end_object();
    }
    if (r.reference_norms) {
      w.key("reference").begin_object().field("measured_as", "cell averages on the reference grid");
      norms_fields(w, *r.reference_norms);
      w.end_object();
    }
    w.field("interrupted", r.interrupted)
        .field("t_reached", r.t_reached)
        .field("exact_skipped", r.exact_skipped);
    if (r.mass_series.empty()) w.field("measured", false);  // stopped during set-up
    w.end_object();
  }
  w.end_object().end_object();
  return w.str() + "\n";
}

namespace {

// The largest slice drawn cell by cell in an SVG (see the slices below).
constexpr std::size_t kSvgRectangleCells = 32 * 32;

// gnuplot preamble: a picture in `format` of the given size written to the temporary name of `stem`.
std::string picture_header(PictureFormat format, const std::string& stem, int width, int height) {
  return picture_terminal(format, width, height) +
         fmt::format("set output {}\nset datafile separator ','\n", gnuplot_quote(gnuplot_temporary(stem, format)));
}

// The mid-plane of a field on a grid with cells n (z = n_z / 2 in 3D, the grid itself in 2D), x fastest.
template <int D>
std::vector<double> mid_plane(const std::vector<int>& n, const std::vector<double>& v) {
  const std::size_t nxy = static_cast<std::size_t>(n[0]) * (D > 1 ? n[1] : 1), k = D == 3 ? n[2] / 2 : 0;
  return {v.begin() + static_cast<std::ptrdiff_t>(k * nxy), v.begin() + static_cast<std::ptrdiff_t>((k + 1) * nxy)};
}

// The same of a distributed field, on rank 0 (empty elsewhere): each rank whose block (r.block_first,
// r.block_cells) holds cells of the plane sends them with their places. A plane, never the whole grid, travels.
template <int D>
std::vector<double> gathered_mid_plane(const SolverReport& r, const std::vector<double>& v,
                                       const core::Communicator& comm) {
  const int nx = r.grid_cells[0], ny = D > 1 ? r.grid_cells[1] : 1, k = D == 3 ? r.grid_cells[2] / 2 : 0;
  const int bx = r.block_cells[0], by = D > 1 ? r.block_cells[1] : 1;
  const int fx = r.block_first[0], fy = D > 1 ? r.block_first[1] : 0, fz = D == 3 ? r.block_first[2] : 0;
  std::vector<double> mine;  // (place in the plane, value) pairs
  if (D < 3 || (fz <= k && k < fz + r.block_cells[D - 1]))
    for (int j = 0; j < by; ++j)
      for (int i = 0; i < bx; ++i) {
        mine.push_back(static_cast<double>(static_cast<long>(fy + j) * nx + fx + i));
        mine.push_back(v[(static_cast<std::size_t>(k - fz) * by + j) * bx + i]);
      }
  const std::vector<double> all = comm.gather(mine);
  std::vector<double> plane(comm.rank() == 0 ? static_cast<std::size_t>(nx) * ny : 0);
  for (std::size_t m = 0; m + 1 < all.size(); m += 2) plane[static_cast<std::size_t>(all[m])] = all[m + 1];
  return plane;
}

// A mid-plane (mid_plane) of a field on a grid with cells n, as gnuplot matrix rows "x,y,value".
template <int D>
std::string slice_csv(const std::vector<int>& n, const core::Box<D>& box, const std::vector<double>& plane) {
  std::string s = "# x,y,value\n";
  const int nx = n[0], ny = D > 1 ? n[1] : 1;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const double x = box.lo[0] + (i + 0.5) * (box.hi[0] - box.lo[0]) / nx;
      const double y = D > 1 ? box.lo[1] + (j + 0.5) * (box.hi[1] - box.lo[1]) / ny : 0.0;
      s += fmt::format("{:.9g},{:.9g},{:.9g}\n", x, y, plane[static_cast<std::size_t>(j) * nx + i]);
    }
    s += "\n";
  }
  return s;
}

// A distributed run's fields: every rank writes its pieces (SOLVER_tT_pRANK.vti), rank 0 the .pvti of each
// snapshot and the .pvd of each solver, and receives the mid-plane slices at t_end (planes[solver]: density
// and exact). Collective; returns rank 0's files.
template <int D>
std::vector<std::filesystem::path> write_distributed_fields(
    const core::Case<D>& c, const std::vector<SolverReport>& reports, const std::filesystem::path& dir,
    const core::Communicator& comm, std::map<std::string, std::pair<std::vector<double>, std::vector<double>>>& planes) {
  std::vector<std::filesystem::path> files;
  for (const auto& r : reports) {
    core::Index<D> n, first, cells;
    for (int a = 0; a < D; ++a) n[a] = r.grid_cells[a], first[a] = r.block_first[a], cells[a] = r.block_cells[a];
    const core::Grid<D> global(c.box.lo, c.box.hi, n);
    const core::Grid<D> block = core::Grid<D>::block(c.box.lo, c.box.hi, n, first, cells);
    // Every rank's block, on rank 0, for the .pvti pieces.
    std::vector<double> mine;
    for (int a = 0; a < D; ++a) mine.push_back(first[a]), mine.push_back(cells[a]);
    const std::vector<double> blocks = comm.gather(mine);
    std::vector<std::pair<double, std::string>> series;
    for (const auto& s : r.snapshots) {
      std::vector<double> error(s.grid_rho.size());
      for (std::size_t i = 0; i < error.size(); ++i) error[i] = s.grid_rho[i] - s.grid_exact[i];
      const std::string stem = fmt::format("{}_t{:.6f}", r.solver, s.t);
      auto piece = [&](int rank) { return fmt::format("{}_p{}.vti", stem, rank); };
      write_file_atomic(dir / piece(comm.rank()), [&](std::ostream& out) {
        write_vti_appended<D>(out, block,
                              {{"rho", s.grid_rho}, {"rho_exact", s.grid_exact}, {"error", error}}, s.t);
      });
      if (comm.rank() != 0) continue;
      std::vector<VtiPiece<D>> pieces(comm.size());
      for (int rank = 0; rank < comm.size(); ++rank) {
        for (int a = 0; a < D; ++a) {
          pieces[rank].first[a] = static_cast<int>(blocks[2 * (rank * D + a)]);
          pieces[rank].cells[a] = static_cast<int>(blocks[2 * (rank * D + a) + 1]);
        }
        pieces[rank].file = piece(rank);
        files.push_back(dir / piece(rank));
      }
      write_file_atomic(dir / (stem + ".pvti"), pvti_document<D>(global, pieces, {"rho", "rho_exact", "error"}));
      files.push_back(dir / (stem + ".pvti"));
      series.emplace_back(s.t, stem + ".pvti");
    }
    if (comm.rank() == 0 && !series.empty()) {
      write_file_atomic(dir / (r.solver + ".pvd"), pvd_document(series));
      files.push_back(dir / (r.solver + ".pvd"));
    }
    if (!r.snapshots.empty() && r.snapshots.back().t == c.t_end) {
      auto rho = gathered_mid_plane<D>(r, r.snapshots.back().grid_rho, comm);
      auto exact = gathered_mid_plane<D>(r, r.snapshots.back().grid_exact, comm);
      planes[r.solver] = {std::move(rho), std::move(exact)};
    }
  }
  return files;
}

}  // namespace

template <int D>
std::vector<std::filesystem::path> write_run_outputs(const core::Case<D>& c,
                                                     const std::vector<SolverReport>& all_reports,
                                                     const std::filesystem::path& dir,
                                                     const ReferenceGrid<D>* reference,
                                                     const core::Communicator* comm, GnuplotPool* gnuplots) {
  // A solver stopped during its set-up measured nothing: summary.json names it ("measured": false), report.md
  // says so, and the table, mass.csv and the pictures hold the others.
  std::vector<SolverReport> measured_only;  // copied only when some solver measured nothing
  const bool all_measured =
      std::all_of(all_reports.begin(), all_reports.end(), [](const auto& r) { return !r.mass_series.empty(); });
  std::string unmeasured;
  if (!all_measured) {
    for (const auto& r : all_reports) {
      if (!r.mass_series.empty())
        measured_only.push_back(r);
      else
        unmeasured += fmt::format("**Interrupted during set-up**: {} was stopped before its first step; nothing of "
                                  "it was measured.\n\n",
                                  r.solver);
    }
  }
  const std::vector<SolverReport>& reports = all_measured ? all_reports : measured_only;
  // Distributed: the fields are written by every rank, the rest by rank 0 alone.
  const bool distributed = comm && comm->size() > 1;
  std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> planes;
  std::vector<std::filesystem::path> piece_files;
  if (distributed) {
    if constexpr (D >= 2) piece_files = write_distributed_fields<D>(c, reports, dir, *comm, planes);
    if (comm->rank() != 0) return {};
  }
  std::vector<std::filesystem::path> written;
  auto put = [&](const std::string& name, const std::string& content) {
    write_file_atomic(dir / name, content);
    written.push_back(dir / name);
  };
  // Pictures: each gnuplot (about 50 ms of start-up and drawing) runs beside the rest of the output and the other
  // pictures; the report and the list of files take a picture's lines, where it was asked for, once it exists.
  struct Picture {
    std::future<std::filesystem::path> picture;
    std::size_t report_at, written_at;
    std::string text;  // the report's lines about it
  };
  std::vector<Picture> pictures;
  std::future<std::vector<std::filesystem::path>> vtk_files;  // 2D and 3D fields, written by a task of their own
  std::string report;
  const PictureFormat format = c.output.picture_format;
  const std::string ext = picture_extension(format);
  auto plot = [&](const std::string& stem, const std::string& script, std::string text) {
    written.push_back(dir / (stem + ".gp"));
    if (!c.output.pictures) {  // the script only: gnuplot (about 60 ms a picture here) is not run
      write_file_atomic(dir / (stem + ".gp"), script);
      return;
    }
    pictures.push_back({std::async(std::launch::async,
                                   [dir, stem, script, format, gnuplots] {
                                     return plot_picture(dir, stem, script, format, gnuplots);
                                   }),
                        report.size(), written.size(), std::move(text)});
  };
  std::vector<int> ref_cells;
  if (reference)
    for (int a = 0; a < D; ++a) ref_cells.push_back(reference->grid.cells(a));
  put("summary.json", summary_json(c.name, all_reports, ref_cells));
  if (reports.empty()) return written;

  std::string mass = "t,solver,mass,mass_drift,outflow,mass_balance\n";
  for (const auto& r : reports)
    for (const auto& m : r.mass_series)
      mass += fmt::format("{:.17g},{},{:.17g},{:.6e},{:.17g},{:.6e}\n", m.t, r.solver, m.mass, m.drift,
                          m.outflow, m.balance);
  put("mass.csv", mass);

  // report.md: the case, the side-by-side table, the pictures, the settings.
  report = fmt::format("# {}\n\n{}\n\n", c.name, c.description) + unmeasured;
  for (const auto& r : reports)
    if (r.exact_skipped)
      report += fmt::format(
          "**Interrupted**: {} was stopped at t = {:g} of t_end = {:g}, where the exact solution "
          "has no closed form: its errors are not measured (nan; null in summary.json), since "
          "a characteristic traced back from every quadrature node would take minutes. Its "
          "mass history and its extrema are those of the state it reached.\n\n",
          r.solver, r.t_reached, c.t_end);
    else if (r.interrupted)
      report += fmt::format("**Interrupted**: {} was stopped at t = {:g} of t_end = {:g}; its numbers measure the "
                            "state it reached, against the exact solution at that time.\n\n",
                            r.solver, r.t_reached, c.t_end);
  report += fmt::format("Dimension {}, domain [{}] to [{}], t_end = {:g}. ", D,
                        fmt::join(std::vector<double>(c.box.lo.data(), c.box.lo.data() + D), ", "),
                        fmt::join(std::vector<double>(c.box.hi.data(), c.box.hi.data() + D), ", "), c.t_end);
  report += reference ? fmt::format(
                            "Every method is measured on the same reference grid ({} cells per axis): its "
                            "density averaged over those cells against the exact cell averages (finite "
                            "volumes: conservative remap; strong form: a cubic interpolant of its point "
                            "values; SPH: its kernel interpolant). Native errors follow below.\n\n",
                            fmt::join(ref_cells, " x "))
                      : std::string(
                            "Errors: the solver's cell averages on its own grid against exact cell "
                            "averages.\n\n");
  report += "| solver | L1 | L2 | Linf | rel L1 | mass drift at t_end | max abs drift | min | max | steps | wall s | "
            "throughput |\n";
  report += "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const auto& r : reports) {
    const ErrorNorms& n = r.reference_norms ? *r.reference_norms : r.norms;
    report += fmt::format(
        "| {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.2e} | {:.2e} | {:.6g} | {:.6g} | {} | {:.3g} | {} |\n",
        r.solver, n.L1, n.L2, n.Linf, n.rel_L1, r.mass_drift, r.max_abs_mass_drift, r.min, r.max, r.steps,
        r.wall_s, throughput_text(r));
  }
  report +=
      "\nMass drift (M(t) - M(0)) / M(0), at t_end and the largest over the history in mass.csv: finite volumes "
      "and the strong form sum their cells or points. SPH's particle masses are constant by construction "
      "(particle_mass_drift in summary.json); its mass here is its kernel interpolant summed over its grid, which "
      "on a periodic box hands out every particle's mass exactly, so there the drift is 0 by construction; with "
      "open sides the interpolant's part outside the box is lost and measured. What SPH does not keep exactly is "
      "volume: volume_consistency in summary.json.\n";
  bool any_native = false;
  for (const auto& r : reports) any_native = any_native || r.native_norms;
  if (any_native) {
    report +=
        "\nNative errors (point values against exact point values at the solver's own points or "
        "particles):\n\n"
        "| solver | L1 | L2 | Linf | rel L1 |\n| --- | ---: | ---: | ---: | ---: |\n";
    for (const auto& r : reports)
      if (r.native_norms)
        report += fmt::format("| {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} |\n", r.solver, r.native_norms->L1,
                              r.native_norms->L2, r.native_norms->Linf, r.native_norms->rel_L1);
  }
  if (c.box.all_periodic() == false) {
    report += "\nOpen boundary: outflow and mass balance (M(t) + outflow - M(0)) / M(0):\n\n";
    for (const auto& r : reports)
      report += fmt::format("- {}: outflow {:.6g}, balance {:.2e}\n", r.solver, r.outflow, r.mass_balance);
  }

  // |mass drift| against time, one line per solver.
  {
    std::string curves;
    for (const auto& r : reports) {
      std::string csv = "t,abs_drift\n";
      for (const auto& m : r.mass_series)
        if (m.t > 0) csv += fmt::format("{:.9g},{:.6e}\n", m.t, std::max(std::abs(m.drift), 1e-17));
      const std::string name = fmt::format("mass_{}.csv", r.solver);
      put(name, csv);
      curves += fmt::format("{}{} using 1:2 with lines lw 2 title {}", curves.empty() ? "" : ", ",
                            gnuplot_quote(name), gnuplot_quote(r.solver + " (" + r.settings + ")"));
    }
    const std::string script =
        picture_header(format, "mass_drift", 1000, 600) +
        fmt::format(
            "set logscale y\nset format y '%.0e'\nset key outside below left vertical\nset bmargin 9\n"
            "set xlabel 't'\nset ylabel '|M(t) - M(0)| / M(0)'\n"
            "set title {}\nset yrange [3e-18:*]\nplot {}\n",
            gnuplot_quote(c.name + ": mass drift of each method (1e-17 = exact)"), curves);
    plot("mass_drift", script, fmt::format("\n![mass drift](mass_drift{})\n", ext));
  }

  if constexpr (D == 1) {
    report +=
        "\nProfiles: each method's own samples (FV cell averages, strong-form point values, SPH particles) "
        "against the exact solution, and the error:\n\n";
    std::string top, bottom;
    int colour = 0;  // one colour per method in both panels
    for (const auto& r : reports) {
      ++colour;
      for (const auto& s : r.snapshots) {
        std::string csv = "x,rho,rho_exact,error\n";
        for (std::size_t i = 0; i < s.x.size(); ++i)
          csv += fmt::format("{:.17g},{:.17g},{:.17g},{:.6e}\n", s.x[i], s.rho[i], s.rho_exact[i],
                             s.rho[i] - s.rho_exact[i]);
        const std::string name = fmt::format("{}_t{:.6f}.csv", r.solver, s.t);
        put(name, csv);
        report += fmt::format("- {} t = {:g}: [{}]({})\n", r.solver, s.t, name, name);
        if (s.t != c.t_end) continue;  // the pictures show the final time
        top += fmt::format("{}{} using 1:2 with points pt 7 ps 0.5 lc {} title {}", top.empty() ? "" : ", ",
                           gnuplot_quote(name), colour, gnuplot_quote(r.solver + ": " + r.native_kind));
        if (bottom.empty())
          top += fmt::format(", {} using 1:3 with lines lw 2 lc 'black' dt 2 title 'exact'",
                             gnuplot_quote(name));
        bottom += fmt::format("{}{} using 1:4 with linespoints pt 7 ps 0.3 lc {} title {}",
                              bottom.empty() ? "" : ", ", gnuplot_quote(name), colour, gnuplot_quote(r.solver));
      }
    }
    if (!top.empty()) {
      const std::string script =
          picture_header(format, "profiles", 1000, 800) +
          fmt::format(
              "set multiplot layout 2,1 title {}\nset key outside right\nset xlabel 'x'\nset ylabel 'rho'\n"
              "set title 'density at t = {:g}'\nplot {}\nset ylabel 'rho - rho_exact'\n"
              "set title 'error (each against the exact value of its own kind)'\nplot {}\nunset multiplot\n",
              gnuplot_quote(c.name), c.t_end, top, bottom);
      plot("profiles", script, fmt::format("\n![profiles](profiles{})\n", ext));
    }
  } else {
    // VTK per solver on its own grid (written beside the slices and their picture: at 48^3 each snapshot is
    // 8 MB of base64), and mid-plane slices at t_end.
    if (distributed) written.insert(written.end(), piece_files.begin(), piece_files.end());
    if (!distributed) vtk_files = std::async(std::launch::async, [&c, &reports, &dir] {
      std::vector<std::filesystem::path> files;
      for (const auto& r : reports) {
        core::Index<D> n;
        for (int a = 0; a < D; ++a) n[a] = r.grid_cells[a];
        const core::Grid<D> grid(c.box.lo, c.box.hi, n);
        std::vector<std::pair<double, std::string>> series;
        // The snapshots other than the last are written by tasks of their own (two snapshots of 48^3 take
        // about 20 ms each), the last by this one.
        std::vector<std::future<void>> others;
        for (const auto& s : r.snapshots) {
          const std::string name = fmt::format("{}_t{:.6f}.vti", r.solver, s.t);
          auto write = [&grid, &dir, &s, name] {
            std::vector<double> error(s.grid_rho.size());
            for (std::size_t i = 0; i < error.size(); ++i) error[i] = s.grid_rho[i] - s.grid_exact[i];
            write_file_atomic(dir / name, [&](std::ostream& out) {
              write_vti_appended<D>(
                  out, grid, {{"rho", s.grid_rho}, {"rho_exact", s.grid_exact}, {"error", error}}, s.t);
            });
          };
          if (&s != &r.snapshots.back())
            others.push_back(std::async(std::launch::async, write));
          else
            write();
          files.push_back(dir / name);
          series.emplace_back(s.t, name);
        }
        for (auto& f : others) f.get();
        if (!series.empty()) {
          write_file_atomic(dir / (r.solver + ".pvd"), pvd_document(series));
          files.push_back(dir / (r.solver + ".pvd"));
        }
      }
      return files;
    });
    for (const auto& r : reports)
      if (!r.snapshots.empty())
        report += fmt::format(
            "\nFields of {0}: [{0}.pvd]({0}.pvd) (ParaView: rho, rho_exact, error per cell)\n", r.solver);
    std::string panels;
    int rows = 0;
    for (const auto& r : reports) {
      if (r.snapshots.empty() || r.snapshots.back().t != c.t_end) continue;
      const Snapshot& s = r.snapshots.back();
      const bool on_ref = reference && !s.ref_rho.empty();
      const std::vector<int> cells = on_ref ? ref_cells : r.grid_cells;
      // The mid-plane only: the picture's data, and its colour ranges.
      const std::vector<double> rho = distributed ? planes.at(r.solver).first
                                                  : mid_plane<D>(cells, on_ref ? s.ref_rho : s.grid_rho);
      const std::vector<double> exact =
          distributed ? planes.at(r.solver).second
                      : mid_plane<D>(cells, on_ref ? reference->exact.at(c.t_end) : s.grid_exact);
      std::vector<double> error(rho.size());
      double emax = 0;
      for (std::size_t i = 0; i < rho.size(); ++i) {
        error[i] = rho[i] - exact[i];
        emax = std::max(emax, std::abs(error[i]));
      }
      if (!(emax > 0)) emax = 1e-300;
      // Density and exact share one colour range, so that the two panels of a row compare by colour.
      const auto [rlo, rhi] = std::minmax_element(rho.begin(), rho.end());
      const auto [xlo, xhi] = std::minmax_element(exact.begin(), exact.end());
      const double lo = std::min(*rlo, *xlo), hi = std::max({*rhi, *xhi, lo + 1e-300});
      // An SVG embeds `with image` as a bitmap of one pixel a cell, marked for browsers to scale it without
      // smoothing (compare/gnuplot.hpp); other viewers may smooth it anyway (librsvg does). Up to 32 x 32 cells,
      // where a cell spans 8 screen pixels or more, each cell is drawn as its own rectangle (`pixels`, about
      // 150 bytes a cell) instead; at 48 x 48 that cost gnuplot 20 to 30 ms more than the bitmap.
      const char* cells_as = format == PictureFormat::kSvg && rho.size() <= kSvgRectangleCells ? " pixels" : "";
      const std::string base = fmt::format("slice_{}", r.solver);
      put(base + "_rho.csv", slice_csv<D>(cells, c.box, rho));
      put(base + "_exact.csv", slice_csv<D>(cells, c.box, exact));
      put(base + "_error.csv", slice_csv<D>(cells, c.box, error));
      for (const auto& [what, label] :
           {std::pair<std::string, std::string>{"rho", "density"}, {"exact", "exact"}, {"error", "error"}})
        panels += fmt::format(
            "set title {}\n{}plot {} using 1:2:3 with image{} notitle\n",
            gnuplot_quote(fmt::format("{}: {}{}", r.solver, label, what == "error" ? " (rho - exact)" : "")),
            what == "error" ? fmt::format("set palette defined (-1 'blue', 0 'white', 1 'red')\n"
                                          "set cbrange [{:.6e}:{:.6e}]\n",
                                          -emax, emax)
                            : fmt::format("set palette rgbformulae 33,13,10\nset cbrange [{:.6e}:{:.6e}]\n", lo, hi),
            gnuplot_quote(base + "_" + what + ".csv"), cells_as);
      ++rows;
    }
    if (rows > 0) {
      const std::string where = D == 3 ? "mid-plane z slice" : "the plane";
      const std::string script =
          picture_header(format, "slices", 1200, 380 * rows) +
          fmt::format(
              "set size ratio -1\nset xlabel 'x'\nset ylabel 'y'\nunset key\nset autoscale xfix\nset autoscale yfix\n"
              "set multiplot layout {},3 title {}\n{}unset multiplot\n",
              rows, gnuplot_quote(fmt::format("{}: {} at t = {:g}", c.name, where, c.t_end)), panels);
      plot("slices", script,
           fmt::format("\n![slices](slices{})\n\nSlices: {} at t = {:g}; one row per method: its density, the "
                       "exact cell averages, the error.\n",
                       ext, where, c.t_end));
    }
  }

  if (vtk_files.valid())
    for (auto& f : vtk_files.get()) written.push_back(std::move(f));
  // The pictures' lines, last first so that the earlier places stay where they were.
  for (auto p = pictures.rbegin(); p != pictures.rend(); ++p) {
    const std::filesystem::path picture = p->picture.get();
    if (picture.empty()) continue;
    report.insert(p->report_at, p->text);
    written.insert(written.begin() + static_cast<std::ptrdiff_t>(p->written_at), picture);
  }
  if (!c.output.pictures)
    report += "\nPictures not drawn (`output.pictures = false`): `gnuplot NAME.gp` in this folder draws each one.\n";
  report += "\n## Settings\n\n";
  for (const auto& r : reports) {
    report += fmt::format("- **{}**: {}; grid {}; {} steps, {} stage evaluations", r.solver, r.settings,
                          fmt::join(r.grid_cells, " x "), r.steps, r.stage_evaluations);
    for (const auto& e : r.extras) report += fmt::format("; {} {:.4g}", e.key, e.value);
    if (!r.cfl_regime.empty()) report += "; CFL regime: " + r.cfl_regime;
    report += "\n";
  }
  for (const auto& r : reports)
    if (r.cfl_regime == "unstable")
      report += fmt::format("\n**Warning: {} ran above its linear stability limit** (--allow-unstable or a fixed "
                            "step): its numbers measure an unstable run.\n",
                            r.solver);
    else if (r.cfl_regime == "above TVD bound")
      report += fmt::format("\n**Note: {} ran above the TVD bound of its limiter** (linearly stable, but new "
                            "extrema may appear: see min and max).\n",
                            r.solver);
  report +=
      "\nFiles: summary.json (every number above), mass.csv (mass history of every method), the CSV or VTK "
      "fields, and the gnuplot scripts (*.gp) that drew the pictures.\n";
  put("report.md", report);
  return written;
}

#define MASSLAB_INSTANTIATE(D)                                                              \
  template std::vector<std::filesystem::path> write_run_outputs<D>(                         \
      const core::Case<D>&, const std::vector<SolverReport>&, const std::filesystem::path&, \
      const ReferenceGrid<D>*, const core::Communicator*, GnuplotPool*);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE

}  // namespace masslab::compare
