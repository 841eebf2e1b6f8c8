// Gauss–Legendre quadrature rules (Abramowitz & Stegun 1964, 25.4.29), for the cell averages of
// the problem generators and the integrals of the cosmology module.
#pragma once

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <vector>

namespace strata {

// n-point Gauss–Legendre rule on [−1/2, 1/2] with weights summing to 1: exact for polynomials of
// degree 2n − 1, so a cell average of a smooth function has error O(h^2n).
class GaussLegendre {
 public:
  explicit GaussLegendre(int n) {
    if (n < 1 || n > 64) throw std::invalid_argument("Gauss-Legendre rule needs 1..64 points");
    const auto size = static_cast<std::size_t>(n);
    nodes_.resize(size);
    weights_.resize(size);
    const double pi = std::acos(-1.0);
    for (int i = 0; i < (n + 1) / 2; ++i) {
      // Newton's iteration on P_n from the asymptotic guess of the i-th root (A&S 22.16.6).
      double x = std::cos(pi * (i + 0.75) / (n + 0.5));
      double derivative = 1;
      for (int iteration = 0; iteration < 100; ++iteration) {
        double p0 = 1.0, p1 = x;  // P_0, P_1; the recurrence (k+1)P_{k+1} = (2k+1)x P_k − k P_{k−1}
        for (int k = 1; k < n; ++k) {
          const double p2 = ((2.0 * k + 1.0) * x * p1 - k * p0) / (k + 1.0);
          p0 = p1;
          p1 = p2;
        }
        derivative = n * (x * p1 - p0) / (x * x - 1.0);
        const double step = p1 / derivative;
        x -= step;
        if (std::fabs(step) < 1e-16) break;
      }
      const double w = 2.0 / ((1.0 - x * x) * derivative * derivative);  // A&S 25.4.29
      const auto lo = static_cast<std::size_t>(i), hi = size - 1 - lo;
      nodes_[lo] = -0.5 * x;
      nodes_[hi] = 0.5 * x;
      weights_[lo] = weights_[hi] = 0.5 * w;
    }
    if (n % 2 == 1) nodes_[size / 2] = 0.0;
  }

  int size() const { return static_cast<int>(nodes_.size()); }
  double node(int i) const { return nodes_[static_cast<std::size_t>(i)]; }
  double weight(int i) const { return weights_[static_cast<std::size_t>(i)]; }

 private:
  std::vector<double> nodes_, weights_;
};

}  // namespace strata
