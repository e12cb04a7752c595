// A scenario's configuration (configs/<name>.toml): one source of truth for
// every number of a run. Parsing is strict: malformed TOML (with the line),
// a missing or unknown key, or a value out of range is an error.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "adp/hdp/hdp.hpp"
#include "adp/sim/plant.hpp"

namespace adp::cli {

// [collect]: how `collect` logs the simulated plant (and the excitation
// signal `excite` writes). Replaced as a whole by a log-kind file
// (`--collect FILE`, a TOML file with only a [collect] table).
struct CollectSettings {
  // "states": every row an independent transition from a state drawn
  // uniformly over the training envelope under a command drawn over the
  // limits (as if the plant could be reset before each sample);
  // "trajectory": episodes of the open-loop plant under the excitation
  // signal; "closed_loop": episodes under a stabilising controller (a linear
  // feedback or a blob) plus the excitation signal as a dither.
  std::string mode = "states";
  int samples = 4000;            // transitions in the log
  int episode_length = 200;      // ticks per episode, at most (trajectory, closed_loop)
  std::string start = "random";  // "rest" (x = 0) or "random" (uniform over the training envelope)
  // The excitation: "hold" (random levels over the amplitude range, each held
  // for a random number of ticks in [hold_min, hold_max]), "prbs" (two
  // levels, the range's ends, switching on a maximum-length sequence of
  // bits hold_min ticks long) or "multisine" (a sum of sines with periods
  // from 2 hold_min to 2 hold_max ticks, Schroeder phases, scaled to the
  // range).
  std::string signal = "hold";
  int hold_min = 5, hold_max = 40;
  double amplitude = 1.0;  // share of the command range the signal spans, about its centre
  // closed_loop: v = clamp(controller(x) + dither * signal).
  std::string controller = "linear";  // "linear": v = -feedback x; "blob": the firmware on `params`
  Eigen::MatrixXd feedback;           // m x n
  std::string params;                 // a params.bin, relative to the file that names it
  double dither = 1.0;                // share of the signal added to the controller's command
  // Measurement of the log (the simulator's state stays exact): Gaussian
  // noise of sigma per state and per output channel, then rounding to the
  // resolution (0: none).
  Eigen::VectorXd sensor_noise, sensor_resolution;  // n each
  Eigen::VectorXd output_noise, output_resolution;  // m each
  std::string layout = "transitions";               // or "per_tick" (x, v, u rows)
  std::string source;                               // the file the table came from
};

// [identify]: settings of identification (no setting needs C++).
struct IdentifySettings {
  double output_noise = -1;      // "estimate" (-1, the default) or the sigma of u (0: u is exact)
  double confidence = 0.95;      // of the breakpoint intervals
  double holdout = 0.2;          // share of the transitions held out to measure the model
  int holdout_block = 0;         // transitions per held-out block of a long run (0: automatic)
  double max_bad_rows = 0.05;    // share of the log's rows that may be skipped
  int coverage_cells = 0;        // grid cells per state for coverage (0: automatic)
  int coverage_min_samples = 3;  // a cell with fewer samples is not covered
};

struct Config {
  std::string name;  // scenario name: the `name` key, else the file's stem
  std::string path;
  std::uint64_t seed = 1;

  // The simulated world (collect, sil, verify only; never identify/train).
  // A config without [plant] model (plant empty) has no simulator: it names
  // its dimensions with [plant] states and inputs, and only the verbs that
  // learn from a log (identify, train, export, run --log) work.
  std::string plant;
  std::vector<sim::DeadZone> dead_zone;  // one per input channel
  bool has_simulator() const { return !plant.empty(); }

  int n = 0, m = 0;
  double gamma = 0.35;
  Eigen::MatrixXd Q, R;
  int n_star = 1000;

  Eigen::VectorXd command_min, command_max;
  Eigen::VectorXd train_min, train_max;  // training envelope
  Eigen::VectorXd fault_min, fault_max;  // firmware envelope (fault outside)

  CollectSettings collect;
  IdentifySettings identify;
  // Identification uses at most this many transitions of a log, evenly
  // spaced (a long real log is subsampled, and the report says so). Read
  // from the config's [collect] table; a log-kind file does not set it.
  int collect_max_transitions = 20000;

  int model_hidden = 12, dead_zone_hidden = 12, critic_hidden = 8, action_hidden = 8;
  int lut_points = 97;  // the firmware's default (adp::Shape)

  // Identification always fits by Levenberg-Marquardt (tools/lib/trainer): the
  // paper's l_m = 0.05 backprop is offered for HDP only (train.optimizer).

  hdp::Optimizer train_optimizer = hdp::Optimizer::LevenbergMarquardt;
  double critic_learning_rate = 0.05, action_learning_rate = 0.05;
  int iterations = 50;           // HDP iterations (minimum when until_converged)
  bool until_converged = false;  // go on until the Bellman residual stops falling
  int max_iterations = 50;
  int train_samples = 1000;
  // The critic's sample weights, mean / (target + critic_weight_floor * mean)
  // (hdp::Options; docs/design-choices.md).
  double critic_weight_floor = 1.0;
  // Trajectory logs: HDP's states are drawn over the covered cells grown by
  // this many cells (0: the covered cells alone).
  int coverage_margin = 1;

  Eigen::VectorXd x0;
  int steps = 200;
  int grid = 7;
  // The plant's sample period in seconds ([run] sample_period): the
  // control timer's period on the target, carried in the blob.
  double sample_period = 0.0;

  // The serial link of the real-time application ([link]): its baud rate
  // and one telemetry frame every `telemetry_decimation` ticks; `adp export`
  // refuses a blob whose telemetry the line cannot carry (app/realtime.hpp).
  int link_baud = 115200;
  int telemetry_decimation = 1;

  // Monitor settings carried into the blob.
  int residual_persist = 3, fault_clear = 20, stuck_window = 1, tick_budget = 100000;
  double residual_sigmas = 8.0;  // residual limit = sigmas * held-out residual RMS (+ floor)
  double residual_floor = 3e-3;  // zero false positives under sensor noise up to sigma 6e-4 (adp faults)
  // The filtered residual's limit: bias_window * bias_sigmas * held-out RMS
  // (what the model's own error can add up to over the window) + the floor
  // (the sensor noise, which does not add up there).
  int bias_window = 8;
  // Faults reported without holding the safe state ("model_residual",
  // "deadline_miss"): for a plant the neutral command does not keep stable.
  std::vector<std::string> report_only;
  double bias_sigmas = 3.0;  // measured: no false positive under sensor noise up to sigma 6e-4 (adp faults)

  // The online dead-zone estimator ([adapt], firmware adaptation.hpp),
  // carried into the blob's Adaptation section. enabled: adp sil, faults,
  // robustness and verify run the adaptive controller on the blob.
  bool adapt = false;
  double adapt_forgetting = 0.995;                    // RLS forgetting factor lambda, [0.5, 1]
  double adapt_covariance = 1.0;                      // RLS initial covariance p0 (and trace bound 2 p0)
  int adapt_edge_ticks = 3;                           // updates past a range's edge before AdaptationLimit
  double adapt_gain_min = 0.5, adapt_gain_max = 1.5;  // each side's gain k
  double adapt_breakpoint_range = 0.5;                // each breakpoint may move by this share of its identified value
  // The simulated world measures the actuator output (the HAL's
  // read_actuator_output): the estimator learns from it instead of the
  // model residual. A property of the plant's HAL, not of the blob.
  bool adapt_output_sensor = false;
};

// Every state (the columns of `states`) finite and inside [lo, hi] in every
// component: a run inside the config's fault envelope (fault_min, fault_max).
template <class Derived>
bool inside_envelope(const Eigen::MatrixBase<Derived>& states, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  return states.allFinite() && ((states.colwise() - lo).array() >= 0.0).all() &&
         ((states.colwise() - hi).array() <= 0.0).all();
}

// What a verb does with the config beyond identify and train, so that a
// value a later stage could not take is refused at load, with its key and
// line: `verify` needs gamma < 1 and a horizon it can afford, `controller`
// a shape adp has a compiled controller for, `run` enough collected samples
// for identify and train (unless it reads a log).
struct ConfigUse {
  bool verify = false;
  bool controller = false;
  bool run = false;
  bool log = false;  // run --log: the run learns from a log instead of collecting one
};

// The longest verify horizon (gamma^N < 1e-12) adp accepts: gamma <= 0.99972.
inline constexpr int kMaxVerifyHorizon = 100000;
// Rows a data log needs: identification's own minimum.
inline constexpr int kMinLogRows = 100;
// Largest magnitude of a command limit or an envelope bound.
inline constexpr double kMaxMagnitude = 1e6;
// Largest stage cost x'Qx + W(u) over the fault envelope and the command
// limits: far inside float32 (the firmware's critic and cost), so no sum of
// a run overflows.
inline constexpr double kMaxStageCost = 1e30;

// collect_file: a log-kind file whose [collect] table replaces the
// config's (empty: none).
Config load_config(const std::string& path, const ConfigUse& use = {}, const std::string& collect_file = "");

// Throws "<verb> needs the config's simulator ([plant] model); <path> names none".
void require_simulator(const Config& c, const std::string& verb);

// The log rows training holds out beyond train.samples.
inline int train_holdout_rows(int train_samples) { return train_samples / 5 > 50 ? train_samples / 5 : 50; }

// A config name is a plain file name: letters, digits, '-', '_', '.', not
// starting with a dot, at most 63 bytes (it names the output folder, the
// header file and the blob's provenance).
bool plain_name(const std::string& name);

// Refuses a state x (named what, say "--x0") outside the fault envelope
// (envelope.fault_min/max), naming the state and its bounds.
void check_in_envelope(const Config& c, const Eigen::VectorXd& x, const std::string& what);

Eigen::VectorXd parse_vector(const std::string& text, int expected, const std::string& what);

}  // namespace adp::cli
