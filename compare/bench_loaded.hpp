// `masslab bench --throughput --loaded` (issue 10, "threads that never lose"): N threads against 1 while
// another process holds one of the two cores the benchmark runs on (compare/bench_busy_loop.hpp). After one
// uncounted call of each thread count (thread pool, page faults), rounds interleave the two counts (the order
// alternating) and keep each round's ratio t_N / t_1 of the best wall times: the acceptance is ratio <= 1.2
// in every round. A benchmark, not a test: the numbers depend on the machine.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/case.hpp"

namespace masslab::compare {

struct LoadedRound {
  double t1_s = 0, tn_s = 0, ratio = 0;  // ratio = tn_s / t1_s
};

struct LoadedStudy {
  int threads = 2;
  std::vector<LoadedRound> rounds;
  double ratio_median = 0, ratio_max = 0;
  long busy_pid = 0;            // the child, gone when loaded_study returns
  std::optional<int> busy_cpu;  // empty: nothing pinned (one CPU allowed)
  std::vector<int> bench_cpus;
  std::string wait_policy;
  bool busy_loop_ended = false;  // the busy loop's time limit came before the last round (rounds cut short)
  bool interrupted = false;      // stop() said so between two measurements
};

struct LoadedOptions {
  int threads = 2;
  int rounds = 5;
  double limit_s = 60;         // the busy loop ends after this at the latest
  std::function<bool()> stop;  // asked between measurements (Ctrl-C)
};

// `wall(threads)` runs the benchmark kernel on that many threads and returns its wall time in seconds.
LoadedStudy loaded_study(const std::function<double(int)>& wall, const LoadedOptions& o);

// The wall time of one throughput measurement on `threads` threads, for loaded_study: the FV steps of the
// case's settings (fv_throughput, fastest of `repeats`) or, for solver "sph", the cell-list build and
// summation density (sph_throughput). The OpenMP thread count is restored afterwards.
template <int D>
double throughput_wall(const core::Case<D>& c, const std::string& solver, int threads, long steps,
                       int repeats);

// What throughput_wall measures, for the printed lines: "fv throughput", "sph summation density".
std::string throughput_what(const std::string& solver);

// The printed lines (one per round, then the summary) and the JSON object of summary.json.
std::string loaded_text(const std::string& what, const LoadedStudy& s);
std::string loaded_json(const std::string& case_name, const std::string& what, const LoadedStudy& s);

}  // namespace masslab::compare
