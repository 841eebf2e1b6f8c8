#include "strata/cosmology/zeldovich.hpp"

#include <cmath>
#include <string>

#include "strata/core/error.hpp"

namespace strata::cosmology {

double zeldovich_velocity_factor(const Cosmology& cosmology, double a) {
  return cosmology.adot(a) * cosmology.growth_rate(a);
}

ZeldovichPancake::ZeldovichPancake(const Cosmology& cosmology, double wavelength, double a_caustic)
    : cosmology_(cosmology), wavelength_(wavelength), k_(0), d_caustic_(1) {
  if (!(wavelength > 0)) throw InputError("zeldovich: wavelength must be > 0 (got " + std::to_string(wavelength) + ")");
  if (!(a_caustic > 0)) throw InputError("zeldovich: a_caustic must be > 0 (got " + std::to_string(a_caustic) + ")");
  k_ = 2.0 * std::acos(-1.0) / wavelength;
  d_caustic_ = cosmology_.growth_factor(a_caustic);
}

double ZeldovichPancake::amplitude(double a) const { return cosmology_.growth_factor(a) / d_caustic_; }

ZeldovichPancake::State ZeldovichPancake::lagrangian(double q, double a) const {
  const double A = amplitude(a), s = std::sin(k_ * q), c = std::cos(k_ * q);
  State st;
  st.q = q;
  st.x = q - A * s / k_;
  st.density = 1.0 / (1.0 - A * c);
  st.velocity = -zeldovich_velocity_factor(cosmology_, a) * A * s / k_;
  return st;
}

ZeldovichPancake::State ZeldovichPancake::eulerian(double x, double a) const {
  const double A = amplitude(a);
  if (!(A < 1.0))
    throw RuntimeFailure("zeldovich: a = " + std::to_string(a) + " is past the caustic (A = " + std::to_string(A) +
                         "); the flow is multi-stream");
  // Solve x = q − A sin(kq)/k for q: monotone (dx/dq = 1 − A cos kq ≥ 1 − A > 0). Newton from
  // q = x, safeguarded by the bracket [x − A/k, x + A/k].
  double lo = x - A / k_, hi = x + A / k_, q = x;
  for (int iter = 0; iter < 100; ++iter) {
    const double g = q - A * std::sin(k_ * q) / k_ - x;
    if (g == 0) break;
    if (g < 0)
      lo = q;
    else
      hi = q;
    double next = q - g / (1.0 - A * std::cos(k_ * q));
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const bool done = std::abs(next - q) <= 1e-15 * (std::abs(q) + wavelength_);
    q = next;
    if (done) break;
  }
  return lagrangian(q, a);
}

}  // namespace strata::cosmology
