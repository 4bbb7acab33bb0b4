// The exact sum of doubles, rounded once: a fixed-point accumulator covering the whole double range (Kulisch
// and Miranker 1986, "The arithmetic of the digital computer"; the "long accumulator" of Demmel and Hida
// 2003, SIAM J. Sci. Comput. 25:1214). Each term is added exactly, so the result is the same bits for any
// order of the terms and any way of splitting them into partial sums that are merged afterwards: a field and
// its permutation, any thread count, any number of MPI ranks (core/communicator.hpp reduces the words
// exactly). The value is the exact sum rounded to nearest (ties to even) by the 128-bit integer conversion,
// with a sticky bit for the words below; only a subnormal result can be rounded twice. Non-finite terms are
// counted apart: any NaN, or +inf with -inf, gives NaN; otherwise an infinity wins.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>

namespace masslab::core {

__extension__ typedef unsigned __int128 ExactSumWide;  // GCC and Clang; __extension__ keeps -Wpedantic quiet

class ExactSum {
 public:
  // 32-bit digits in 64-bit words: the lowest bit of word 0 is 2^-1074, a finite double's 53 bits land on at
  // most three words, and the top words leave room for 2^64 times the largest double.
  static constexpr int kDigits = 68;
  // The digits, then the counts of NaN, +inf and -inf terms: what a reduction adds word by word (normalised).
  static constexpr int kWords = kDigits + 3;
  using Words = std::array<std::int64_t, kWords>;

  void add(double x) {
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
    const int biased = static_cast<int>((bits >> 52) & 0x7ff);
    if (biased == 0x7ff) {
      ++w_[kDigits + ((bits & kFraction) ? 0 : (bits >> 63) ? 2 : 1)];
      return;
    }
    const std::uint64_t m = biased ? (bits & kFraction) | (kFraction + 1) : bits & kFraction;
    // The bit of 2^-1074 * m's lowest bit: subnormals and the smallest normals share the scale 2^-1074.
    add_scaled(static_cast<std::int64_t>(m), bits >> 63, biased ? biased - 1 : 0);
  }
  // The terms of a field, through an ExactSumStream (below): about 1.3 ns a term here, against 4 to 5 for
  // add(double).
  void add(std::span<const double> xs);
  // Adds another sum exactly.
  void add(const ExactSum& o) {
    ExactSum b = o;
    b.normalise();
    normalise();
    for (int k = 0; k < kWords; ++k) w_[k] += b.w_[k];
    normalise();
  }

  // The words in their unique normal form (digits in [0, 2^32), the top one signed): the sum of the normal
  // forms of up to 2^31 partial sums, word by word in 64-bit integers, is exact (MPI_SUM on MPI_INT64_T).
  Words words() const {
    ExactSum c = *this;
    c.normalise();
    return c.w_;
  }
  static ExactSum from_words(const Words& w) {
    ExactSum s;
    s.w_ = w;
    s.normalise();
    return s;
  }

  // No term was a NaN or an infinity (a finite total may still round to an infinity).
  bool terms_finite() const { return w_[kDigits] == 0 && w_[kDigits + 1] == 0 && w_[kDigits + 2] == 0; }

  double value() const {
    if (w_[kDigits] > 0 || (w_[kDigits + 1] > 0 && w_[kDigits + 2] > 0))
      return std::numeric_limits<double>::quiet_NaN();
    if (w_[kDigits + 1] > 0) return std::numeric_limits<double>::infinity();
    if (w_[kDigits + 2] > 0) return -std::numeric_limits<double>::infinity();
    ExactSum c = *this;
    c.normalise();
    const bool negative = c.w_[kDigits - 1] < 0;
    if (negative) {  // the magnitude, in normal form
      for (int k = 0; k < kDigits; ++k) c.w_[k] = -c.w_[k];
      c.normalise();
    }
    const auto& d = c.w_;
    int h = kDigits - 1;
    while (h >= 0 && d[h] == 0) --h;
    if (h < 0) return 0.0;
    ExactSumWide m = 0;
    const int low = h >= 2 ? h - 2 : 0;
    for (int k = h; k >= low; --k) m = (m << 32) | static_cast<std::uint64_t>(d[k]);
    for (int k = low - 1; k >= 0; --k)
      if (d[k] != 0) {
        m |= 1;  // sticky: m has at least 65 significant bits, so this only breaks ties
        break;
      }
    const double r = std::ldexp(static_cast<double>(m), 32 * low - 1074);
    return negative ? -r : r;
  }

 private:
  friend class ExactSumStream;
  static constexpr std::uint64_t kFraction = (std::uint64_t{1} << 52) - 1;
  static constexpr std::uint64_t kDigitMask = 0xffffffffu;
  static constexpr int kNormaliseEvery = 1 << 30;  // each add moves a word by less than 2^32

  // Adds (negative ? -m : m) 2^(p - 1074), 0 <= m < 2^63: at most 95 bits, three digits from digit p / 32.
  void add_scaled(std::int64_t m, bool negative, int p) {
    const ExactSumWide v = static_cast<ExactSumWide>(static_cast<std::uint64_t>(m)) << (p & 31);
    const int k = p >> 5;
    const auto d0 = static_cast<std::int64_t>(static_cast<std::uint64_t>(v) & kDigitMask);
    const auto d1 = static_cast<std::int64_t>(static_cast<std::uint64_t>(v >> 32) & kDigitMask);
    const auto d2 = static_cast<std::int64_t>(static_cast<std::uint64_t>(v >> 64));
    if (negative) {
      w_[k] -= d0, w_[k + 1] -= d1, w_[k + 2] -= d2;
    } else {
      w_[k] += d0, w_[k + 1] += d1, w_[k + 2] += d2;
    }
    if (++pending_ == kNormaliseEvery) normalise();
  }

  void normalise() {
    for (int k = 0; k + 1 < kDigits; ++k) {
      const std::int64_t carry = w_[k] >> 32;  // floor division: the digit left is in [0, 2^32)
      w_[k] -= carry * (std::int64_t{1} << 32);
      w_[k + 1] += carry;
    }
    pending_ = 0;
  }

  Words w_{};
  int pending_ = 0;
};

// Terms added to an ExactSum in pieces (the rows of a field, say), at the speed of one long span: each term goes
// to a 64-bit integer per exponent (Neal 2015, "Fast exact summation using small and large superaccumulators",
// arXiv:1505.05571), two such tables taking turns so that equal exponents in a row do not wait on each other,
// and the tables are carried into the sum's digits every 1024 terms (1024 mantissas of 53 bits fit a 64-bit
// integer) and when the stream ends. The 32 KB of tables are cleared once, not per piece.
class ExactSumStream {
 public:
  explicit ExactSumStream(ExactSum& into) : into_(into) {}
  ExactSumStream(const ExactSumStream&) = delete;
  ExactSumStream& operator=(const ExactSumStream&) = delete;
  ~ExactSumStream() { flush(); }

  void add(std::span<const double> xs) {
    const std::size_t n = xs.size();
    for (std::size_t i = 0; i < n;) {
      const std::size_t end = i + std::min<std::size_t>(n - i, kBatch - pending_);
      pending_ += static_cast<int>(end - i);
      widen_range(xs.data() + i, end - i);
      if (odd_turn_ && i < end) put(odd_, xs[i++]), odd_turn_ = false;  // the tables take turns across pieces
      for (; i + 1 < end; i += 2) {
        put(even_, xs[i]);
        put(odd_, xs[i + 1]);
      }
      if (i < end) put(even_, xs[i++]), odd_turn_ = true;
      if (pending_ == kBatch) flush();
    }
  }
  // Carries the tables into the sum (also done by the destructor).
  void flush() {
    for (int e = lo_; e <= hi_; ++e) {
      const std::int64_t v = even_[e] + odd_[e];  // together below 1024 (2^53 - 1) in size: no overflow
      even_[e] = odd_[e] = 0;
      if (v != 0) into_.add_scaled(v < 0 ? -v : v, v < 0, e - 1);
    }
    lo_ = kExponents;
    hi_ = -1;
    pending_ = 0;
    odd_turn_ = false;
  }

 private:
  static constexpr int kExponents = 2048;
  static constexpr int kBatch = 1024;  // 512 a table: their sum stays below 2^63

  // The exponents the terms can touch, in a pass of their own (min and max in the adding loop would chain it);
  // zeros, subnormals (table entry 1), infinities and NaNs only widen the range.
  void widen_range(const double* x, std::size_t n) {
    auto lo = static_cast<std::uint32_t>(lo_), hi = static_cast<std::uint32_t>(std::max(hi_, 0));
    for (std::size_t k = 0; k < n; ++k) {
      const auto e = static_cast<std::uint32_t>(std::bit_cast<std::uint64_t>(x[k]) >> 52) & 0x7ffu;
      lo = std::min(lo, e);
      hi = std::max(hi, e);
    }
    if (lo == 0) lo = 1, hi = std::max(hi, 1u);  // zeros and subnormals: entry 1
    lo_ = static_cast<int>(lo);
    hi_ = static_cast<int>(hi);
  }

  void put(std::array<std::int64_t, kExponents>& table, double x) {
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
    const auto biased = static_cast<std::uint32_t>(bits >> 52) & 0x7ffu;
    if (biased - 1 >= 0x7fe) [[unlikely]] {  // zero, subnormal, infinity or NaN
      if (biased == 0x7ff)
        into_.add(x);
      else if (const auto m = static_cast<std::int64_t>(bits & ExactSum::kFraction); m != 0)
        table[1] += (bits >> 63) ? -m : m;  // the scale of the subnormals is the smallest normals'
      return;
    }
    const auto m = static_cast<std::int64_t>((bits & ExactSum::kFraction) | (ExactSum::kFraction + 1));
    const std::int64_t sign = static_cast<std::int64_t>(bits) >> 63;  // 0 or -1
    table[biased] += (m ^ sign) - sign;
  }

  ExactSum& into_;
  std::array<std::int64_t, kExponents> even_{}, odd_{};
  int lo_ = kExponents, hi_ = -1, pending_ = 0;
  bool odd_turn_ = false;
};

inline void ExactSum::add(std::span<const double> xs) {
  ExactSumStream stream(*this);
  stream.add(xs);
}

// The exact sum of xs rounded once: the same bits for any order of the terms.
inline double exact_sum(std::span<const double> xs) {
  ExactSum s;
  s.add(xs);
  return s.value();
}

}  // namespace masslab::core
