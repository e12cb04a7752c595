// adp run's report.json and the summary table it prints.
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "artifacts.hpp"
#include "pipeline.hpp"
#include "provenance.hpp"

namespace adp::cli {

using Eigen::VectorXd;

namespace {
// Output grid points of the inverse-table comparison with the truth.
constexpr int kTruthGrid = 4000;
}  // namespace

json identification_vs_truth(const Config& c, const IdentifyResult& id) {
  require_simulator(c, "the identification's comparison with the truth");
  json channels = json::array();
  double worst_b = 0, worst_inv = 0, worst_near = 0;
  bool all_inside = true;
  for (int j = 0; j < c.m; ++j) {
    const auto& d = id.identification.dead_zone[static_cast<std::size_t>(j)];
    const sim::DeadZone& z = c.dead_zone[static_cast<std::size_t>(j)];
    const double lo = c.command_min(j), hi = c.command_max(j);
    // The table against the true inverse on a dense grid of the output range
    // both cover, apart for |u| >= 0.1 and below (where the table starts at
    // the identified breakpoint).
    const double u_lo = std::max(z.output(lo), d.table.u_min), u_hi = std::min(z.output(hi), d.table.u_max);
    double inv = 0, near = 0;
    for (int i = 0; i <= kTruthGrid; ++i) {
      const double u = u_lo + (u_hi - u_lo) * i / kTruthGrid;
      if (u == 0) continue;
      const double e = std::abs(d.table.command(u) - z.inverse(u, lo, hi));
      (std::abs(u) >= 0.1 ? inv : near) = std::max(std::abs(u) >= 0.1 ? inv : near, e);
    }
    const double el = d.model.b_l() - z.b_l, er = d.model.b_r() - z.b_r;
    const bool in_l = d.b_l_bracket[0] <= z.b_l && z.b_l <= d.b_l_bracket[1];
    const bool in_r = d.b_r_bracket[0] <= z.b_r && z.b_r <= d.b_r_bracket[1];
    channels.push_back(json{{"b_l_error", el},
                            {"b_r_error", er},
                            {"b_l_in_interval", in_l},
                            {"b_r_in_interval", in_r},
                            {"inverse_error", inv},
                            {"inverse_error_near_zero", near}});
    worst_b = std::max({worst_b, std::abs(el), std::abs(er)});
    worst_inv = std::max(worst_inv, inv);
    worst_near = std::max(worst_near, near);
    all_inside = all_inside && in_l && in_r;
  }
  return json{{"breakpoint_error", worst_b},
              {"breakpoints_in_intervals", all_inside},
              {"inverse_error", worst_inv},
              {"inverse_error_near_zero", worst_near},
              {"channels", channels}};
}

json run_report(const Config& c, const IdentifyResult& id, const hdp::Result& trained, const json& sil,
                const json& fixed_point, const json& verify) {
  bool monotone = true;
  for (const auto& it : trained.history) monotone = monotone && it.nondecreasing;
  const double critic_x0 = trained.value(c.x0, hdp_options(c));
  json report{{"provenance", provenance(c, "run", Stage::Export)},
              {"scenario", c.name},
              {"config", c.path},
              {"collect", c.collect.source == c.path ? json(nullptr) : json(c.collect.source)},
              {"identify", identify_report(id)},
              {"identify_vs_truth", c.has_simulator() ? identification_vs_truth(c, id) : json(nullptr)},
              {"train",
               {{"optimizer", hdp::to_string(c.train_optimizer)},
                {"iterations", trained.iterations},
                {"stop_reason", trained.stop_reason},
                {"value_nondecreasing", monotone},
                {"critic_value_x0", critic_x0},
                {"history", hdp_to_json(trained)["history"]}}},
              {"sil", sil},
              {"fixed_point", fixed_point}};
  // The monitors' limits the blob carries: from the held-out error, so a
  // noisy log widens them.
  const MonitorLimits lim = monitor_limits(c, id.identification.model.holdout_rms, id.max_increment);
  const auto list = [](const VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  report["monitor"] =
      json{{"residual_limit", list(lim.residual)}, {"spike_limit", list(lim.spike)}, {"bias_limit", list(lim.bias)}};
  if (verify.is_null()) {
    report["verify"] = nullptr;
    report["verify_skipped"] = "the config names no simulator ([plant] model): sil and verify need one";
    return report;
  }
  const json& p0 = verify["points"][0];
  report["verify"] =
      json{{"optimal_cost", p0["optimal_cost"]}, {"zero_control_cost", p0["zero_control_cost"]},
           {"policy_cost", p0["policy_cost"]},   {"gap", p0["gap"]},
           {"x0_covered", p0["covered"]},        {"critic_error", critic_x0 / p0["optimal_cost"].get<double>() - 1.0}};
  if (verify.contains("grid")) {
    const json& grid = verify["grid"];
    report["verify"]["eta"] = grid["eta"];
    report["verify"]["eta_points"] = grid["eta_points"];
    report["verify"]["grid"] = c.grid;
    report["verify"]["mean_gap"] = grid["mean_gap"];
    report["verify"]["max_gap"] = grid["max_gap"];
    report["verify"]["worse_than_zero_control"] = grid["worse_than_zero_control"];
    report["verify"]["unbounded"] = grid["unbounded"];
    report["verify"]["covered"] = grid["covered"];
    report["verify"]["uncovered"] = grid["uncovered"];
  }
  return report;
}

void print_run_summary(const Config& c, const json& report, const std::string& out_dir, double figure_seconds) {
  const json& dz = report["identify"]["dead_zone"];
  const json& tr = report["train"];
  const json& ver = report["verify"];
  const json& timings = report["timings"];
  auto pct = [](const json& v) {
    return v.is_null() ? std::string("n/a") : fmt::format("{:.4f}%", 100.0 * v.get<double>());
  };
  auto opt5 = [](const json& v) { return v.is_null() ? std::string("n/a") : fmt::format("{:.5f}", v.get<double>()); };
  fmt::print("adp run: {} ({}), results in {}\n", c.name, c.has_simulator() ? c.plant : "no simulator", out_dir);
  fmt::print("  {:<34} {:>14}\n", "quantity", "value");
  for (std::size_t j = 0; j < dz.size(); ++j) {
    const std::string truth_l = c.has_simulator() ? fmt::format(" (true {:.4f})", c.dead_zone[j].b_l) : "";
    const std::string truth_r = c.has_simulator() ? fmt::format(" (true {:.4f})", c.dead_zone[j].b_r) : "";
    const json& il = dz[j]["b_l_interval"];
    const json& ir = dz[j]["b_r_interval"];
    fmt::print("  {:<34} {:>7.4f} [{:.4f}, {:.4f}]{}\n", fmt::format("b_l[{}] identified", j),
               dz[j]["b_l"].get<double>(), il[0].get<double>(), il[1].get<double>(), truth_l);
    fmt::print("  {:<34} {:>7.4f} [{:.4f}, {:.4f}]{}\n", fmt::format("b_r[{}] identified", j),
               dz[j]["b_r"].get<double>(), ir[0].get<double>(), ir[1].get<double>(), truth_r);
    if (dz[j]["method"] == "noisy")
      fmt::print("  {:<34} {:>14.4g}\n",
                 fmt::format("output noise[{}] ({})", j,
                             dz[j]["output_noise_estimated"].get<bool>() ? "estimated" : "given"),
                 dz[j]["output_noise"].get<double>());
  }
  const json& model = report["identify"]["model"];
  fmt::print("  {:<34} {:>14}\n", "model held-out RMS / RMS increment", pct(model["holdout_relative"]));
  if (model.contains("holdout_over_noise_floor") && model["holdout_over_noise_floor"].is_number())
    fmt::print("  {:<34} {:>14.4g}\n", "model held-out RMS / noise floor",
               model["holdout_over_noise_floor"].get<double>());
  if (model.contains("outliers_left_out") && model["outliers_left_out"].get<long long>() > 0) {
    std::string lines;
    for (const json& l : model["outlier_lines"]) lines += (lines.empty() ? "" : ", ") + std::to_string(l.get<int>());
    fmt::print("  note: the model was fitted without {} transitions it leaves far off (a glitch of the sensor?){}\n",
               model["outliers_left_out"].get<long long>(), lines.empty() ? "" : ", log lines " + lines);
  }
  const json& cov = report["identify"]["coverage"];
  fmt::print("  {:<34} {:>13.1f}%\n", "envelope covered by the log", 100.0 * cov["share"].get<double>());
  const int iterations = tr["iterations"].get<int>();
  fmt::print("  {:<34} {:>14d}\n", "HDP iterations", iterations);
  fmt::print("  {:<34} {:>14}\n", "V^i(x0) nondecreasing", tr["value_nondecreasing"].get<bool>() ? "yes" : "NO");
  fmt::print("  {:<34} {:>14.6g}\n", "critic V(x0)", tr["critic_value_x0"].get<double>());
  if (ver.is_null()) {
    fmt::print("  sil and verify skipped: {}\n", report["verify_skipped"].get<std::string>());
  } else {
    fmt::print("  {:<34} {:>14.6g}\n", "V*(x0) (trajectory optimum)", ver["optimal_cost"].get<double>());
    fmt::print("  {:<34} {:>14}\n", "critic error at x0", pct(ver["critic_error"]));
    fmt::print("  {:<34} {:>14}\n", "J0(x0) (zero control)", cost_text(ver["zero_control_cost"]));
    fmt::print("  {:<34} {:>14.6g}\n", "Jpi(x0) (exported policy, SIL)", ver["policy_cost"].get<double>());
    fmt::print("  {:<34} {:>14}{}\n", "gap Jpi/V* - 1 at x0", pct(ver["gap"]),
               ver["x0_covered"].get<bool>() ? "" : " (x0 outside the covered region)");
    if (ver.contains("eta_points")) {
      fmt::print("  {:<34} {:>14}\n",
                 fmt::format("eta over {}x{} grid ({} with finite J0)", c.grid, c.grid, ver["eta_points"].get<int>()),
                 opt5(ver["eta"]));
      fmt::print("  {:<34} {:>14}\n", "mean gap over grid", pct(ver["mean_gap"]));
      const json& in = ver["covered"];
      const json& out = ver["uncovered"];
      if (out["points"].get<int>() > 0) {
        fmt::print("  {:<34} {:>14}\n", fmt::format("covered ({} points): eta", in["points"].get<int>()),
                   opt5(in["eta"]));
        fmt::print("  {:<34} {:>14}\n", "  mean gap", pct(in["mean_gap"]));
        fmt::print("  {:<34} {:>14}\n", "  largest gap", pct(in["max_gap"]));
        fmt::print("  {:<34} {:>14}\n", fmt::format("uncovered ({} points): eta", out["points"].get<int>()),
                   opt5(out["eta"]));
        fmt::print("  {:<34} {:>14}\n", "  mean gap", pct(out["mean_gap"]));
      }
      if (ver["worse_than_zero_control"].get<int>() > 0)
        fmt::print(
            "  note: the policy costs more than zero control at {} grid states ({} of them outside the covered "
            "region)\n",
            ver["worse_than_zero_control"].get<int>(), out["worse_than_zero_control"].get<int>());
      if (ver["unbounded"].get<int>() > 0)
        fmt::print(
            "  note: the policy's run leaves the fault envelope or diverges from {} grid states ({} outside the "
            "covered region)\n",
            ver["unbounded"].get<int>(), out["unbounded"].get<int>());
    }
  }
  auto sec = [&](const char* k) { return timings.contains(k) ? timings[k].get<double>() : 0.0; };
  fmt::print(
      "  stage seconds: {} {:.2f}, identify {:.2f}, train {:.2f} ({:.3f}/iteration), export {:.2f}, sil {:.2f}, "
      "verify {:.2f}, figures {:.2f}\n",
      timings.contains("read_log") ? "read log" : "collect",
      timings.contains("read_log") ? sec("read_log") : sec("collect"), sec("identify"), sec("train"),
      sec("train") / std::max(1, iterations), sec("export"), sec("sil"), sec("verify"), figure_seconds);
}

}  // namespace adp::cli
