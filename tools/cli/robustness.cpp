#include "robustness.hpp"

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <string>

#include "artifacts.hpp"
#include "blob_io.hpp"
#include "collect.hpp"
#include "json_in.hpp"
#include "options.hpp"
#include "outputs.hpp"
#include "pipeline.hpp"
#include "provenance.hpp"
#include "random.hpp"
#include "resources.hpp"

namespace adp::cli {

namespace {

struct Case {
  const char* name;
  double kb_l, kb_r, ks_l, ks_r;
};

// The drift cases: each quantity alone, both sides together, and the two
// combinations that widen the band while weakening the gain and back.
constexpr Case kDriftCases[] = {
    {"nominal", 1.0, 1.0, 1.0, 1.0},
    {"b_l -30%", 0.7, 1.0, 1.0, 1.0},
    {"b_l +30%", 1.3, 1.0, 1.0, 1.0},
    {"b_r -30%", 1.0, 0.7, 1.0, 1.0},
    {"b_r +30%", 1.0, 1.3, 1.0, 1.0},
    {"b -30%", 0.7, 0.7, 1.0, 1.0},
    {"b +30%", 1.3, 1.3, 1.0, 1.0},
    {"slope_l -30%", 1.0, 1.0, 0.7, 1.0},
    {"slope_l +30%", 1.0, 1.0, 1.3, 1.0},
    {"slope_r -30%", 1.0, 1.0, 1.0, 0.7},
    {"slope_r +30%", 1.0, 1.0, 1.0, 1.3},
    {"slope -30%", 1.0, 1.0, 0.7, 0.7},
    {"slope +30%", 1.0, 1.0, 1.3, 1.3},
    {"b +30%, slope -30%", 1.3, 1.3, 0.7, 0.7},
    {"b -30%, slope +30%", 0.7, 0.7, 1.3, 1.3},
};

json factors(double kb_l, double kb_r, double ks_l, double ks_r) {
  return json{{"b_l", kb_l}, {"b_r", kb_r}, {"slope_l", ks_l}, {"slope_r", ks_r}};
}

// The largest |x_i| over a run; infinite once any entry is not finite.
double max_abs(const Eigen::MatrixXd& m) {
  return m.allFinite() ? m.array().abs().maxCoeff() : std::numeric_limits<double>::infinity();
}

}  // namespace

Config with_dead_zone_scaled(const Config& c, double kb_l, double kb_r, double ks_l, double ks_r) {
  Config d = c;
  for (auto& z : d.dead_zone) {
    z.b_l *= kb_l;
    z.b_r *= kb_r;
    z.s_l *= ks_l;
    z.a_l *= ks_l;
    z.c_l *= ks_l;
    z.s_r *= ks_r;
    z.a_r *= ks_r;
    z.c_r *= ks_r;
  }
  return d;
}

namespace {

// The blob with the model-residual fault opened (the one-step residual's
// persistence at its largest, the filtered residual's limit out of reach):
// the control law alone, as if that monitor were not fitted. The residual
// limit itself stays, so the stuck-sensor gate that uses it is unchanged.
std::vector<std::uint8_t> without_model_monitors(const std::vector<std::uint8_t>& blob) {
  blobio::Decoded d = blobio::read(blob);
  for (float& v : blobio::at(d.sections, blob::Section::BiasLimit)) v = 1.0e30f;
  blobio::at(d.sections, blob::Section::MonitorTicks)[kResidualPersist] = 1.0e7f;
  return blobio::write(d.dims, d.sections);
}

// One drift case for one blob: the cost from x0 over the verify horizon on
// the drifted plant, its optimum, and a long run for stability.
json drift_case(const Config& d, const std::vector<std::uint8_t>& blob, const Eigen::VectorXd& x0, int long_steps) {
  const json v = verify_stage(d, blob, {x0}, false)["points"][0];
  const SilRun run = sil_stage(d, blob, x0, long_steps);
  const double largest = max_abs(run.states);
  // Bounded: every state inside its own fault envelope throughout.
  const bool inside = run.states.allFinite() && ((run.states.colwise() - d.fault_min).array() >= 0.0).all() &&
                      ((run.states.colwise() - d.fault_max).array() <= 0.0).all();
  long long faulted = 0;
  for (unsigned f : run.fault) faulted += f != 0 ? 1 : 0;
  return json{{"policy_cost", v["policy_cost"]},
              {"optimal_cost", v["optimal_cost"]},
              {"gap", v["gap"]},
              {"max_abs_state", std::isfinite(largest) ? json(largest) : json(nullptr)},
              {"final_abs_state", std::isfinite(largest)
                                      ? json(run.states.col(run.states.cols() - 1).cwiseAbs().maxCoeff())
                                      : json(nullptr)},
              {"bounded", inside},
              {"faulted_ticks", faulted}};
}

}  // namespace

json drift_study(const Config& c, const std::vector<std::uint8_t>& blob, int long_steps) {
  const std::vector<std::uint8_t> law = without_model_monitors(blob);
  json cases = json::array();
  double nominal_law = 0.0, nominal_shipped = 0.0;
  double worst_breakpoint_rise = 0.0;
  bool slopes_bounded = true, shipped_bounded = true;
  Progress progress("robustness");
  long long done = 0;
  for (const Case& k : kDriftCases) {
    progress.update(fmt::format("drift case {}/{}", ++done, std::size(kDriftCases)));
    const Config d = with_dead_zone_scaled(c, k.kb_l, k.kb_r, k.ks_l, k.ks_r);
    json a = drift_case(d, law, c.x0, long_steps);
    json b = drift_case(d, blob, c.x0, long_steps);
    if (k.kb_l == 1.0 && k.kb_r == 1.0 && k.ks_l == 1.0 && k.ks_r == 1.0) {
      nominal_law = a["policy_cost"].get<double>();
      nominal_shipped = b["policy_cost"].get<double>();
    }
    a["cost_rise"] = a["policy_cost"].get<double>() / nominal_law - 1.0;
    b["cost_rise"] = b["policy_cost"].get<double>() / nominal_shipped - 1.0;
    const bool slope_case = k.ks_l != 1.0 || k.ks_r != 1.0;
    if (!slope_case) worst_breakpoint_rise = std::max(worst_breakpoint_rise, a["cost_rise"].get<double>());
    else slopes_bounded = slopes_bounded && a["bounded"].get<bool>();
    shipped_bounded = shipped_bounded && b["bounded"].get<bool>();
    cases.push_back(json{
        {"case", k.name}, {"factors", factors(k.kb_l, k.kb_r, k.ks_l, k.ks_r)}, {"control_law", a}, {"shipped", b}});
  }
  return json{{"x0", std::vector<double>(c.x0.data(), c.x0.data() + c.n)},
              {"long_run_steps", long_steps},
              {"envelope_min", std::vector<double>(c.fault_min.data(), c.fault_min.data() + c.n)},
              {"envelope_max", std::vector<double>(c.fault_max.data(), c.fault_max.data() + c.n)},
              {"cases", cases},
              {"worst_breakpoint_cost_rise", worst_breakpoint_rise},
              {"slope_cases_bounded", slopes_bounded},
              {"shipped_cases_bounded", shipped_bounded}};
}

json retrain_study(const Config& c, int cases, std::uint64_t seed) {
  Uniform draw(seed);
  json out = json::array();
  json worst_eta = nullptr;
  double worst_gap = 0.0, worst_mean_gap = 0.0;
  for (int r = 0; r < cases; ++r) {
    Progress progress("robustness");
    progress.update(fmt::format("retraining on unseen dead-zone {}/{}", r + 1, cases));
    const double kb_l = draw(0.7, 1.3), kb_r = draw(0.7, 1.3), ks_l = draw(0.7, 1.3), ks_r = draw(0.7, 1.3);
    const Config d = with_dead_zone_scaled(c, kb_l, kb_r, ks_l, ks_r);
    const DataLog log = collect(d, d.collect.samples, d.seed + std::uint64_t{1000} * static_cast<unsigned>(r + 1));
    const IdentifyResult id = identify_stage(d, log);
    const hdp::Result trained = train_stage(d, id, log);
    const auto blob = export_blob(d, id, trained);
    const json v = verify_at(d, blob, d.x0, d.grid > 1 ? d.grid : 0);
    const json& p0 = v["points"][0];
    json ident = json::array();
    double breakpoint_error = 0.0;
    for (std::size_t j = 0; j < id.identification.dead_zone.size(); ++j) {
      const auto& est = id.identification.dead_zone[j].model;
      const auto& truth = d.dead_zone[j];
      breakpoint_error = std::max({breakpoint_error, std::abs(est.b_l() - truth.b_l), std::abs(est.b_r() - truth.b_r)});
      ident.push_back(json{{"b_l", est.b_l()}, {"b_r", est.b_r()}, {"true_b_l", truth.b_l}, {"true_b_r", truth.b_r}});
    }
    const double critic_x0 = trained.value(d.x0, hdp_options(d));
    json row{{"factors", factors(kb_l, kb_r, ks_l, ks_r)},
             {"dead_zone", ident},
             {"breakpoint_error", breakpoint_error},
             {"iterations", trained.iterations},
             {"gap", p0["gap"]},
             {"critic_error", critic_x0 / p0["optimal_cost"].get<double>() - 1.0},
             {"eta", v.value("eta", json(nullptr))},
             {"mean_gap", v.value("mean_gap", json(nullptr))}};
    if (row["eta"].is_number() && (worst_eta.is_null() || row["eta"].get<double>() < worst_eta.get<double>()))
      worst_eta = row["eta"];
    if (p0["gap"].is_number()) worst_gap = std::max(worst_gap, p0["gap"].get<double>());
    if (row["mean_gap"].is_number()) worst_mean_gap = std::max(worst_mean_gap, row["mean_gap"].get<double>());
    out.push_back(row);
  }
  return json{{"cases", out},
              {"seed", seed},
              {"worst_eta", worst_eta},
              {"worst_gap", worst_gap},
              {"worst_mean_gap", worst_mean_gap}};
}

void register_robustness_verb(CLI::App& app) {
  struct Args {
    std::string config, params, json_out;
    int retrain = 0, long_steps = 2000;
    long long seed = -1;
    bool force = false;
    std::uint64_t max_input_mb = 0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* s =
      app.add_subcommand("robustness",
                         "The controller against a drifted dead-zone (no retraining), and retrained on unseen ones");
  s->add_option("--config", a->config, "Scenario config (TOML)")->required();
  s->add_option("--params", a->params, "Parameter blob trained on the config's dead-zone")
      ->required()
      ->check(CLI::ExistingFile);
  s->add_option("--retrain", a->retrain, "Also collect, identify and train on N unseen dead-zones (default 0)")
      ->check(integer_in(0, 1000));
  s->add_option("--seed", a->seed, "Seed of the unseen dead-zones (default: config seed)")
      ->check(integer_in(0, std::numeric_limits<long long>::max()));
  s->add_option("--long-steps", a->long_steps, "Ticks of the stability run per drift case (default 2000)")
      ->check(integer_in(1, 1000000));
  s->add_option("--json", a->json_out, "Results JSON to write");
  s->add_flag("--force", a->force,
              "Replace an existing output adp did not make, and use a blob exported from other settings");
  s->add_option("--max-input-mb", a->max_input_mb, "Raise the size limit of every input file to this many MB")
      ->check(integer_in(1, 1000000));
  s->callback([a] {
    if (a->max_input_mb > 0) raise_input_limits(a->max_input_mb);
    const Config c = load_config(a->config, ConfigUse{true, true, a->retrain > 0});
    require_simulator(c, "robustness");
    Outputs outputs({{"--config", a->config}, {"--params", a->params}}, a->force);
    if (!a->json_out.empty()) outputs.declare("--json", a->json_out, OutputKind::Json);
    const auto bytes = read_blob(a->params, c, a->force);
    std::vector<Estimate> work{estimate_verify(c, 2 * static_cast<long long>(std::size(kDriftCases)))};
    for (int r = 0; r < a->retrain; ++r)
      for (const Estimate& e : estimate_run(c)) work.push_back(e);
    check_resources(work);
    json out{{"provenance", provenance(c, "robustness", Stage::Export)},
             {"scenario", c.name},
             {"gamma", c.gamma},
             {"drift", drift_study(c, bytes, a->long_steps)}};
    if (a->retrain > 0)
      out["retrain"] = retrain_study(c, a->retrain, a->seed >= 0 ? static_cast<std::uint64_t>(a->seed) : c.seed);
    if (!a->json_out.empty()) outputs.write(a->json_out, json_text(out));
    outputs.commit();
    fmt::print(
        "robustness: {}: dead-zone drift without retraining, from x0 (control law alone | as shipped, with "
        "the model monitors)\n",
        c.name);
    fmt::print("  {:<20} {:>10} {:>10} {:>11} {:>10} {:>11} {:>8}\n", "case", "cost rise", "gap to V*", "max |x|",
               "cost rise", "max |x|", "faulted");
    auto state = [](const json& v) {
      return v.is_null() ? std::string("diverges") : fmt::format("{:.4g}", v.get<double>());
    };
    for (const json& k : out["drift"]["cases"]) {
      const json &l = k["control_law"], &h = k["shipped"];
      fmt::print("  {:<20} {:>9.3f}% {:>9.3f}% {:>11} {:>9.3f}% {:>11} {:>8}\n", k["case"].get<std::string>(),
                 100.0 * l["cost_rise"].get<double>(), 100.0 * l["gap"].get<double>(), state(l["max_abs_state"]),
                 100.0 * h["cost_rise"].get<double>(), state(h["max_abs_state"]), h["faulted_ticks"].get<long long>());
    }
    if (a->retrain > 0) {
      const json& r = out["retrain"];
      const std::string eta =
          r["worst_eta"].is_null() ? std::string("n/a") : fmt::format("{:.5f}", r["worst_eta"].get<double>());
      fmt::print(
          "robustness: retrained on {} unseen dead-zones: worst eta {}, worst gap at x0 {:.4f}%, "
          "worst mean gap {:.4f}%\n",
          a->retrain, eta, 100.0 * r["worst_gap"].get<double>(), 100.0 * r["worst_mean_gap"].get<double>());
    }
  });
}

}  // namespace adp::cli
