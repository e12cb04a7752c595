// The costs V*(x0) is compared with, on the TRUE plant over the horizon of
// optimal.hpp: a closed-loop policy's J_pi and the zero-control cost J0.
#pragma once

#include <functional>

#include "adp/sim/plant.hpp"
#include "adp/verify/optimal.hpp"

namespace adp::verify {

// A closed-loop policy: state -> actuator output u (what the plant receives).
using Policy = std::function<Vec(const Vec& x)>;

struct Rollout {
  double cost = 0.0;
  Mat states;    // n x (N+1)
  Mat controls;  // m x N
};

// The discounted cost of running `policy` on the true plant for N =
// horizon(gamma) steps; +inf if the closed loop leaves the finite numbers
// (the trajectory then holds NaN from that step on).
Rollout policy_cost(const sim::Plant& plant, const Problem& problem, const Vec& x0, const Policy& policy);

// J0: the discounted cost of u = 0 for N steps (+inf if it diverges, as an
// open-loop unstable or finite-escape plant can).
double zero_control_cost(const sim::Plant& plant, const Problem& problem, const Vec& x0);

}  // namespace adp::verify
