// The stages of the data flow as functions; the verbs wrap them with files,
// and `adp run` chains them in memory.
//
//   collect -> identify -> train -> export -> sil -> verify
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "adp/hdp/hdp.hpp"
#include "adp/trainer/identify.hpp"
#include "artifacts.hpp"
#include "blob_io.hpp"
#include "config.hpp"
#include "coverage.hpp"
#include "datalog.hpp"

namespace adp::sim {
class Plant;
struct SilSetup;
}  // namespace adp::sim

namespace adp::cli {

using nlohmann::json;

// Transitions a data log needs: identification's own minimum.
constexpr int kMinLogTransitions = kMinLogRows;

// The data log of a config: read with the config's identify settings
// (max_bad_rows) and identification's minimum of rows.
DataLog read_log(const Config& c, const std::string& path);
// What identified.json records of its log: its fingerprint
// (log_fingerprint), file, layout, rows and runs.
json data_log_json(const DataLog& log);

// Refuses degenerate data with the reason (a constant state, a state that
// never changes, no change at all), subsamples a log longer than
// collect.max_transitions evenly, then identifies; the coverage and the
// largest one-tick change are the whole log's.
IdentifyResult identify_stage(const Config& c, const DataLog& log);
// Data that cannot identify a model or train on its states, with the reason:
// a constant state, a state that never changes, a constant command.
void refuse_degenerate(const DataLog& log);
json identify_report(const IdentifyResult& id);

// The figures' dead-zone data (dead_zone.json), per input: the true
// Phi(v) at `points` evenly spaced commands over the identified command
// range, with its breakpoints; the identified breakpoints, their brackets
// from the data, and the inverse table's nodes per side (command v, output
// u, and the true Phi(v) at the same command).
json dead_zone_curves(const Config& c, const IdentifyResult& id, int points = 801);

// HDP options from the config; the network input normalisation maps the
// training envelope onto [-1, 1].
hdp::Options hdp_options(const Config& c);
// Training and held-out states: the log's own states when its rows are
// independent draws (every transition its own run, as `collect` in states
// mode writes), else drawn uniformly over the cells the log covers
// (id.coverage) and a margin of train.coverage_margin cells around them,
// the states the data supports. Refuses a log that cannot train (too few
// rows, degenerate), then calls before_training (if any), then trains.
hdp::Result train_stage(const Config& c, const IdentifyResult& id, const DataLog& log,
                        const std::function<void()>& before_training = {});

// The monitors' limits per state, from the model's held-out one-step RMS
// error and the largest one-tick change in the log: residual = sigmas * rms
// + floor, spike = 2 * max change + floor, bias (the filtered residual) =
// window * bias_sigmas * rms + floor.
struct MonitorLimits {
  Eigen::VectorXd residual, spike, bias;
};
MonitorLimits monitor_limits(const Config& c, const Eigen::VectorXd& holdout_rms, const Eigen::VectorXd& max_increment);

// The blob's Adaptation section from the config's [adapt] and the
// identified breakpoints (each may move by adapt.breakpoint_range of itself).
std::vector<float> adaptation_section(const Config& c, const IdentifyResult& id);

// The blob's sections that come from the config alone (envelope, command
// limits, cost, monitor ticks, report-only faults, real-time settings).
blobio::Sections config_sections(const Config& c);
// Refuses a blob (decoded, file names it) whose config-only sections that the
// settings hash covers (all but the real-time ones) or adaptation settings
// differ from what c exports: its settings hash matches, so it was edited
// after export.
void check_config_sections(const blobio::Decoded& d, const std::string& file, const Config& c);

// The firmware parameter blob, and the C++ header that bakes it into flash.
std::vector<std::uint8_t> export_blob(const Config& c, const IdentifyResult& id, const hdp::Result& r);
std::string export_header(const Config& c, const std::vector<std::uint8_t>& blob);
std::string header_file_name(const Config& c);

// The dead-zone estimates of an adaptive controller over a run: per tick k,
// column k; rows 2j and 2j + 1 are input j's left and right side (the
// adapted breakpoints b + d, command units).
struct Estimates {
  Eigen::MatrixXd gain, breakpoint;
};

struct SilRun {
  int n = 0, m = 0;
  Eigen::MatrixXd states;    // n x (steps + 1): x_0 .. x_steps
  Eigen::MatrixXd commands;  // m x steps: v_k
  Eigen::MatrixXd outputs;   // m x steps: u_k after the true dead-zone
  Eigen::VectorXd utility;   // per tick, x'Qx + W_true(u)
  // Per tick k, sum_{t >= k} gamma^(t-k) utility_t over the recorded ticks
  // (the last ticks lack the unrecorded tail).
  Eigen::VectorXd cost_to_go;
  double discounted_cost = 0;
  std::vector<double> critic_value;             // the blob's critic V(x_k), float
  std::vector<unsigned> fault;                  // active fault per tick
  std::vector<unsigned> held;                   // per tick, 1 while a fault held the safe state
  bool adaptive = false;                        // the blob's Adaptation flag: the adaptive controller ran
  Estimates estimates;                          // adaptive: the recorded run's estimates
  Estimates warmup_estimates;                   // adaptive, with WarmUp::keep: the warm-up's
  long long warmup_held_ticks = 0;              // warm-up ticks holding the safe state
  std::vector<long long> warmup_held_by_fault;  // the same by FaultCode
};

// adp sil --warmup: ticks on the same plant before the recorded run, the
// plant restarted from a seeded random state of the config's training box
// every `restart` ticks (sim/include/adp/sim/sil.hpp). ramp_from: a
// dead-zone that drifts from these to the config's over the first
// `ramp` warm-up ticks.
struct WarmUp {
  int ticks = 0;
  int restart = 200;
  std::uint64_t seed = 1;
  bool keep = false;  // keep the warm-up's estimates (SilRun::warmup_estimates)
  std::vector<sim::DeadZone> ramp_from;
  int ramp = 0;
};

// The SIL setup of config c for the blob on the plant (both must outlive it).
sim::SilSetup sil_setup(const Config& c, const sim::Plant& plant, const std::vector<std::uint8_t>& blob,
                        const Eigen::VectorXd& x0, int steps, const WarmUp& warmup = {});
// Runs the firmware controller on the blob in lockstep with the true plant:
// the adaptive controller when the blob's Adaptation flag is set (an actuator
// output sensor when the config's adapt.output_sensor), after the warm-up.
SilRun sil_stage(const Config& c, const std::vector<std::uint8_t>& blob, const Eigen::VectorXd& x0, int steps,
                 const WarmUp& warmup = {});
// The trajectory CSV (its first line the provenance, then the contract's
// k,x1..xn,v..,u.. and then the columns utility, critic_value and cost_to_go).
std::string sil_csv(const Config& c, const SilRun& run);
// Refuses a run whose state or cost left the range of double (the plant
// diverged), naming the tick; then the summary JSON.
json sil_summary(const Config& c, const SilRun& run);
// Tick counts by FaultCode index (SilRun::warmup_held_by_fault) as
// {fault name: ticks}, the faults with none left out.
json ticks_by_fault(const std::vector<long long>& by);

// How closely the fixed-point backend (adp::FixedNetworks) represents the
// blob's action and model networks: "status" (the backend's load status)
// and, when it loads, the largest |fixed - float| over the corners and
// `probes` uniform points of each network's input box in the tick
// (fixed_point_errors): the action in its tanh units ("action_max_error")
// and in actuator-output units, the model in its normalised units
// ("model_max_error") and its predicted step as a share of the residual
// monitor's limit ("model_max_error_share_of_residual_limit"); and the SIL
// from the config's x0 with the fixed backend against float_run (the same
// SIL with the float backend, sil_stage): discounted costs, their relative
// difference and the largest command difference.
// Without float_run (a config without a simulator) the SIL part is left out.
json fixed_point_report(const Config& c, const std::vector<std::uint8_t>& blob, const SilRun* float_run, int probes);

// Ground truth at the given initial states, plus eta over them when grid.
// Each point says whether it lies in the region the log covers (coverage;
// every point when null or unknown), whether the policy's run stayed
// bounded (finite, inside the fault envelope) and whether it cost more than
// zero control; a grid's eta and mean gap are given over all points and
// over the covered and the uncovered ones apart.
// With a warm-up, the policy's cost from each point is taken after it.
json verify_stage(const Config& c, const std::vector<std::uint8_t>& blob, const std::vector<Eigen::VectorXd>& x0s,
                  bool grid, const Coverage* coverage = nullptr, const WarmUp& warmup = {});
std::vector<Eigen::VectorXd> grid_states(const Config& c, int g);
// verify_stage at x0 and, for grid > 0, over a grid x grid set too (with eta).
json verify_at(const Config& c, const std::vector<std::uint8_t>& blob, const Eigen::VectorXd& x0, int grid,
               const Coverage* coverage = nullptr);
// A cost for printing: "diverges" where it is null (not finite).
std::string cost_text(const json& cost);

// `adp run`: every stage, files under out_dir (checked, locked and written
// whole, see RunFolder); prints a summary table. With log_path the data log is read from there instead of collected;
// sil, verify and the fixed-point SIL need the config's simulator and are left out (and said so) without one.
// collect_file: the log-kind file the config was loaded with (an input).
void run_all(const Config& c, const std::string& out_dir, const std::string& log_path = "",
             const std::string& collect_file = "");
// coverage.json of adp run (plot.py's coverage figure): the coverage grid,
// the envelopes, the log's states (at most 4000, evenly through the log)
// and the verify grid's points with their covered flags.
json coverage_figure_json(const Config& c, const IdentifyResult& id, const DataLog& log, const json& verify);
// The identification against the simulator's true dead-zones: breakpoint
// errors and whether the intervals hold the truth, the inverse table's
// largest error for |u| >= 0.1 and below (its first node is the breakpoint).
json identification_vs_truth(const Config& c, const IdentifyResult& id);
// adp run's report.json (identification, HDP history, SIL, fixed point,
// verify at x0 and the grid's eta); the caller adds "timings".
json run_report(const Config& c, const IdentifyResult& id, const hdp::Result& trained, const json& sil,
                const json& fixed_point, const json& verify);
// The summary table adp run prints, from its report.
void print_run_summary(const Config& c, const json& report, const std::string& out_dir, double figure_seconds);

}  // namespace adp::cli
