// The fault-injection campaign of `adp faults`: the firmware controller, run
// in lockstep with the true plant, under injected sensor, actuator, plant,
// clock and parameter-blob faults, plus fault-free runs with realistic
// sensor noise. It measures what the monitors detect, how fast, and whether
// any command ever leaves its limits or stops being finite.
//
// One file per part: the schedule (fault_schedule.hpp), the fault types
// (fault_types.hpp), the injectors (fault_injection.hpp), the scoring
// (fault_scoring.hpp); this file runs the campaign.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "config.hpp"
#include "fault_schedule.hpp"

namespace CLI {
class App;
}

namespace adp::cli {

// Runs the campaign: the contract's JSON summary (runs, faults_injected,
// faults_detected, max_detection_latency_ticks, false_positive_ticks,
// command_out_of_bounds, nonfinite_commands, crashes) with a per-fault-type
// breakdown under "per_fault".
nlohmann::json run_campaign(const Config& c, const std::vector<std::uint8_t>& blob, const Campaign& k);

// Adds the `faults` verb: --config C --params P [--schedule S] [--json F].
void register_faults_verb(CLI::App& app);

}  // namespace adp::cli
