#include "strata/core/exact_sum.hpp"

#include <cmath>
#include <limits>

namespace strata {

namespace {
constexpr std::int64_t kBase = std::int64_t{1} << 32;

// Carries so that digits 0 … kDigits − 2 lie in [0, 2^32) and the top one takes the sign.
void carry(std::int64_t* d) {
  for (int i = 0; i + 1 < ExactSum::kDigits; ++i) {
    const std::int64_t c = d[i] >= 0 ? d[i] / kBase : -((-d[i] + kBase - 1) / kBase);  // floor
    d[i] -= c * kBase;
    d[i + 1] += c;
  }
}
}  // namespace

void ExactSum::add(double x) {
  if (!std::isfinite(x)) {
    ++w_[kDigits];
    return;
  }
  if (x == 0.0) return;
  int e = 0;
  const double m = std::frexp(x, &e);  // x = m 2^e, 0.5 ≤ |m| < 1
  const auto mant = static_cast<std::int64_t>(std::ldexp(std::fabs(m), 53));  // < 2^53, exact
  const int bit = e - 53 + kOffset;  // x = ±mant 2^(bit − kOffset), bit ≥ 1152 − 1074 − 53 > 0
  const int digit = bit / 32;
  const unsigned __int128 v = static_cast<unsigned __int128>(mant) << (bit % 32);
  const std::int64_t sign = x < 0 ? -1 : 1;
  w_[static_cast<std::size_t>(digit)] += sign * static_cast<std::int64_t>(v & 0xffffffffu);
  w_[static_cast<std::size_t>(digit + 1)] += sign * static_cast<std::int64_t>((v >> 32) & 0xffffffffu);
  w_[static_cast<std::size_t>(digit + 2)] += sign * static_cast<std::int64_t>(v >> 64);
  if (++pending_ >= (std::int64_t{1} << 30)) normalise();  // each digit moves by < 2^32 an addition
}

void ExactSum::normalise() {
  carry(w_.data());
  pending_ = 0;
}

void ExactSum::merge(const ExactSum& other) {
  ExactSum o = other;
  o.normalise();
  normalise();
  add_words(o.w_.data(), w_.data(), 1);
}

void ExactSum::add_words(const std::int64_t* v, std::int64_t* w, int n) {
  for (int s = 0; s < n; ++s) {
    for (int i = 0; i < kWords; ++i) w[s * kWords + i] += v[s * kWords + i];
    carry(w + s * kWords);
  }
}

double ExactSum::value() const {
  if (w_[kDigits] != 0) return std::numeric_limits<double>::quiet_NaN();
  std::array<std::int64_t, kWords> d = w_;
  carry(d.data());
  // A negative sum: its magnitude's digits, then the sign; so the rounding below never cancels.
  double sign = 1.0;
  if (d[kDigits - 1] < 0) {
    sign = -1.0;
    for (int i = 0; i < kDigits; ++i) d[static_cast<std::size_t>(i)] = -d[static_cast<std::size_t>(i)];
    carry(d.data());
  }
  // From the most significant digit down: the first three non-zero digits hold the 53 leading bits
  // and more; the fixed order makes the rounding a function of the exact value alone.
  double r = 0.0;
  for (int i = kDigits - 1; i >= 0; --i)
    if (d[static_cast<std::size_t>(i)] != 0) r += std::ldexp(double(d[static_cast<std::size_t>(i)]), 32 * i - kOffset);
  return sign * r;
}

}  // namespace strata
