// Reconstructions: exactness on the polynomials of their degree, the orders of their face values on smooth data,
// mirror symmetry, boundedness of the limited ones, and the limiters' TVD traits against their functions.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "fv/reconstruction.hpp"

using namespace masslab::fv;

namespace {

// Cell averages of f over cells [i - 1/2, i + 1/2] h around x0, for i = -2..2, by the exact antiderivative F.
template <class F>
std::array<double, 5> averages(F antiderivative, double x0, double h) {
  std::array<double, 5> q;
  for (int i = -2; i <= 2; ++i)
    q[i + 2] = (antiderivative(x0 + (i + 0.5) * h) - antiderivative(x0 + (i - 0.5) * h)) / h;
  return q;
}

template <class R>
double face(const std::array<double, 5>& q) {
  return R::face(q[0], q[1], q[2], q[3], q[4]);
}

// Observed order of the face value error for sin(x) near x0 (no extremum near x0 = 0.3).
template <class R>
double face_order(double x0) {
  auto F = [](double x) { return -std::cos(x); };
  double e[2];
  const double hs[2] = {0.02, 0.01};
  for (int k = 0; k < 2; ++k) e[k] = std::abs(face<R>(averages(F, x0, hs[k])) - std::sin(x0 + 0.5 * hs[k]));
  return std::log(e[0] / e[1]) / std::log(2.0);
}

}  // namespace

TEST_CASE("Donor and the PLM limiters reproduce linear data (Fromm exactly)", "[unit][reconstruction]") {
  auto F = [](double x) { return 0.5 * 3 * x * x + 2 * x; };  // f = 3x + 2
  const auto q = averages(F, 0.0, 0.1);
  const double exact = 3 * 0.05 + 2;
  CHECK(face<Plm<Unlimited>>(q) == Approx(exact).epsilon(1e-14));
  CHECK(face<Plm<Minmod>>(q) == Approx(exact).epsilon(1e-14));
  CHECK(face<Plm<MonotonizedCentral>>(q) == Approx(exact).epsilon(1e-14));
  CHECK(face<Plm<VanLeer>>(q) == Approx(exact).epsilon(1e-14));
  CHECK(face<Plm<Superbee>>(q) == Approx(exact).epsilon(1e-14));
  CHECK(face<Donor>(q) == q[2]);
}

TEST_CASE("Face values converge at the schemes' design orders on smooth monotone data", "[unit][reconstruction]") {
  CHECK(face_order<Donor>(0.3) == Approx(1.0).margin(0.05));
  CHECK(face_order<Plm<Unlimited>>(0.3) == Approx(2.0).margin(0.1));
  CHECK(face_order<Plm<MonotonizedCentral>>(0.3) == Approx(2.0).margin(0.1));
  CHECK(face_order<Ppm>(0.3) == Approx(4.0).margin(0.15));  // the fourth-order interface value, unlimited here
  CHECK(face_order<Weno5JS>(0.3) == Approx(5.0).margin(0.2));
  CHECK(face_order<Weno5Z>(0.3) == Approx(5.0).margin(0.2));
  CHECK(face_order<Upwind5>(0.3) == Approx(5.0).margin(0.2));  // WENO5's optimal blend, unlimited
}

TEST_CASE("Limited reconstructions stay within their neighbours and are mirror symmetric", "[unit][reconstruction]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 2000; ++k) {
    std::array<double, 5> q;
    for (auto& v : q) v = u(rng);
    const double lo = std::min(q[2], q[3]), hi = std::max(q[2], q[3]);
    for (double f : {face<Plm<Minmod>>(q), face<Plm<MonotonizedCentral>>(q), face<Plm<VanLeer>>(q),
                     face<Plm<Superbee>>(q)}) {
      CHECK(f >= lo - 1e-15);
      CHECK(f <= hi + 1e-15);
    }
    // Reflecting the data x -> -x and negating the values negates every face value.
    const std::array<double, 5> m{-q[0], -q[1], -q[2], -q[3], -q[4]};
    CHECK(face<Weno5Z>(m) == Approx(-face<Weno5Z>(q)).margin(1e-14));
    CHECK(face<Ppm>(m) == Approx(-face<Ppm>(q)).margin(1e-14));
  }
}

TEST_CASE("Each limiter's kPhiMax is the sharp bound of phi(r) and phi(r)/r (Sweby's TVD region)",
          "[unit][reconstruction]") {
  // phi(r) = slope(1, r): the face value q_i + phi(r)(q_i - q_{i-1})/2 with r = (q_{i+1} - q_i)/(q_i -
  // q_{i-1}).
  auto check = [](auto limiter, double phi_max) {
    using L = decltype(limiter);
    REQUIRE(L::kPhiMax.has_value());
    CHECK(*L::kPhiMax == phi_max);
    double sup = 0;
    for (int k = -600; k <= 600; ++k) {
      const double r = std::pow(10.0, k / 100.0);  // 1e-6 .. 1e6
      const double phi = L::slope(1.0, r);
      CHECK(phi >= 0);
      CHECK(phi <= phi_max * (1 + 1e-15));
      CHECK(phi / r <= phi_max * (1 + 1e-15));
      sup = std::max({sup, phi, phi / r});
    }
    CHECK(sup >= 0.999 * phi_max);      // sharp: the bound is reached (or approached) somewhere
    CHECK(L::slope(1.0, -0.5) == 0.0);  // r <= 0: no slope at an extremum
  };
  check(Minmod{}, 1.0);
  check(MonotonizedCentral{}, 2.0);
  check(VanLeer{}, 2.0);
  check(Superbee{}, 2.0);
  CHECK_FALSE(Unlimited::kPhiMax.has_value());
  CHECK_FALSE(Ppm::kTvdPhiMax.has_value());
  CHECK(*Donor::kTvdPhiMax == 0.0);
}

TEST_CASE("The branch-free limiters give the bits of their textbook branching definitions",
          "[unit][reconstruction]") {
  // The definitions as first written here (and in Sweby 1984, Roe 1985): 0 where dm dp <= 0, else the
  // limited value with the sign of dm. Finite differences: an infinite or NaN one leaves a non-finite cell,
  // which stops the run (a zero slope's sign may differ there).
  auto minmod = [](double dm, double dp) {
    return dm * dp <= 0 ? 0.0 : (dm > 0 ? std::min(dm, dp) : std::max(dm, dp));
  };
  auto mc = [](double dm, double dp) {
    if (dm * dp <= 0) return 0.0;
    const double m = std::min({2 * std::abs(dm), 2 * std::abs(dp), 0.5 * std::abs(dm + dp)});
    return dm > 0 ? m : -m;
  };
  auto van_leer = [](double dm, double dp) { return dm * dp <= 0 ? 0.0 : 2 * dm * dp / (dm + dp); };
  auto superbee = [](double dm, double dp) {
    if (dm * dp <= 0) return 0.0;
    const double a = std::abs(dm), b = std::abs(dp);
    const double m = std::max(std::min(2 * a, b), std::min(a, 2 * b));
    return dm > 0 ? m : -m;
  };
  // Van Leer's 2 dm dp / (dm + dp) is inf / inf = NaN at the largest doubles, in both forms.
  auto same_bits = [](double a, double b) {
    return std::isnan(a) ? std::isnan(b) : std::signbit(a) == std::signbit(b) && a == b;
  };
  std::vector<double> values = {0.0,
                                -0.0,
                                1.0,
                                -1.0,
                                0.5,
                                -2.0,
                                3.0,
                                1e-300,
                                -1e-300,
                                4.9e-324,
                                1e300,
                                -1e300,
                                std::numeric_limits<double>::max(),
                                -std::numeric_limits<double>::max()};
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 2000; ++k) values.push_back(u(gen) * std::pow(10.0, (k % 7) - 3));
  long mismatches = 0;
  for (double dm : values)
    for (double dp : values) {
      mismatches += !same_bits(Minmod::slope(dm, dp), minmod(dm, dp));
      mismatches += !same_bits(MonotonizedCentral::slope(dm, dp), mc(dm, dp));
      mismatches += !same_bits(VanLeer::slope(dm, dp), van_leer(dm, dp));
      mismatches += !same_bits(Superbee::slope(dm, dp), superbee(dm, dp));
    }
  CHECK(mismatches == 0);
}
