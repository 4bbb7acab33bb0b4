// core::ExactSum: exact accumulation rounded once, independent of the order and of how the terms are split.
#include <algorithm>
#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <span>
#include <vector>

#include <omp.h>

#include "compare/metrics.hpp"
#include "core/exact_sum.hpp"
#include "core/summation.hpp"

using masslab::core::exact_sum;
using masslab::core::ExactSum;

TEST_CASE("ExactSum keeps every bit of every term and rounds once to nearest even", "[unit][summation]") {
  CHECK(exact_sum(std::vector<double>{1.0, 1e100, 1.0, -1e100}) == 2.0);
  CHECK(exact_sum(std::vector<double>{1.0, std::ldexp(1.0, -60), -1.0}) == std::ldexp(1.0, -60));
  // A tie rounds to even; anything below the tie breaks it.
  CHECK(exact_sum(std::vector<double>{1.0, std::ldexp(1.0, -53)}) == 1.0);
  CHECK(exact_sum(std::vector<double>{1.0, std::ldexp(1.0, -53), std::ldexp(1.0, -200)}) ==
        1.0 + std::ldexp(1.0, -52));
  CHECK(exact_sum(std::vector<double>{-1.0, -std::ldexp(1.0, -53), -std::ldexp(1.0, -200)}) ==
        -(1.0 + std::ldexp(1.0, -52)));
  const double tiny = std::numeric_limits<double>::denorm_min();
  CHECK(exact_sum(std::vector<double>{tiny, tiny, tiny}) == 3 * tiny);
  const double big = std::numeric_limits<double>::max();
  CHECK(exact_sum(std::vector<double>{big, big, -big}) == big);  // no overflow on the way
  CHECK(exact_sum(std::vector<double>{0.1, -0.1, -0.0}) == 0.0);
  CHECK(std::isnan(exact_sum(std::vector<double>{1.0, std::nan("")})));
  const double inf = std::numeric_limits<double>::infinity();
  CHECK(exact_sum(std::vector<double>{1.0, inf}) == inf);
  CHECK(exact_sum(std::vector<double>{-inf, 1.0}) == -inf);
  CHECK(std::isnan(exact_sum(std::vector<double>{inf, -inf})));
}

TEST_CASE("ExactSum gives the same bits for any order and any split into merged partial sums",
          "[unit][summation]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-80, 80);
  std::vector<double> xs(20000);
  for (double& x : xs) x = std::ldexp(mantissa(rng), exponent(rng));
  const double reference = exact_sum(xs);
  // Within one rounding of a compensated sum of the sorted terms, itself accurate to about one rounding.
  std::vector<double> sorted = xs;
  std::sort(sorted.begin(), sorted.end());
  const double neumaier = masslab::core::neumaier_sum(sorted);
  CHECK(std::abs(reference - neumaier) <= 2 * std::numeric_limits<double>::epsilon() * std::abs(reference));
  for (int round = 0; round < 5; ++round) {
    std::shuffle(xs.begin(), xs.end(), rng);
    CHECK(exact_sum(xs) == reference);
    // Partial sums of uneven pieces, merged in another order and through the words (the MPI reduction).
    ExactSum a, b, c;
    const std::size_t cut1 = 1 + rng() % 5000, cut2 = cut1 + rng() % 10000;
    for (std::size_t i = 0; i < xs.size(); ++i) (i < cut1 ? a : i < cut2 ? b : c).add(xs[i]);
    ExactSum merged = ExactSum::from_words(c.words());
    merged.add(a);
    merged.add(ExactSum::from_words(b.words()));
    CHECK(merged.value() == reference);
  }
}

TEST_CASE("ExactSum's batched field sum agrees with term-by-term adds, at the largest mantissas too",
          "[unit][summation]") {
  // 5000 terms of the largest mantissa of one sign fill the per-exponent integers to their limit between
  // carries.
  std::vector<double> xs(5000, 2.0 - std::ldexp(1.0, -52));
  xs.push_back(-std::numeric_limits<double>::denorm_min());
  xs.push_back(std::numeric_limits<double>::infinity());
  for (std::size_t drop : {std::size_t{2}, std::size_t{1}, std::size_t{0}}) {
    const std::span<const double> terms(xs.data(), xs.size() - drop);
    ExactSum batched, one_by_one;
    batched.add(terms);
    for (double x : terms) one_by_one.add(x);
    CHECK(batched.words() == one_by_one.words());
    CHECK(std::bit_cast<std::uint64_t>(batched.value()) == std::bit_cast<std::uint64_t>(one_by_one.value()));
  }
  std::vector<double> negative(3000, -(2.0 - std::ldexp(1.0, -52)));
  ExactSum a, b;
  a.add(negative);
  for (double x : negative) b.add(x);
  CHECK(a.value() == b.value());
  CHECK(a.value() == -3000 * (2.0 - std::ldexp(1.0, -52)));
}

TEST_CASE("ExactSumStream fed in pieces gives the bits of one span, across batch carries", "[unit][summation]") {
  // Magnitudes over 600 binades and both signs, so that the per-exponent integers and the carries between
  // batches (every 1024 terms) are exercised; pieces of 1 to 97 terms cut the batches anywhere.
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300), piece(1, 97);
  std::vector<double> xs(10000);
  for (double& x : xs) x = std::ldexp(mantissa(random), exponent(random));
  xs[5000] = 2.0 - std::ldexp(1.0, -52);
  ExactSum whole;
  whole.add(xs);
  ExactSum pieces;
  {
    masslab::core::ExactSumStream stream(pieces);
    for (std::size_t i = 0; i < xs.size();) {
      const std::size_t n = std::min<std::size_t>(piece(random), xs.size() - i);
      stream.add(std::span<const double>(xs.data() + i, n));
      i += n;
    }
  }
  ExactSum one_by_one;
  for (double x : xs) one_by_one.add(x);
  CHECK(pieces.words() == whole.words());
  CHECK(pieces.words() == one_by_one.words());
  // An infinity in a piece is counted, as by add(double).
  ExactSum with_inf;
  {
    masslab::core::ExactSumStream stream(with_inf);
    stream.add(std::span<const double>(xs.data(), 3));
    const double inf = std::numeric_limits<double>::infinity();
    stream.add(std::span<const double>(&inf, 1));
  }
  CHECK(with_inf.value() == std::numeric_limits<double>::infinity());
}

TEST_CASE("Error norms and the mass scale are the exact sums of their terms, on any number of threads",
          "[unit][summation]") {
  // 100,003 cells: split over threads, in pieces that do not divide them.
  const std::size_t n = 100003;
  std::vector<double> numeric(n), exact(n);
  for (std::size_t i = 0; i < n; ++i) {
    exact[i] = std::sin(0.001 * i) * std::ldexp(1.0, static_cast<int>(i % 40) - 20);
    numeric[i] = exact[i] * (1 + 1e-3 * std::cos(0.37 * i));
  }
  ExactSum e1, e2, x1, x2, s0, s1;
  double einf = 0, xinf = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = std::abs(numeric[i] - exact[i]), x = std::abs(exact[i]);
    e1.add(e), e2.add(e * e), x1.add(x), x2.add(x * x);
    einf = std::max(einf, e), xinf = std::max(xinf, x);
    s0.add(numeric[i]), s1.add(std::abs(numeric[i]));
  }
  const double w = 0.5 / 2.0;
  const int threads = omp_get_max_threads();
  for (const int t : {1, 2}) {
    INFO(t << " threads");
    omp_set_num_threads(t);
    const masslab::compare::ErrorNorms norms = masslab::compare::error_norms(numeric, exact, 0.5, 2.0);
    CHECK(norms.L1 == e1.value() * w);
    CHECK(norms.L2 == std::sqrt(e2.value() * w));
    CHECK(norms.Linf == einf);
    CHECK(norms.rel_L1 == norms.L1 / (x1.value() * w));
    CHECK(norms.rel_L2 == norms.L2 / std::sqrt(x2.value() * w));
    CHECK(norms.rel_Linf == einf / xinf);
    CHECK(masslab::compare::mass_scale(numeric, 0.5) == std::max(std::abs(s0.value()), s1.value()) * 0.5);
    // A non-finite error anywhere: Linf says so (NaN for a NaN, inf for an infinity).
    std::vector<double> bad = numeric;
    bad[n / 2 + 17] = std::numeric_limits<double>::quiet_NaN();
    CHECK(std::isnan(masslab::compare::error_norms(bad, exact, 0.5, 2.0).Linf));
    bad[n / 2 + 17] = std::numeric_limits<double>::infinity();
    CHECK(std::isinf(masslab::compare::error_norms(bad, exact, 0.5, 2.0).Linf));
  }
  omp_set_num_threads(threads);
}
