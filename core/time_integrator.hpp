// Time integration of the semi-discrete system dy/dt = f(t, y) (method of lines).
// TimeIntegrator is the interface the solvers step with; ExplicitRungeKutta is the native integrator, driven by a
// ButcherTableau (the same data the ARKODE adapter hands to SUNDIALS), with stage storage allocated once.
#pragma once

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/butcher_tableau.hpp"

namespace masslab::core {

using RhsFunction = std::function<void(double t, std::span<const double> y, std::span<double> dydt)>;

class TimeIntegrator {
 public:
  virtual ~TimeIntegrator() = default;
  // One step of size dt from time t, in place.
  virtual void step(std::span<double> y, double t, double dt) = 0;
  // Adaptive integrators choose their own steps from t0 to t1 and return how many they took.
  virtual bool adaptive() const { return false; }
  virtual long evolve(std::span<double> y, double t0, double t1);
  virtual std::string name() const = 0;
  // Right-hand-side evaluations so far (the cost measure: one per stage).
  virtual long rhs_evaluations() const = 0;
  // What a compensated update carries from one step to the next (core::add_compensated), one entry per
  // unknown, or empty: a checkpoint saves it so that a restart continues bit for bit.
  virtual std::vector<double> carried_rounding() const { return {}; }
  virtual void set_carried_rounding(std::span<const double>) {}
};

// A right-hand side whose rates of the unknowns [lo, lo + y.size()) depend on those unknowns only (particles that
// each follow a prescribed velocity field, say): y and dydt are that range.
using LocalRhsFunction = std::function<void(double t, long lo, std::span<const double> y, std::span<double> dydt)>;

// What a local right-hand side reads (ExplicitRungeKutta::steps_local). kState: the unknowns (the stages'
// states are formed). kNoState: its time and range only (a steady field's rates at fixed points): the states
// are not formed, f sees the step's start. kSameEveryBlock: its time only, the same rates for every block (a
// uniform velocity, rates periodic with a period that divides the block): f is called for the first block
// alone, once a stage, and the step's increment it gives serves every block.
enum class LocalRates { kState, kNoState, kSameEveryBlock };

// One step of a batch (ExplicitRungeKutta::steps_local): from time t, of size dt.
struct LocalStep {
  double t = 0, dt = 0;
};

class ExplicitRungeKutta final : public TimeIntegrator {
 public:
  ExplicitRungeKutta(ButcherTableau tableau, RhsFunction rhs, std::size_t size);
  void step(std::span<double> y, double t, double dt) override;
  // step() for a local right-hand side: block by block of `block` unknowns (a multiple of whatever f needs
  // together), every stage of a block while it is in cache, one pass over y instead of about 3 per stage. Each
  // unknown sees the operations of step() in its order, so the bits are the same. Blocks run on threads when
  // `parallel` (f must then be safe to call concurrently). Counts s evaluations, as step() does. `finish`, if
  // given, then sees each block's new values (lo, y[lo, lo + size)) while they are in cache, and may change them
  // (a periodic wrap). y may be a leading part of the state: the unknowns after it, whose rates must be exactly 0
  // and values 0 (so that step() leaves them and their carry at 0), are not touched.
  void step_local(std::span<double> y, double t, double dt, const LocalRhsFunction& f, long block, bool parallel,
                  const std::function<void(long lo, std::span<double> y)>& finish = {});
  // step_local() for several steps in a row: each block takes every step of `steps` (and its finish after
  // each) before the next block starts, so that it stays in L1 between steps instead of a pass over y per
  // step. The bits are those of step_local() once per step, whatever `rates` promises about f (LocalRates).
  void steps_local(std::span<double> y, std::span<const LocalStep> steps, const LocalRhsFunction& f,
                   long block, bool parallel,
                   const std::function<void(long lo, std::span<double> y)>& finish = {},
                   LocalRates rates = LocalRates::kState);
  std::string name() const override { return tableau_.name; }
  long rhs_evaluations() const override { return evaluations_; }
  const ButcherTableau& tableau() const { return tableau_; }
  std::vector<double> carried_rounding() const override { return carry_; }
  void set_carried_rounding(std::span<const double> e) override;

 private:
  // out = base + dt sum_j w_j k_j; with `carry`, the update of the step, compensated into carry_.
  void combine(const double* base, const auto& weight_of, int count, double dt, double* out, bool carry);
  template <int N>
  void combine_terms(const double* base, long n, double* e, double* out) const;
  ButcherTableau tableau_;
  RhsFunction rhs_;
  std::vector<std::vector<double>> k_;
  std::vector<double> stage_;
  std::vector<double> carry_;  // the rounding of the last update of each unknown (core::add_compensated)
  std::vector<const double*> terms_;
  std::vector<double> weights_;
  long evaluations_ = 0;
};

}  // namespace masslab::core
