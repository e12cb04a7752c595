// verify: ground truth at initial states (V* by trajectory optimisation on
// the true plant, zero-control and policy costs), with eta over a grid.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "adp/sim/sil.hpp"
#include "adp/verify/costs.hpp"
#include "adp/verify/grid.hpp"
#include "adp/verify/optimal.hpp"
#include "provenance.hpp"

namespace adp::cli {

using Eigen::MatrixXd;
using Eigen::VectorXd;

std::vector<VectorXd> grid_states(const Config& c, int g) { return verify::grid_initial_states(g, c.n); }

json verify_at(const Config& c, const std::vector<std::uint8_t>& blob, const VectorXd& x0, int grid) {
  json out = verify_stage(c, blob, {x0}, false);
  out["provenance"] = provenance(c, "verify", Stage::Export);
  if (grid > 0) {
    json g = verify_stage(c, blob, grid_states(c, grid), true);
    out["eta"] = g["eta"];
    if (g.contains("eta_undefined")) out["eta_undefined"] = g["eta_undefined"];
    out["mean_gap"] = g["mean_gap"];
    out["grid"] = std::move(g);
  }
  return out;
}

std::string cost_text(const json& cost) {
  return cost.is_null() ? std::string("diverges") : fmt::format("{:.10g}", cost.get<double>());
}

json verify_stage(const Config& c, const std::vector<std::uint8_t>& bytes, const std::vector<VectorXd>& x0s,
                  bool grid) {
  if (!(c.gamma < 1.0)) throw std::runtime_error("verify needs gamma < 1 (a finite horizon with gamma^N < 1e-12)");
  const auto plant = sim::make_plant(c.plant);
  const verify::Problem problem =
      verify::dead_zone_problem(c.Q, c.R.diagonal(), c.dead_zone, c.command_min, c.command_max, c.gamma);
  const int N = verify::horizon(c.gamma);
  json points = json::array();
  std::vector<double> eta_j0, eta_jpi, eta_vstar;
  double sum_gap = 0;
  for (const VectorXd& x0 : x0s) {
    const verify::OptimalResult opt = verify::optimal_cost(*plant, problem, x0);
    const verify::Rollout zero = verify::policy_cost(*plant, problem, x0, [&](const VectorXd&) { return VectorXd::Zero(c.m); });
    const SilRun run = sil_stage(c, bytes, x0, N);
    const double jpi = verify::trajectory_cost(problem, run.states, run.outputs);
    // At the origin V* = Jpi = 0 and the gap is 0 by definition.
    const double gap = opt.cost > 0.0 ? jpi / opt.cost - 1.0 : 0.0;
    // Zero control can diverge (example 1 is an undamped oscillator in
    // explicit Euler form): such a point has no finite J0 and stays out of eta.
    const bool zero_finite = std::isfinite(zero.cost);
    if (zero_finite) {
      eta_j0.push_back(zero.cost);
      eta_jpi.push_back(jpi);
      eta_vstar.push_back(opt.cost);
    }
    sum_gap += gap;
    points.push_back(json{{"x0", std::vector<double>(x0.data(), x0.data() + x0.size())},
                          {"optimal_cost", opt.cost},
                          {"zero_control_cost", zero_finite ? json(zero.cost) : json(nullptr)},
                          {"zero_control_diverges", !zero_finite},
                          {"policy_cost", jpi},
                          {"critic_value", run.critic_value.front()},
                          {"gap", gap},
                          {"optimal_first_control", std::vector<double>(opt.first_control.data(), opt.first_control.data() + c.m)},
                          {"policy_first_control", std::vector<double>(run.outputs.data(), run.outputs.data() + c.m)},
                          {"optimiser_converged", opt.converged},
                          {"optimiser_kkt_residual", opt.kkt_residual}});
  }
  json out{{"scenario", c.name}, {"gamma", c.gamma}, {"horizon", N}, {"points", points}};
  if (grid) {
    // eta is null, and the reason said, where it is undefined or the policy diverges.
    double eta = std::numeric_limits<double>::quiet_NaN();
    std::string undefined;
    if (eta_j0.empty()) undefined = "no grid point has a finite zero-control cost";
    else if (!verify::eta_defined(eta_j0, eta_vstar))
      undefined = "the optimal control gains nothing over zero control at the grid points";
    else {
      eta = verify::eta(eta_j0, eta_jpi, eta_vstar);
      if (!std::isfinite(eta)) undefined = "the policy diverges from a grid point";
    }
    out["eta"] = std::isfinite(eta) ? json(eta) : json(nullptr);
    if (!undefined.empty()) out["eta_undefined"] = undefined;
    out["eta_points"] = eta_j0.size();
    out["mean_gap"] = sum_gap / static_cast<double>(x0s.size());
    out["grid_points"] = x0s.size();
  }
  return out;
}

}  // namespace adp::cli
