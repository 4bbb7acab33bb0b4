// Runs the built masslab executable from a test through popen: exit code, stdout and stderr kept apart (stderr
// through a file in `dir`). The arguments are one shell word string: tests quote what needs it.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#ifndef MASSLAB_EXECUTABLE
#error "MASSLAB_EXECUTABLE must be defined by the build"
#endif

namespace masslab::tests {

struct CommandResult {
  int code = -1;
  std::string out, err;
};

// The whole file, as bytes ("" where it cannot be read).
inline std::string file_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline CommandResult masslab_command(const std::string& args, const std::filesystem::path& dir) {
  const auto err_file = dir / "stderr.txt";
  const std::string cmd = std::string(MASSLAB_EXECUTABLE) + " " + args + " 2>" + err_file.string();
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("popen failed: " + cmd);
  std::string out;
  std::array<char, 512> buf;
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, file_text(err_file)};
}

}  // namespace masslab::tests
