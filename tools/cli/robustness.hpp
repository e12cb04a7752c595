// `adp robustness`: how the method copes with a dead-zone it does not know.
//
// (b) Drift after training, no retraining: the exported controller runs
//     against the true actuator with its breakpoints, or its slopes (each
//     side's whole gain s + a sin v + c cos v), moved by +-30%. Per case:
//     the closed-loop cost from x0 against the nominal one, the optimum V*
//     of the drifted plant (so the controller's own loss is visible apart
//     from the cost the drift adds for any controller), and a long run for
//     stability: the largest state and the final one, and the ticks the
//     monitors held the safe state.
// (a) Unseen dead-zones, retrained: each breakpoint and each side's slope
//     drawn independently in [0.7, 1.3] x the config's; the whole pipeline
//     (collect on the drifted actuator, identify, train, export) runs on
//     fresh data and verify reports eta and the gaps, as for the config.
#pragma once

#include <algorithm>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "config.hpp"
#include "pipeline.hpp"

namespace CLI {
class App;
}

namespace adp::cli {

// Every channel's dead-zone of c with its breakpoints scaled by kb_l, kb_r
// and its two sides' gains by ks_l, ks_r (1 leaves a quantity as it is).
Config with_dead_zone_scaled(const Config& c, double kb_l, double kb_r, double ks_l, double ks_r);

// (b) over the fixed cases. For an adaptive blob (its Adaptation flag) the
//     fixed-inverse columns run the same blob with the flag cleared, and an
//     adaptive column adds, per case: the transient from x0 at the step, and
//     after a warm-up with the drift as a step and as a ramp over `ramp`
//     ticks (then `settle` more), the cost from x0 against the drifted
//     optimum, the ticks until the estimates settle within 2%, the ticks
//     holding the safe state and the final estimates. retrain: the offline
//     reference, the whole pipeline rerun on each drifted actuator.
struct DriftOptions {
  int long_steps = 2000;  // ticks of each stability run
  int settle = 1000;      // warm-up ticks after the step, or after the ramp
  int ramp = 2000;
  bool retrain = false;
};
nlohmann::json drift_study(const Config& c, const std::vector<std::uint8_t>& blob, const DriftOptions& o);

// The adaptive blob's estimator on the nominal actuator under the fault
// campaign's sensor noise (default_campaign), `ticks` ticks with restarts
// every 200 from seeded states of the training box: per side, the
// estimates' mean and standard deviation after the first tenth (the
// breakpoint's as a share of the band's width), their largest excursion from
// the blob's dead-zone, and the ticks held or raising adaptation_limit.
nlohmann::json noise_study(const Config& c, const std::vector<std::uint8_t>& blob, long long ticks);

// The cost target of an adaptive controller on a changed actuator:
// within 0.5% of that plant's optimum, or within the scenario's no-drift gap
// plus 0.2%, whichever is larger (adp robustness, and adp faults' adapted).
inline double adapted_cost_target(double no_drift_gap) { return std::max(0.005, no_drift_gap + 0.002); }

// The same blob with its Adaptation flag cleared: the fixed inverse of the
// same parameters and monitors.
std::vector<std::uint8_t> without_adaptation(const std::vector<std::uint8_t>& blob);

// The pipeline (collect with seed, identify, train, export) on config d.
struct Retrained {
  IdentifyResult id;
  hdp::Result trained;
  std::vector<std::uint8_t> blob;
};
Retrained retrain(const Config& d, std::uint64_t seed);

// (a) over `cases` random dead-zones drawn from seed.
nlohmann::json retrain_study(const Config& c, int cases, std::uint64_t seed);

// Adds the `robustness` verb: --config C --params P [--retrain N] [--seed S] [--json F].
void register_robustness_verb(CLI::App& app);

}  // namespace adp::cli
