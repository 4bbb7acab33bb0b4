// Explicit Runge-Kutta steps of the finite-volume system with each stage combination folded into the flux
// sweep:
//   k_i = L(t_n + c_i dt, Y_i),  Y_{i+1} = y_n + dt sum_{j<=i} a_{i+1,j} k_j,  y_{n+1} = y_n + dt sum_j b_j
//   k_j
// (Butcher 2016, ch. 3). A row of Y_{i+1} (or of y_{n+1}) is formed as soon as the sweep hands over that row
// of k_i, while it is in cache, and k_i is stored only where a later stage needs it. The terms are the ones
// core::ExplicitRungeKutta adds, in the same order, so the result is bit for bit the same, at about a third
// of the memory traffic (no copy into a ghosted array, no separate combination passes: DESIGN.md section 9).
// Tableaux with a two-register (Shu-Osher) form, SSPRK2 and SSPRK3, step in that form instead,
//   Y_{i+1} = alpha_i y_n + beta_i (Y_i + dt L(Y_i)),
// which reads y_n and the stage input only and stores no k_i: the same method with other rounding (to about
// 1e-16 relative per step), at 10 array passes per SSPRK3 step instead of 17. Sparse mode keeps a zero flag
// per x-row of every array: a row that is zero and stays zero is neither computed nor written.
// The update of y_{n+1} is compensated (Kahan; core::add_compensated): each cell keeps the rounding of its last
// update and adds it to the next increment, so a plateau at 1 whose increments fall below half an ulp keeps
// them instead of losing them, and the mass drifts by at most a rounding per cell over any number of steps.
#pragma once

#include <array>
#include <atomic>
#include <span>
#include <vector>

#include "core/butcher_tableau.hpp"
#include "core/exact_sum.hpp"
#include "fv/flux_divergence.hpp"

namespace masslab::fv {

template <int D>
class FusedRungeKutta {
 public:
  // rhs must outlive the integrator; its grid() fixes the storage layout.
  FusedRungeKutta(core::ButcherTableau tableau, FluxDivergence<D>& rhs);

  // Interior cell values, x fastest, and the accumulated outflow (FluxDivergence's extra entry).
  void load(std::span<const double> cells, double outflow);
  void store(std::span<double> cells) const;
  // The exact sum of the interior cells (core::ExactSum), read in place: the same bits as summing store()'s
  // copy, on any number of threads.
  core::ExactSum interior_sum() const;
  double outflow() const { return y_.outflow; }
  // The rounding carried into the next step by the compensated update (core::add_compensated): interior cells
  // in load's order, then the outflow's. load() clears it; a checkpoint saves and restores it.
  std::vector<double> carried_rounding() const;
  void set_carried_rounding(std::span<const double> e);

  void step(double t, double dt);
  bool finite() const { return finite_; }  // false once a step produced a NaN or an infinity
  long rhs_evaluations() const { return evaluations_; }
  const core::ButcherTableau& tableau() const { return tableau_; }

 private:
  struct Field {
    std::vector<double> q;               // the layout of rhs.grid(), ghosts included
    std::vector<unsigned char> nonzero;  // per padded x-row, sparse mode only: 0 = exactly zero
    double outflow = 0.0;
  };
  void allocate(Field& f) const;
  // out = y + sum_j w_j k_j over the stored k_j of `terms`, then + w_last L; cells x0 .. x0 + n - 1 of a row
  // (the sweep's RowSink: a whole row, or a segment of a long 1D row).
  void combine_row(long r, int x0, int n, const double* L, double w_last, Field& out, Field* keep, bool last);
  // Sparse mode: where the row has no flux (L nullptr) and in and, with_y, y are zero rows, out's row is made
  // zero (flag and values) and true returned; two_register_row would give the same.
  bool zero_row_stays_zero(long r, int x0, int n, const double* L, bool with_y, const Field& in, Field& out);
  // out = alpha y + beta (in + dt L) on the same cells; not for a row that stays zero (zero_row_stays_zero).
  void two_register_row(long r, int x0, int n, const double* L, double alpha, double beta, double dt,
                        const Field& in, Field& out, bool last);
  void step_butcher(double t, double dt);
  void step_two_register(double t, double dt);
  void check_row(const double* row, int n) const;
  // The storage offset of the row whose update comes core::kPrefetchRowsAhead rows after row r's (its arrays
  // are prefetched), or -1 where there is none.
  std::ptrdiff_t next_row_offset(long r) const;

  core::ButcherTableau tableau_;
  FluxDivergence<D>& rhs_;
  bool sparse_;
  bool prefetch_;  // row updates prefetch the rows ahead (core::worth_prefetching of a field array)
  int nx_;
  Field y_;
  std::vector<double> carry_;  // y_'s layout: what the last update of each cell dropped
  double outflow_carry_ = 0.0;
  std::array<Field, 2> stage_;
  std::vector<Field> k_;  // k_j where keep_[j]
  std::vector<bool> keep_;
  std::vector<int> terms_;  // the stored k_j of the current combination, ascending j
  std::vector<double> weights_;
  bool finite_ = true;
  mutable std::atomic<bool> bad_{false};  // set by the sweep's threads
  long evaluations_ = 0;
};

extern template class FusedRungeKutta<1>;
extern template class FusedRungeKutta<2>;
extern template class FusedRungeKutta<3>;

}  // namespace masslab::fv
