// adp run's report.json and the summary table it prints.
#include <fmt/core.h>

#include <algorithm>
#include <string>

#include "artifacts.hpp"
#include "pipeline.hpp"
#include "provenance.hpp"

namespace adp::cli {

json run_report(const Config& c, const IdentifyResult& id, const hdp::Result& trained, const json& sil,
                const json& fixed_point, const json& verify) {
  bool monotone = true;
  for (const auto& it : trained.history) monotone = monotone && it.nondecreasing;
  const json& p0 = verify["points"][0];
  const double critic_x0 = trained.value(c.x0, hdp_options(c));
  json report{{"provenance", provenance(c, "run", Stage::Export)},
              {"scenario", c.name},
              {"config", c.path},
              {"identify", identify_report(id)},
              {"train",
               {{"optimizer", hdp::to_string(c.train_optimizer)},
                {"iterations", trained.iterations},
                {"stop_reason", trained.stop_reason},
                {"value_nondecreasing", monotone},
                {"critic_value_x0", critic_x0},
                {"history", hdp_to_json(trained)["history"]}}},
              {"sil", sil},
              {"fixed_point", fixed_point},
              {"verify",
               {{"optimal_cost", p0["optimal_cost"]},
                {"zero_control_cost", p0["zero_control_cost"]},
                {"policy_cost", p0["policy_cost"]},
                {"gap", p0["gap"]},
                {"critic_error", critic_x0 / p0["optimal_cost"].get<double>() - 1.0}}}};
  if (verify.contains("grid")) {
    const json& grid = verify["grid"];
    report["verify"]["eta"] = grid["eta"];
    report["verify"]["eta_points"] = grid["eta_points"];
    report["verify"]["grid"] = c.grid;
    report["verify"]["mean_gap"] = grid["mean_gap"];
  }
  return report;
}

void print_run_summary(const Config& c, const json& report, const std::string& out_dir, double figure_seconds) {
  const json& dz = report["identify"]["dead_zone"];
  const json& tr = report["train"];
  const json& ver = report["verify"];
  const json& timings = report["timings"];
  auto pct = [](const json& v) { return 100.0 * v.get<double>(); };
  fmt::print("adp run: {} ({}), results in {}\n", c.name, c.plant, out_dir);
  fmt::print("  {:<34} {:>14}\n", "quantity", "value");
  for (std::size_t j = 0; j < dz.size(); ++j) {
    const auto& truth = c.dead_zone[j];
    fmt::print("  {:<34} {:>7.4f} (true {:.4f})\n", fmt::format("b_l[{}] identified", j), dz[j]["b_l"].get<double>(),
               truth.b_l);
    fmt::print("  {:<34} {:>7.4f} (true {:.4f})\n", fmt::format("b_r[{}] identified", j), dz[j]["b_r"].get<double>(),
               truth.b_r);
  }
  fmt::print("  {:<34} {:>13.4f}%\n", "model held-out RMS / RMS increment",
             pct(report["identify"]["model"]["holdout_relative"]));
  const int iterations = tr["iterations"].get<int>();
  fmt::print("  {:<34} {:>14d}\n", "HDP iterations", iterations);
  fmt::print("  {:<34} {:>14}\n", "V^i(x0) nondecreasing", tr["value_nondecreasing"].get<bool>() ? "yes" : "NO");
  fmt::print("  {:<34} {:>14.6g}\n", "critic V(x0)", tr["critic_value_x0"].get<double>());
  fmt::print("  {:<34} {:>14.6g}\n", "V*(x0) (trajectory optimum)", ver["optimal_cost"].get<double>());
  fmt::print("  {:<34} {:>13.4f}%\n", "critic error at x0", pct(ver["critic_error"]));
  fmt::print("  {:<34} {:>14}\n", "J0(x0) (zero control)", cost_text(ver["zero_control_cost"]));
  fmt::print("  {:<34} {:>14.6g}\n", "Jpi(x0) (exported policy, SIL)", ver["policy_cost"].get<double>());
  fmt::print("  {:<34} {:>13.4f}%\n", "gap Jpi/V* - 1 at x0", pct(ver["gap"]));
  if (ver.contains("eta_points")) {
    fmt::print("  {:<34} {:>14}\n",
               fmt::format("eta over {}x{} grid ({} with finite J0)", c.grid, c.grid, ver["eta_points"].get<int>()),
               ver["eta"].is_null() ? std::string("n/a") : fmt::format("{:.5f}", ver["eta"].get<double>()));
    fmt::print("  {:<34} {:>13.4f}%\n", "mean gap over grid", pct(ver["mean_gap"]));
  }
  auto sec = [&](const char* k) { return timings[k].get<double>(); };
  fmt::print(
      "  stage seconds: collect {:.2f}, identify {:.2f}, train {:.2f} ({:.3f}/iteration), export {:.2f}, sil {:.2f}, "
      "verify {:.2f}, figures {:.2f}\n",
      sec("collect"), sec("identify"), sec("train"), sec("train") / std::max(1, iterations), sec("export"), sec("sil"),
      sec("verify"), figure_seconds);
}

}  // namespace adp::cli
