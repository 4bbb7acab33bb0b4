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
