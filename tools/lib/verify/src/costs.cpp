// J_pi and J0 on the true plant.
#include "adp/verify/costs.hpp"

#include <limits>
#include <stdexcept>
#include <string>

#include "detail.hpp"

namespace adp::verify {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

Rollout policy_cost(const sim::Plant& plant, const Problem& problem, const Vec& x0, const Policy& policy) {
  detail::check_problem(plant, problem, x0);
  if (!policy) throw std::invalid_argument("verify: empty policy");
  const int n = plant.n(), m = plant.m(), N = horizon(problem.gamma);
  Rollout r;
  r.states = Mat::Constant(n, N + 1, std::numeric_limits<double>::quiet_NaN());
  r.controls = Mat::Constant(m, N, std::numeric_limits<double>::quiet_NaN());
  r.states.col(0) = x0;
  for (int k = 0; k < N; ++k) {
    const Vec x = r.states.col(k);
    const Vec u = policy(x);
    if (u.size() != m)
      throw std::invalid_argument("verify: the policy returned " + std::to_string(u.size()) +
                                  " inputs, the plant has " + std::to_string(m));
    r.controls.col(k) = u;
    r.states.col(k + 1) = plant.step(x, u);
    if (!u.allFinite() || !r.states.col(k + 1).allFinite()) {
      r.cost = kInf;  // the closed loop leaves the finite numbers
      return r;
    }
  }
  r.cost = trajectory_cost(problem, r.states, r.controls);
  return r;
}

double zero_control_cost(const sim::Plant& plant, const Problem& problem, const Vec& x0) {
  const int m = plant.m();
  return policy_cost(plant, problem, x0, [m](const Vec&) { return Vec::Zero(m).eval(); }).cost;
}

}  // namespace adp::verify
