// A grid of initial states (`adp verify --grid G`) and the figure of merit
// over it: eta = sum(J0 - J_pi) / sum(J0 - V*).
#pragma once

#include <vector>

#include "adp/sim/plant.hpp"
#include "adp/verify/costs.hpp"
#include "adp/verify/optimal.hpp"

namespace adp::verify {

// Initial states of a `--grid G` run: a G x G grid over the first two states
// on [-half_width, half_width]^2 (x1 the slower index, x2 the faster), all
// other states 0; for n = 1, G points on the one state. G = 1 is the origin.
std::vector<Vec> grid_initial_states(int G, int n, double half_width = 1.5);

// eta = sum(J0 - J_pi) / sum(J0 - V*): 1 for an optimal policy, 0 for one
// no better than u = 0. -inf if some J_pi is +inf (the policy diverges).
// Throws if sizes differ, a J0 or V* is not finite, or the denominator is
// not positive.
double eta(const std::vector<double>& zero_control, const std::vector<double>& policy,
           const std::vector<double>& optimal);

// Whether eta is defined for these J0 and V*: as many of each, at least one,
// all finite, and sum(J0 - V*) > 0 (the optimum gains over u = 0).
bool eta_defined(const std::vector<double>& zero_control, const std::vector<double>& optimal);

struct GridPoint {
  Vec x0;
  OptimalResult optimal;
  double zero_control_cost = 0.0;
  double policy_cost = 0.0;
  Vec policy_first_control;
};

struct GridResult {
  std::vector<GridPoint> points;
  double eta = 0.0;    // over the points with a finite J0; NaN if there are none
  int eta_points = 0;  // how many points entered eta
};

// V*, J0 and J_pi at each initial state, and eta over the states whose J0 is
// finite (from a state where u = 0 diverges, J0 - V* is infinite and would
// swamp the sum; such states still get V* and J_pi).
GridResult evaluate_grid(const sim::Plant& plant, const Problem& problem, const std::vector<Vec>& initial_states,
                         const Policy& policy, const OptimalOptions& options = {});

}  // namespace adp::verify
