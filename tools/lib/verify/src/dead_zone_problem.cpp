// The problem as the simulator's true dead-zones define it. Kept in its own
// translation unit: it is the only part of the library that calls into the
// simulator's dead-zone code.
#include <cmath>
#include <stdexcept>
#include <string>

#include "adp/format.hpp"
#include "adp/sim/models.hpp"
#include "adp/verify/optimal.hpp"

namespace adp::verify {

namespace {

bool piecewise_linear(const sim::DeadZone& d) { return d.a_l == 0.0 && d.c_l == 0.0 && d.a_r == 0.0 && d.c_r == 0.0; }

}  // namespace

ChannelUtility dead_zone_utility(const sim::DeadZone& dead_zone, double r, double v_min, double v_max) {
  if (!(v_min <= dead_zone.b_l && dead_zone.b_r <= v_max))
    throw std::invalid_argument("dead-zone utility: command limits must contain the band");
  if (piecewise_linear(dead_zone))
    return linear_dead_zone_utility(r, dead_zone.b_l, dead_zone.b_r, dead_zone.s_l, dead_zone.s_r);
  if (!(r > 0.0) || !std::isfinite(r)) throw std::invalid_argument("dead-zone utility: r must be positive and finite");
  // Phi'(v) just outside the band, for the one-sided curvature at u = 0.
  const sim::DeadZone& d = dead_zone;
  const double dphi_right = sim::models::dead_zone_side_slope(d.s_r, d.a_r, d.c_r, d.b_r, d.b_r);
  const double dphi_left = sim::models::dead_zone_side_slope(d.s_l, d.a_l, d.c_l, d.b_l, d.b_l);
  if (!(dphi_right > 0.0 && dphi_left > 0.0))
    throw std::invalid_argument("dead-zone utility: Phi must be increasing at the band edges");
  return [d, r, v_min, v_max, dphi_right, dphi_left](double u, int side) {
    if (u == 0.0) {
      const bool right = side > 0;
      return UtilityPoint{0.0, 2.0 * r * (right ? d.b_r : d.b_l), 2.0 * r / (right ? dphi_right : dphi_left)};
    }
    // W' = 2 r Phi^{-1}(u) (DeadZone::utility_derivative) and
    // W'' = 2 r / Phi'(Phi^{-1}(u)), from one inversion.
    const double v = d.inverse(u, v_min, v_max);
    const double dphi = d.derivative(v);
    if (!(dphi > 0.0)) throw std::runtime_error("dead-zone utility: Phi is not increasing at u = " + number_text(u));
    return UtilityPoint{d.utility(u, r, v_min, v_max), 2.0 * r * v, 2.0 * r / dphi};
  };
}

Problem dead_zone_problem(const Mat& Q, const Vec& r, const std::vector<sim::DeadZone>& dead_zones, const Vec& v_min,
                          const Vec& v_max, double gamma) {
  const Eigen::Index m = r.size();
  if (static_cast<Eigen::Index>(dead_zones.size()) != m || v_min.size() != m || v_max.size() != m)
    throw std::invalid_argument("dead-zone problem: r, dead_zones, v_min, v_max must have m entries");
  Problem p;
  p.Q = Q;
  p.gamma = gamma;
  p.u_min.resize(m);
  p.u_max.resize(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    const sim::DeadZone& d = dead_zones[static_cast<std::size_t>(j)];
    if (!(v_min(j) < v_max(j)))
      throw std::invalid_argument("dead-zone problem: v_min must be below v_max on channel " + std::to_string(j));
    if (!d.monotone_on(v_min(j), v_max(j)))
      throw std::invalid_argument("dead-zone problem: channel " + std::to_string(j) +
                                  " is not monotone on [v_min, v_max]");
    p.u_min(j) = d.output(v_min(j));
    p.u_max(j) = d.output(v_max(j));
    p.utility.push_back(dead_zone_utility(d, r(j), v_min(j), v_max(j)));
  }
  horizon(gamma);  // validates gamma
  return p;
}

}  // namespace adp::verify
