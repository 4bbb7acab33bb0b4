// Run outputs (DESIGN.md section 6) for one solver (`run`) or several side by side (`compare`): summary.json,
// mass.csv (the mass history of every solver), 1D field CSVs (x, rho, rho_exact per solver and snapshot),
// 2D/3D VTK ImageData with a .pvd series per solver, pictures through gnuplot (1D profiles against exact with
// an error panel; 2D/3D mid-plane slices, one row per solver with solution, exact and error; |mass drift|
// against time on a log axis) and report.md. Every file is written to a temporary name in the same folder and
// renamed, so a failed run leaves no half file.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "compare/gnuplot.hpp"
#include "compare/measure.hpp"
#include "core/case.hpp"

namespace masslab::compare {

void write_file_atomic(const std::filesystem::path& path, const std::string& content);
// The same for content that `write` streams to the file (a field of 256^3 cells, never copied into a string).
void write_file_atomic(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

std::string summary_json(const std::string& case_name, const std::vector<SolverReport>& reports,
                         const std::vector<int>& reference_cells = {});

// reference: the grid every solver was also measured on (compare), or nullptr (run). comm: a distributed run,
// called on every rank with its reports (snapshots of its block): each rank writes its VTK pieces, rank 0 the
// .pvti and .pvd that join them and every other file (the mid-plane slices gathered from the ranks that hold
// them); the list of files is rank 0's, empty elsewhere. pictures: gnuplot processes started for dir before the
// run (nullptr: each picture starts its own).
template <int D>
std::vector<std::filesystem::path> write_run_outputs(const core::Case<D>& c,
                                                     const std::vector<SolverReport>& reports,
                                                     const std::filesystem::path& dir,
                                                     const ReferenceGrid<D>* reference = nullptr,
                                                     const core::Communicator* comm = nullptr,
                                                     GnuplotPool* pictures = nullptr);

}  // namespace masslab::compare
