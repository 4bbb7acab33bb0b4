// FusedRungeKutta: stage storage, the row combination and the step.
#include "fv/fused_runge_kutta.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "core/parallel_exact_sum.hpp"
#include "core/parallel_for.hpp"
#include "core/prefetch.hpp"
#include "core/summation.hpp"

namespace masslab::fv {

namespace {

// Dormand-Prince, the longest tableau in the catalogue, has 7 stages.
constexpr int kMaxFusedTerms = 7;

// dst = base + (w_0 k_0 + w_1 k_1 + ...): the increment is summed first and added to base once, in every
// cell, as ExplicitRungeKutta does. One rounding at the size of the density per stage instead of one per term
// keeps the mass drift of many-stage methods at round-off (RK4 on square_1d, 50,000 steps: -2.7e-13 added
// term by term). dst may be base (the update in place); the k_j are other arrays. With e (the update of the
// step), the addition is compensated (core::add_compensated), so that increments below half an ulp of the
// density are carried in e instead of lost.
template <int N>
void combine_terms(double* dst, const double* base, const double* const* k, const double* w, int n, double* e) {
  if (e) {
    for (int m = 0; m < n; ++m) {
      double inc = 0.0;
      for (int j = 0; j < N; ++j) inc = j ? inc + w[j] * k[j][m] : w[0] * k[0][m];
      dst[m] = core::add_compensated(base[m], inc, e[m]);
    }
    return;
  }
  for (int m = 0; m < n; ++m) {
    double inc = w[0] * k[0][m];
    for (int j = 1; j < N; ++j) inc += w[j] * k[j][m];
    dst[m] = base[m] + inc;
  }
}

// The two-register updates of one row (two_register_row). restrict: no run-time overlap tests before the vector
// loops (a 32-cell row paid about a hundred instructions for them). The last stage updates y in place, read and
// written through one pointer; the other outputs overlap no input. L may be nullptr (no flux: L = 0).
void update_compensated_in_place(double* __restrict y, const double* __restrict q, const double* __restrict L,
                                 double* __restrict e, double beta, double dt, int n) {
  if (L)
    for (int m = 0; m < n; ++m) y[m] = core::add_compensated(y[m], beta * ((q[m] - y[m]) + dt * L[m]), e[m]);
  else
    for (int m = 0; m < n; ++m) y[m] = core::add_compensated(y[m], beta * (q[m] - y[m]), e[m]);
}

void update_with_y(double* __restrict dst, const double* __restrict y, const double* __restrict q,
                   const double* __restrict L, double beta, double dt, int n) {
  if (L)
    for (int m = 0; m < n; ++m) dst[m] = y[m] + beta * ((q[m] + dt * L[m]) - y[m]);
  else
    for (int m = 0; m < n; ++m) dst[m] = y[m] + beta * (q[m] - y[m]);
}

void update_without_y(double* __restrict dst, const double* __restrict q, const double* __restrict L, double beta,
                      double dt, int n) {
  if (L)
    for (int m = 0; m < n; ++m) dst[m] = beta * (q[m] + dt * L[m]);
  else
    for (int m = 0; m < n; ++m) dst[m] = beta * q[m];
}

}  // namespace

template <int D>
FusedRungeKutta<D>::FusedRungeKutta(core::ButcherTableau tableau, FluxDivergence<D>& rhs)
    : tableau_(std::move(tableau)),
      rhs_(rhs),
      sparse_(rhs.sparse()),
      prefetch_(core::worth_prefetching(rhs.grid().padded_size() * sizeof(double))),
      nx_(rhs.grid().cells(0)) {
  const int s = tableau_.stages();
  allocate(y_);
  carry_.assign(rhs_.grid().padded_size(), 0.0);
  for (auto& f : stage_) allocate(f);
  keep_.assign(s, false);
  k_.resize(s);
  for (int j = 0; j + 1 < s && tableau_.shu_osher_alpha.empty(); ++j) {
    bool needed = tableau_.b[j] != 0.0;
    for (int l = j + 2; l < s; ++l) needed |= tableau_.a(l, j) != 0.0;
    keep_[j] = needed;
    if (needed) allocate(k_[j]);
  }
  if (s > kMaxFusedTerms)
    throw std::invalid_argument("FusedRungeKutta: more than 7 stages in " + tableau_.name);
  terms_.reserve(s);
  weights_.reserve(s);
  // The two-register form is applied as y + beta (v - y) (see two_register_row): alpha must be 1 - beta.
  for (std::size_t i = 0; i < tableau_.shu_osher_alpha.size(); ++i)
    if (const double a = tableau_.shu_osher_alpha[i];
        a != 0.0 && std::abs(a + tableau_.shu_osher_beta[i] - 1.0) > 1e-15)
      throw std::invalid_argument("FusedRungeKutta: Shu-Osher weights of " + tableau_.name +
                                  " do not sum to 1");
}

template <int D>
void FusedRungeKutta<D>::allocate(Field& f) const {
  f.q.assign(rhs_.grid().padded_size(), 0.0);
  if (sparse_) f.nonzero.assign(rhs_.flag_count(), 0);
}

template <int D>
void FusedRungeKutta<D>::load(std::span<const double> cells, double outflow) {
  core::parallel_for(rhs_.rows(), static_cast<long>(cells.size()), [&](long r) {
    const double* src = cells.data() + r * nx_;
    std::memcpy(y_.q.data() + rhs_.row_offset(r), src, sizeof(double) * nx_);
    if (sparse_)
      y_.nonzero[rhs_.row_flag(r)] = std::any_of(src, src + nx_, [](double v) { return v != 0.0; });
  });
  y_.outflow = outflow;
  std::fill(carry_.begin(), carry_.end(), 0.0);
  outflow_carry_ = 0.0;
}

template <int D>
std::vector<double> FusedRungeKutta<D>::carried_rounding() const {
  std::vector<double> e(static_cast<std::size_t>(rhs_.rows()) * nx_ + 1);
  core::parallel_for(rhs_.rows(), static_cast<long>(e.size()), [&](long r) {
    std::memcpy(e.data() + r * nx_, carry_.data() + rhs_.row_offset(r), sizeof(double) * nx_);
  });
  e.back() = outflow_carry_;
  return e;
}

template <int D>
void FusedRungeKutta<D>::set_carried_rounding(std::span<const double> e) {
  if (e.size() != static_cast<std::size_t>(rhs_.rows()) * nx_ + 1)
    throw std::invalid_argument("FusedRungeKutta: carried rounding of another size");
  core::parallel_for(rhs_.rows(), static_cast<long>(e.size()), [&](long r) {
    std::memcpy(carry_.data() + rhs_.row_offset(r), e.data() + r * nx_, sizeof(double) * nx_);
  });
  outflow_carry_ = e.back();
}

template <int D>
void FusedRungeKutta<D>::store(std::span<double> cells) const {
  core::parallel_for(rhs_.rows(), static_cast<long>(cells.size()), [&](long r) {
    std::memcpy(cells.data() + r * nx_, y_.q.data() + rhs_.row_offset(r), sizeof(double) * nx_);
  });
}

template <int D>
core::ExactSum FusedRungeKutta<D>::interior_sum() const {
  const long rows = rhs_.rows();
  return core::parallel_exact_sums<1>(rows, rows * nx_, [&](long r, const auto& streams) {
    if (!sparse_ || y_.nonzero[rhs_.row_flag(r)])  // a zero row adds nothing (sparse mode knows them)
      streams[0]->add(std::span<const double>(y_.q.data() + rhs_.row_offset(r), nx_));
  })[0];
}

template <int D>
void FusedRungeKutta<D>::combine_row(long r, int x0, int n, const double* L, double w_last, Field& out,
                                     Field* keep, bool last) {
  const std::ptrdiff_t o = rhs_.row_offset(r) + x0;
  const std::size_t f = sparse_ ? rhs_.row_flag(r) : 0;
  if (keep) {
    double* k = keep->q.data() + o;
    if (L)
      std::memcpy(k, L, sizeof(double) * n);
    else if (!sparse_ || keep->nonzero[f])
      std::fill(k, k + n, 0.0);
    if (sparse_) keep->nonzero[f] = L != nullptr;
  }
  const double* base = y_.q.data() + o;
  double* dst = out.q.data() + o;
  if (const std::ptrdiff_t ahead = next_row_offset(r); ahead >= 0) {
    core::prefetch_row(base + (ahead - o), n);
    for (int t : terms_) core::prefetch_row(k_[t].q.data() + ahead + x0, n);
    if (keep) core::prefetch_row_for_write(keep->q.data() + ahead + x0, n);
    if (last)
      core::prefetch_row_for_write(carry_.data() + ahead + x0, n);
    else
      core::prefetch_row_for_write(out.q.data() + ahead + x0, n);  // the last stage's output is y
  }
  if (sparse_) {
    bool any = y_.nonzero[f] || (L && w_last != 0.0);
    for (int t : terms_) any = any || k_[t].nonzero[f];
    if (!any) {
      if (out.nonzero[f]) std::fill(dst, dst + n, 0.0);
      out.nonzero[f] = 0;
      return;
    }
  }
  const double* k[kMaxFusedTerms];
  double w[kMaxFusedTerms];
  int count = 0;
  for (std::size_t t = 0; t < terms_.size(); ++t) {
    k[count] = k_[terms_[t]].q.data() + o;
    w[count++] = weights_[t];
  }
  if (L && w_last != 0.0) {
    k[count] = L;
    w[count++] = w_last;
  }
  double* e = last ? carry_.data() + o : nullptr;
  switch (count) {
    case 0:
      if (e)
        for (int m = 0; m < n; ++m) dst[m] = core::add_compensated(base[m], 0.0, e[m]);
      else if (dst != base)
        std::memcpy(dst, base, sizeof(double) * n);
      break;
    case 1:
      combine_terms<1>(dst, base, k, w, n, e);
      break;
    case 2:
      combine_terms<2>(dst, base, k, w, n, e);
      break;
    case 3:
      combine_terms<3>(dst, base, k, w, n, e);
      break;
    case 4:
      combine_terms<4>(dst, base, k, w, n, e);
      break;
    case 5:
      combine_terms<5>(dst, base, k, w, n, e);
      break;
    case 6:
      combine_terms<6>(dst, base, k, w, n, e);
      break;
    default:
      combine_terms<7>(dst, base, k, w, n, e);
      break;
  }
  if (sparse_) out.nonzero[f] = std::any_of(dst, dst + n, [](double v) { return v != 0.0; });
  if (last) check_row(dst, n);
}

template <int D>
std::ptrdiff_t FusedRungeKutta<D>::next_row_offset(long r) const {
  // 1D: one row, read as one stream; a small grid: its arrays stay in the caches (core::worth_prefetching).
  // Rows are numbered y fastest, the order a block of the sweep visits them, except at the end of a block's
  // plane: there the row two on belongs to the neighbouring block and the request is wasted (2 rows in 16).
  const long ahead = r + core::kPrefetchRowsAhead;
  if (D == 1 || !prefetch_ || ahead >= rhs_.rows()) return -1;
  return rhs_.row_offset(ahead);
}

template <int D>
void FusedRungeKutta<D>::check_row(const double* row, int n) const {
  int bad = 0;  // an int OR reduction: the loop vectorises (a bool one did not)
#pragma omp simd reduction(| : bad)
  for (int m = 0; m < n; ++m) bad |= !(std::abs(row[m]) <= DBL_MAX) ? 1 : 0;
  if (bad) bad_.store(true, std::memory_order_relaxed);
}

template <int D>
bool FusedRungeKutta<D>::zero_row_stays_zero(long r, int x0, int n, const double* L, bool with_y,
                                             const Field& in, Field& out) {
  if (!sparse_ || L) return false;
  const std::size_t f = rhs_.row_flag(r);
  if (in.nonzero[f] || (with_y && y_.nonzero[f])) return false;
  if (out.nonzero[f]) {
    double* dst = out.q.data() + rhs_.row_offset(r) + x0;
    std::fill(dst, dst + n, 0.0);
  }
  out.nonzero[f] = 0;
  return true;
}

template <int D>
void FusedRungeKutta<D>::two_register_row(long r, int x0, int n, const double* L, double alpha, double beta,
                                          double dt, const Field& in, Field& out, bool last) {
  const std::ptrdiff_t o = rhs_.row_offset(r) + x0;
  const std::size_t f = sparse_ ? rhs_.row_flag(r) : 0;
  const double* y = y_.q.data() + o;
  const double* q = in.q.data() + o;
  double* dst = out.q.data() + o;
  const bool with_y = alpha != 0.0;  // a row that stays zero never gets here (zero_row_stays_zero)
  if (const std::ptrdiff_t ahead = next_row_offset(r); ahead >= 0) {
    if (with_y) core::prefetch_row(y_.q.data() + ahead + x0, n);
    if (last)
      core::prefetch_row_for_write(carry_.data() + ahead + x0, n);
    else
      core::prefetch_row_for_write(out.q.data() + ahead + x0, n);  // the last stage's output is y
  }
  // alpha y + beta v with alpha = 1 - beta is written y + beta (v - y): the two weights then add up to one
  // exactly, whatever the rounding of beta. As alpha y + beta v, 1/3 + 2/3 is 1 - 2^-54 in double and SSPRK3
  // lost that fraction of the mass at every step (-3e-12 after 50,000 steps). The update of the step is
  // y + beta ((v - y) + dt L), compensated (core::add_compensated); v - y is exact where v and y are within a
  // factor 2 (Sterbenz), so a plateau's increments below half an ulp are carried, not absorbed in v + dt L.
  if (last && with_y) {
    if (dst != y) std::memcpy(dst, y, sizeof(double) * n);  // the last stage's output is y itself (step_two_register)
    update_compensated_in_place(dst, q, L, carry_.data() + o, beta, dt, n);
  } else if (with_y) {
    update_with_y(dst, y, q, L, beta, dt, n);
  } else {
    update_without_y(dst, q, L, beta, dt, n);
  }
  if (sparse_) out.nonzero[f] = std::any_of(dst, dst + n, [](double v) { return v != 0.0; });
  if (last) check_row(dst, n);
}

template <int D>
void FusedRungeKutta<D>::step(double t, double dt) {
  bad_.store(false, std::memory_order_relaxed);
  if (tableau_.shu_osher_alpha.empty())
    step_butcher(t, dt);
  else
    step_two_register(t, dt);
  finite_ = finite_ && !bad_.load(std::memory_order_relaxed);
}

template <int D>
void FusedRungeKutta<D>::step_two_register(double t, double dt) {
  const int s = tableau_.stages();
  for (int i = 0; i < s; ++i) {
    const bool last = i + 1 == s;
    Field& in = i == 0 ? y_ : stage_[(i - 1) % 2];
    Field& out = last ? y_ : stage_[i % 2];  // y in place: each cell reads only its own y and input value
    const double alpha = tableau_.shu_osher_alpha[i], beta = tableau_.shu_osher_beta[i];
    // A row that stays zero is found before two_register_row's call: 9 rows in 10 of a sparse scene, and the
    // call's set-up cost more than the test (about 70 instructions a row).
    auto row = [&](long r, int x0, int n, const double* L) {
      if (zero_row_stays_zero(r, x0, n, L, alpha != 0.0, in, out)) return;
      two_register_row(r, x0, n, L, alpha, beta, dt, in, out, last);
    };
    const double rate =
        rhs_.sweep(t + tableau_.c[i] * dt, in.q.data(), sparse_ ? in.nonzero.data() : nullptr, row);
    if (last && alpha != 0.0) {
      out.outflow = core::add_compensated(y_.outflow, beta * ((in.outflow - y_.outflow) + dt * rate), outflow_carry_);
    } else {
      const double v = in.outflow + dt * rate;
      out.outflow = alpha != 0.0 ? y_.outflow + beta * (v - y_.outflow) : beta * v;
    }
    ++evaluations_;
  }
}

template <int D>
void FusedRungeKutta<D>::step_butcher(double t, double dt) {
  const int s = tableau_.stages();
  for (int i = 0; i < s; ++i) {
    const bool last = i + 1 == s;
    Field& in = i == 0 ? y_ : stage_[(i - 1) % 2];
    // The last stage updates y in place (each cell reads only its own y); with one stage y is also the
    // sweep's input, so the update goes to a stage array that then becomes y.
    Field& out = last ? (s == 1 ? stage_[0] : y_) : stage_[i % 2];
    auto weight = [&](int j) { return dt * (last ? tableau_.b[j] : tableau_.a(i + 1, j)); };
    terms_.clear();
    weights_.clear();
    for (int j = 0; j < i; ++j)
      if (const double w = weight(j); w != 0.0) {
        terms_.push_back(j);
        weights_.push_back(w);
      }
    const double w_last = weight(i);
    Field* keep = keep_[i] ? &k_[i] : nullptr;
    const double rate =
        rhs_.sweep(t + tableau_.c[i] * dt, in.q.data(), sparse_ ? in.nonzero.data() : nullptr,
                   [&](long r, int x0, int n, const double* L) { combine_row(r, x0, n, L, w_last, out, keep, last); });
    if (keep) keep->outflow = rate;
    // Increment first, as in the cells (combine_terms).
    double inc = 0.0;
    bool any = false;
    auto add = [&](double term) {
      inc = any ? inc + term : term;
      any = true;
    };
    for (std::size_t m = 0; m < terms_.size(); ++m) add(weights_[m] * k_[terms_[m]].outflow);
    if (w_last != 0.0) add(w_last * rate);
    if (last)
      out.outflow = core::add_compensated(y_.outflow, inc, outflow_carry_);  // inc is 0 when !any
    else
      out.outflow = any ? y_.outflow + inc : y_.outflow;
    ++evaluations_;
  }
  if (s == 1) std::swap(y_, stage_[0]);
}

template class FusedRungeKutta<1>;
template class FusedRungeKutta<2>;
template class FusedRungeKutta<3>;

}  // namespace masslab::fv
