// The Gauss-Legendre rule of inflow ghost cells that are averaged one at a time, at every stage: the fewest
// points per axis of 2, 4, 6, ... below the case's `exact.quadrature` whose averages agree with that rule to
// kInflowRuleAgreement of the largest |average|, at a sample of the inflow sides' ghost cells (every fourth
// along each side, every ghost layer) at t = 0, t_end / 2 and t_end; else the case's points. Smooth inflow
// data need far fewer points than the 8^3 default (an expression profile on expansion_3d at 16^3: 50
// steps 14.9 s with 8^3 on one thread, 3.2 s with the 6^3 chosen here on two), discontinuous data keep the
// full rule. The sample lies on the whole box's sides, so every rank of a distributed run makes the same
// choice.
#pragma once

#include "core/case.hpp"
#include "core/grid.hpp"

namespace masslab::fv {

inline constexpr double kInflowRuleAgreement = 1e-12;

// `global`: the whole box's interior grid. Returns `points` where no side takes inflow, or where the exact
// solution averages a side's ghost slab by its separable form (FvSolver's slab path: no per-cell rule).
template <int D>
int inflow_rule_points(const core::Case<D>& c, const core::Grid<D>& global, int points);

extern template int inflow_rule_points<1>(const core::Case<1>&, const core::Grid<1>&, int);
extern template int inflow_rule_points<2>(const core::Case<2>&, const core::Grid<2>&, int);
extern template int inflow_rule_points<3>(const core::Case<3>&, const core::Grid<3>&, int);

}  // namespace masslab::fv
