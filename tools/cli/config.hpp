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

struct Config {
  std::string name;  // scenario name: the `name` key, else the file's stem
  std::string path;
  std::uint64_t seed = 1;

  // The simulated world (collect, sil, verify only; never identify/train).
  std::string plant;
  std::vector<sim::DeadZone> dead_zone;  // one per input channel

  int n = 0, m = 0;
  double gamma = 0.35;
  Eigen::MatrixXd Q, R;
  int n_star = 1000;

  Eigen::VectorXd command_min, command_max;
  Eigen::VectorXd train_min, train_max;  // training envelope
  Eigen::VectorXd fault_min, fault_max;  // firmware envelope (fault outside)

  int collect_samples = 4000;
  double collect_holdout = 0.2;
  // Identification uses at most this many transitions of a log, evenly
  // spaced (a long real log is subsampled, and the report says so).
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
};

// What a verb does with the config beyond identify and train, so that a
// value a later stage could not take is refused at load, with its key and
// line: `verify` needs gamma < 1 and a horizon it can afford, `controller`
// a shape adp has a compiled controller for, `run` enough collected samples
// for identify and train.
struct ConfigUse {
  bool verify = false;
  bool controller = false;
  bool run = false;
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

Config load_config(const std::string& path, const ConfigUse& use = {});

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
