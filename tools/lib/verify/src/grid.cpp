// Grids of initial states, eta, and V*, J0 and J_pi over a grid.
#include "adp/verify/grid.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "detail.hpp"

namespace adp::verify {

using detail::Sum;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

std::vector<Vec> grid_initial_states(int G, int n, double half_width) {
  if (G < 1) throw std::invalid_argument("verify: grid size must be at least 1");
  if (n < 1) throw std::invalid_argument("verify: need at least one state");
  if (!(half_width >= 0.0) || !std::isfinite(half_width))
    throw std::invalid_argument("verify: grid half-width must be finite and non-negative");
  auto coord = [&](int i) { return G == 1 ? 0.0 : -half_width + 2.0 * half_width * i / (G - 1); };
  std::vector<Vec> out;
  if (n == 1) {
    for (int i = 0; i < G; ++i) out.push_back(Vec::Constant(1, coord(i)));
    return out;
  }
  for (int i = 0; i < G; ++i)
    for (int l = 0; l < G; ++l) {
      Vec x = Vec::Zero(n);
      x(0) = coord(i);
      x(1) = coord(l);
      out.push_back(x);
    }
  return out;
}

bool eta_defined(const std::vector<double>& zero_control, const std::vector<double>& optimal) {
  if (zero_control.size() != optimal.size() || optimal.empty()) return false;
  Sum den;
  for (std::size_t i = 0; i < optimal.size(); ++i) {
    if (!std::isfinite(zero_control[i]) || !std::isfinite(optimal[i])) return false;
    den.add(zero_control[i] - optimal[i]);
  }
  return den.value() > 0.0;
}

double eta(const std::vector<double>& zero_control, const std::vector<double>& policy,
           const std::vector<double>& optimal) {
  if (zero_control.size() != policy.size() || policy.size() != optimal.size())
    throw std::invalid_argument("verify: eta needs as many J0, J_pi and V* values");
  Sum num, den;
  for (std::size_t i = 0; i < optimal.size(); ++i) {
    if (!std::isfinite(zero_control[i]) || !std::isfinite(optimal[i]))
      throw std::invalid_argument("verify: eta needs finite J0 and V*");
    if (std::isnan(policy[i])) throw std::invalid_argument("verify: J_pi is NaN");
    if (std::isinf(policy[i])) return -kInf;  // the policy diverges from this state
    num.add(zero_control[i] - policy[i]);
    den.add(zero_control[i] - optimal[i]);
  }
  if (!(den.value() > 0.0))
    throw std::invalid_argument("verify: eta is undefined: the optimal control gains nothing over u = 0");
  return num.value() / den.value();
}

GridResult evaluate_grid(const sim::Plant& plant, const Problem& problem, const std::vector<Vec>& initial_states,
                         const Policy& policy, const OptimalOptions& options) {
  GridResult g;
  std::vector<double> j0, jpi, vstar;
  for (const Vec& x0 : initial_states) {
    GridPoint pt;
    pt.x0 = x0;
    pt.optimal = optimal_cost(plant, problem, x0, options);
    pt.zero_control_cost = zero_control_cost(plant, problem, x0);
    pt.policy_cost = policy_cost(plant, problem, x0, policy).cost;
    pt.policy_first_control = policy(x0);
    if (std::isfinite(pt.zero_control_cost)) {
      j0.push_back(pt.zero_control_cost);
      jpi.push_back(pt.policy_cost);
      vstar.push_back(pt.optimal.cost);
    }
    g.points.push_back(std::move(pt));
  }
  g.eta_points = static_cast<int>(j0.size());
  g.eta = j0.empty() ? std::numeric_limits<double>::quiet_NaN() : eta(j0, jpi, vstar);
  return g;
}

}  // namespace adp::verify
