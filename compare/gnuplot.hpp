// gnuplot without a shell: the script is a file in the output folder, gnuplot runs there as a child process
// (fork, chdir, execvp), so no folder or case name is ever parsed by a shell; strings inside the script are
// single-quoted with gnuplot's own escape (a quote doubled), so a name cannot end a string and run gnuplot
// code.
#pragma once

#include <filesystem>
#include <string>

namespace masslab::compare {

// True when a gnuplot executable is on PATH (searched directly, no shell).
bool gnuplot_available();

// Runs `gnuplot script` with `dir` as working directory, its output discarded; true on exit status 0.
bool run_gnuplot(const std::filesystem::path& dir, const std::string& script);

// s as a gnuplot single-quoted string literal: 'it''s'. Newlines become spaces (a script line stays one
// line).
std::string gnuplot_quote(const std::string& s);

// Writes `script` to dir/<stem>.gp and runs it; the script must write its picture to the name returned by
// gnuplot_temporary(stem), which is renamed to dir/<stem>.png once gnuplot succeeds (no half picture is
// left). Returns the picture's path, or an empty path when gnuplot is missing or failed.
std::filesystem::path plot_png(const std::filesystem::path& dir, const std::string& stem,
                               const std::string& script);
std::string gnuplot_temporary(const std::string& stem);

}  // namespace masslab::compare
