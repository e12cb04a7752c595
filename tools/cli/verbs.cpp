#include "verbs.hpp"

#include <fmt/core.h>

#include <cctype>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "adp/fault.hpp"
#include "adp/files/files.hpp"
#include "adp/sim/plant.hpp"
#include "artifacts.hpp"
#include "collect.hpp"
#include "config.hpp"
#include "datalog.hpp"
#include "excite.hpp"
#include "faults.hpp"
#include "inspect.hpp"
#include "link_verbs.hpp"
#include "options.hpp"
#include "outputs.hpp"
#include "pipeline.hpp"
#include "provenance.hpp"
#include "resources.hpp"
#include "robustness.hpp"
#include "text.hpp"

namespace adp::cli {

namespace {

struct Args {
  std::string config, collect, out, log, identified, trained, params, header, csv, json_out, x0;
  int samples = 0, steps = 0, grid = 0, ticks = 0, warmup = 0;
  long long seed = -1;
  bool force = false;
  std::uint64_t max_input_mb = 0;
};

Config load(const Args& a, const ConfigUse& use) { return load_config(a.config, use, a.collect); }

// The verb's inputs, with the log-kind file and the closed-loop
// controller's blob where there are.
std::vector<Input> inputs(const Args& a, const Config& c, std::vector<Input> in) {
  if (!a.collect.empty()) in.push_back({"--collect", a.collect});
  if (!c.collect.params.empty()) in.push_back({"collect.params", c.collect.params});
  return in;
}

CLI::Option* collect_option(CLI::App* s, Args& a) {
  return s
      ->add_option("--collect", a.collect,
                   "Log-kind file: a TOML file whose [collect] table replaces the config's (configs/logs/)")
      ->check(CLI::ExistingFile);
}

CLI::Option* config_option(CLI::App* s, Args& a) {
  return s->add_option("--config", a.config, "Scenario config (TOML)")->required();
}

void force_option(CLI::App* s, Args& a) {
  s->add_flag("--force", a.force,
              "Replace an existing output adp did not make, and use an input artifact made from other settings "
              "(never an output over an input)");
}

void input_option(CLI::App* s, Args& a) {
  s->add_option("--max-input-mb", a.max_input_mb,
                "Raise the size limit of every input file to this many MB (defaults: config 1, data log 2000, "
                "JSON artifact 256, blob 16)")
      ->check(integer_in(1, 1000000));
}

void begin(const Args& a) {
  if (a.max_input_mb > 0) raise_input_limits(a.max_input_mb);
}

DataLog read_log(const Args& a, const Config& c, const std::vector<Estimate>& also) {
  const std::uint64_t bytes = files::check_input_file(a.log, input_limits().log, "data log", input_limit_hint());
  std::vector<Estimate> all{estimate_read_log(bytes)};
  for (Estimate e : also) {
    if (e.stage == "identify") e = estimate_identify(c, rows_of_log(bytes, c));
    all.push_back(e);
  }
  check_resources(all);
  return read_log(c, a.log);
}

Eigen::VectorXd initial_state(const Args& a, const Config& c) {
  if (a.x0.empty()) return c.x0;
  Eigen::VectorXd x0 = parse_vector(a.x0, c.n, "--x0");
  check_in_envelope(c, x0, "--x0");
  return x0;
}

std::string bytes_view(const std::vector<std::uint8_t>& b) { return std::string(b.begin(), b.end()); }

void verb_collect(const Args& a) {
  begin(a);
  const Config c = load(a, {});
  Outputs out(inputs(a, c, {{"--config", a.config}}), a.force, "adp collect");
  out.declare("--out", a.out, OutputKind::Csv);
  const int samples = a.samples > 0 ? a.samples : c.collect.samples;
  const std::uint64_t seed = a.seed >= 0 ? static_cast<std::uint64_t>(a.seed) : c.seed;
  check_resources({estimate_collect(c, samples)});
  const DataLog log = collect(c, samples, seed);
  out.write(a.out, datalog_csv(log,
                               csv_provenance_line(c, "collect",
                                                   fmt::format("{} {} transitions, seed {}", c.collect.mode, log.size(),
                                                               seed)),
                               c.collect.layout == "per_tick"));
  out.commit();
  if (c.collect.layout == "per_tick") {
    // A per-tick row per transition; a run's last row has no next reading,
    // so the file gives one transition fewer per run (and a run of one row none).
    std::map<Eigen::Index, long long> rows;
    for (Eigen::Index k = 0; k < log.size(); ++k) ++rows[log.run_of(k)];
    long long runs = 0;
    for (const auto& [run, count] : rows) runs += count >= 2 ? 1 : 0;
    fmt::print("collect: {} per-tick rows of {} ({}, {} runs), which give {} transitions in {} runs -> {}\n",
               log.size(), c.plant, c.collect.mode, rows.size(), log.size() - static_cast<long long>(rows.size()), runs,
               a.out);
  } else {
    fmt::print("collect: {} transitions of {} ({}, {} runs, transition rows) -> {}\n", log.size(), c.plant,
               c.collect.mode, log.info.runs, a.out);
  }
}

// The commands a user plays on a real plant; with a simulator, the envelope
// coverage they reach from rest (restarting from rest where the state
// leaves the training envelope).
void verb_excite(const Args& a) {
  begin(a);
  const Config c = load(a, {});
  Outputs files_out(inputs(a, c, {{"--config", a.config}}), a.force, "adp excite");
  files_out.declare("--out", a.out, OutputKind::Csv);
  if (!a.json_out.empty()) files_out.declare("--json", a.json_out, OutputKind::Json);
  const std::uint64_t seed = a.seed >= 0 ? static_cast<std::uint64_t>(a.seed) : c.seed;
  check_resources({estimate_collect(c, a.ticks)});
  const Eigen::MatrixXd v = excitation(c, a.ticks, seed + 1);
  std::string text =
      csv_provenance_line(c, "excite", fmt::format("{} ticks of {}, seed {}", a.ticks, c.collect.signal, seed));
  text += "k";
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
      const bool out_of =
          !xn.allFinite() || (xn.array() < c.train_min.array()).any() || (xn.array() > c.train_max.array()).any();
      if (out_of) ++restarts;
      x = out_of ? Eigen::VectorXd::Zero(c.n) : xn;
    }
    const Coverage cov = coverage_of(c, log);
    out["coverage"] = coverage_to_json(cov);
    out["restarts_from_rest"] = restarts;
    reach = fmt::format(
        "on the simulator from rest it covers {:.1f}% of the training envelope ({} of {} cells, {} "
        "restarts where the state left it)",
        100.0 * cov.share(), cov.covered_cells(), cov.total_cells(), restarts);
  }
  out["summary"] = reach;
  out["provenance"] = provenance(c, "excite", Stage::Identify);
  files_out.write(a.out, text);
  if (!a.json_out.empty()) files_out.write(a.json_out, json_text(out));
  files_out.commit();
  fmt::print("excite: {} ticks of '{}' -> {}; {}\n", a.ticks, c.collect.signal, a.out, reach);
}

void verb_identify(const Args& a) {
  begin(a);
  const Config c = load(a, {});
  Outputs out(inputs(a, c, {{"--config", a.config}, {"--log", a.log}}), a.force, "adp identify");
  out.declare("--out", a.out, OutputKind::Json);
  const DataLog log = read_log(a, c, {Estimate{"identify", "", 0, 0}});
  const IdentifyResult id = identify_stage(c, log);
  json j = identified_to_json(id);
  j["provenance"] = provenance(c, "identify", Stage::Identify);
  out.write(a.out, json_text(j));
  out.commit();
  if (id.used_transitions < id.log_transitions)
    fmt::print(
        "identify: the log has {} transitions; identification used {} of them, evenly spaced "
        "(collect.max_transitions)\n",
        id.log_transitions, id.used_transitions);
  fmt::print("identify: {}\n", json_line(identify_report(id)));
}

void verb_train(const Args& a) {
  begin(a);
  const Config c = load(a, {});
  Outputs out(inputs(a, c, {{"--config", a.config}, {"--log", a.log}, {"--identified", a.identified}}), a.force,
              "adp train");
  out.declare("--out", a.out, OutputKind::Json);
  const IdentifyResult id = read_identified(a.identified, c, a.force);
  const DataLog log = read_log(a, c, {estimate_train(c)});
  // The critic trains on the log's states inside what the identification
  // covered: the two must be of one log (checked once the log is known to
  // train at all).
  const hdp::Result r = train_stage(c, id, log, [&] {
    const std::string fingerprint = log_fingerprint(log);
    check_made_from(identified_log_fingerprint(id), fingerprint,
                    fmt::format("{} was identified from another data log ({}, fingerprint {}) than {} ({} "
                                "transitions, fingerprint {})",
                                printable(a.identified, 200), identified_log_text(id), identified_log_fingerprint(id),
                                printable(a.log, 200), log.size(), fingerprint),
                    "identify " + printable(a.log, 200) + " again", a.force);
  });
  json j = hdp_to_json(r);
  j["provenance"] = provenance(c, "train", Stage::Train);
  j["provenance"]["identification"] = id.fingerprint;
  out.write(a.out, json_text(j));
  out.commit();
  const auto& last = r.history.back();
  fmt::print("train: {} iterations ({}), V(x0) = {:.6g}, Bellman residual {:.3g} ({:.3f}% of V)\n", r.iterations,
             r.stop_reason, last.value_x0, last.bellman_residual, 100.0 * last.bellman_relative);
}

void verb_export(const Args& a) {
  begin(a);
  const Config c = load_config(a.config);
  const std::string header =
      a.header.empty() ? (std::filesystem::path(a.out).parent_path() / header_file_name(c)).string() : a.header;
  Outputs out({{"--config", a.config}, {"--identified", a.identified}, {"--trained", a.trained}}, a.force,
              "adp export");
  out.declare("--out", a.out, OutputKind::Blob);
  out.declare(a.header.empty() ? "the header beside --out" : "--header", header, OutputKind::Header);
  const IdentifyResult id = read_identified(a.identified, c, a.force);
  std::string trained_on;
  const hdp::Result r = read_trained(a.trained, c, a.force, &trained_on);
  const auto bytes = export_blob(c, id, r);
  // (After export_blob, whose refusals say more of a damaged artifact.)
  check_made_from(trained_on, id.fingerprint,
                  printable(a.trained, 200) + " was trained on another identification (" + trained_on + ") than " +
                      printable(a.identified, 200) + " (" + id.fingerprint + ")",
                  "train again on " + printable(a.identified, 200), a.force);
  out.write(a.out, bytes_view(bytes));
  out.write(header, export_header(c, bytes));
  out.commit();
  fmt::print("export: {} bytes -> {}, header {}\n", bytes.size(), a.out, header);
}

void verb_sil(const Args& a) {
  begin(a);
  const Config c = load_config(a.config, ConfigUse{false, true, false});
  Outputs out({{"--config", a.config}, {"--params", a.params}}, a.force, "adp sil");
  if (!a.csv.empty()) out.declare("--csv", a.csv, OutputKind::Csv);
  if (!a.json_out.empty()) out.declare("--json", a.json_out, OutputKind::Json);
  const Eigen::VectorXd x0 = initial_state(a, c);
  const int steps = a.steps > 0 ? a.steps : c.steps;
  check_resources({estimate_sil(c, steps, a.warmup)});
  const auto bytes = read_blob(a.params, c, a.force);
  WarmUp warmup;
  warmup.ticks = a.warmup;
  warmup.seed = a.seed >= 0 ? static_cast<std::uint64_t>(a.seed) : c.seed;
  const SilRun run = sil_stage(c, bytes, x0, steps, warmup);
  json summary = sil_summary(c, run);
  if (a.warmup > 0) {
    summary["warmup"] = json{{"ticks", a.warmup},
                             {"restart_ticks", warmup.restart},
                             {"seed", warmup.seed},
                             {"held_ticks", run.warmup_held_ticks},
                             {"held_ticks_by_fault", ticks_by_fault(run.warmup_held_by_fault)}};
  }
  if (!a.csv.empty()) out.write(a.csv, sil_csv(c, run));
  if (!a.json_out.empty()) out.write(a.json_out, json_text(summary));
  out.commit();
  fmt::print("sil: {} steps, discounted cost {:.10g}, final state {}\n", steps, run.discounted_cost,
             json_line(summary["final_state"]));
}

void verb_verify(const Args& a) {
  begin(a);
  const Config c = load_config(a.config, ConfigUse{true, true, false});
  require_simulator(c, "verify");
  std::vector<Input> ins{{"--config", a.config}, {"--params", a.params}};
  if (!a.identified.empty()) ins.push_back({"--identified", a.identified});
  Outputs out(ins, a.force, "adp verify");
  if (!a.json_out.empty()) out.declare("--json", a.json_out, OutputKind::Json);
  const Eigen::VectorXd x0 = initial_state(a, c);
  check_resources({estimate_verify(c, 1 + static_cast<long long>(a.grid) * a.grid)});
  const auto bytes = read_blob(a.params, c, a.force);
  std::unique_ptr<IdentifyResult> id;
  if (!a.identified.empty()) id = std::make_unique<IdentifyResult>(read_identified(a.identified, c, a.force));
  const json result = verify_at(c, bytes, x0, a.grid, id ? &id->coverage : nullptr);
  if (!a.json_out.empty()) out.write(a.json_out, json_text(result));
  out.commit();
  const json& p = result["points"][0];
  fmt::print("verify: V*(x0) = {:.10g}, J0 = {}, Jpi = {:.10g}, gap = {:.4f}%, critic = {:.10g}\n",
             p["optimal_cost"].get<double>(), cost_text(p["zero_control_cost"]), p["policy_cost"].get<double>(),
             100.0 * p["gap"].get<double>(), p["critic_value"].get<double>());
  if (a.grid > 0) {
    fmt::print("verify: {}x{} grid: eta = {} over {} points with finite J0, mean gap = {:.4f}%\n", a.grid, a.grid,
               result["eta"].is_null() ? std::string("n/a") : fmt::format("{:.5f}", result["eta"].get<double>()),
               result["grid"]["eta_points"].get<int>(), 100.0 * result["mean_gap"].get<double>());
    for (const char* part : {"covered", "uncovered"}) {
      const json& g = result["grid"][part];
      if (!id || g["points"].get<int>() == 0) continue;
      fmt::print("verify: {} ({} points): eta = {}, mean gap = {}, {} worse than zero control, {} unbounded\n", part,
                 g["points"].get<int>(),
                 g["eta"].is_null() ? std::string("n/a") : fmt::format("{:.5f}", g["eta"].get<double>()),
                 g["mean_gap"].is_null() ? std::string("n/a")
                                         : fmt::format("{:.4f}%", 100.0 * g["mean_gap"].get<double>()),
                 g["worse_than_zero_control"].get<int>(), g["unbounded"].get<int>());
    }
  }
}

// A file's stem as a word of the default run folder's name: letters,
// digits, '.', '-' and '_' kept, anything else (a newline, a space, '$')
// as '_', no leading '.', at most 64 bytes.
std::string folder_word(const std::string& path) {
  std::string w = std::filesystem::path(path).stem().string();
  for (char& ch : w)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '-' || ch == '_')) ch = '_';
  w.erase(0, w.find_first_not_of('.'));
  if (w.size() > 64) w.resize(64);
  return w.empty() ? "log" : w;
}

void verb_run(const Args& a) {
  begin(a);
  ConfigUse use{true, true, true};
  use.log = !a.log.empty();
  const Config c = load(a, use);
  std::string out = a.out;
  if (out.empty()) {
    out = "out/" + c.name;
    if (!a.collect.empty()) out += "-" + folder_word(a.collect);
    if (!a.log.empty()) out += "-" + folder_word(a.log);
  }
  run_all(c, out, a.log, a.collect);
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
        ->check(integer_in(kMinLogRows, 10000000));
    s->add_option("--seed", a->seed, "Random seed (default: config seed)")
        ->check(integer_in(0, std::numeric_limits<long long>::max()));
    force_option(s, *a);
    input_option(s, *a);
    s->callback([a = a] { verb_collect(*a); });
  }
  {
    auto [s, a] = add("identify", "Fit the dead-zone and model networks to a data log; build the inverse table");
    config_option(s, *a);
    collect_option(s, *a);
    s->add_option("--log", a->log, "Data log (CSV) from collect or a real plant")->required()->check(CLI::ExistingFile);
    s->add_option("--out", a->out, "Identification to write (JSON)")->required();
    force_option(s, *a);
    input_option(s, *a);
    s->callback([a = a] { verb_identify(*a); });
  }
  {
    auto [s, a] = add("train", "Iterative HDP on the identified model: critic and action networks");
    config_option(s, *a);
    collect_option(s, *a);
    s->add_option("--log", a->log, "Data log whose states train the critic")->required()->check(CLI::ExistingFile);
    s->add_option("--identified", a->identified, "Identification (JSON) from identify")
        ->required()
        ->check(CLI::ExistingFile);
    s->add_option("--out", a->out, "Trained networks and per-iteration diagnostics to write (JSON)")->required();
    force_option(s, *a);
    input_option(s, *a);
    s->callback([a = a] { verb_train(*a); });
  }
  {
    auto [s, a] = add("export", "Write the firmware parameter blob and the constexpr C++ header");
    config_option(s, *a);
    s->add_option("--identified", a->identified, "Identification (JSON)")->required()->check(CLI::ExistingFile);
    s->add_option("--trained", a->trained, "Trained networks (JSON)")->required()->check(CLI::ExistingFile);
    s->add_option("--out", a->out, "Parameter blob to write (params.bin)")->required();
    s->add_option("--header", a->header, "Header to write (default: params_<name>.hpp beside the blob)");
    force_option(s, *a);
    input_option(s, *a);
    s->callback([a = a] { verb_export(*a); });
  }
  {
    auto [s, a] = add("sil", "Run the firmware controller against the simulated plant, in lockstep");
    config_option(s, *a);
    s->add_option("--params", a->params, "Parameter blob")->required()->check(CLI::ExistingFile);
    s->add_option("--x0", a->x0, "Initial state, comma-separated, inside the fault envelope (default: config run.x0)")
        ->check(
            CLI::Validator([](std::string& t) { return t.empty() ? std::string("the list is empty") : std::string(); },
                           "LIST", "NONEMPTY"));
    s->add_option("--steps", a->steps, "Ticks to run (default: config run.steps)")->check(integer_in(1, 10000000));
    s->add_option("--csv", a->csv,
                  "Trajectory CSV to write (k,x1..xn,v..,u.., then utility, critic_value, cost_to_go)");
    s->add_option("--json", a->json_out, "Summary JSON to write (discounted_cost, final_state, ...)");
    s->add_option("--warmup", a->warmup,
                  "First run N ticks on the same plant, restarting from seeded random states of the training box "
                  "every 200 ticks, the controller's state (dead-zone estimates included) kept; then record the "
                  "run from --x0 (default 0)")
        ->check(integer_in(0, 100000000));
    s->add_option("--seed", a->seed, "Seed of the warm-up's restart states (default: config seed)")
        ->check(integer_in(0, std::numeric_limits<long long>::max()));
    force_option(s, *a);
    input_option(s, *a);
    s->callback([a = a] { verb_sil(*a); });
  }
  {
    auto [s, a] = add("verify", "Ground truth: V*(x0) by trajectory optimisation on the true plant, gap and eta");
    config_option(s, *a);
    s->add_option("--params", a->params, "Parameter blob")->required()->check(CLI::ExistingFile);
    s->add_option("--x0", a->x0, "Initial state, comma-separated, inside the fault envelope (default: config run.x0)")
        ->check(
            CLI::Validator([](std::string& t) { return t.empty() ? std::string("the list is empty") : std::string(); },
                           "LIST", "NONEMPTY"));
    s->add_option("--grid", a->grid, "Also a GxG grid of initial states on [-1.5, 1.5]^2, with eta")
        ->check(integer_in(2, 101));
    s->add_option("--identified", a->identified,
                  "Identification (JSON): marks the states outside the region its log covers, and reports them apart")
        ->check(CLI::ExistingFile);
    s->add_option("--json", a->json_out, "Results JSON to write");
    force_option(s, *a);
    input_option(s, *a);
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
                  "Output folder: new, or one an earlier adp run made (default: out/<config name>, with -<log-kind> "
                  "or -<log> appended for --collect, --log)");
    input_option(s, *a);
    s->callback([a = a] { verb_run(*a); });
  }
  {
    auto [s, a] = add("excite",
                      "Write the command sequence to play on a plant ([collect] signal); with a simulator, the "
                      "envelope coverage it reaches");
    config_option(s, *a);
    collect_option(s, *a);
    s->add_option("--ticks", a->ticks, "Commands to write")->required()->check(integer_in(1, 100000000));
    s->add_option("--out", a->out, "Command sequence to write (CSV: k,v1..vm)")->required();
    s->add_option("--seed", a->seed, "Random seed (default: config seed)")
        ->check(integer_in(0, std::numeric_limits<long long>::max()));
    s->add_option("--json", a->json_out, "Summary JSON to write (the signal, and the coverage it reaches)");
    force_option(s, *a);
    input_option(s, *a);
    s->callback([a = a] { verb_excite(*a); });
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
  {
    // monitor and update: the real-time application's serial link (tools/cli/link_verbs.cpp).
    register_link_verbs(app);
  }
}

}  // namespace adp::cli
