// gnuplot as a child process with no shell in between.
#include "compare/gnuplot.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <sstream>
#include <system_error>

#include "compare/output.hpp"

namespace masslab::compare {

bool gnuplot_available() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string d; std::getline(dirs, d, ':');) {
    const std::filesystem::path p =
        (d.empty() ? std::filesystem::path(".") : std::filesystem::path(d)) / "gnuplot";
    if (::access(p.c_str(), X_OK) == 0) return true;
  }
  return false;
}

bool run_gnuplot(const std::filesystem::path& dir, const std::string& script) {
  const std::string d = dir.string(), s = script;
  const pid_t pid = ::fork();
  if (pid < 0) return false;
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec.
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) {
      ::dup2(null, 1);
      ::dup2(null, 2);
    }
    if (::chdir(d.c_str()) != 0) ::_exit(126);
    char* const argv[] = {const_cast<char*>("gnuplot"), const_cast<char*>(s.c_str()), nullptr};
    ::execvp("gnuplot", argv);
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return false;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

std::string gnuplot_quote(const std::string& s) {
  std::string q(1, '\'');
  q.reserve(s.size() + 8);
  for (char c : s) {
    if (c == '\'') q.push_back('\'');  // doubled below
    q.push_back(c == '\n' || c == '\r' ? ' ' : c);
  }
  q.push_back('\'');
  return q;
}

std::string gnuplot_temporary(const std::string& stem) {
  return fmt::format("{}.png.tmp{}", stem, static_cast<long>(::getpid()));
}

std::filesystem::path plot_png(const std::filesystem::path& dir, const std::string& stem,
                               const std::string& script) {
  write_file_atomic(dir / (stem + ".gp"), script);
  if (!gnuplot_available()) return {};
  const std::filesystem::path tmp = dir / gnuplot_temporary(stem), png = dir / (stem + ".png");
  std::error_code ec;
  if (run_gnuplot(dir, stem + ".gp") && std::filesystem::exists(tmp)) {
    std::filesystem::rename(tmp, png, ec);
    if (!ec) return png;
  }
  std::filesystem::remove(tmp, ec);
  return {};
}

}  // namespace masslab::compare
