// gnuplot as a child process with no shell in between.
#include "compare/gnuplot.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <iterator>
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

namespace {

constexpr int kBackgroundNice = 19;  // a gnuplot started ahead: the lowest priority

// The cairo terminal drawn once into /dev/null: its fonts are loaded before the real picture is asked for. On
// 8 x 8 pixels: most of a 640 x 480 warm-up went into encoding the PNG (12 ms of CPU of 36, while the run steps);
// the pictures drawn after it take as long either way. The SVG terminal loads no fonts: choosing it is all.
constexpr char kPngWarmUp[] =
    "set terminal pngcairo size 8,8 noenhanced font ',10'\nset output '/dev/null'\nplot x\nset output\n";
constexpr char kSvgWarmUp[] = "set terminal svg\n";

// Embedded bitmaps scaled without smoothing (CSS image-rendering), placed as the first child of the <svg>
// element.
constexpr char kCrispImages[] = "\n<style>image { image-rendering: pixelated; }</style>";

bool send_all(int fd, const std::string& text) {
  for (std::size_t sent = 0; sent < text.size();) {
    const ssize_t n = ::send(fd, text.data() + sent, text.size() - sent, MSG_NOSIGNAL);  // no SIGPIPE
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

std::unique_ptr<GnuplotProcess> GnuplotProcess::start(const std::filesystem::path& dir, bool background,
                                                      PictureFormat format) {
  int ends[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, ends) != 0) return nullptr;
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attributes;
  posix_spawn_file_actions_init(&actions);
  posix_spawnattr_init(&attributes);
  posix_spawn_file_actions_adddup2(&actions, ends[1], 0);  // the copy on 0 is not close-on-exec
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  if (!dir.empty()) posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  for (int s : {SIGINT, SIGTERM, SIGPIPE, SIGUSR1, SIGUSR2}) sigaddset(&defaults, s);
  posix_spawnattr_setsigmask(&attributes, &none);
  posix_spawnattr_setsigdefault(&attributes, &defaults);
  posix_spawnattr_setpgroup(&attributes, 0);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  char* const argv[] = {const_cast<char*>("gnuplot"), nullptr};
  pid_t pid = -1;
  const int spawned = ::posix_spawnp(&pid, "gnuplot", &actions, &attributes, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  ::close(ends[1]);
  if (spawned != 0) {
    ::close(ends[0]);
    return nullptr;
  }
  std::unique_ptr<GnuplotProcess> p(new GnuplotProcess(pid, ends[0]));
  if (background) {
    // Started ahead, it must not take CPU from the run's threads: it loads its libraries and fonts on cores they
    // leave idle (at 48^3 on 2 threads, two warm-ups at normal priority slowed the stepping by 20 %; niceness 10
    // left 48^3 at 0.41 s and 24^3 at 0.122 s, 19 at 0.40 s and 0.119 s).
    ::setpriority(PRIO_PROCESS, static_cast<id_t>(pid), kBackgroundNice);
  }
  send_all(p->input_, format == PictureFormat::kSvg ? kSvgWarmUp : kPngWarmUp);  // a failure shows in draw()
  return p;
}

GnuplotProcess::~GnuplotProcess() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGTERM);
  ::close(input_);
  while (::waitpid(pid_, nullptr, 0) < 0 && errno == EINTR) {
  }
}

bool GnuplotProcess::draw(const std::string& script, const std::filesystem::path& dir) {
  if (pid_ <= 0) return false;
  const std::string cd =
      dir.empty() ? std::string() : fmt::format("cd {}\n", gnuplot_quote(std::filesystem::absolute(dir).string()));
  const bool sent = send_all(input_, fmt::format("{}load {}\n", cd, gnuplot_quote(script)));
  ::close(input_);  // end of input: gnuplot exits once the script is drawn
  int status = 0;
  pid_t waited;
  while ((waited = ::waitpid(pid_, &status, 0)) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  return sent && waited > 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

GnuplotPool::GnuplotPool(int processes, PictureFormat format) {
  if (!gnuplot_available()) return;
  for (int k = 0; k < processes; ++k)
    if (auto p = GnuplotProcess::start({}, true, format)) ready_.push_back(std::move(p));
}

std::unique_ptr<GnuplotProcess> GnuplotPool::take() {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (ready_.empty()) return nullptr;
  auto p = std::move(ready_.back());
  ready_.pop_back();
  return p;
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

std::string picture_extension(PictureFormat format) {
  return format == PictureFormat::kSvg ? ".svg" : ".png";
}

std::string picture_terminal(PictureFormat format, int width, int height, const std::string& font) {
  return format == PictureFormat::kSvg
             ? fmt::format("set terminal svg size {},{} noenhanced font {} background '#ffffff'\n", width, height,
                           gnuplot_quote(font))
             : fmt::format("set terminal pngcairo size {},{} noenhanced font {}\n", width, height, gnuplot_quote(font));
}

std::string gnuplot_temporary(const std::string& stem, PictureFormat format) {
  return fmt::format("{}{}.tmp{}", stem, picture_extension(format), static_cast<long>(::getpid()));
}

namespace {

// The SVG at `path` with kCrispImages inside its <svg> element, when it embeds a bitmap; false when it cannot
// be read or written.
bool mark_crisp_images(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string svg((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) return false;
  if (svg.find("<image") == std::string::npos) return true;
  const std::size_t root = svg.find("<svg");
  const std::size_t end = root == std::string::npos ? root : svg.find('>', root);
  if (end == std::string::npos) return false;
  svg.insert(end + 1, kCrispImages);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << svg;
  return static_cast<bool>(out.flush());
}

}  // namespace

std::filesystem::path plot_picture(const std::filesystem::path& dir, const std::string& stem,
                                   const std::string& script, PictureFormat format, GnuplotPool* pool) {
  write_file_atomic(dir / (stem + ".gp"), script);
  if (!gnuplot_available()) return {};
  const std::string name = dir.string();
  auto ready = pool && name.find_first_of("\r\n") == std::string::npos ? pool->take() : nullptr;
  const bool started_ahead = ready != nullptr;  // in masslab's working directory: it changes to dir
  const auto gnuplot = started_ahead ? std::move(ready) : GnuplotProcess::start(dir, false, format);
  const std::filesystem::path tmp = dir / gnuplot_temporary(stem, format),
                              picture = dir / (stem + picture_extension(format));
  std::error_code ec;
  if (gnuplot && gnuplot->draw(stem + ".gp", started_ahead ? dir : std::filesystem::path()) &&
      std::filesystem::exists(tmp) && (format != PictureFormat::kSvg || mark_crisp_images(tmp))) {
    std::filesystem::rename(tmp, picture, ec);
    if (!ec) return picture;
  }
  std::filesystem::remove(tmp, ec);
  return {};
}

}  // namespace masslab::compare
