// The bad-input matrix (issue 9, point 6): every line of bad_cases/cases.tsv runs the real executable,
// without a shell, in a fresh working folder, and must exit 2 within a second with exactly one line on stderr
// holding the listed text (file with line, key, value), leaving neither its --out folder nor any other file
// behind.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#ifndef MASSLAB_EXECUTABLE
#error "MASSLAB_EXECUTABLE must be defined by the build"
#endif
#ifndef MASSLAB_SOURCE_DIR
#error "MASSLAB_SOURCE_DIR must be defined by the build"
#endif

namespace {

namespace fs = std::filesystem;

// The slowest a refusal may be: input is checked before anything is allocated or run.
constexpr double kMaxSeconds = 1.0;
// A run still going after this is killed (a case that is not refused would otherwise run for minutes).
constexpr int kKillAfterMs = 20000;

struct Row {
  int line = 0;
  std::string file;                   // in bad_cases/, or "-"
  std::string command;                // as written
  std::vector<std::string> expected;  // substrings of the one stderr line
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(s);
  while (std::getline(in, field, sep)) out.push_back(field);
  return out;
}

std::vector<Row> read_manifest(const fs::path& path) {
  std::ifstream in(path);
  REQUIRE(in);
  std::vector<Row> rows;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (text.empty() || text[0] == '#') continue;
    const auto cols = split(text, '\t');
    INFO(path.string() << ":" << line << ": " << text);
    REQUIRE(cols.size() >= 3);  // file, command line, at least one expected text
    rows.push_back({line, cols[0], cols[1], std::vector<std::string>(cols.begin() + 2, cols.end())});
  }
  return rows;
}

// \n, \t and \s inside an argument.
std::string unescape(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 1 < s.size() && (s[i + 1] == 'n' || s[i + 1] == 't' || s[i + 1] == 's')) {
      out.push_back(s[i + 1] == 'n' ? '\n' : (s[i + 1] == 't' ? '\t' : ' '));
      ++i;
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = 0; (at = s.find(from, at)) != std::string::npos; at += to.size())
    s.replace(at, from.size(), to);
  return s;
}

struct Outcome {
  int status = -1;  // exit status, -1 when killed by a signal or never exited
  std::string err;  // everything written to stderr
  double seconds = 0;
};

// Runs masslab with `args` in `cwd`, stdout to /dev/null, stderr captured.
Outcome run_in(const fs::path& cwd, const std::vector<std::string>& args) {
  int pipe_fd[2];
  REQUIRE(::pipe(pipe_fd) == 0);
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    if (::chdir(cwd.c_str()) != 0) ::_exit(126);
    const int null = ::open("/dev/null", O_RDWR);
    ::dup2(null, 0);
    ::dup2(null, 1);
    ::dup2(pipe_fd[1], 2);
    ::close(pipe_fd[0]);
    ::close(pipe_fd[1]);
    std::vector<char*> argv{const_cast<char*>(MASSLAB_EXECUTABLE)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(MASSLAB_EXECUTABLE, argv.data());
    ::_exit(127);
  }
  ::close(pipe_fd[1]);
  Outcome o;
  char buf[4096];
  bool killed = false;
  for (;;) {
    const auto waited =
        std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start)
            .count();
    if (waited > kKillAfterMs && !killed) {
      ::kill(pid, SIGKILL);
      killed = true;
    }
    pollfd p{pipe_fd[0], POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    const ssize_t n = ::read(pipe_fd[0], buf, sizeof buf);
    if (n <= 0) break;  // EOF: the child (and anything it started) closed stderr
    o.err.append(buf, static_cast<std::size_t>(n));
  }
  ::close(pipe_fd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  o.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return o;
}

std::set<std::string> entries(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

}  // namespace

TEST_CASE(
    "Every malformed case file and command line of bad_cases/ exits 2 with one line, at once, leaving "
    "nothing",
    "[stress][input][matrix]") {
  const fs::path cases = fs::path(MASSLAB_SOURCE_DIR) / "tests" / "stress" / "bad_cases";
  const auto rows = read_manifest(cases / "cases.tsv");
  CHECK(rows.size() >= 30);
  const fs::path base = fs::temp_directory_path() / ("masslab_bad_cases_" + std::to_string(::getpid()));
  fs::remove_all(base);
  for (const auto& row : rows) {
    INFO("cases.tsv:" << row.line << ": " << row.file << "  " << row.command);
    if (row.file != "-") REQUIRE(fs::is_regular_file(cases / row.file));
    // A fresh working folder: relative output folders land here, so anything left behind shows.
    const fs::path work = base / ("line_" + std::to_string(row.line));
    fs::create_directories(work);
    std::ofstream(work / "regular_file") << "a regular file, not a folder\n";
    {
      std::ofstream garbage(work / "garbage.toml", std::ios::binary);
      for (int k = 0; k < 1024; ++k) garbage.put(static_cast<char>((k * 37 + 11) % 256));
      garbage.put('\0');
    }
    const auto before = entries(work);
    const fs::path out = work / "out";
    std::vector<std::string> args;
    for (const auto& token : split(row.command, ' ')) {
      if (token.empty()) continue;
      std::string a = unescape(token);
      a = replace_all(a, "{case}", (cases / row.file).string());
      a = replace_all(a, "{out}", out.string());
      a = replace_all(a, "{file}", (work / "regular_file").string());
      a = replace_all(a, "{garbage}", (work / "garbage.toml").string());
      a = replace_all(a, "{dir}", work.string());
      args.push_back(a);
    }
    const Outcome r = run_in(work, args);
    INFO("stderr: " << r.err);
    INFO("seconds: " << r.seconds);
    CHECK(r.status == 2);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK((!r.err.empty() && r.err.back() == '\n'));
    for (const auto& e : row.expected) CHECK_THAT(r.err, Catch::Contains(e));
    CHECK(r.seconds < kMaxSeconds);
    CHECK_FALSE(fs::exists(out));
    CHECK(entries(work) == before);
  }
  fs::remove_all(base);
}

TEST_CASE("The --max-steps option raises the step limit that refuses t_end = 10 at 100 steps",
          "[stress][input]") {
  // valid_1d.toml: 40 cells on [-1, 1], u = 1, CFL 0.4: t_end = 10 is 500 steps.
  const fs::path cases = fs::path(MASSLAB_SOURCE_DIR) / "tests" / "stress" / "bad_cases";
  const fs::path work = fs::temp_directory_path() / ("masslab_max_steps_" + std::to_string(::getpid()));
  fs::remove_all(work);
  fs::create_directories(work);
  const std::vector<std::string> base{"run", (cases / "valid_1d.toml").string(), "--set", "t_end=10"};
  auto with = [&](const std::string& limit, const std::string& out) {
    auto a = base;
    for (const auto& s : {std::string("--max-steps"), limit, std::string("--out"), (work / out).string()})
      a.push_back(s);
    return a;
  };
  const Outcome refused = run_in(work, with("100", "refused"));
  INFO(refused.err);
  CHECK(refused.status == 2);
  CHECK_THAT(refused.err, Catch::Contains("t_end = 10") && Catch::Contains("500 time steps") &&
                              Catch::Contains("more than the limit 100"));
  CHECK_FALSE(fs::exists(work / "refused"));
  const Outcome ran = run_in(work, with("1000", "ran"));
  INFO(ran.err);
  CHECK(ran.status == 0);
  CHECK(fs::exists(work / "ran" / "summary.json"));
  fs::remove_all(work);
}
