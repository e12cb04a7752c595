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

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "config.hpp"

namespace CLI {
class App;
}

namespace adp::cli {

// Every channel's dead-zone of c with its breakpoints scaled by kb_l, kb_r
// and its two sides' gains by ks_l, ks_r (1 leaves a quantity as it is).
Config with_dead_zone_scaled(const Config& c, double kb_l, double kb_r, double ks_l, double ks_r);

// (b) over the fixed cases; long_steps ticks for the stability run.
nlohmann::json drift_study(const Config& c, const std::vector<std::uint8_t>& blob, int long_steps);

// (a) over `cases` random dead-zones drawn from seed.
nlohmann::json retrain_study(const Config& c, int cases, std::uint64_t seed);

// Adds the `robustness` verb: --config C --params P [--retrain N] [--seed S] [--json F].
void register_robustness_verb(CLI::App& app);

}  // namespace adp::cli
