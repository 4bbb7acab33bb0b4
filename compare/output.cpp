// Output files, each written atomically.
#include "compare/output.hpp"

#include <unistd.h>

#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include "compare/gnuplot.hpp"
#include "compare/json_writer.hpp"
#include "compare/vtk_writer.hpp"

namespace masslab::compare {

void write_file_atomic(const std::filesystem::path& path, const std::string& content) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  const std::filesystem::path tmp = path.string() + fmt::format(".tmp{}", static_cast<long>(::getpid()));
  {
    std::ofstream f(tmp, std::ios::binary);
    f << content;
    f.close();
    if (!f) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw std::runtime_error("cannot write " + path.string());
    }
  }
  std::filesystem::rename(tmp, path);
}

std::string summary_json(const std::string& case_name, const std::vector<SolverReport>& reports) {
  JsonWriter w;
  w.begin_object().field("case", case_name).key("solvers").begin_object();
  for (const auto& r : reports) {
    w.key(r.solver).begin_object();
    w.field("settings", r.settings)
        .field("L1", r.norms.L1)
        .field("L2", r.norms.L2)
        .field("Linf", r.norms.Linf)
        .field("rel_L1", r.norms.rel_L1)
        .field("rel_L2", r.norms.rel_L2)
        .field("rel_Linf", r.norms.rel_Linf)
        .field("mass_drift", r.mass_drift)
        .field("outflow", r.outflow)
        .field("mass_balance", r.mass_balance)
        .field("min", r.min)
        .field("max", r.max)
        .field("steps", r.steps)
        .field("cells", r.cells)
        .field("stage_evaluations", r.stage_evaluations)
        .field("wall_s", r.wall_s)
        .field("cell_updates_per_s", r.cell_updates_per_s)
        .field("cell_stage_updates_per_s", r.cell_stage_updates_per_s)
        .field("cfl_used", r.cfl_used)
        .field("cfl_stability_limit", r.stability_limit);
    if (r.particle_norms) {
      w.key("particle").begin_object();
      w.field("L1", r.particle_norms->L1).field("L2", r.particle_norms->L2).field("Linf", r.particle_norms->Linf);
      w.field("rel_L1", r.particle_norms->rel_L1).field("rel_L2", r.particle_norms->rel_L2);
      w.field("rel_Linf", r.particle_norms->rel_Linf).end_object();
      w.field("particles", r.particles).field("pair_interactions_per_s", r.pair_interactions_per_s);
    }
    if (r.volume_consistency) w.field("volume_consistency", *r.volume_consistency);
    if (r.particle_mass_drift) w.field("particle_mass_drift", *r.particle_mass_drift);
    w.end_object();
  }
  w.end_object().end_object();
  return w.str() + "\n";
}

template <int D>
std::vector<std::filesystem::path> write_run_outputs(const core::Case<D>& c, const std::vector<SolverReport>& reports,
                                                     const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> written;
  auto put = [&](const std::string& name, const std::string& content) {
    write_file_atomic(dir / name, content);
    written.push_back(dir / name);
  };
  put("summary.json", summary_json(c.name, reports));

  std::string mass = "t,solver,mass,mass_drift\n";
  for (const auto& r : reports)
    for (const auto& m : r.mass_series) mass += fmt::format("{:.17g},{},{:.17g},{:.6e}\n", m.t, r.solver, m.mass, m.drift);
  put("mass.csv", mass);

  std::string report = fmt::format("# {}\n\n{}\n\n", c.name, c.description);
  report += "| solver | settings | L1 | L2 | Linf | rel L1 | mass drift | steps | wall s | cell-stage updates/s |\n";
  report += "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const auto& r : reports)
    report += fmt::format("| {} | {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.1e} | {} | {:.3g} | {:.3g} |\n", r.solver,
                          r.settings, r.norms.L1, r.norms.L2, r.norms.Linf, r.norms.rel_L1, r.mass_drift, r.steps,
                          r.wall_s, r.cell_stage_updates_per_s);
  if constexpr (D == 1) {
    report += "\nProfiles (cell averages against exact cell averages):\n\n";
    std::string plots;  // gnuplot commands, one curve pair per snapshot
    for (const auto& r : reports)
      for (const auto& s : r.snapshots) {
        std::string csv = "x,rho,rho_exact\n";
        for (std::size_t i = 0; i < s.x.size(); ++i)
          csv += fmt::format("{:.17g},{:.17g},{:.17g}\n", s.x[i], s.rho[i], s.rho_exact[i]);
        const std::string name = fmt::format("{}_t{:.6f}.csv", r.solver, s.t);
        put(name, csv);
        report += fmt::format("- t = {:g}: [{}]({})\n", s.t, name, name);
        plots += fmt::format("{}{} using 1:2 with linespoints pt 7 ps 0.4 title {}, {} using 1:3 with lines "
                             "dt 2 lw 2 title {}",
                             plots.empty() ? "" : ", ", gnuplot_quote(name),
                             gnuplot_quote(fmt::format("{} t={:g}", r.solver, s.t)), gnuplot_quote(name),
                             gnuplot_quote(fmt::format("exact t={:g}", s.t)));
      }
    if (!plots.empty()) {
      const std::string script = fmt::format(
          "set terminal pngcairo size 1000,600 noenhanced\nset output {}\nset datafile separator ','\nset key outside\n"
          "set xlabel 'x'\nset ylabel 'rho'\nset title {}\nplot {}\n",
          gnuplot_quote(gnuplot_temporary("profiles")), gnuplot_quote(c.name), plots);
      written.push_back(dir / "profiles.gp");
      if (const auto png = plot_png(dir, "profiles", script); !png.empty()) {
        written.push_back(png);
        report += "\n![profiles](profiles.png)\n";
      }
    }
  } else {
    // 2D/3D: VTK ImageData per snapshot and a ParaView time series (.pvd).
    for (const auto& r : reports) {
      // FV fields live on the FV cells; SPH snapshots are projected on sph.grid.
      core::Index<D> n;
      for (int a = 0; a < D; ++a) n[a] = r.solver == "sph" ? c.sph.grid[a] : c.fv.cells[a];
      const core::Grid<D> grid(c.box.lo, c.box.hi, n);
      std::vector<std::pair<double, std::string>> series;
      for (const auto& s : r.snapshots) {
        std::vector<double> error(s.rho.size());
        for (std::size_t i = 0; i < error.size(); ++i) error[i] = s.rho[i] - s.rho_exact[i];
        const std::string name = fmt::format("{}_t{:.6f}.vti", r.solver, s.t);
        put(name, vti_document<D>(grid, {{"rho", s.rho}, {"rho_exact", s.rho_exact}, {"error", error}}, s.t));
        series.emplace_back(s.t, name);
      }
      if (!series.empty()) {
        put(r.solver + ".pvd", pvd_document(series));
        report += fmt::format("\nFields: [{0}.pvd]({0}.pvd) (open in ParaView: rho, rho_exact, error per cell)\n",
                              r.solver);
      }
    }
  }
  put("report.md", report);
  return written;
}

template std::vector<std::filesystem::path> write_run_outputs<1>(const core::Case<1>&, const std::vector<SolverReport>&,
                                                                 const std::filesystem::path&);
template std::vector<std::filesystem::path> write_run_outputs<2>(const core::Case<2>&, const std::vector<SolverReport>&,
                                                                 const std::filesystem::path&);
template std::vector<std::filesystem::path> write_run_outputs<3>(const core::Case<3>&, const std::vector<SolverReport>&,
                                                                 const std::filesystem::path&);

}  // namespace masslab::compare
