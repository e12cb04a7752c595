// labels: sil
// The fixed-point network backend in closed loop on the paper's Example 1
// (configs/example1.toml): the blob trained here (collect, identify, train,
// export, as `adp run` does) drives the true plant and dead-zone once with
// the float networks and once with their quantised copies
// (Controller<S, Hal, FixedNetworks>), from x0 and from the 7x7 grid of
// initial states. Measured and printed: the trained networks' fixed-point
// errors over the fault envelope, the largest command difference and the
// largest relative difference of the discounted cost.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "adp/blob_reader.hpp"
#include "adp/fixed_networks.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "adp/sim/sil.hpp"
#include "collect.hpp"
#include "config.hpp"
#include "fixed_point.hpp"
#include "pipeline.hpp"
#include "support/trained_blob.hpp"

namespace {

using S = adp::PaperShape;
using Params = adp::Params<S>;

// Budgets from the measurement (printed below) with about 2-3x margin.
// The trained action network within the 1e-3 target (measured 3.3e-4); the
// model within 6e-4 in its normalised units (measured 2.8e-4), which is at most 2% of the residual monitor's
// limit once scaled to the state: the fixed model moves that monitor's
// threshold by no more than 2%. In closed loop: the aimed-for output u and
// the command (slope 1 beyond the band) within 2e-3 (measured 7.3e-4: the
// action error times the output scale 2.1, plus the loop's own drift over
// 200 ticks), at most 0.2% of ticks on the other side of the band
// (measured 4 of 10^4), the discounted cost within 1e-5 relative (measured
// 3.5e-6) and 5e-6 absolute (2.0e-6).
constexpr double kTrainedActionBudget = 1.0e-3;
constexpr double kTrainedModelBudget = 6.0e-4;
constexpr double kResidualShareBudget = 0.02;
constexpr double kOutputBudget = 2.0e-3;
constexpr double kCommandBudget = 2.0e-3;
constexpr double kCostBudget = 1.0e-5;
constexpr double kCostAbsBudget = 5.0e-6;

const adp::cli::Config& example1() {
  static const adp::cli::Config c = [] {
    const char* d = std::getenv("ADP_SOURCE_DIR");
    REQUIRE(d != nullptr);
    return adp::cli::load_config(std::string(d) + "/configs/example1.toml");
  }();
  return c;
}

const std::vector<std::uint8_t>& trained_blob() {
  static const std::vector<std::uint8_t> blob = adp::test::trained_blob(example1());
  return blob;
}

template <class Nets>
adp::sim::SilResult<S::n, S::m> run(const Eigen::VectorXd& x0) {
  const auto& c = example1();
  auto plant = adp::sim::make_plant(c.plant);
  return adp::sim::run_sil<S, Nets>(adp::cli::sil_setup(c, *plant, trained_blob(), x0, c.steps));
}

}  // namespace

TEST_CASE("Fixed-point backend on the trained Example 1 networks", "[fixed][sil]") {
  const auto& bytes = trained_blob();
  // The inputs the tick forms (the normalised state over the envelope, and
  // the model's state and predicted output over envelope and table range),
  // measured as adp run reports them.
  const auto& c = example1();
  const adp::cli::SilRun sil = adp::cli::sil_stage(c, bytes, c.x0, c.steps);
  const nlohmann::json report = adp::cli::fixed_point_report(c, bytes, &sil, 50000);
  REQUIRE(report.at("status") == "ok");
  const double action = report.at("action_max_error").get<double>();
  const double model = report.at("model_max_error").get<double>();
  // The model's error as the residual monitor sees it: times the output
  // scale, against the residual limit.
  const double residual_share = report.at("model_max_error_share_of_residual_limit").get<double>();
  std::printf(
      "fixed, trained example1: action max |error| %.3g, model max |error| %.3g (normalised; %.3g of the "
      "residual limit)\n",
      action, model, residual_share);
  CHECK(action <= kTrainedActionBudget);
  CHECK(model <= kTrainedModelBudget);
  CHECK(residual_share <= kResidualShareBudget);
}

TEST_CASE("Fixed-point backend in closed loop on Example 1: commands and cost follow the float backend",
          "[fixed][sil]") {
  // Compared per tick: the actuator output the policy aims for (telemetry
  // u_pred, before the inverse table), and the command where both lie on
  // the same side of the dead band (at u = 0 the inverse jumps across the
  // band, b_l to b_r, so outputs a hair apart near 0 can command 0.2 apart:
  // those ticks are counted). The discounted cost relative to the float
  // one, from starts whose cost is at least 0.01 (the start at the origin
  // costs 5e-5), and absolute from every start.
  const auto& c = example1();
  std::vector<Eigen::VectorXd> starts{c.x0};
  for (const auto& x : adp::cli::grid_states(c, 7)) starts.push_back(x);
  double worst_output = 0.0, worst_cost = 0.0, worst_cost_abs = 0.0;
  adp::cli::CommandAgreement commands;
  int faults_float = 0, faults_fixed = 0;
  for (const auto& x0 : starts) {
    const auto f = run<adp::FloatNetworks>(x0);
    const auto q = run<adp::FixedNetworks>(x0);
    REQUIRE(f.trajectory.rows.size() == q.trajectory.rows.size());
    for (std::size_t k = 0; k < f.trajectory.rows.size(); ++k) {
      worst_output =
          std::max(worst_output, std::fabs(static_cast<double>(q.telemetry[k].u_pred[0]) - f.telemetry[k].u_pred[0]));
      commands.add(q.trajectory.rows[k].v, f.trajectory.rows[k].v, S::m);
      faults_float += f.telemetry[k].fault != 0;
      faults_fixed += q.telemetry[k].fault != 0;
    }
    const double d = std::fabs(q.discounted_cost - f.discounted_cost);
    worst_cost_abs = std::max(worst_cost_abs, d);
    if (f.discounted_cost >= 0.01) worst_cost = std::max(worst_cost, d / f.discounted_cost);
  }
  std::printf(
      "fixed, closed loop example1 (%zu starts x %d ticks): max |u_pred difference| %.3g, max |command "
      "difference| %.3g (%d of %d ticks across the band), discounted cost max relative difference %.3g, "
      "absolute %.3g; fault ticks float %d, fixed %d\n",
      starts.size(), c.steps, worst_output, commands.max_same_side, commands.across_band, commands.ticks, worst_cost,
      worst_cost_abs, faults_float, faults_fixed);
  CHECK(worst_output <= kOutputBudget);
  CHECK(commands.max_same_side <= kCommandBudget);
  CHECK(commands.across_band <= commands.ticks / 500);
  CHECK(worst_cost <= kCostBudget);
  CHECK(worst_cost_abs <= kCostAbsBudget);
  CHECK(faults_fixed == faults_float);
}
