#include "robustness.hpp"

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "adp/sim/sil.hpp"
#include "artifacts.hpp"
#include "blob_io.hpp"
#include "collect.hpp"
#include "fault_injection.hpp"
#include "fault_schedule.hpp"
#include "json_in.hpp"
#include "options.hpp"
#include "outputs.hpp"
#include "pipeline.hpp"
#include "provenance.hpp"
#include "random.hpp"
#include "resources.hpp"
#include "shapes.hpp"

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
  const bool inside = inside_envelope(run.states, d.fault_min, d.fault_max);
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

// The ticks from `from` until every estimate (each side's gain and
// breakpoint) stays within 2% of its value at the end of the warm-up: 0 when
// it never left that band, the whole window when it was still moving at the
// end.
long long settle_ticks(const Estimates& e, Eigen::Index from) {
  const Eigen::Index last = e.gain.cols() - 1;
  Eigen::Index out_last = from - 1;  // the last tick outside the band
  for (Eigen::Index k = from; k <= last; ++k)
    for (Eigen::Index r = 0; r < e.gain.rows(); ++r) {
      const double g = e.gain(r, last), b = e.breakpoint(r, last);
      if (std::abs(e.gain(r, k) - g) > 0.02 * std::abs(g) || std::abs(e.breakpoint(r, k) - b) > 0.02 * std::abs(b))
        out_last = k;
    }
  return static_cast<long long>(out_last + 1 - from);
}

// The adaptive controller on the drifted plant d after a warm-up of
// `ramp + settle` ticks (restarts every 200 ticks from seeded states of the
// training box, the estimator kept): the actuator stepped to d's dead-zone at
// the warm-up's first tick (ramp 0), or drifting to it from the nominal one,
// c's, over the first `ramp` ticks. The settling ticks count from the step,
// or from the ramp's end; the cost from x0 is taken after the warm-up
// against d's optimum; the held ticks are the warm-up's and the long run's.
json adaptive_case(const Config& c, const Config& d, const std::vector<std::uint8_t>& blob, int long_steps, int ramp,
                   int settle) {
  WarmUp w;
  w.ticks = ramp + settle;
  w.seed = c.seed;
  if (ramp > 0) {
    w.ramp_from = c.dead_zone;
    w.ramp = ramp;
  }
  const json v = verify_stage(d, blob, {c.x0}, false, nullptr, w)["points"][0];
  w.keep = true;
  const SilRun run = sil_stage(d, blob, c.x0, long_steps, w);
  long long held = run.warmup_held_ticks;
  std::vector<long long> by = run.warmup_held_by_fault;
  for (std::size_t k = 0; k < run.held.size(); ++k)
    if (run.held[k] != 0) {
      ++held;
      if (run.fault[k] < by.size()) ++by[run.fault[k]];
    }
  const Estimates& e = run.warmup_estimates;
  const Eigen::Index end = e.gain.cols() - 1;
  json gains = json::array(), breakpoints = json::array(), true_breakpoints = json::array();
  for (Eigen::Index r = 0; r < e.gain.rows(); ++r) {
    gains.push_back(e.gain(r, end));
    breakpoints.push_back(e.breakpoint(r, end));
    const sim::DeadZone& z = d.dead_zone[static_cast<std::size_t>(r / 2)];
    true_breakpoints.push_back(r % 2 == 0 ? z.b_l : z.b_r);
  }
  return json{{"warmup_ticks", w.ticks},
              {"ramp_ticks", ramp},
              {"policy_cost", v["policy_cost"]},
              {"optimal_cost", v["optimal_cost"]},
              {"gap", v["gap"]},
              {"settle_ticks", settle_ticks(e, ramp)},
              {"held_ticks", held},
              {"held_by_fault", ticks_by_fault(by)},
              {"max_abs_state", v["max_abs_state"]},
              {"bounded", v["bounded"]},
              {"gains", gains},
              {"breakpoints", breakpoints},
              {"true_breakpoints", true_breakpoints}};
}

}  // namespace

std::vector<std::uint8_t> without_adaptation(const std::vector<std::uint8_t>& blob) {
  blobio::Decoded d = blobio::read(blob);
  std::vector<float>& a = blobio::at(d.sections, blob::Section::Adaptation);
  if (!a.empty()) a[kAdaptEnabled] = 0.0f;
  return blobio::write(d.dims, d.sections, d.provenance);
}

json noise_study(const Config& c, const std::vector<std::uint8_t>& blob, long long ticks) {
  const blobio::Decoded dec = blobio::read(blob);
  if (!adaptive(dec)) throw std::runtime_error("--noise-ticks needs an adaptive blob ([adapt] enabled = true)");
  const Eigen::VectorXd sigma = default_campaign(c).noise_sigma;
  const auto plant = sim::make_plant(c.plant);
  WarmUp w;
  w.ticks = static_cast<int>(ticks);
  w.seed = c.seed;
  w.keep = true;
  json out;
  with_build(dec, [&](auto shape, auto adapt) {
    using S = decltype(shape);
    if constexpr (decltype(adapt)::active) {
      const sim::SilSetup setup = sil_setup(c, *plant, blob, c.x0, 1, w);
      faults::Injector noise;  // fault-free: the campaign's sensor noise only
      noise.sigma = sigma;
      noise.noise = Gauss(c.seed * 0x100000001B3ull + 1);
      const auto res = sim::run_sil<S, FloatNetworks, DeadZoneAdaptation>(setup, noise);
      const auto p = std::make_unique<Params<S>>();
      if (blob::load(blob.data(), blob.size(), *p) != blob::Status::Ok)
        throw std::logic_error("the blob the controller ran on did not load on the host");
      const auto& rec = res.warmup_adaptation;
      const std::size_t from = rec.size() / 10;  // steady state: after the first tenth
      const auto count = static_cast<double>(rec.size() - from);
      json inputs = json::array();
      for (int j = 0; j < S::m; ++j) {
        const double width = static_cast<double>(p->table[j].v_pos[0] - p->table[j].v_neg[0]);
        json sides = json::array();
        for (int s = 0; s < 2; ++s) {
          double sg = 0, sg2 = 0, sd = 0, sd2 = 0, worst_g = 0, worst_d = 0;
          for (std::size_t k = 0; k < rec.size(); ++k) {
            const double g = rec[k].gain[j][s], d = rec[k].shift[j][s];
            worst_g = std::max(worst_g, std::abs(g - 1.0));
            worst_d = std::max(worst_d, std::abs(d));
            if (k < from) continue;
            sg += g, sg2 += g * g, sd += d, sd2 += d * d;
          }
          auto sd_of = [count](double a, double a2) {
            return std::sqrt(std::max(0.0, a2 / count - (a / count) * (a / count)));
          };
          sides.push_back(json{{"side", s == 0 ? "left" : "right"},
                               {"gain_mean", sg / count},
                               {"gain_std", sd_of(sg, sg2)},
                               {"breakpoint_shift_mean", sd / count},
                               {"breakpoint_std_share_of_band", sd_of(sd, sd2) / width},
                               {"largest_gain_excursion", worst_g},
                               {"largest_breakpoint_excursion_share_of_band", worst_d / width}});
        }
        inputs.push_back(json{{"band_width", width}, {"sides", sides}});
      }
      long long limit = 0;
      for (const auto& t : res.warmup_telemetry) limit += (t.raised & fault_bit(FaultCode::AdaptationLimit)) != 0;
      out = json{{"ticks", ticks},
                 {"steady_state_from", from},
                 {"noise_sigma", std::vector<double>(sigma.data(), sigma.data() + sigma.size())},
                 {"held_ticks", res.warmup_held_ticks},
                 {"adaptation_limit_ticks", limit},
                 {"inputs", inputs}};
    }
  });
  return out;
}

Retrained retrain(const Config& d, std::uint64_t seed) {
  const DataLog log = collect(d, d.collect.samples, seed);
  Retrained r{identify_stage(d, log), {}, {}};
  r.trained = train_stage(d, r.id, log);
  r.blob = export_blob(d, r.id, r.trained);
  return r;
}

json drift_study(const Config& c, const std::vector<std::uint8_t>& blob, const DriftOptions& o) {
  const bool adapt = adaptive(blobio::read(blob));
  const std::vector<std::uint8_t> fixed = adapt ? without_adaptation(blob) : blob;
  const std::vector<std::uint8_t> law = without_model_monitors(fixed);
  // Every case's actuator must be a dead-zone inside the command limits
  // (the verifier needs one): said before any case runs.
  for (const Case& k : kDriftCases) {
    const Config d = with_dead_zone_scaled(c, k.kb_l, k.kb_r, k.ks_l, k.ks_r);
    for (int j = 0; j < d.m; ++j) {
      const sim::DeadZone& z = d.dead_zone[static_cast<std::size_t>(j)];
      const double lo = d.command_min(j), hi = d.command_max(j);
      if (!z.fits(lo, hi))
        throw std::runtime_error(fmt::format(
            "the drift case '{}' gives input {} a dead-zone band [{:.6g}, {:.6g}] that is not inside its command "
            "limits [{:.6g}, {:.6g}], or not monotone there: the +-30% cases need a dead_zone well inside them",
            k.name, j + 1, z.b_l, z.b_r, lo, hi));
    }
  }
  json cases = json::array();
  double nominal_law = 0.0, nominal_shipped = 0.0, nominal_adaptive = 0.0, nominal_gap = 0.0;
  double worst_breakpoint_rise = 0.0;
  bool slopes_bounded = true, shipped_bounded = true;
  Progress progress("robustness");
  long long done = 0;
  for (const Case& k : kDriftCases) {
    progress.update(fmt::format("drift case {}/{}", ++done, std::size(kDriftCases)));
    const Config d = with_dead_zone_scaled(c, k.kb_l, k.kb_r, k.ks_l, k.ks_r);
    const bool nominal = k.kb_l == 1.0 && k.kb_r == 1.0 && k.ks_l == 1.0 && k.ks_r == 1.0;
    json a = drift_case(d, law, c.x0, o.long_steps);
    json b = drift_case(d, fixed, c.x0, o.long_steps);
    if (nominal) {
      nominal_law = a["policy_cost"].get<double>();
      nominal_shipped = b["policy_cost"].get<double>();
      nominal_gap = b["gap"].get<double>();
    }
    a["cost_rise"] = a["policy_cost"].get<double>() / nominal_law - 1.0;
    b["cost_rise"] = b["policy_cost"].get<double>() / nominal_shipped - 1.0;
    const bool slope_case = k.ks_l != 1.0 || k.ks_r != 1.0;
    if (!slope_case) worst_breakpoint_rise = std::max(worst_breakpoint_rise, a["cost_rise"].get<double>());
    else slopes_bounded = slopes_bounded && a["bounded"].get<bool>();
    shipped_bounded = shipped_bounded && b["bounded"].get<bool>();
    json row{{"case", k.name},
             {"factors", factors(k.kb_l, k.kb_r, k.ks_l, k.ks_r)},
             {"control_law", a},
             {"shipped", b}};
    if (adapt) {
      json t = drift_case(d, blob, c.x0, o.long_steps);
      if (nominal) nominal_adaptive = t["policy_cost"].get<double>();
      t["cost_rise"] = t["policy_cost"].get<double>() / nominal_adaptive - 1.0;
      row["adaptive"] = json{{"transient", t},
                             {"step", adaptive_case(c, d, blob, o.long_steps, 0, o.settle)},
                             {"ramp", adaptive_case(c, d, blob, o.long_steps, o.ramp, o.settle)}};
    }
    if (o.retrain) {
      const Retrained r = retrain(d, d.seed);
      const json v = verify_stage(d, without_adaptation(r.blob), {c.x0}, false)["points"][0];
      row["retrained"] = json{{"policy_cost", v["policy_cost"]},
                              {"optimal_cost", v["optimal_cost"]},
                              {"gap", v["gap"]},
                              {"iterations", r.trained.iterations}};
    }
    cases.push_back(row);
  }
  json out{{"x0", std::vector<double>(c.x0.data(), c.x0.data() + c.n)},
           {"long_run_steps", o.long_steps},
           {"envelope_min", std::vector<double>(c.fault_min.data(), c.fault_min.data() + c.n)},
           {"envelope_max", std::vector<double>(c.fault_max.data(), c.fault_max.data() + c.n)},
           {"cases", cases},
           {"worst_breakpoint_cost_rise", worst_breakpoint_rise},
           {"slope_cases_bounded", slopes_bounded},
           {"shipped_cases_bounded", shipped_bounded},
           {"adaptive", adapt}};
  if (adapt) {
    const double target = adapted_cost_target(nominal_gap);
    double worst_step = 0.0, worst_ramp = 0.0;
    long long worst_settle = 0, worst_ramp_settle = 0, held = 0;
    bool meets = true;
    for (json& row : out["cases"]) {
      const json &st = row["adaptive"]["step"], &ra = row["adaptive"]["ramp"];
      const double gs = st["gap"].get<double>(), gr = ra["gap"].get<double>();
      row["adaptive"]["meets_cost_target"] = gs <= target && gr <= target;
      meets = meets && gs <= target && gr <= target;
      worst_step = std::max(worst_step, gs);
      worst_ramp = std::max(worst_ramp, gr);
      worst_settle = std::max(worst_settle, st["settle_ticks"].get<long long>());
      worst_ramp_settle = std::max(worst_ramp_settle, ra["settle_ticks"].get<long long>());
      held += st["held_ticks"].get<long long>() + ra["held_ticks"].get<long long>();
    }
    out["adaptive_summary"] = json{{"cost_target", target},
                                   {"worst_step_gap", worst_step},
                                   {"worst_ramp_gap", worst_ramp},
                                   {"all_meet_cost_target", meets},
                                   {"worst_step_settle_ticks", worst_settle},
                                   {"worst_ramp_settle_ticks", worst_ramp_settle},
                                   {"held_ticks", held},
                                   {"settle_window", o.settle},
                                   {"ramp_ticks", o.ramp}};
  }
  return out;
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
    const Retrained fresh = retrain(d, d.seed + std::uint64_t{1000} * static_cast<unsigned>(r + 1));
    const IdentifyResult& id = fresh.id;
    const hdp::Result& trained = fresh.trained;
    const auto& blob = fresh.blob;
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
    int retrain = 0;
    long long noise_ticks = 0;
    DriftOptions drift;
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
  s->add_option("--long-steps", a->drift.long_steps, "Ticks of the stability run per drift case (default 2000)")
      ->check(integer_in(1, 1000000));
  CLI::Option* settle =
      s->add_option(
           "--settle", a->drift.settle,
           "Adaptive blob: warm-up ticks after the drift's step or ramp before the cost from x0 (default 1000)")
          ->check(integer_in(1, 1000000));
  CLI::Option* ramp =
      s->add_option("--ramp", a->drift.ramp, "Adaptive blob: ticks of the slow drift's ramp (default 2000)")
          ->check(integer_in(1, 1000000));
  s->add_option("--noise-ticks", a->noise_ticks,
                "Adaptive blob: the estimates under the campaign's sensor noise over this many ticks (e.g. 1000000)")
      ->check(integer_in(1000, 100000000));
  s->add_flag("--retrain-drift", a->drift.retrain,
              "Also rerun the pipeline on each drifted actuator: the offline reference beside the fixed inverse");
  s->add_option("--json", a->json_out, "Results JSON to write");
  s->add_flag("--force", a->force,
              "Replace an existing output adp did not make, and use a blob exported from other settings");
  s->add_option("--max-input-mb", a->max_input_mb, "Raise the size limit of every input file to this many MB")
      ->check(integer_in(1, 1000000));
  s->callback([a, settle, ramp] {
    if (a->max_input_mb > 0) raise_input_limits(a->max_input_mb);
    const Config c = load_config(a->config, ConfigUse{true, true, a->retrain > 0 || a->drift.retrain});
    require_simulator(c, "robustness");
    Outputs outputs({{"--config", a->config}, {"--params", a->params}}, a->force, "adp robustness");
    if (!a->json_out.empty()) outputs.declare("--json", a->json_out, OutputKind::Json);
    const auto bytes = read_blob(a->params, c, a->force);
    const bool adapt = adaptive(blobio::read(bytes));
    const auto cases = static_cast<long long>(std::size(kDriftCases));
    std::vector<Estimate> work{estimate_verify(c, (adapt ? 5 : 2) * cases)};
    if (a->noise_ticks > 0 && !adapt)
      throw std::runtime_error(
          "--noise-ticks needs an adaptive blob ([adapt] enabled = true in the config it was exported from)");
    if ((settle->count() > 0 || ramp->count() > 0) && !adapt)
      throw std::runtime_error(std::string(settle->count() > 0 ? "--settle" : "--ramp") +
                               " needs an adaptive blob ([adapt] enabled = true in the config it was exported "
                               "from): the fixed inverse has no warm-up");
    // The runs follow one another: memory is one run's, time all of them.
    if (a->noise_ticks > 0) work.push_back(estimate_sil(c, 1, a->noise_ticks, true));
    if (adapt) {
      // Per case, a step and a ramp: each a verify from x0 after a warm-up,
      // then the run that keeps its warm-up's records.
      const long long warm = a->drift.ramp + static_cast<long long>(a->drift.settle);
      Estimate e = estimate_sil(c, a->drift.long_steps, warm, true);
      e.seconds = 2.0 * static_cast<double>(cases) * (e.seconds + estimate_sil(c, 0, warm).seconds);
      e.what = std::to_string(2 * cases) + " runs of " + e.what;
      work.push_back(e);
    }
    const int retrains = a->retrain + (a->drift.retrain ? static_cast<int>(cases) : 0);
    for (int r = 0; r < retrains; ++r)
      for (const Estimate& e : estimate_run(c)) work.push_back(e);
    check_resources(work);
    json out{{"provenance", provenance(c, "robustness", Stage::Export)},
             {"scenario", c.name},
             {"gamma", c.gamma},
             {"drift", drift_study(c, bytes, a->drift)}};
    if (a->noise_ticks > 0) out["noise"] = noise_study(c, bytes, a->noise_ticks);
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
    const json& drift = out["drift"];
    if (adapt || a->drift.retrain) {
      fmt::print(
          "robustness: {}: gap to the drifted plant's optimum from x0: the fixed inverse as shipped{}{}\n", c.name,
          adapt ? fmt::format("; the adaptive controller after a step and after a {}-tick ramp, each then {} ticks "
                              "(settle: ticks until its estimates stay within 2%; held: safe-state ticks)",
                              a->drift.ramp, a->drift.settle)
                : "",
          a->drift.retrain ? "; retrained offline on the drifted actuator" : "");
      fmt::print("  {:<20} {:>9}", "case", "fixed");
      if (adapt)
        fmt::print(" {:>9} {:>7} {:>5} {:>9} {:>7} {:>5} {:>11}", "step", "settle", "held", "ramp", "settle", "held",
                   "max |x| 0");
      if (a->drift.retrain) fmt::print(" {:>10}", "retrained");
      fmt::print("\n");
      auto pct = [](const json& v) { return fmt::format("{:.3f}%", 100.0 * v.get<double>()); };
      for (const json& k : drift["cases"]) {
        fmt::print("  {:<20} {:>9}", k["case"].get<std::string>(), pct(k["shipped"]["gap"]));
        if (adapt) {
          const json &st = k["adaptive"]["step"], &ra = k["adaptive"]["ramp"], &tr = k["adaptive"]["transient"];
          fmt::print(" {:>9} {:>7} {:>5} {:>9} {:>7} {:>5} {:>11}", pct(st["gap"]), st["settle_ticks"].get<long long>(),
                     st["held_ticks"].get<long long>(), pct(ra["gap"]), ra["settle_ticks"].get<long long>(),
                     ra["held_ticks"].get<long long>(), state(tr["max_abs_state"]));
        }
        if (a->drift.retrain) fmt::print(" {:>10}", pct(k["retrained"]["gap"]));
        fmt::print("\n");
      }
      if (adapt) {
        const json& su = drift["adaptive_summary"];
        fmt::print(
            "robustness: adaptive: worst gap {} after a step, {} after a ramp (target {}: {}); worst settling {} "
            "ticks after a step, {} after a ramp; {} ticks holding the safe state\n",
            pct(su["worst_step_gap"]), pct(su["worst_ramp_gap"]), pct(su["cost_target"]),
            su["all_meet_cost_target"].get<bool>() ? "met" : "missed", su["worst_step_settle_ticks"].get<long long>(),
            su["worst_ramp_settle_ticks"].get<long long>(), su["held_ticks"].get<long long>());
      }
    }
    if (a->noise_ticks > 0) {
      const json& nz = out["noise"];
      fmt::print(
          "robustness: adaptive, nominal actuator, campaign sensor noise, {} ticks (restarts every 200): {} "
          "ticks holding the safe state, {} raising adaptation_limit\n",
          a->noise_ticks, nz["held_ticks"].get<long long>(), nz["adaptation_limit_ticks"].get<long long>());
      for (const json& in : nz["inputs"])
        for (const json& sd : in["sides"])
          fmt::print(
              "  {:<5} breakpoint std {:.3f}% of the band, gain std {:.3f}%; largest excursion {:.3f}% of the "
              "band, gain {:.3f}%\n",
              sd["side"].get<std::string>(), 100.0 * sd["breakpoint_std_share_of_band"].get<double>(),
              100.0 * sd["gain_std"].get<double>(),
              100.0 * sd["largest_breakpoint_excursion_share_of_band"].get<double>(),
              100.0 * sd["largest_gain_excursion"].get<double>());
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
