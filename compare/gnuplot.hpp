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

#include "core/picture_format.hpp"

namespace masslab::compare {

using core::PictureFormat;

// True when a gnuplot executable is on PATH (searched directly, no shell).
bool gnuplot_available();

// One gnuplot child reading its commands from a socket, started before its script exists: the exec, the
// libraries and, for PNG, the cairo terminal's fonts (about 50 of the 60 to 90 ms a PNG picture takes here) are
// loaded while the run is stepping, and draw() is left with the drawing. It runs in a process group of its own (a Ctrl-C at
// the terminal stops masslab, which still writes its pictures, and not gnuplot), its output discarded.
class GnuplotProcess {
 public:
  // Started in dir, or in masslab's working directory when dir is empty; nullptr when gnuplot cannot be
  // started. background: started ahead of its script, at the lowest priority (niceness 19) so that its start-up
  // runs on cores the run leaves idle; it keeps that priority while it draws.
  // format: the terminal whose start-up (pngcairo's fonts; SVG has next to none) is done ahead.
  static std::unique_ptr<GnuplotProcess> start(const std::filesystem::path& dir = {}, bool background = false,
                                               PictureFormat format = PictureFormat::kPng);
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
  // Starts `processes` of them, for pictures in `format`, when gnuplot is on PATH (none otherwise).
  GnuplotPool(int processes, PictureFormat format);
  std::unique_ptr<GnuplotProcess> take();

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<GnuplotProcess>> ready_;
};

// s as a gnuplot single-quoted string literal: 'it''s'. Newlines become spaces (a script line stays one
// line).
std::string gnuplot_quote(const std::string& s);

// ".svg" or ".png".
std::string picture_extension(PictureFormat format);
// A script's first line: the terminal of `format` at width x height pixels, text without enhanced markup in the
// given font ("name,size"; ",10" is the default face at 10 pt). SVG: a white background (gnuplot's is none,
// which a dark viewer shows as black behind black text).
std::string picture_terminal(PictureFormat format, int width, int height, const std::string& font = ",10");

// Writes `script` to dir/<stem>.gp and runs it; the script must write its picture to the name returned by
// gnuplot_temporary(stem, format), which is renamed to dir/<stem> + picture_extension(format) once gnuplot
// succeeds (no half picture is left). An SVG's embedded bitmaps (`with image`: one pixel a cell) are marked
// to be scaled without smoothing, so that cells show as cells. Returns the picture's path, or an empty path
// when gnuplot is missing or failed. pool: processes started ahead (used unless dir's name holds a line break,
// which a gnuplot string cannot), or nullptr to start one now.
std::filesystem::path plot_picture(const std::filesystem::path& dir, const std::string& stem,
                                   const std::string& script, PictureFormat format, GnuplotPool* pool = nullptr);
std::string gnuplot_temporary(const std::string& stem, PictureFormat format);

}  // namespace masslab::compare
