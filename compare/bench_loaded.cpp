// The loaded rounds of `masslab bench --throughput --loaded`: 1 and N threads interleaved next to a busy
// loop.
#include "compare/bench_loaded.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <stdexcept>

#include "compare/bench.hpp"
#include "compare/bench_busy_loop.hpp"
#include "compare/json_writer.hpp"
#include "compare/openmp_start.hpp"
#include "compare/sph_bench.hpp"

namespace masslab::compare {

LoadedStudy loaded_study(const std::function<double(int)>& wall, const LoadedOptions& o) {
  if (o.threads < 1 || o.rounds < 1 || !(o.limit_s > 0))
    throw std::invalid_argument("loaded_study: threads, rounds and the time limit must be positive");
  LoadedStudy s;
  s.threads = o.threads;
  s.wait_policy = wait_policy();
  const LoadedCpus cpus;  // the benchmark on two CPUs; the child narrows its own mask to the second
  s.busy_cpu = cpus.busy_cpu();
  s.bench_cpus = cpus.bench_cpus();
  BusyLoop busy(o.limit_s, s.busy_cpu);
  s.busy_pid = busy.pid();
  auto stopped = [&] { return o.stop && o.stop(); };
  // One call of each count first, not counted: the first pays for the thread pool, page faults and caches.
  for (int threads : {1, o.threads})
    if (!stopped()) wall(threads);
  for (int r = 0; r < o.rounds && !s.interrupted; ++r) {
    LoadedRound round;
    // Odd rounds start with N threads: a drift of the machine's load favours neither count.
    for (int k = 0; k < 2; ++k) {
      if (stopped()) {
        s.interrupted = true;
        break;
      }
      const bool one = (k == 0) == (r % 2 == 0);
      (one ? round.t1_s : round.tn_s) = wall(one ? 1 : o.threads);
    }
    if (s.interrupted) break;
    if (!busy.running()) {  // the limit ended the load during this round: it does not count
      s.busy_loop_ended = true;
      break;
    }
    round.ratio = round.tn_s / round.t1_s;
    s.rounds.push_back(round);
  }
  std::vector<double> ratios;
  for (const auto& r : s.rounds) ratios.push_back(r.ratio);
  if (!ratios.empty()) {
    std::sort(ratios.begin(), ratios.end());
    const std::size_t m = ratios.size();
    s.ratio_median = m % 2 ? ratios[m / 2] : 0.5 * (ratios[m / 2 - 1] + ratios[m / 2]);
    s.ratio_max = ratios.back();
  }
  return s;
}

template <int D>
double throughput_wall(const core::Case<D>& c, const std::string& solver, int threads, long steps,
                       int repeats) {
  if (solver == "sph") {
    const auto t = sph_throughput(c, threads, repeats);
    return t.cell_build_s + t.density_s;
  }
  const int previous = omp_get_max_threads();
  omp_set_num_threads(threads);
  const double wall = fv_throughput(c, steps, repeats).wall_s;
  omp_set_num_threads(previous);
  return wall;
}

std::string throughput_what(const std::string& solver) {
  return solver == "sph" ? "sph summation density" : "fv throughput";
}

template double throughput_wall<1>(const core::Case<1>&, const std::string&, int, long, int);
template double throughput_wall<2>(const core::Case<2>&, const std::string&, int, long, int);
template double throughput_wall<3>(const core::Case<3>&, const std::string&, int, long, int);

namespace {

std::string where(const LoadedStudy& s) {
  if (!s.busy_cpu) return "busy loop unpinned (one CPU allowed)";
  return fmt::format("busy loop on CPU {}, benchmark on CPUs {}", *s.busy_cpu, fmt::join(s.bench_cpus, ","));
}

}  // namespace

std::string loaded_text(const std::string& what, const LoadedStudy& s) {
  std::string out = fmt::format("{}: loaded ({}; {})\n", what, where(s), s.wait_policy);
  for (std::size_t k = 0; k < s.rounds.size(); ++k) {
    const auto& r = s.rounds[k];
    out += fmt::format("  round {}: 1 thread {:.4g} s, {} threads {:.4g} s, ratio {:.3f}\n", k + 1, r.t1_s,
                       s.threads, r.tn_s, r.ratio);
  }
  if (s.rounds.empty())
    out += "  no round finished\n";
  else
    out +=
        fmt::format("  loaded ratio t{}/t1: median {:.3f}, worst {:.3f} of {} round{} (target <= 1.2)\n",
                    s.threads, s.ratio_median, s.ratio_max, s.rounds.size(), s.rounds.size() == 1 ? "" : "s");
  if (s.busy_loop_ended) out += "  the busy loop's time limit (--budget-s) ended the rounds early\n";
  if (s.interrupted) out += "  interrupted: the rounds above were measured\n";
  return out;
}

std::string loaded_json(const std::string& case_name, const std::string& what, const LoadedStudy& s) {
  JsonWriter w;
  w.begin_object().field("case", case_name).key("loaded").begin_object();
  w.field("benchmark", what).field("threads", s.threads).field("wait_policy", s.wait_policy);
  w.field("busy_pid", s.busy_pid);
  w.key("busy_cpu");
  if (s.busy_cpu)
    w.value(*s.busy_cpu);
  else
    w.value(std::optional<double>{});
  w.key("bench_cpus").begin_array();
  for (int c : s.bench_cpus) w.value(c);
  w.end_array().key("rounds").begin_array();
  for (const auto& r : s.rounds)
    w.begin_object().field("t1_s", r.t1_s).field("tn_s", r.tn_s).field("ratio", r.ratio).end_object();
  w.end_array();
  w.field("ratio_median", s.rounds.empty() ? std::optional<double>{} : std::optional<double>{s.ratio_median});
  w.field("ratio_max", s.rounds.empty() ? std::optional<double>{} : std::optional<double>{s.ratio_max});
  w.field("busy_loop_ended", s.busy_loop_ended).field("interrupted", s.interrupted);
  w.end_object().end_object();
  return w.str() + "\n";
}

}  // namespace masslab::compare
