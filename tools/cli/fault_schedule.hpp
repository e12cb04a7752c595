// The schedule of an `adp faults` campaign: which runs, which faults, and
// the built-in campaign. A schedule (TOML) names the runs:
//
//   [campaign]
//   steps = 4000                      # ticks per run
//   seed = 1                          # sensor-noise seed (each run its own stream)
//   noise_sigma = [2e-4, 2e-4]        # Gaussian sensor noise per state, every run
//   initial_states = [[1.0, -1.0], [-1.5, 1.0]]
//   onsets = [5, 30, 150]             # ticks at which each fault starts
//   fault_free_runs = 2               # per initial state, noise seeds differ
//   window = 50                       # ticks after onset in which detection counts
//   loop_tolerance = 0.01             # a fault "changes the closed loop" if the
//                                     # true state leaves the fault-free run's by more
//
//   [[fault]]
//   type = "sensor_bias"              # see fault_types()
//   channel = 0                       # state (sensor_*) or input (actuator_*) index
//   magnitude = 0.5                   # meaning per type, see fault_types()
//   duration = 0                      # ticks the fault lasts, 0: to the end
//
// Errors (malformed TOML, unknown type or key, a non-finite number, an onset
// outside the run, a channel out of range) throw std::runtime_error with one
// line, by the rules of toml_read.hpp.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "config.hpp"

namespace adp::cli {

struct FaultSpec {
  std::string type;
  int channel = 0;
  double magnitude = 0.0;
  int duration = 0;  // 0: until the end of the run
};

struct Campaign {
  int steps = 4000;
  std::uint64_t seed = 1;
  Eigen::VectorXd noise_sigma;
  std::vector<Eigen::VectorXd> initial_states;
  std::vector<int> onsets;
  int fault_free_runs = 2;
  int window = 50;
  double loop_tolerance = 0.01;
  std::vector<FaultSpec> faults;
};

// Known fault types and what `magnitude` means for each, one line per type.
std::vector<std::pair<std::string, std::string>> fault_types();

// Parses a schedule from TOML text; `where` names it in errors.
Campaign parse_campaign(const std::string& text, const std::string& where, const Config& c);
Campaign load_campaign(const std::string& path, const Config& c);
// The built-in campaign: every fault type at several onsets from several
// initial states, plus fault-free runs; for a config with adaptation on,
// also actuator changes inside its ranges (a gain of 0.8, a band wider by a
// quarter of its narrower breakpoint, a gain ramping up by 20%).
Campaign default_campaign(const Config& c);

}  // namespace adp::cli
