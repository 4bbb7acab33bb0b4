// gnuplot without a shell: the script is a file in the output folder, gnuplot runs as a child process
// (posix_spawnp, reading commands from a socket: `load 'STEM.gp'`), so no folder or case name is ever parsed by
// a shell; strings inside the script are single-quoted with gnuplot's own escape (a quote doubled), so a name
// cannot end a string and run gnuplot code.
#pragma once

#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace masslab::compare {

// True when a gnuplot executable is on PATH (searched directly, no shell).
bool gnuplot_available();

// One gnuplot child reading its commands from a socket, started before its script exists: the exec, the
// libraries and the cairo terminal's fonts (about 50 of the 60 to 90 ms a picture takes here) are loaded while
// the run is stepping, and draw() is left with the drawing. It runs in a process group of its own (a Ctrl-C at
// the terminal stops masslab, which still writes its pictures, and not gnuplot), its output discarded.
class GnuplotProcess {
 public:
  // Started in dir, or in masslab's working directory when dir is empty; nullptr when gnuplot cannot be
  // started. background: started ahead of its script, at the lowest priority (niceness 19) so that its start-up
  // runs on cores the run leaves idle; it keeps that priority while it draws.
  static std::unique_ptr<GnuplotProcess> start(const std::filesystem::path& dir = {}, bool background = false);
  GnuplotProcess(const GnuplotProcess&) = delete;
  GnuplotProcess& operator=(const GnuplotProcess&) = delete;
  // A process never asked to draw is stopped and waited for.
  ~GnuplotProcess();

  // Changes to dir (when not empty), loads `script` (a file there), ends gnuplot's input and waits for it:
  // true on exit status 0. Once.
  bool draw(const std::string& script, const std::filesystem::path& dir = {});

 private:
  GnuplotProcess(int pid, int input) : pid_(pid), input_(input) {}
  int pid_;
  int input_;
};

// gnuplot processes started ahead for a run's pictures. take() hands out one of them, or nullptr when all are
// taken; safe from several threads.
class GnuplotPool {
 public:
  // Starts `processes` of them when gnuplot is on PATH (none otherwise).
  explicit GnuplotPool(int processes);
  std::unique_ptr<GnuplotProcess> take();

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<GnuplotProcess>> ready_;
};

// s as a gnuplot single-quoted string literal: 'it''s'. Newlines become spaces (a script line stays one
// line).
std::string gnuplot_quote(const std::string& s);

// Writes `script` to dir/<stem>.gp and runs it; the script must write its picture to the name returned by
// gnuplot_temporary(stem), which is renamed to dir/<stem>.png once gnuplot succeeds (no half picture is
// left). Returns the picture's path, or an empty path when gnuplot is missing or failed. pool: processes
// started ahead (used unless dir's name holds a line break, which a gnuplot string cannot), or nullptr to
// start one now.
std::filesystem::path plot_png(const std::filesystem::path& dir, const std::string& stem,
                               const std::string& script, GnuplotPool* pool = nullptr);
std::string gnuplot_temporary(const std::string& stem);

}  // namespace masslab::compare
