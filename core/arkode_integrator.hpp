// Explicit Runge-Kutta stepping of dy/dt = f(t, y) by SUNDIALS ARKODE (ARKStep, explicit-only), driven by our
// ButcherTableau: fixed steps (ARKStepSetFixedStep) or adaptive steps with the embedded error estimate.
// Reference: Reynolds et al., ARKODE, ACM TOMS 49:2 (2023); ARKODE v5.4 / SUNDIALS 6.4 user guide, ARKStep.
#pragma once

#include <memory>
#include <span>
#include <string>

#include "core/butcher_tableau.hpp"
#include "core/communicator.hpp"
#include "core/time_integrator.hpp"

namespace masslab::core {

// SUNDIALS headers stay in the .cpp: the adapter's state lives behind a pointer.
// The error norm (N_VWrmsNorm) sums its squares exactly (core::ExactSum) and rounds once, so that the steps
// chosen do not depend on the order of the unknowns or on how they are split over MPI ranks: a distributed run
// takes the one-process steps.
// ERKStep is not used: in SUNDIALS 6.4.1 it reuses the last stage wrongly for tables whose last node is 1
// (DESIGN.md section 10); ARKStep with the Lagrange interpolant reproduces the hand-written step.
class ArkodeIntegrator final : public TimeIntegrator {
 public:
  // step(y, t, dt) takes exactly one step of size dt with the tableau; evolve() is not offered.
  static std::unique_ptr<ArkodeIntegrator> fixed_step(ButcherTableau tableau, RhsFunction rhs,
                                                      std::size_t size);
  // evolve(y, t0, t1) chooses its own steps (tableau.b_embedded must be non-empty); step() throws. With a
  // communicator of more than one rank, y is this rank's part of a distributed state (SUNDIALS' MPIPlusX
  // vector over the local values), and every rank takes the same steps.
  static std::unique_ptr<ArkodeIntegrator> adaptive_step(ButcherTableau tableau, RhsFunction rhs,
                                                         std::size_t size, double rtol, double atol,
                                                         std::shared_ptr<const Communicator> communicator = nullptr);

  ~ArkodeIntegrator() override;
  ArkodeIntegrator(const ArkodeIntegrator&) = delete;
  ArkodeIntegrator& operator=(const ArkodeIntegrator&) = delete;

  void step(std::span<double> y, double t, double dt) override;
  bool adaptive() const override { return adaptive_; }
  long evolve(std::span<double> y, double t0, double t1) override;
  std::string name() const override;
  long rhs_evaluations() const override;
  const ButcherTableau& tableau() const { return tableau_; }

  // Generous cap on internal steps for one evolve() call; reaching it is reported as an error.
  static constexpr long kMaxSteps = 10'000'000;

 private:
  struct Sundials;
  ArkodeIntegrator(ButcherTableau tableau, RhsFunction rhs, std::size_t size, bool adaptive, double rtol,
                   double atol, std::shared_ptr<const Communicator> communicator);

  ButcherTableau tableau_;
  bool adaptive_;
  std::unique_ptr<Sundials> sun_;
};

}  // namespace masslab::core
