// Every threshold the tests assert, in one table, with the source of each number.
// [B], [C], [D], [E]: ../shared/reference/fv_1d.md sections; [issue 2]: the acceptance list of issue 2.
#pragma once

namespace masslab::tests {

// [B] FV WENO5 on sin(pi x), [-1,1], t = 2, SSPRK3, dt ~ dx^(5/3), L1 against exact cell averages at N = 320.
inline constexpr double kWeno5zL1At320 = 2.011e-10;
inline constexpr double kWeno5jsL1At320 = 1.366e-9;
inline constexpr double kWenoL1Factor = 1.25;    // [issue 2] at most 1.25x the reference
inline constexpr double kWenoMinOrderL1 = 4.8;   // [issue 2] last observed L1 order

// [C] sin(2 pi x), [0,1], t = 1, PLM + SSPRK2, CFL 0.4, orders between N = 512 and 1024 (L1 / L2 / Linf).
struct LimiterRow {
  const char* scheme;
  double L1_at_1024, order_L1, order_L2, order_Linf, Linf_at_1024;
};
inline constexpr LimiterRow kLimiterTable[] = {
    {"donor", 1.22e-2, 0.99, 0.99, 0.99, 1.91e-2},      {"plm-fromm", 1.66e-5, 2.00, 2.00, 2.00, 2.60e-5},
    {"plm-minmod", 1.14e-4, 1.91, 1.66, 1.32, 1.58e-3}, {"plm-vanleer", 3.97e-5, 2.02, 1.74, 1.28, 6.61e-4},
    {"plm-mc", 3.44e-5, 1.98, 1.69, 1.26, 6.62e-4},
};
inline constexpr double kLimiterOrderTolerance = 0.05;  // orders quoted to two decimals
inline constexpr double kLimiterErrorTolerance = 0.20;  // [issue 2] L1 at 1024 within 20 %
inline constexpr double kMcMinOrderL1 = 1.9, kMcMinOrderLinf = 1.1, kDonorMinOrderL1 = 0.95;  // [issue 2]

// [D] rho0 = 1 + 0.5 sin(2 pi x), u = 2 + sin(2 pi x), t = 1/sqrt(3), SSPRK3 CFL 0.4: last L1 order.
inline constexpr double kCompressibleDonorOrder = 0.94, kCompressibleMcOrder = 1.93, kCompressibleWenoOrder = 5.00;
inline constexpr double kCompressibleOrderTolerance = 0.1;  // [issue 2]
inline constexpr double kCompressibleMassDrift = 1e-11;     // [issue 2] every scheme and integrator

// [issue 2] conservation: |mass drift| <= C * steps * eps.
inline constexpr double kConservationC = 100.0;

// [E] linear stability on the imaginary axis.
inline constexpr double kRk3ImaginaryLimit = 1.7320508075688772, kRk4ImaginaryLimit = 2.8284271247461903;

}  // namespace masslab::tests
