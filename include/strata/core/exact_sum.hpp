// An exact sum of doubles (a long accumulator after Kulisch): a fixed-point integer spanning every
// finite double, in 32-bit digits held in 64-bit words. Additions are exact, so any order of them,
// and any grouping into partial sums merged later, gives the same value: a sum over ranks is the
// same bits on any decomposition (Comm::sum(ExactSum&)), whatever the number of terms, in one
// reduction of 73 words. The value is the exact sum rounded to a double by a fixed procedure.
#pragma once

#include <array>
#include <cstdint>

namespace strata {

class ExactSum {
 public:
  // 32-bit digits; digit i weighs 2^(32 i − kOffset). The smallest subnormal is 2^-1074 and the
  // largest double below 2^1024, so 2^-1152 … 2^1152 with room for carries.
  static constexpr int kDigits = 72;
  static constexpr int kOffset = 1152;
  static constexpr int kWords = kDigits + 1;  // the digits and the count of non-finite terms

  void add(double x);
  void merge(const ExactSum& other);
  double value() const;  // NaN if a term was not finite

  // For the reduction over ranks: the normalised words (digits in [0, 2^32) below the top one).
  std::int64_t* words() { return w_.data(); }
  void normalise();
  // w ← w + v for normalised word arrays of n sums each (the MPI reduction's operator).
  static void add_words(const std::int64_t* v, std::int64_t* w, int n);

 private:
  std::array<std::int64_t, kWords> w_{};
  std::int64_t pending_ = 0;  // additions since the last normalisation
};

}  // namespace strata
