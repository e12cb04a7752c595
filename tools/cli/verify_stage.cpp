// verify: ground truth at initial states (V* by trajectory optimisation on
// the true plant, zero-control and policy costs), with eta over a grid.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <algorithm>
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

json verify_at(const Config& c, const std::vector<std::uint8_t>& blob, const VectorXd& x0, int grid,
               const Coverage* coverage) {
  json out = verify_stage(c, blob, {x0}, false, coverage);
  out["provenance"] = provenance(c, "verify", Stage::Export);
  if (grid > 0) {
    json g = verify_stage(c, blob, grid_states(c, grid), true, coverage);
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

namespace {

// Worse than zero control: by more than this share of J0 (and 1e-9), so the
// origin's rounding and a policy equal to zero control to 4 digits are not.
constexpr double kWorseShare = 1e-3;

bool worse_than_zero(double jpi, double j0) { return std::isfinite(j0) && jpi > j0 * (1 + kWorseShare) + 1e-9; }

struct PointResult {
  double j0, jpi, vstar, gap;
  bool zero_finite, covered, bounded;
};

// eta and the mean gap over a set of points; eta only over those where
// zero control stays finite, undefined where the optimum gains nothing.
json summary(const std::vector<PointResult>& pts) {
  std::vector<double> j0, jpi, vstar;
  double sum_gap = 0, max_gap = -std::numeric_limits<double>::infinity();
  int worse = 0, unbounded = 0;
  for (const PointResult& p : pts) {
    sum_gap += p.gap;
    max_gap = std::max(max_gap, p.gap);
    if (p.zero_finite) {
      j0.push_back(p.j0);
      jpi.push_back(p.jpi);
      vstar.push_back(p.vstar);
      if (worse_than_zero(p.jpi, p.j0)) ++worse;
    }
    if (!p.bounded) ++unbounded;
  }
  // eta is null, and the reason said, where it is undefined or the policy diverges.
  double eta = std::numeric_limits<double>::quiet_NaN();
  std::string undefined;
  if (j0.empty()) undefined = "no grid point has a finite zero-control cost";
  else if (!verify::eta_defined(j0, vstar))
    undefined = "the optimal control gains nothing over zero control at the grid points";
  else {
    eta = verify::eta(j0, jpi, vstar);
    if (!std::isfinite(eta)) undefined = "the policy diverges from a grid point";
  }
  json out{{"points", pts.size()},
           {"eta", std::isfinite(eta) ? json(eta) : json(nullptr)},
           {"eta_points", j0.size()},
           {"mean_gap", pts.empty() ? json(nullptr) : json(sum_gap / static_cast<double>(pts.size()))},
           {"max_gap", pts.empty() ? json(nullptr) : json(max_gap)},
           {"worse_than_zero_control", worse},
           {"unbounded", unbounded}};
  if (!undefined.empty()) out["eta_undefined"] = undefined;
  return out;
}

}  // namespace

json verify_stage(const Config& c, const std::vector<std::uint8_t>& bytes, const std::vector<VectorXd>& x0s, bool grid,
                  const Coverage* coverage, const WarmUp& warmup) {
  require_simulator(c, "verify");
  if (!(c.gamma < 1.0)) throw std::runtime_error("verify needs gamma < 1 (a finite horizon with gamma^N < 1e-12)");
  const auto plant = sim::make_plant(c.plant);
  const verify::Problem problem =
      verify::dead_zone_problem(c.Q, c.R.diagonal(), c.dead_zone, c.command_min, c.command_max, c.gamma);
  const int N = verify::horizon(c.gamma);
  json points = json::array();
  std::vector<PointResult> all, inside, outside;
  for (const VectorXd& x0 : x0s) {
    const verify::OptimalResult opt = verify::optimal_cost(*plant, problem, x0);
    const verify::Rollout zero =
        verify::policy_cost(*plant, problem, x0, [&](const VectorXd&) { return VectorXd::Zero(c.m); });
    const SilRun run = sil_stage(c, bytes, x0, N, warmup);
    const double jpi = verify::trajectory_cost(problem, run.states, run.outputs);
    // At the origin V* = Jpi = 0 and the gap is 0 by definition.
    const double gap = opt.cost > 0.0 ? jpi / opt.cost - 1.0 : 0.0;
    // Zero control can diverge (example 1 is an undamped oscillator in
    // explicit Euler form): such a point has no finite J0 and stays out of eta.
    const bool zero_finite = std::isfinite(zero.cost);
    // Bounded: the policy's run finite and inside the fault envelope throughout.
    bool bounded = run.states.allFinite();
    double max_abs = 0;
    for (Eigen::Index k = 0; k < run.states.cols() && bounded; ++k) {
      bounded = (run.states.col(k).array() >= c.fault_min.array()).all() &&
                (run.states.col(k).array() <= c.fault_max.array()).all();
      max_abs = std::max(max_abs, run.states.col(k).cwiseAbs().maxCoeff());
    }
    const bool covered = coverage == nullptr || coverage->covered(x0);
    const PointResult pr{zero.cost, jpi, opt.cost, gap, zero_finite, covered, bounded};
    all.push_back(pr);
    (covered ? inside : outside).push_back(pr);
    points.push_back(
        json{{"x0", std::vector<double>(x0.data(), x0.data() + x0.size())},
             {"optimal_cost", opt.cost},
             {"zero_control_cost", zero_finite ? json(zero.cost) : json(nullptr)},
             {"zero_control_diverges", !zero_finite},
             {"policy_cost", jpi},
             {"critic_value", run.critic_value.front()},
             {"gap", gap},
             {"covered", covered},
             {"bounded", bounded},
             {"max_abs_state", std::isfinite(max_abs) ? json(max_abs) : json(nullptr)},
             {"worse_than_zero_control", worse_than_zero(jpi, zero.cost)},
             {"optimal_first_control", std::vector<double>(opt.first_control.data(), opt.first_control.data() + c.m)},
             {"policy_first_control", std::vector<double>(run.outputs.data(), run.outputs.data() + c.m)},
             {"optimiser_converged", opt.converged},
             {"optimiser_kkt_residual", opt.kkt_residual}});
  }
  json out{{"scenario", c.name},
           {"gamma", c.gamma},
           {"horizon", N},
           {"points", points},
           {"coverage_known", coverage != nullptr && coverage->known()}};
  if (grid) {
    const json s = summary(all);
    out["eta"] = s["eta"];
    if (s.contains("eta_undefined")) out["eta_undefined"] = s["eta_undefined"];
    out["eta_points"] = s["eta_points"];
    out["mean_gap"] = s["mean_gap"];
    out["max_gap"] = s["max_gap"];
    out["grid_points"] = x0s.size();
    out["worse_than_zero_control"] = s["worse_than_zero_control"];
    out["unbounded"] = s["unbounded"];
    out["covered"] = summary(inside);
    out["uncovered"] = summary(outside);
  }
  return out;
}

}  // namespace adp::cli
