// Native explicit Runge-Kutta stepping from a Butcher tableau.
#include "core/time_integrator.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>

#include "core/parallel_for.hpp"
#include "core/summation.hpp"

namespace masslab::core {

long TimeIntegrator::evolve(std::span<double>, double, double) {
  throw std::logic_error(name() + " is a fixed-step integrator: call step()");
}

ExplicitRungeKutta::ExplicitRungeKutta(ButcherTableau tableau, RhsFunction rhs, std::size_t size)
    : tableau_(std::move(tableau)),
      rhs_(std::move(rhs)),
      k_(tableau_.stages(), std::vector<double>(size)),
      stage_(size),
      carry_(size, 0.0) {
  terms_.reserve(tableau_.stages());
  weights_.reserve(tableau_.stages());
}

void ExplicitRungeKutta::set_carried_rounding(std::span<const double> e) {
  if (e.size() != carry_.size()) throw std::invalid_argument("ExplicitRungeKutta: carried rounding of another size");
  std::copy(e.begin(), e.end(), carry_.begin());
}

void ExplicitRungeKutta::combine(const double* base, const auto& weight_of, int count, double dt, double* out,
                                 bool carry) {
  // out = base + dt sum_j w_j k_j in one fused, threaded pass: the increment is summed first, left to right,
  // and added to base once (one rounding at the size of y per stage keeps many-stage methods' mass drift at
  // round-off); the update of the step is compensated (core::add_compensated), so increments below half an ulp
  // of y are carried, not lost. The result does not depend on the thread count.
  terms_.clear();
  weights_.clear();
  for (int j = 0; j < count; ++j) {
    const double w = dt * weight_of(j);
    if (w == 0.0) continue;
    terms_.push_back(k_[j].data());
    weights_.push_back(w);
  }
  const long n = static_cast<long>(stage_.size());
  const int nt = static_cast<int>(terms_.size());
  double* e = carry ? carry_.data() : nullptr;
  switch (nt) {  // up to 4 terms (every stage of the built-in tables but Verner's) as loops that vectorise
    case 1: combine_terms<1>(base, n, e, out); break;
    case 2: combine_terms<2>(base, n, e, out); break;
    case 3: combine_terms<3>(base, n, e, out); break;
    case 4: combine_terms<4>(base, n, e, out); break;
    default: {
      const double* const* tk = terms_.data();
      const double* tw = weights_.data();
      parallel_for(n, n, [=](long m) {
        if (nt == 0) {
          out[m] = e ? add_compensated(base[m], 0.0, e[m]) : base[m];
          return;
        }
        double inc = tw[0] * tk[0][m];
        for (int j = 1; j < nt; ++j) inc += tw[j] * tk[j][m];
        out[m] = e ? add_compensated(base[m], inc, e[m]) : base[m] + inc;
      });
    }
  }
}

namespace {

// out[m] = y[m] + sum_j w_j k_j[m] (inc summed left to right, then added once; compensated with the carry c when
// given) for m in [lo, hi): the general loop's operations in its order, with the term count known and no
// aliasing but out == y (in place), so the loop vectorises.
template <int N, bool kCarry, bool kInPlace>
void combine_block(const double* __restrict y, double* __restrict out, double* __restrict c,
                   const double* __restrict k0, const double* __restrict k1, const double* __restrict k2,
                   const double* __restrict k3, const std::array<double, 4>& w, long lo, long hi) {
  for (long m = lo; m < hi; ++m) {
    double inc = w[0] * k0[m];
    if constexpr (N > 1) inc += w[1] * k1[m];
    if constexpr (N > 2) inc += w[2] * k2[m];
    if constexpr (N > 3) inc += w[3] * k3[m];
    const double base = kInPlace ? out[m] : y[m];
    if constexpr (kCarry)
      out[m] = add_compensated(base, inc, c[m]);
    else
      out[m] = base + inc;
  }
}

}  // namespace

template <int N>
void ExplicitRungeKutta::combine_terms(const double* base, long n, double* e, double* out) const {
  std::array<const double*, 4> k{};
  std::array<double, 4> w{};
  for (int j = 0; j < N; ++j) k[j] = terms_[j], w[j] = weights_[j];
  for (int j = N; j < 4; ++j) k[j] = k[0];  // unread
  constexpr long kBlock = 4096;  // blocks of the state, threaded when there is enough work
  const long blocks = (n + kBlock - 1) / kBlock;
  const bool in_place = base == out;
  parallel_for(blocks, n, [&](long block) {
    const long lo = block * kBlock, hi = std::min(n, lo + kBlock);
    if (e && in_place) combine_block<N, true, true>(nullptr, out, e, k[0], k[1], k[2], k[3], w, lo, hi);
    else if (e) combine_block<N, true, false>(base, out, e, k[0], k[1], k[2], k[3], w, lo, hi);
    else if (in_place) combine_block<N, false, true>(nullptr, out, nullptr, k[0], k[1], k[2], k[3], w, lo, hi);
    else combine_block<N, false, false>(base, out, nullptr, k[0], k[1], k[2], k[3], w, lo, hi);
  });
}

void ExplicitRungeKutta::step(std::span<double> y, double t, double dt) {
  const int s = tableau_.stages();
  for (int i = 0; i < s; ++i) {
    std::span<const double> input = y;
    if (i > 0) {
      combine(
          y.data(), [&](int j) { return tableau_.a(i, j); }, i, dt, stage_.data(), false);
      input = stage_;
    }
    rhs_(t + tableau_.c[i] * dt, input, k_[i]);
    ++evaluations_;
  }
  combine(
      y.data(), [&](int j) { return tableau_.b[j]; }, s, dt, y.data(), true);
}

namespace {

// use(u, w_0 k_0[u] + w_1 k_1[u] + ... + w_{T-1} k_{T-1}[u]) for u in [0, m), the terms added left to right.
template <int T, class Use>
void increment_loop(const std::array<const double*, 4>& k, const std::array<double, 4>& w, long m, Use& use) {
  for (long u = 0; u < m; ++u) {
    double inc = w[0] * k[0][u];
    for (int t = 1; t < T; ++t) inc += w[t] * k[t][u];  // T is a constant: unrolled
    use(u, inc);
  }
}

// Calls use(u, inc_u) for u in [0, m), inc = w_0 k_0 + w_1 k_1 + ... of the nonzero weights (j, w), left to
// right, each unknown's operations in combine()'s order (the same bits); false when there is no term. Up to 4
// terms in one loop over the unknowns, so that a block's increment is never stored; more in passes over `inc`.
template <class Scratch, class Use>
bool for_increment(const std::vector<std::pair<int, double>>& weights, Scratch& sc, long block, long m, Use&& use) {
  const std::size_t terms = weights.size();
  if (terms == 0) return false;
  std::array<const double*, 4> k{};
  std::array<double, 4> w{};
  for (std::size_t t = 0; t < std::min<std::size_t>(terms, 4); ++t) {
    k[t] = sc.k.data() + weights[t].first * block;
    w[t] = weights[t].second;
  }
  switch (terms) {
    case 1: increment_loop<1>(k, w, m, use); return true;
    case 2: increment_loop<2>(k, w, m, use); return true;
    case 3: increment_loop<3>(k, w, m, use); return true;
    case 4: increment_loop<4>(k, w, m, use); return true;
    default: break;
  }
  double* inc = sc.inc.data();
  for (std::size_t t = 0; t < terms; ++t) {
    const auto [j, wj] = weights[t];
    const double* kj = sc.k.data() + j * block;
    if (t == 0)
      for (long u = 0; u < m; ++u) inc[u] = wj * kj[u];
    else
      for (long u = 0; u < m; ++u) inc[u] += wj * kj[u];
  }
  for (long u = 0; u < m; ++u) use(u, inc[u]);
  return true;
}

}  // namespace

void ExplicitRungeKutta::step_local(std::span<double> y, double t, double dt, const LocalRhsFunction& f, long block,
                                    bool parallel, const std::function<void(long, std::span<double>)>& finish) {
  const LocalStep one{t, dt};
  steps_local(y, std::span<const LocalStep>(&one, 1), f, block, parallel, finish);
}

void ExplicitRungeKutta::steps_local(std::span<double> y, std::span<const LocalStep> steps,
                                     const LocalRhsFunction& f, long block, bool parallel,
                                     const std::function<void(long, std::span<double>)>& finish,
                                     LocalRates rates) {
  const int s = tableau_.stages();
  const long n = static_cast<long>(y.size());
  if (static_cast<std::size_t>(n) > carry_.size())
    throw std::invalid_argument("ExplicitRungeKutta::step_local: a state larger than the integrator's");
  // The nonzero weights of each stage's combination and of the update, as combine() picks them, step by step.
  using Weights = std::vector<std::vector<std::pair<int, double>>>;
  std::vector<Weights> weights(steps.size(), Weights(s + 1));
  for (std::size_t q = 0; q < steps.size(); ++q)
    for (int i = 0; i <= s; ++i)
      for (int j = 0; j < std::min(i, s); ++j)
        if (const double w = steps[q].dt * (i < s ? tableau_.a(i, j) : tableau_.b[j]); w != 0.0)
          weights[q][i].push_back({j, w});
  const long blocks = (n + block - 1) / block;
  struct Scratch {
    std::vector<double> k, stage, inc;
  };
  auto run = [&](long b, Scratch& sc) {
    const long lo = b * block, m = std::min(n, lo + block) - lo;
    double* yb = y.data() + lo;
    double* e = carry_.data() + lo;
    for (std::size_t q = 0; q < steps.size(); ++q) {
      const auto [t, dt] = steps[q];
      for (int i = 0; i < s; ++i) {
        std::span<const double> input(yb, m);
        if (i > 0 && rates == LocalRates::kState) {
          double* stage = sc.stage.data();
          if (!for_increment(weights[q][i], sc, block, m,
                             [&](long u, double inc) { stage[u] = yb[u] + inc; }))
            std::copy(yb, yb + m, stage);
          input = std::span<const double>(stage, m);
        }
        f(t + tableau_.c[i] * dt, lo, input, std::span<double>(sc.k.data() + i * block, m));
      }
      auto update = [&](long u, double inc) { yb[u] = add_compensated(yb[u], inc, e[u]); };
      if (!for_increment(weights[q][s], sc, block, m, update))
        for (long u = 0; u < m; ++u) yb[u] = add_compensated(yb[u], 0.0, e[u]);
      if (finish) finish(lo, std::span<double>(yb, m));
    }
  };
  auto scratch = [&] { return Scratch{std::vector<double>(static_cast<std::size_t>(s) * block),
                                      std::vector<double>(block), std::vector<double>(block)}; };
  // The same rates in every block: each step's increment of the first block, formed once (the same operations
  // on the same rates as in every block), then added to each block's unknowns.
  std::vector<double> shared_increment;
  std::vector<char> shared_has_increment;
  if (rates == LocalRates::kSameEveryBlock && n > 0) {
    Scratch sc = scratch();
    const long m = std::min(n, block);
    shared_increment.assign(steps.size() * static_cast<std::size_t>(block), 0.0);
    shared_has_increment.assign(steps.size(), 0);
    for (std::size_t q = 0; q < steps.size(); ++q) {
      const auto [t, dt] = steps[q];
      for (int i = 0; i < s; ++i)
        f(t + tableau_.c[i] * dt, 0, std::span<const double>(y.data(), m),
          std::span<double>(sc.k.data() + i * block, m));
      double* inc = shared_increment.data() + q * block;
      shared_has_increment[q] =
          for_increment(weights[q][s], sc, block, m, [&](long u, double v) { inc[u] = v; });
    }
  }
  auto run_shared = [&](long b, Scratch&) {
    const long lo = b * block, m = std::min(n, lo + block) - lo;
    double* __restrict yb = y.data() + lo;
    double* __restrict e = carry_.data() + lo;
    for (std::size_t q = 0; q < steps.size(); ++q) {
      const double* __restrict inc = shared_increment.data() + q * block;
      const bool has = shared_has_increment[q] != 0;
      for (long u = 0; u < m; ++u) yb[u] = add_compensated(yb[u], has ? inc[u] : 0.0, e[u]);
      if (finish) finish(lo, std::span<double>(yb, m));
    }
  };
  auto each_block = [&](auto&& one) {
    if (parallel && n >= kParallelMinimumWork) {
#pragma omp parallel
      {
        Scratch sc = scratch();
#pragma omp for schedule(static)
        for (long b = 0; b < blocks; ++b) one(b, sc);
      }
    } else {
      Scratch sc = scratch();
      for (long b = 0; b < blocks; ++b) one(b, sc);
    }
  };
  if (rates == LocalRates::kSameEveryBlock)
    each_block(run_shared);
  else
    each_block(run);
  evaluations_ += s * static_cast<long>(steps.size());
}

}  // namespace masslab::core
