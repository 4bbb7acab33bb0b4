// Run outputs (DESIGN.md section 6): summary.json, mass.csv, 1D field CSVs (x,rho,rho_exact) and report.md.
// Every file is written to a temporary name in the same folder and renamed, so a failed run leaves no half file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "compare/fv_run.hpp"
#include "core/case.hpp"

namespace masslab::compare {

void write_file_atomic(const std::filesystem::path& path, const std::string& content);

std::string summary_json(const std::string& case_name, const std::vector<SolverReport>& reports);

template <int D>
std::vector<std::filesystem::path> write_run_outputs(const core::Case<D>& c, const std::vector<SolverReport>& reports,
                                                     const std::filesystem::path& dir);

}  // namespace masslab::compare
