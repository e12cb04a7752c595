#include "verbs.hpp"

#include <fmt/core.h>

#include <filesystem>
#include <memory>
#include <Eigen/Dense>

#include "adp/sim/plant.hpp"
#include <string>

#include "artifacts.hpp"
#include "blob_io.hpp"
#include "collect.hpp"
#include "config.hpp"
#include "datalog.hpp"
#include "excite.hpp"
#include "faults.hpp"
#include "pipeline.hpp"
#include "robustness.hpp"

namespace adp::cli {

namespace {

struct Args {
  std::string config, collect, out, log, identified, trained, params, header, csv, json_out, x0;
  int samples = 0, steps = 0, grid = 0, ticks = 0;
  long long seed = -1;
};

Config load(const Args& a) { return load_config(a.config, a.collect); }

CLI::Option* collect_option(CLI::App* s, Args& a) {
  return s->add_option("--collect", a.collect,
                       "Log-kind file: a TOML file whose [collect] table replaces the config's (configs/logs/)")
      ->check(CLI::ExistingFile);
}

CLI::Option* config_option(CLI::App* s, Args& a) {
  return s->add_option("--config", a.config, "Scenario config (TOML)")->required();
}

void verb_collect(const Args& a) {
  const Config c = load(a);
  const int samples = a.samples > 0 ? a.samples : c.collect.samples;
  const std::uint64_t seed = a.seed >= 0 ? static_cast<std::uint64_t>(a.seed) : c.seed;
  const DataLog log = collect(c, samples, seed);
  write_datalog(a.out, log, c.collect.layout == "per_tick");
  fmt::print("collect: {} transitions of {} ({}, {} runs, {} rows) -> {}\n", log.size(), c.plant, c.collect.mode,
             log.info.runs, c.collect.layout == "per_tick" ? "per-tick" : "transition", a.out);
}

// The commands a user plays on a real plant; with a simulator, the envelope
// coverage they reach from rest (restarting from rest where the state
// leaves the training envelope).
void verb_excite(const Args& a) {
  const Config c = load(a);
  const std::uint64_t seed = a.seed >= 0 ? static_cast<std::uint64_t>(a.seed) : c.seed;
  const Eigen::MatrixXd v = excitation(c, a.ticks, seed + 1);
  std::string text = "k";
  for (int j = 1; j <= c.m; ++j) text += ",v" + std::to_string(j);
  text += "\n";
  for (Eigen::Index k = 0; k < v.cols(); ++k) {
    text += std::to_string(k);
    for (int j = 0; j < c.m; ++j) text += fmt::format(",{:.17g}", v(j, k));
    text += "\n";
  }
  const Eigen::VectorXd vlo = v.rowwise().minCoeff(), vhi = v.rowwise().maxCoeff();
  json out{{"scenario", c.name},
           {"ticks", a.ticks},
           {"signal", c.collect.signal},
           {"hold_min", c.collect.hold_min},
           {"hold_max", c.collect.hold_max},
           {"amplitude", c.collect.amplitude},
           {"command_min", std::vector<double>(vlo.data(), vlo.data() + c.m)},
           {"command_max", std::vector<double>(vhi.data(), vhi.data() + c.m)}};
  std::string reach = "no simulator in the config, so no coverage";
  if (c.has_simulator()) {
    const auto plant = sim::make_plant(c.plant);
    DataLog log;
    log.n = c.n;
    log.m = c.m;
    log.X.resize(c.n, a.ticks);
    log.V = v;
    log.U.resize(c.m, a.ticks);
    log.Xnext.resize(c.n, a.ticks);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(c.n);
    int restarts = 0;
    for (int k = 0; k < a.ticks; ++k) {
      Eigen::VectorXd u(c.m);
      for (int j = 0; j < c.m; ++j) u(j) = c.dead_zone[static_cast<std::size_t>(j)].output(v(j, k));
      const Eigen::VectorXd xn = plant->step(x, u);
      log.X.col(k) = x;
      log.U.col(k) = u;
      log.Xnext.col(k) = xn;
      const bool out_of = !xn.allFinite() || (xn.array() < c.train_min.array()).any() ||
                          (xn.array() > c.train_max.array()).any();
      if (out_of) ++restarts;
      x = out_of ? Eigen::VectorXd::Zero(c.n) : xn;
    }
    const Coverage cov = coverage_of(c, log);
    out["coverage"] = coverage_to_json(cov);
    out["restarts_from_rest"] = restarts;
    reach = fmt::format("on the simulator from rest it covers {:.1f}% of the training envelope ({} of {} cells, {} "
                        "restarts where the state left it)",
                        100.0 * cov.share(), cov.covered_cells(), cov.total_cells(), restarts);
  }
  out["summary"] = reach;
  write_text_atomic(a.out, text);
  if (!a.json_out.empty()) write_json(a.json_out, out);
  fmt::print("excite: {} ticks of '{}' -> {}; {}\n", a.ticks, c.collect.signal, a.out, reach);
}

void verb_identify(const Args& a) {
  const Config c = load(a);
  const DataLog log = read_log(c, a.log);
  const IdentifyResult id = identify_stage(c, log);
  write_json(a.out, identified_to_json(id));
  fmt::print("identify: {}\n", identify_report(id).dump());
}

void verb_train(const Args& a) {
  const Config c = load(a);
  const DataLog log = read_log(c, a.log);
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
  require_simulator(c, "verify");
  const auto bytes = blobio::read_file(a.params);
  const Eigen::VectorXd x0 = a.x0.empty() ? c.x0 : parse_vector(a.x0, c.n, "--x0");
  std::unique_ptr<IdentifyResult> id;
  if (!a.identified.empty()) id = std::make_unique<IdentifyResult>(identified_from_json(read_json(a.identified), c));
  const json out = verify_at(c, bytes, x0, a.grid, id ? &id->coverage : nullptr);
  if (!a.json_out.empty()) write_json(a.json_out, out);
  const json& p = out["points"][0];
  fmt::print("verify: V*(x0) = {:.10g}, J0 = {}, Jpi = {:.10g}, gap = {:.4f}%, critic = {:.10g}\n",
             p["optimal_cost"].get<double>(), cost_text(p["zero_control_cost"]), p["policy_cost"].get<double>(),
             100.0 * p["gap"].get<double>(), p["critic_value"].get<double>());
  if (a.grid > 0) {
    fmt::print("verify: {}x{} grid: eta = {} over {} points with finite J0, mean gap = {:.4f}%\n", a.grid, a.grid,
               out["eta"].is_null() ? std::string("n/a") : fmt::format("{:.5f}", out["eta"].get<double>()),
               out["grid"]["eta_points"].get<int>(), 100.0 * out["mean_gap"].get<double>());
    for (const char* part : {"covered", "uncovered"}) {
      const json& g = out["grid"][part];
      if (!id || g["points"].get<int>() == 0) continue;
      fmt::print("verify: {} ({} points): eta = {}, mean gap = {}, {} worse than zero control, {} unbounded\n", part,
                 g["points"].get<int>(), g["eta"].is_null() ? std::string("n/a") : fmt::format("{:.5f}", g["eta"].get<double>()),
                 g["mean_gap"].is_null() ? std::string("n/a") : fmt::format("{:.4f}%", 100.0 * g["mean_gap"].get<double>()),
                 g["worse_than_zero_control"].get<int>(), g["unbounded"].get<int>());
    }
  }
}

void verb_run(const Args& a) {
  const Config c = load(a);
  std::string out = a.out;
  if (out.empty()) {
    out = "out/" + c.name;
    if (!a.collect.empty()) out += "-" + std::filesystem::path(a.collect).stem().string();
    if (!a.log.empty()) out += "-" + std::filesystem::path(a.log).stem().string();
  }
  run_all(c, out, a.log);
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
    collect_option(s, *a);
    s->add_option("--out", a->out, "Data log to write (x1..xn,v1..vm,u1..um,x1_next..xn_next,episode)")->required();
    s->add_option("--samples", a->samples, "Number of transitions (default: config collect.samples)")
        ->check(CLI::Range(50, 10000000));
    s->add_option("--seed", a->seed, "Random seed (default: config seed)")->check(CLI::NonNegativeNumber);
    s->callback([a = a] { verb_collect(*a); });
  }
  {
    auto [s, a] = add("identify", "Fit the dead-zone and model networks to a data log; build the inverse table");
    config_option(s, *a);
    collect_option(s, *a);
    s->add_option("--log", a->log, "Data log (CSV) from collect or a real plant")->required()->check(CLI::ExistingFile);
    s->add_option("--out", a->out, "Identification to write (JSON)")->required();
    s->callback([a = a] { verb_identify(*a); });
  }
  {
    auto [s, a] = add("train", "Iterative HDP on the identified model: critic and action networks");
    config_option(s, *a);
    collect_option(s, *a);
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
    s->add_option("--steps", a->steps, "Ticks to run (default: config run.steps)")->check(CLI::Range(1, 10000000));
    s->add_option("--csv", a->csv, "Trajectory CSV to write (k,x1..xn,v..,u..)");
    s->add_option("--json", a->json_out, "Summary JSON to write (discounted_cost, final_state, ...)");
    s->callback([a = a] { verb_sil(*a); });
  }
  {
    auto [s, a] = add("verify", "Ground truth: V*(x0) by trajectory optimisation on the true plant, gap and eta");
    config_option(s, *a);
    s->add_option("--params", a->params, "Parameter blob")->required()->check(CLI::ExistingFile);
    s->add_option("--x0", a->x0, "Initial state, comma-separated (default: config run.x0)");
    s->add_option("--grid", a->grid, "Also a GxG grid of initial states on [-1.5, 1.5]^2, with eta")
        ->check(CLI::Range(2, 101));
    s->add_option("--identified", a->identified,
                  "Identification (JSON): marks the states outside the region its log covers, and reports them apart")
        ->check(CLI::ExistingFile);
    s->add_option("--json", a->json_out, "Results JSON to write");
    s->callback([a = a] { verb_verify(*a); });
  }
  {
    auto [s, a] = add("run", "Every stage end to end: collect, identify, train, export, sil, verify, figures");
    config_option(s, *a);
    CLI::Option* k = collect_option(s, *a);
    s->add_option("--log", a->log, "Learn from this recorded data log instead of collecting one")
        ->check(CLI::ExistingFile)
        ->excludes(k);
    s->add_option("--out", a->out,
                  "Output folder (default: out/<config name>, with -<log-kind> or -<log> appended for --collect, --log)");
    s->callback([a = a] { verb_run(*a); });
  }
  {
    auto [s, a] = add("excite",
                      "Write the command sequence to play on a plant ([collect] signal); with a simulator, the "
                      "envelope coverage it reaches");
    config_option(s, *a);
    collect_option(s, *a);
    s->add_option("--ticks", a->ticks, "Commands to write")->required()->check(CLI::Range(1, 100000000));
    s->add_option("--out", a->out, "Command sequence to write (CSV: k,v1..vm)")->required();
    s->add_option("--seed", a->seed, "Random seed (default: config seed)")->check(CLI::NonNegativeNumber);
    s->add_option("--json", a->json_out, "Summary JSON to write (the signal, and the coverage it reaches)");
    s->callback([a = a] { verb_excite(*a); });
  }
  {
    // faults: the fault-injection campaign (tools/cli/faults.cpp).
    register_faults_verb(app);
  }
  {
    // robustness: drift after training and retraining on unseen dead-zones (tools/cli/robustness.cpp).
    register_robustness_verb(app);
  }
}

}  // namespace adp::cli
