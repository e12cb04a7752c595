// Closed-form utilities: quadratic and piecewise-linear dead-zone.
#include <cmath>
#include <stdexcept>
#include <string>

#include "adp/format.hpp"
#include "adp/verify/optimal.hpp"

namespace adp::verify {

ChannelUtility quadratic_utility(double r) {
  if (!(r > 0.0) || !std::isfinite(r))
    throw std::invalid_argument("quadratic utility: r must be positive and finite, got " + number_text(r));
  return [r](double u, int) { return UtilityPoint{r * u * u, 2.0 * r * u, 2.0 * r}; };
}

ChannelUtility linear_dead_zone_utility(double r, double b_l, double b_r, double s_l, double s_r) {
  if (!(r > 0.0) || !std::isfinite(r)) throw std::invalid_argument("dead-zone utility: r must be positive and finite");
  if (!(b_l <= 0.0 && b_r >= 0.0) || !std::isfinite(b_l) || !std::isfinite(b_r))
    throw std::invalid_argument("dead-zone utility: the band must contain 0 (b_l <= 0 <= b_r)");
  if (!(s_l > 0.0 && s_r > 0.0) || !std::isfinite(s_l) || !std::isfinite(s_r))
    throw std::invalid_argument("dead-zone utility: slopes must be positive and finite");
  // Phi^{-1}(u) = u / s + b on each side, so W = 2 r (u^2 / (2 s) + b u).
  return [r, b_l, b_r, s_l, s_r](double u, int side) {
    const bool right = u > 0.0 || (u == 0.0 && side > 0);
    const double s = right ? s_r : s_l;
    const double b = right ? b_r : b_l;
    return UtilityPoint{r * u * u / s + 2.0 * r * b * u, 2.0 * r * (u / s + b), 2.0 * r / s};
  };
}

}  // namespace adp::verify
