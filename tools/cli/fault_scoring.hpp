// The scoring of `adp faults`: from what each run recorded, which faults
// the monitors detected, how fast, what each did to the closed loop before
// it was detected, and, for each one missed or late, why.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "adp/blob_layout.hpp"
#include "adp/sim/plant.hpp"
#include "adp/sim/sil.hpp"
#include "adp/telemetry.hpp"
#include "fault_schedule.hpp"
#include "fault_types.hpp"

namespace adp::cli::faults {

// What one run recorded, per tick k.
struct RunResult {
  std::vector<sim::Vec> x;             // true state x_k
  std::vector<std::uint32_t> raised;   // monitors raised
  std::vector<std::uint32_t> fault;    // latched fault
  std::vector<double> residual_ratio;  // max_i |residual_i| / limit_i
  std::vector<double> bias_ratio;      // max_i |filtered residual_i| / bias limit_i
  std::vector<double> step_ratio;      // max_i |x_k - x_{k-1}| (as read) / spike limit
  // An adaptive controller's estimates: sum over inputs and sides of
  // |k - 1| + |d| / (b_r - b_l), their distance from the blob's dead-zone
  // (empty for the default controller).
  std::vector<double> moved;
  bool left_envelope = false;                  // the true state left the fault envelope (or was not finite)
  long long out_of_bounds = 0, nonfinite = 0;  // commands
  bool refused = false;                        // the controller refused the blob
  std::string refused_reason;
  int ticks = 0;
};

// The blob's limits the runs are measured against.
struct Limits {
  std::vector<double> command_min, command_max, residual, spike, bias;
  std::vector<double> band_width;              // per input, b_r - b_l of the blob's table
  Eigen::VectorXd envelope_min, envelope_max;  // the config's fault envelope, for the true state (empty: unchecked)
};

// How far an adaptive controller's estimates are from the blob's dead-zone:
// the sum over inputs and sides of |k - 1| + |d| / (b_r - b_l).
template <int M>
double moved(const AdaptationRecord<M>& a, const Limits& lim) {
  double sum = 0.0;
  for (int j = 0; j < M; ++j)
    for (int s = 0; s < 2; ++s)
      sum += std::abs(a.gain[j][s] - 1.0) + std::abs(a.shift[j][s]) / lim.band_width[static_cast<std::size_t>(j)];
  return sum;
}

// What the scoring reads from one SIL run (run with true_cost off and
// boot_must_succeed off): the true states, the monitors' view per tick and
// the commands against their limits (a disarmed controller's only
// acceptable command is 0).
template <int N, int M>
RunResult record(sim::SilResult<N, M>&& sil, const Limits& lim) {
  const std::size_t steps = sil.trajectory.rows.size();
  if (sil.telemetry.size() != steps)
    throw std::runtime_error("the run kept " + std::to_string(sil.telemetry.size()) + " telemetry records of " +
                             std::to_string(steps) + " ticks");
  RunResult r;
  r.refused = sil.status != blob::Status::Ok;
  r.refused_reason = blob::status_name(sil.status);
  for (auto* v : {&r.raised, &r.fault}) v->reserve(steps);
  for (auto* v : {&r.residual_ratio, &r.bias_ratio, &r.step_ratio}) v->reserve(steps);
  r.x.reserve(steps);
  float prev_read[N] = {};
  for (std::size_t k = 0; k < steps; ++k) {
    sim::TrajectoryRow& row = sil.trajectory.rows[k];
    const Telemetry<N, M>& t = sil.telemetry[k];
    if (lim.envelope_min.size() > 0)
      r.left_envelope = r.left_envelope || !inside_envelope(row.x, lim.envelope_min, lim.envelope_max);
    r.x.push_back(std::move(row.x));
    r.raised.push_back(t.raised);
    r.fault.push_back(t.fault);
    double rr = 0.0, sr = 0.0, br = 0.0;
    for (int i = 0; i < N; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      rr = std::max(rr, std::abs(static_cast<double>(t.residual[i])) / lim.residual[ii]);
      br = std::max(br, std::abs(static_cast<double>(t.residual_filtered[i])) / lim.bias[ii]);
      const double d = static_cast<double>(t.x[i]) - static_cast<double>(prev_read[i]);
      if (k > 0 && std::isfinite(d)) sr = std::max(sr, std::abs(d) / lim.spike[ii]);
      prev_read[i] = t.x[i];
    }
    r.residual_ratio.push_back(rr);
    r.bias_ratio.push_back(br);
    r.step_ratio.push_back(sr);
    if (!sil.adaptation.empty()) r.moved.push_back(moved(sil.adaptation[k], lim));
    for (int j = 0; j < M; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const double v = row.v(j);  // the float command, exactly
      if (!std::isfinite(v)) ++r.nonfinite;
      const bool within = r.refused ? v == 0.0 : (v >= lim.command_min[jj] && v <= lim.command_max[jj]);
      if (!within) ++r.out_of_bounds;
    }
    ++r.ticks;
  }
  if (lim.envelope_min.size() > 0 && sil.final_state.size() > 0)
    r.left_envelope = r.left_envelope || !inside_envelope(sil.final_state, lim.envelope_min, lim.envelope_max);
  return r;
}

// How one faulty run compares with its fault-free reference.
struct Detection {
  int latency = -1;            // ticks from onset to the first matching monitor in the window; -1: none
  double effect = 0.0;         // largest |x - x_ref| from onset to detection (or the window's end)
  double effect_target = 0.0;  // the same, up to the target latency
  double residual_max = 0.0, bias_max = 0.0, step_max = 0.0;  // the monitors' ratios over the window
  bool must_detect = false;  // unusable readings, a late tick, a bad blob: whatever their effect
  bool changes = false;      // changes the closed loop (or must be detected anyway)
};

Detection detect(const TypeInfo& type, const Campaign& k, int onset, int target, const RunResult& run,
                 const RunResult& reference);

// What an actuator change did to an adaptive controller that did not detect
// it in the window: adapted when the change lies inside the controller's
// ranges, the estimates moved beyond the fault-free run's (by more than
// kShows, over the run and the restart) and the loop, restarted at the
// config's x0 on the changed actuator after the run, costs within
// `tolerance` of that plant's optimum (adapted_cost_target: 0.5%, or the
// gap at x0 of the blob's fixed inverse plus 0.2%). A change beyond the ranges (a gain
// loss past the gain range, a band wider than the breakpoint range) and a
// stuck actuator, which is no dead-zone, can only be detected: in the
// window, or, for a change the loop at rest never felt in its run (no
// effect on the closed loop), in the restart's window.
struct AdaptedCheck {
  static constexpr double kShows = 0.01;
  bool explainable = false;      // a dead-zone change inside the ranges
  double moved = 0.0;            // largest distance of the estimates from the blob's dead-zone, onset to restart end
  double moved_reference = 0.0;  // the same over the whole fault-free run and its restart
  double gap = 0.0;              // the restarted loop's cost over the changed plant's optimum, less 1
  int restart_latency = -1;      // the restart's first tick with a matching monitor, in its window; -1: none
  double tolerance = 0.005;      // the largest gap that counts as adapted
  bool restart_trusted = true;   // the fault-free restart of the same initial state raised nothing
  bool shows() const { return moved > moved_reference + kShows; }
  bool adapted() const { return explainable && shows() && gap <= tolerance; }
};

// The campaign's tallies, overall and per fault type.
class Scoreboard {
 public:
  // stuck_window: the target latency of a stuck sensor; residual_persist:
  // how many ticks in a row the residual must exceed its limit (both from the blob).
  Scoreboard(const Campaign& k, int stuck_window, int residual_persist);

  int target_latency(const TypeInfo& type) const;
  // A fault-free run that counts: its ticks, commands and false positives.
  void fault_free(const RunResult& run);
  void crashed(const std::string& what);
  // A faulty run is counted as injected before it runs (a crash still counts).
  void injected(const TypeInfo& type);
  // adapted: an adaptive controller's outcome for an actuator change it did
  // not detect (nullptr: not checked).
  void faulty(const TypeInfo& type, const FaultSpec& spec, const Eigen::VectorXd& x0, int onset, const RunResult& run,
              const RunResult& reference, const AdaptedCheck* adapted = nullptr);

  // The contract's counts (runs, faults_injected, ...) and "per_fault".
  nlohmann::json summary() const;

 private:
  struct TypeStats {
    long long injected = 0, detected = 0, loop_changing = 0, loop_changing_detected = 0, within_target = 0;
    long long violations = 0;  // changed the closed loop within the target latency, not detected within it
    // Actuator changes, adaptive controller: adapted; detected only in the
    // restart (no effect on the closed loop in their run); neither.
    long long adapted = 0, at_restart = 0, silent = 0;
    long long left_envelope = 0;  // faulty runs whose true state left the fault envelope
    int max_restart_latency = -1;
    int max_latency = -1;
    nlohmann::json adapted_runs = nlohmann::json::array();
    nlohmann::json undetected = nlohmann::json::array();
    nlohmann::json late = nlohmann::json::array();
  };
  void tally(const RunResult& run);

  const Campaign& k_;
  int stuck_window_, residual_persist_;
  long long runs_ = 0, ticks_ = 0, injected_ = 0, detected_ = 0, fp_ticks_ = 0, oob_ = 0, nonfinite_ = 0;
  long long crashes_ = 0, violations_ = 0, adapted_ = 0, at_restart_ = 0, silent_ = 0;
  long long left_envelope_ = 0, fault_free_left_envelope_ = 0;
  int max_latency_ = 0;
  nlohmann::json crash_list_ = nlohmann::json::array();
  std::map<std::string, TypeStats> stats_;
};

}  // namespace adp::cli::faults
