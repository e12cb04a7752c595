#include "verbs.hpp"

#include <fmt/core.h>

#include <filesystem>
#include <limits>
#include <memory>
#include <string>

#include "artifacts.hpp"
#include "blob_io.hpp"
#include "collect.hpp"
#include "config.hpp"
#include "datalog.hpp"
#include "faults.hpp"
#include "inspect.hpp"
#include "options.hpp"
#include "pipeline.hpp"
#include "robustness.hpp"

namespace adp::cli {

namespace {

// Rows a data log needs: identification's own minimum.
constexpr int kMinLogRows = 100;

struct Args {
  std::string config, out, log, identified, trained, params, header, csv, json_out, x0;
  int samples = 0, steps = 0, grid = 0;
  long long seed = -1;
};

CLI::Option* config_option(CLI::App* s, Args& a) {
  return s->add_option("--config", a.config, "Scenario config (TOML)")->required();
}

void verb_collect(const Args& a) {
  const Config c = load_config(a.config);
  const int samples = a.samples > 0 ? a.samples : c.collect_samples;
  const std::uint64_t seed = a.seed >= 0 ? static_cast<std::uint64_t>(a.seed) : c.seed;
  const DataLog log = collect(c, samples, seed);
  write_datalog(a.out, log);
  fmt::print("collect: {} transitions of {} -> {}\n", log.size(), c.plant, a.out);
}

void verb_identify(const Args& a) {
  const Config c = load_config(a.config);
  const DataLog log = read_datalog(a.log, c.n, c.m, kMinLogRows);
  const IdentifyResult id = identify_stage(c, log);
  write_json(a.out, identified_to_json(id));
  fmt::print("identify: {}\n", identify_report(id).dump());
}

void verb_train(const Args& a) {
  const Config c = load_config(a.config);
  const DataLog log = read_datalog(a.log, c.n, c.m, kMinLogRows);
  const IdentifyResult id = identified_from_json(read_json(a.identified), c);
  const hdp::Result r = train_stage(c, id, log);
  write_json(a.out, hdp_to_json(r));
  const auto& last = r.history.back();
  fmt::print("train: {} iterations ({}), V(x0) = {:.6g}, Bellman residual {:.3g} ({:.3f}% of V)\n", r.iterations,
             r.stop_reason, last.value_x0, last.bellman_residual, 100.0 * last.bellman_relative);
}

void verb_export(const Args& a) {
  const Config c = load_config(a.config);
  const IdentifyResult id = identified_from_json(read_json(a.identified), c);
  const hdp::Result r = hdp_from_json(read_json(a.trained));
  const auto bytes = export_blob(c, id, r);
  const std::string header = a.header.empty()
                                 ? (std::filesystem::path(a.out).parent_path() / header_file_name(c)).string()
                                 : a.header;
  const std::string text = export_header(c, bytes);
  blobio::write_file_atomic(a.out, bytes);
  write_text_atomic(header, text);
  fmt::print("export: {} bytes -> {}, header {}\n", bytes.size(), a.out, header);
}

void verb_sil(const Args& a) {
  const Config c = load_config(a.config);
  const auto bytes = blobio::read_file(a.params);
  const Eigen::VectorXd x0 = a.x0.empty() ? c.x0 : parse_vector(a.x0, c.n, "--x0");
  const int steps = a.steps > 0 ? a.steps : c.steps;
  const SilRun run = sil_stage(c, bytes, x0, steps);
  const json summary = sil_summary(c, run);
  if (!a.csv.empty()) write_sil_csv(a.csv, run);
  if (!a.json_out.empty()) write_json(a.json_out, summary);
  fmt::print("sil: {} steps, discounted cost {:.10g}, final state {}\n", steps, run.discounted_cost,
             summary["final_state"].dump());
}

void verb_verify(const Args& a) {
  const Config c = load_config(a.config);
  const auto bytes = blobio::read_file(a.params);
  const Eigen::VectorXd x0 = a.x0.empty() ? c.x0 : parse_vector(a.x0, c.n, "--x0");
  const json out = verify_at(c, bytes, x0, a.grid);
  if (!a.json_out.empty()) write_json(a.json_out, out);
  const json& p = out["points"][0];
  fmt::print("verify: V*(x0) = {:.10g}, J0 = {}, Jpi = {:.10g}, gap = {:.4f}%, critic = {:.10g}\n",
             p["optimal_cost"].get<double>(), cost_text(p["zero_control_cost"]), p["policy_cost"].get<double>(),
             100.0 * p["gap"].get<double>(), p["critic_value"].get<double>());
  if (a.grid > 0)
    fmt::print("verify: {}x{} grid: eta = {} over {} points with finite J0, mean gap = {:.4f}%\n", a.grid, a.grid,
               out["eta"].is_null() ? std::string("n/a") : fmt::format("{:.5f}", out["eta"].get<double>()),
               out["grid"]["eta_points"].get<int>(), 100.0 * out["mean_gap"].get<double>());
}

void verb_run(const Args& a) {
  const Config c = load_config(a.config);
  run_all(c, a.out.empty() ? "out/" + c.name : a.out);
}

}  // namespace

void register_verbs(CLI::App& app) {
  auto add = [&app](const char* name, const char* help) {
    auto args = std::make_shared<Args>();
    CLI::App* s = app.add_subcommand(name, help);
    return std::make_pair(s, args);
  };
  {
    auto [s, a] = add("collect", "Excite the simulated plant and actuator and write a data log (CSV)");
    config_option(s, *a);
    s->add_option("--out", a->out, "Data log to write (x1..xn,v1..vm,u1..um,x1_next..xn_next)")->required();
    s->add_option("--samples", a->samples, "Number of transitions (default: config collect.samples)")
        ->check(integer_in(50, 10000000));
    s->add_option("--seed", a->seed, "Random seed (default: config seed)")->check(integer_in(0, std::numeric_limits<long long>::max()));
    s->callback([a = a] { verb_collect(*a); });
  }
  {
    auto [s, a] = add("identify", "Fit the dead-zone and model networks to a data log; build the inverse table");
    config_option(s, *a);
    s->add_option("--log", a->log, "Data log (CSV) from collect or a real plant")->required()->check(CLI::ExistingFile);
    s->add_option("--out", a->out, "Identification to write (JSON)")->required();
    s->callback([a = a] { verb_identify(*a); });
  }
  {
    auto [s, a] = add("train", "Iterative HDP on the identified model: critic and action networks");
    config_option(s, *a);
    s->add_option("--log", a->log, "Data log whose states train the critic")->required()->check(CLI::ExistingFile);
    s->add_option("--identified", a->identified, "Identification (JSON) from identify")->required()->check(CLI::ExistingFile);
    s->add_option("--out", a->out, "Trained networks and per-iteration diagnostics to write (JSON)")->required();
    s->callback([a = a] { verb_train(*a); });
  }
  {
    auto [s, a] = add("export", "Write the firmware parameter blob and the constexpr C++ header");
    config_option(s, *a);
    s->add_option("--identified", a->identified, "Identification (JSON)")->required()->check(CLI::ExistingFile);
    s->add_option("--trained", a->trained, "Trained networks (JSON)")->required()->check(CLI::ExistingFile);
    s->add_option("--out", a->out, "Parameter blob to write (params.bin)")->required();
    s->add_option("--header", a->header, "Header to write (default: params_<name>.hpp beside the blob)");
    s->callback([a = a] { verb_export(*a); });
  }
  {
    auto [s, a] = add("sil", "Run the firmware controller against the simulated plant, in lockstep");
    config_option(s, *a);
    s->add_option("--params", a->params, "Parameter blob")->required()->check(CLI::ExistingFile);
    s->add_option("--x0", a->x0, "Initial state, comma-separated (default: config run.x0)");
    s->add_option("--steps", a->steps, "Ticks to run (default: config run.steps)")->check(integer_in(1, 10000000));
    s->add_option("--csv", a->csv, "Trajectory CSV to write (k,x1..xn,v..,u.., then utility, critic_value, cost_to_go)");
    s->add_option("--json", a->json_out, "Summary JSON to write (discounted_cost, final_state, ...)");
    s->callback([a = a] { verb_sil(*a); });
  }
  {
    auto [s, a] = add("verify", "Ground truth: V*(x0) by trajectory optimisation on the true plant, gap and eta");
    config_option(s, *a);
    s->add_option("--params", a->params, "Parameter blob")->required()->check(CLI::ExistingFile);
    s->add_option("--x0", a->x0, "Initial state, comma-separated (default: config run.x0)");
    s->add_option("--grid", a->grid, "Also a GxG grid of initial states on [-1.5, 1.5]^2, with eta")
        ->check(integer_in(2, 101));
    s->add_option("--json", a->json_out, "Results JSON to write");
    s->callback([a = a] { verb_verify(*a); });
  }
  {
    auto [s, a] = add("run", "Every stage end to end: collect, identify, train, export, sil, verify, figures");
    config_option(s, *a);
    s->add_option("--out", a->out, "Output folder (default: out/<config name>)");
    s->callback([a = a] { verb_run(*a); });
  }
  {
    // faults: the fault-injection campaign (tools/cli/faults.cpp).
    register_faults_verb(app);
  }
  {
    // inspect: a blob's header and sections (tools/cli/inspect.cpp).
    register_inspect_verb(app);
  }
  {
    // robustness: drift after training and retraining on unseen dead-zones (tools/cli/robustness.cpp).
    register_robustness_verb(app);
  }
}

}  // namespace adp::cli
