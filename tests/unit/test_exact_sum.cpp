// The exact sum of doubles (core/exact_sum.hpp) and its reduction over ranks (Comm::sum): the value
// of a sum is independent of the order and grouping of its terms, and of the number of ranks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "strata/core/exact_sum.hpp"
#include "strata/parallel/comm.hpp"

using namespace strata;

namespace {
// Terms of every magnitude and sign, with cancellations: products of a multigrid residual spread
// over 10^-300 … 10^300, subnormals and exact opposites.
std::vector<double> terms(std::size_t n) {
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> mant(-1.0, 1.0);
  std::uniform_int_distribution<int> exp(-1000, 1000);
  std::vector<double> v;
  for (std::size_t i = 0; i < n; ++i) v.push_back(std::ldexp(mant(rng), exp(rng) % (i % 3 == 0 ? 1000 : 40)));
  v.push_back(std::numeric_limits<double>::denorm_min());
  v.push_back(-std::numeric_limits<double>::max());
  v.push_back(std::numeric_limits<double>::max());
  v.push_back(1e300);
  v.push_back(-1e300);
  return v;
}

double sum_of(const std::vector<double>& v) {
  ExactSum s;
  for (double x : v) s.add(x);
  return s.value();
}
}  // namespace

TEST(ExactSum, GivenTermsThatCancel_ThenTheSumIsExact) {
  ExactSum s;
  for (double x : {1e100, 1.0, -1e100, 1e-300, -1e-300, 0.5}) s.add(x);
  EXPECT_EQ(s.value(), 1.5);  // a double sum in this order gives 0.5
  ExactSum t;
  for (double x : {0.1, 0.2, -0.3}) t.add(x);
  // 0.1 + 0.2 − 0.3 of the doubles nearest those decimals is exactly 2^-55 (Python's fractions); a
  // double sum in this order gives 2^-54, in the order 0.1 − 0.3 + 0.2 it gives 2^-55.
  EXPECT_EQ(t.value(), std::ldexp(1.0, -55));
  ExactSum u;
  for (double x : {0.1, -0.3, 0.2}) u.add(x);
  EXPECT_EQ(u.value(), t.value());
  ExactSum nan;
  nan.add(1.0);
  nan.add(std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(nan.value()));
  EXPECT_EQ(ExactSum{}.value(), 0.0);
  ExactSum neg;
  for (double x : {-3.0, 1e-20}) neg.add(x);
  EXPECT_EQ(neg.value(), -3.0 + 1e-20);  // a negative sum rounds like its magnitude
}

TEST(ExactSum, GivenTheSameTermsInAnyOrderOrGrouping_ThenTheSameBits) {
  std::vector<double> v = terms(20000);
  const double reference = sum_of(v);
  EXPECT_TRUE(std::isfinite(reference));
  std::mt19937 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    std::shuffle(v.begin(), v.end(), rng);
    EXPECT_EQ(sum_of(v), reference);
    // Split into partial accumulators of uneven sizes, merged in a shuffled order.
    std::vector<ExactSum> parts(7);
    for (std::size_t i = 0; i < v.size(); ++i) parts[(i * i) % parts.size()].add(v[i]);
    std::shuffle(parts.begin(), parts.end(), rng);
    ExactSum merged;
    for (const ExactSum& p : parts) merged.merge(p);
    EXPECT_EQ(merged.value(), reference);
  }
}

TEST(ExactSum, GivenIntegerMultiplesOfAPowerOfTwo_ThenTheValueIsTheIntegerSumWithinOneUlp) {
  // Terms k 2^-30 with |k| < 2^52 are exact doubles and their exact sum is an integer sum
  // (__int128, an independent computation): the value is within one ulp of it.
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<std::int64_t> k(-(std::int64_t{1} << 52) + 1, (std::int64_t{1} << 52) - 1);
  for (int trial = 0; trial < 20; ++trial) {
    ExactSum s;
    __int128 exact = 0;
    for (int i = 0; i < 1000 + 5000 * trial; ++i) {
      const std::int64_t n = k(rng) >> (i % 40);
      exact += n;
      s.add(std::ldexp(double(n), -30));
    }
    const double want = std::ldexp(static_cast<double>(exact), -30);
    EXPECT_LE(std::fabs(s.value() - want), std::fabs(want) * std::numeric_limits<double>::epsilon()) << trial;
  }
}

TEST(ExactSum, GivenTermsSpreadOverTheRanks_WhenSummedOverThem_ThenTheSameBitsAsOneRankSummingAll) {
  const Comm comm = Comm::world();
  const std::vector<double> v = terms(5000);
  ExactSum mine;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (static_cast<int>((i * 7) % static_cast<std::size_t>(comm.size())) == comm.rank()) mine.add(v[i]);
  comm.sum(mine);
  EXPECT_EQ(mine.value(), sum_of(v)) << "on " << comm.size() << " ranks";
}
