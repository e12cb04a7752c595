#include "faults.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "adp/blob_reader.hpp"
#include "adp/files/files.hpp"
#include "adp/sim/sil.hpp"
#include "adp/verify/costs.hpp"
#include "adp/verify/optimal.hpp"
#include "artifacts.hpp"
#include "blob_io.hpp"
#include "fault_injection.hpp"
#include "fault_scoring.hpp"
#include "fault_types.hpp"
#include "json_in.hpp"
#include "options.hpp"
#include "outputs.hpp"
#include "pipeline.hpp"
#include "provenance.hpp"
#include "resources.hpp"
#include "robustness.hpp"
#include "shapes.hpp"

namespace adp::cli {

using nlohmann::json;

namespace {

using namespace faults;

// One run: the firmware controller on the blob from x0, through the one
// SIL loop with the injector's hooks (A: the adaptation the blob asks for).
template <class S, class A>
RunResult run_one(const Config& c, const sim::Plant& plant, const std::vector<std::uint8_t>& blob,
                  const Eigen::VectorXd& x0, int steps, Injector& inj, const Limits& lim) {
  sim::SilSetup setup = sil_setup(c, plant, blob, x0, steps);
  setup.boot_must_succeed = false;
  setup.true_cost = false;
  return record(sim::run_sil<S, FloatNetworks, A>(setup, inj), lim);
}

// Whether the adaptive controller's ranges (the config's [adapt]) hold the
// change an actuator fault makes once it has fully set in: a gain inside
// the gain range, a band no wider than the breakpoint range allows. A stuck
// actuator is no dead-zone.
bool inside_ranges(const Config& c, const FaultSpec& spec, Kind kind) {
  const sim::DeadZone& z = c.dead_zone[static_cast<std::size_t>(spec.channel)];
  switch (kind) {
    case Kind::ActuatorGain: return spec.magnitude >= c.adapt_gain_min && spec.magnitude <= c.adapt_gain_max;
    case Kind::ActuatorDrift:
      return 1.0 + spec.magnitude >= c.adapt_gain_min && 1.0 + spec.magnitude <= c.adapt_gain_max;
    case Kind::ActuatorDeadZone: return spec.magnitude <= c.adapt_breakpoint_range * std::min(-z.b_l, z.b_r);
    default: return false;
  }
}

// The dead-zone an actuator fault leaves in place of the config's, once it
// has fully set in (false: a stuck actuator, which no dead-zone is).
bool changed_dead_zones(const Config& c, const FaultSpec& spec, Kind kind, std::vector<sim::DeadZone>& out) {
  out = c.dead_zone;
  sim::DeadZone& z = out[static_cast<std::size_t>(spec.channel)];
  const auto scale = [&z](double f) {
    for (double* p : {&z.s_l, &z.a_l, &z.c_l, &z.s_r, &z.a_r, &z.c_r}) *p *= f;
  };
  switch (kind) {
    case Kind::ActuatorGain: scale(spec.magnitude); return true;
    case Kind::ActuatorDrift: scale(1.0 + spec.magnitude); return true;
    case Kind::ActuatorDeadZone: {
      // Phi(v - w) on the right, Phi(v + w) on the left: each side's formula
      // moved by w, its sin and cos terms rotated with it.
      const double w = spec.magnitude, cw = std::cos(w), sw = std::sin(w);
      const double a_r = z.a_r * cw + z.c_r * sw, c_r = z.c_r * cw - z.a_r * sw;
      const double a_l = z.a_l * cw - z.c_l * sw, c_l = z.c_l * cw + z.a_l * sw;
      z.b_r += w;
      z.b_l -= w;
      z.a_r = a_r;
      z.c_r = c_r;
      z.a_l = a_l;
      z.c_l = c_l;
      return true;
    }
    default: return false;
  }
}

// A run played again as the warm-up of an adaptive controller (the same
// injector, its fault, if any, staying on), then the plant restarted at the
// config's x0 for verify's horizon: the restart's first tick in its window
// raising a monitor of `match`, and the estimates' largest distance from the
// blob's dead-zone over the restart. For an initial state's fault-free
// restart (the reference), `moved` also covers its fault-free run, and a
// latency means a monitor fired with no fault.
struct Restart {
  int latency = -1;
  double moved = 0.0;
};

template <class S>
sim::SilResult<S::n, S::m> restart_run(const Config& c, const sim::Plant& plant, const std::vector<std::uint8_t>& blob,
                                       const Eigen::VectorXd& x0, const Campaign& k, Injector inj, std::uint32_t match,
                                       const Limits& lim, Restart& out) {
  sim::SilSetup setup = sil_setup(c, plant, blob, c.x0, verify::horizon(c.gamma));
  setup.true_cost = false;
  setup.warmup = k.steps;
  setup.warmup_restart = 0;
  setup.warmup_start = x0;
  inj.end = std::numeric_limits<std::uint32_t>::max();
  auto res = sim::run_sil<S, FloatNetworks, DeadZoneAdaptation>(setup, inj);
  const auto last =
      static_cast<int>(std::min<std::size_t>(res.telemetry.size(), static_cast<std::size_t>(k.window) + 1));
  for (int t = 0; t < last && out.latency < 0; ++t)
    if ((res.telemetry[static_cast<std::size_t>(t)].raised & match) != 0u) out.latency = t;
  for (const auto& e : res.adaptation) out.moved = std::max(out.moved, moved(e, lim));
  return res;
}

// The adaptive controller after an actuator change it did not detect: the
// faulty run's restart (restart_run). Its cost against the changed plant's
// optimum (V*, cached per fault in `optimum`; a stuck actuator has none),
// the estimates' movement over the run and the restart against the
// fault-free run's and its restart's, and the restart's first matching
// monitor: a change the loop at rest never exercised shows only there.
template <class S>
AdaptedCheck adapted_check(const Config& c, const sim::Plant& plant, const std::vector<std::uint8_t>& blob,
                           const Eigen::VectorXd& x0, const Campaign& k, const Injector& inj, const FaultSpec& spec,
                           const RunResult& run, const Restart& reference, const Limits& lim, int onset,
                           double tolerance, double& optimum) {
  AdaptedCheck a;
  a.tolerance = tolerance;
  a.restart_trusted = reference.latency < 0;
  a.moved_reference = reference.moved;
  for (std::size_t t = static_cast<std::size_t>(onset); t < run.moved.size(); ++t)
    a.moved = std::max(a.moved, run.moved[t]);
  std::vector<sim::DeadZone> changed;
  const bool dead_zone = changed_dead_zones(c, spec, inj.type->kind, changed);
  a.explainable = dead_zone && inside_ranges(c, spec, inj.type->kind);
  Restart r;
  const auto res = restart_run<S>(c, plant, blob, x0, k, inj, inj.type->match, lim, r);
  a.restart_latency = r.latency;
  a.moved = std::max(a.moved, r.moved);
  if (!dead_zone) return a;
  // A change that leaves no dead-zone within the command limits (a reversed
  // or falling gain, a band past a limit) has no optimum to compare with,
  // and no range holds it: not adapted.
  for (int j = 0; j < c.m; ++j)
    if (!changed[static_cast<std::size_t>(j)].fits(c.command_min(j), c.command_max(j))) {
      a.explainable = false;
      return a;
    }
  Config d = c;
  d.dead_zone = changed;
  const verify::Problem problem =
      verify::dead_zone_problem(d.Q, d.R.diagonal(), d.dead_zone, d.command_min, d.command_max, d.gamma);
  if (!(optimum > 0.0)) optimum = verify::optimal_cost(plant, problem, d.x0).cost;
  const int horizon = verify::horizon(c.gamma);
  Eigen::MatrixXd states(c.n, horizon + 1), outputs(c.m, horizon);
  for (int t = 0; t < horizon; ++t) {
    states.col(t) = res.trajectory.rows[static_cast<std::size_t>(t)].x;
    outputs.col(t) = res.trajectory.rows[static_cast<std::size_t>(t)].u;
  }
  states.col(horizon) = res.final_state;
  a.gap = verify::trajectory_cost(problem, states, outputs) / optimum - 1.0;
  return a;
}

}  // namespace

json run_campaign(const Config& c, const std::vector<std::uint8_t>& blob, const Campaign& k) {
  const blobio::Decoded dec = blobio::read(blob);
  if (dec.dims.n_states != c.n || dec.dims.m_inputs != c.m)
    throw std::runtime_error("parameter blob has " + dims_text(dec.dims) +
                             ", the config's plant n=" + std::to_string(c.n) + " m=" + std::to_string(c.m));
  const auto nominal = sim::make_plant(c.plant);
  json out;
  with_build(dec, [&](auto shape, auto adapt) {
    using S = decltype(shape);
    using A = decltype(adapt);
    auto p = std::make_unique<Params<S>>();
    const blob::Status st = blob::load(blob.data(), blob.size(), *p);
    if (st != blob::Status::Ok)
      throw std::runtime_error(std::string("the firmware refuses the parameter blob: ") + blob::status_name(st));
    Limits lim;
    for (int j = 0; j < S::m; ++j) {
      lim.command_min.push_back(p->command_min[j]);
      lim.command_max.push_back(p->command_max[j]);
    }
    for (int j = 0; j < S::m; ++j) lim.band_width.push_back(p->table[j].v_pos[0] - p->table[j].v_neg[0]);
    lim.envelope_min = c.fault_min;
    lim.envelope_max = c.fault_max;
    for (int i = 0; i < S::n; ++i) {
      lim.residual.push_back(p->residual_limit[i]);
      lim.spike.push_back(p->spike_limit[i]);
      lim.bias.push_back(p->bias_limit[i]);
    }
    const int clear = static_cast<int>(p->monitor_ticks[kFaultClear]);
    const int stuck_window = static_cast<int>(p->monitor_ticks[kStuckWindow]);
    Scoreboard board(k, stuck_window, static_cast<int>(p->monitor_ticks[kResidualPersist]));
    // An adapted change's cost target, from the no-drift gap at x0 of the
    // blob's fixed inverse (as adp robustness takes it; a run that does not
    // reach the optimum's cost at all counts as no gap).
    double tolerance = 0.0;
    if constexpr (A::active) {
      const json gap = verify_stage(c, without_adaptation(blob), {c.x0}, false)["points"][0]["gap"];
      tolerance = adapted_cost_target(gap.is_number() && std::isfinite(gap.get<double>()) ? gap.get<double>() : 0.0);
    }

    long long total_faulty = 0, faulty_done = 0;
    for (const FaultSpec& spec : k.faults)
      total_faulty += static_cast<long long>(k.initial_states.size()) *
                      (is_blob(type_info(spec.type).kind) ? 1 : static_cast<long long>(k.onsets.size()));
    Progress progress("faults");

    // Run s of initial state i draws its sensor noise from its own streams.
    auto make_injector = [&](std::uint64_t stream) {
      Injector inj;
      inj.dead_zones = c.dead_zone;
      inj.sigma = k.noise_sigma;
      inj.noise = Gauss(k.seed * 0x100000001B3ull + 2 * stream + 1);
      inj.burst = Gauss(k.seed * 0x100000001B3ull + 2 * stream + 2);
      return inj;
    };

    // Fault-free runs, each with its own noise stream; stream 0 of initial
    // state i is also the reference for that state's faulty runs (it runs
    // even when the schedule counts no fault-free runs).
    std::vector<RunResult> reference(k.initial_states.size());
    for (std::size_t i = 0; i < k.initial_states.size(); ++i) {
      for (int f = 0; f < std::max(1, k.fault_free_runs); ++f) {
        Injector inj = make_injector(i * 1000 + static_cast<std::uint64_t>(f));
        try {
          RunResult r = run_one<S, A>(c, *nominal, blob, k.initial_states[i], k.steps, inj, lim);
          if (f < k.fault_free_runs) board.fault_free(r);
          if (f == 0) reference[i] = std::move(r);
        } catch (const std::exception& e) {
          board.crashed(std::string("fault-free run: ") + e.what());
        }
      }
    }

    // An adaptive controller: each initial state's fault-free restart.
    std::vector<Restart> restarts(k.initial_states.size());
    if constexpr (A::active)
      for (std::size_t i = 0; i < k.initial_states.size(); ++i) {
        restart_run<S>(c, *nominal, blob, k.initial_states[i], k, make_injector(i * 1000), ~0u, lim, restarts[i]);
        for (double m : reference[i].moved) restarts[i].moved = std::max(restarts[i].moved, m);
      }

    for (const FaultSpec& spec : k.faults) {
      const TypeInfo& ti = type_info(spec.type);
      std::unique_ptr<sim::Plant> drifted;
      if (ti.kind == Kind::PlantDrift) drifted = sim::make_plant(c.plant, spec.magnitude);
      std::vector<std::uint8_t> bad = blob;
      if (ti.kind == Kind::BlobCorrupt) {
        const auto at = static_cast<std::size_t>(spec.magnitude) % bad.size();
        bad[at] = static_cast<std::uint8_t>(bad[at] ^ 0x5Au);
      }
      if (ti.kind == Kind::BlobTruncate)
        bad.resize(bad.size() - std::min(bad.size(), static_cast<std::size_t>(spec.magnitude)));
      // Blob faults are present from power-up: one onset, tick 0.
      const std::vector<int> onsets = is_blob(ti.kind) ? std::vector<int>{0} : k.onsets;
      double optimum = 0.0;  // V*(x0) of the changed plant, once needed
      for (std::size_t i = 0; i < k.initial_states.size(); ++i) {
        for (int onset : onsets) {
          Injector inj = make_injector(i * 1000);
          inj.type = &ti;
          inj.spec = spec;
          inj.drifted = drifted.get();
          inj.onset = static_cast<std::uint32_t>(onset);
          const bool ramps = ti.kind == Kind::ActuatorDrift;
          inj.end = spec.duration == 0 || ramps ? static_cast<std::uint32_t>(k.steps)
                                                : static_cast<std::uint32_t>(onset + spec.duration);
          board.injected(ti);
          progress.update(fmt::format("{} of {} faulty runs", ++faulty_done, total_faulty));
          RunResult r;
          AdaptedCheck check;
          bool checked = false;
          const Injector pristine = inj;  // the run replayed by the adaptation check
          try {
            r = run_one<S, A>(c, *nominal, bad, k.initial_states[i], k.steps, inj, lim);
            // An adaptive controller and an actuator change it did not
            // detect: did it adapt?
            if constexpr (A::active) {
              if (is_actuator(ti.kind) && detect(ti, k, onset, board.target_latency(ti), r, reference[i]).latency < 0) {
                check = adapted_check<S>(c, *nominal, blob, k.initial_states[i], k, pristine, spec, r, restarts[i], lim,
                                         onset, tolerance, optimum);
                checked = true;
              }
            }
          } catch (const std::exception& e) {
            board.crashed(spec.type + ": " + e.what());
            continue;
          }
          board.faulty(ti, spec, k.initial_states[i], onset, r, reference[i], checked ? &check : nullptr);
        }
      }
    }

    out = board.summary();
    out["adaptive"] = A::active;
    if constexpr (A::active) {
      out["adapted_cost_target"] = tolerance;
      out["fault_free_restarts_raising"] =
          std::count_if(restarts.begin(), restarts.end(), [](const Restart& r) { return r.latency >= 0; });
    }
    out["fault_free_runs"] = k.fault_free_runs * static_cast<long long>(k.initial_states.size());
    out["steps_per_run"] = k.steps;
    out["noise_sigma"] = std::vector<double>(k.noise_sigma.data(), k.noise_sigma.data() + c.n);
    out["residual_limit"] = lim.residual;
    out["spike_limit"] = lim.spike;
    out["bias_limit"] = lim.bias;
    out["fault_clear_ticks"] = clear;
    out["stuck_window_ticks"] = stuck_window;
    out["window_ticks"] = k.window;
    out["loop_tolerance"] = k.loop_tolerance;
  });
  return out;
}

void register_faults_verb(CLI::App& app) {
  struct Args {
    std::string config, params, schedule, json_out;
    bool force = false;
    std::uint64_t max_input_mb = 0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* s =
      app.add_subcommand("faults", "Fault-injection campaign: the firmware against injected faults, in lockstep");
  s->add_option("--config", a->config, "Scenario config (TOML)")->required();
  s->add_option("--params", a->params, "Parameter blob")->required()->check(CLI::ExistingFile);
  s->add_option("--schedule", a->schedule, "Fault schedule (TOML, see tools/cli/fault_schedule.hpp; default: built in)")
      ->check(CLI::ExistingFile);
  s->add_option("--json", a->json_out, "Campaign summary JSON to write");
  s->add_flag("--force", a->force,
              "Replace an existing output adp did not make, and use a blob exported from other settings");
  s->add_option("--max-input-mb", a->max_input_mb, "Raise the size limit of every input file to this many MB")
      ->check(integer_in(1, 1000000));
  s->callback([a] {
    if (a->max_input_mb > 0) raise_input_limits(a->max_input_mb);
    const Config c = load_config(a->config, ConfigUse{false, true, false});
    require_simulator(c, "faults");
    Outputs outputs({{"--config", a->config}, {"--params", a->params}, {"--schedule", a->schedule}}, a->force,
                    "adp faults");
    if (!a->json_out.empty()) outputs.declare("--json", a->json_out, OutputKind::Json);
    const auto bytes = read_blob(a->params, c, a->force);
    if (!a->schedule.empty())
      files::check_input_file(a->schedule, input_limits().config, "fault schedule", input_limit_hint());
    const Campaign k = a->schedule.empty() ? default_campaign(c) : load_campaign(a->schedule, c);
    const long long runs = static_cast<long long>(k.initial_states.size()) *
                           (std::max(1, k.fault_free_runs) +
                            static_cast<long long>(k.faults.size()) * static_cast<long long>(k.onsets.size()));
    check_resources({estimate_faults(c, runs, k.steps)});
    json out = run_campaign(c, bytes, k);
    out["provenance"] = provenance(c, "faults", Stage::Export);
    if (!a->json_out.empty()) outputs.write(a->json_out, json_text(out));
    outputs.commit();
    fmt::print(
        "faults: {} runs, {} ticks: {} of {} faults detected (max latency {} ticks), {} false-positive ticks, "
        "{} commands out of bounds, {} non-finite, {} crashes, {} missed targets; {} faulty and {} fault-free runs "
        "left the fault envelope\n",
        out["runs"].get<long long>(), out["ticks"].get<long long>(), out["faults_detected"].get<long long>(),
        out["faults_injected"].get<long long>(), out["max_detection_latency_ticks"].get<int>(),
        out["false_positive_ticks"].get<long long>(), out["command_out_of_bounds"].get<long long>(),
        out["nonfinite_commands"].get<long long>(), out["crashes"].get<long long>(),
        out["target_violations"].get<long long>(), out["faulty_runs_left_envelope"].get<long long>(),
        out["fault_free_runs_left_envelope"].get<long long>());
    if (out["adaptive"].get<bool>())
      fmt::print(
          "faults: adaptive controller: {} actuator changes adapted, {} detected only when the loop restarted on "
          "them (no effect on the closed loop before), {} neither detected nor adapted\n",
          out["faults_adapted"].get<long long>(), out["faults_detected_at_restart"].get<long long>(),
          out["faults_silent"].get<long long>());
  });
}

}  // namespace adp::cli
