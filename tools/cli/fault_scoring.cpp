#include "fault_scoring.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "adp/format.hpp"

namespace adp::cli::faults {

using nlohmann::json;

namespace {

// Three significant digits: the reasons compare magnitudes.
std::string num(double x) { return number_text(x, 3); }

// Largest max-norm distance of the run's true state from the reference's on
// ticks [from, to] (infinite once it is not finite); 0 without a reference.
double deviation(const RunResult& run, const RunResult& reference, int from, int to, int steps) {
  double d_max = 0.0;
  if (reference.x.empty()) return d_max;
  for (int t = from; t <= to && t < steps; ++t) {
    const auto i = static_cast<std::size_t>(t);
    const double d = (run.x[i] - reference.x[i]).cwiseAbs().maxCoeff();
    d_max = std::isfinite(d) ? std::max(d_max, d) : std::numeric_limits<double>::infinity();
  }
  return d_max;
}

std::vector<double> to_vector(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

}  // namespace

Detection detect(const TypeInfo& type, const Campaign& k, int onset, int target, const RunResult& run,
                 const RunResult& reference) {
  Detection d;
  // Detection: the first tick at or after onset, inside the window, on which
  // a matching monitor fired.
  const int last = std::min(k.steps - 1, onset + k.window);
  for (int t = onset; t <= last && d.latency < 0; ++t)
    if ((run.raised[static_cast<std::size_t>(t)] & type.match) != 0u) d.latency = t - onset;
  // Effect on the closed loop before detection (or over the window), and
  // the same up to the target latency: a fault that moved the loop by then
  // must have been detected by then.
  const int effect_end = d.latency >= 0 ? onset + d.latency : last;
  d.effect = deviation(run, reference, onset, effect_end, k.steps);
  d.effect_target = deviation(run, reference, onset, std::min(onset + target, effect_end), k.steps);
  for (int t = onset; t <= last; ++t) {
    const auto i = static_cast<std::size_t>(t);
    d.residual_max = std::max(d.residual_max, run.residual_ratio[i]);
    d.bias_max = std::max(d.bias_max, run.bias_ratio[i]);
    d.step_max = std::max(d.step_max, run.step_ratio[i]);
  }
  d.must_detect = is_blob(type.kind) || type.kind == Kind::ClockOverrun || type.kind == Kind::SensorNaN ||
                  type.kind == Kind::SensorInf;
  d.changes = d.must_detect || d.effect > k.loop_tolerance;
  // Blob faults: the controller must refuse and stay neutral.
  if (is_blob(type.kind) && !run.refused) d.latency = -1;
  return d;
}

Scoreboard::Scoreboard(const Campaign& k, int stuck_window, int residual_persist)
    : k_(k), stuck_window_(stuck_window), residual_persist_(residual_persist) {
  for (const auto& t : kTypes) stats_[t.name];
}

int Scoreboard::target_latency(const TypeInfo& type) const {
  return type.target_latency >= 0 ? type.target_latency : stuck_window_;
}

void Scoreboard::tally(const RunResult& run) {
  ++runs_;
  ticks_ += run.ticks;
  oob_ += run.out_of_bounds;
  nonfinite_ += run.nonfinite;
}

void Scoreboard::fault_free(const RunResult& run) {
  tally(run);
  fault_free_left_envelope_ += run.left_envelope ? 1 : 0;
  for (std::size_t t = 0; t < run.raised.size(); ++t) fp_ticks_ += (run.raised[t] != 0u || run.fault[t] != 0u);
}

void Scoreboard::crashed(const std::string& what) {
  ++crashes_;
  crash_list_.push_back(what);
}

void Scoreboard::injected(const TypeInfo& type) {
  ++injected_;
  ++stats_[type.name].injected;
}

void Scoreboard::faulty(const TypeInfo& type, const FaultSpec& spec, const Eigen::VectorXd& x0, int onset,
                        const RunResult& run, const RunResult& reference, const AdaptedCheck* adapted) {
  tally(run);
  TypeStats& ts = stats_[type.name];
  if (run.left_envelope) {
    ++ts.left_envelope;
    ++left_envelope_;
  }
  const int target = target_latency(type);
  const Detection d = detect(type, k_, onset, target, run, reference);
  if (d.changes) ++ts.loop_changing;
  const bool in_time = d.latency >= 0 && d.latency <= target;
  // An adaptive controller that adapted to an actuator change it did not
  // detect has done what it should.
  const bool was_adapted = d.latency < 0 && adapted != nullptr && adapted->adapted();
  // A change the loop did not feel in its run, caught once the loop
  // restarted on it.
  const bool at_restart = d.latency < 0 && !was_adapted && adapted != nullptr && !d.changes &&
                          adapted->restart_latency >= 0 && adapted->restart_trusted;
  if (adapted != nullptr) {
    if (d.latency < 0) {
      json entry{{"x0", to_vector(x0)},
                 {"onset", onset},
                 {"magnitude", spec.magnitude},
                 {"estimates_moved", adapted->moved},
                 {"estimates_moved_fault_free", adapted->moved_reference},
                 {"explainable", adapted->explainable},
                 {"gap_after", adapted->gap},
                 {"restart_latency_ticks",
                  adapted->restart_latency < 0 ? json(nullptr) : json(adapted->restart_latency)},
                 {"adapted", was_adapted},
                 {"detected_at_restart", at_restart}};
      ts.adapted_runs.push_back(entry);
      if (was_adapted) {
        ++ts.adapted;
        ++adapted_;
      } else if (at_restart) {
        ++ts.at_restart;
        ++at_restart_;
        ts.max_restart_latency = std::max(ts.max_restart_latency, adapted->restart_latency);
      } else {
        ++ts.silent;
        ++silent_;
      }
    }
  }
  if ((d.must_detect || d.effect_target > k_.loop_tolerance) && !in_time && !was_adapted) {
    ++ts.violations;
    ++violations_;
  }
  if (d.latency >= 0) {
    ++detected_;
    ++ts.detected;
    if (d.changes) ++ts.loop_changing_detected;
    if (d.latency <= target) ++ts.within_target;
    else
      ts.late.push_back({{"x0", to_vector(x0)},
                         {"onset", onset},
                         {"latency_ticks", d.latency},
                         {"deviation_at_target_latency", d.effect_target},
                         {"reason", d.effect_target > k_.loop_tolerance
                                        ? std::string("late: the closed loop had already moved")
                                        : "small at onset: the true state stayed within " + num(k_.loop_tolerance) +
                                              " of the fault-free run for " + std::to_string(target) + " ticks (max " +
                                              num(d.effect_target) + ")"}});
    ts.max_latency = std::max(ts.max_latency, d.latency);
    max_latency_ = std::max(max_latency_, d.latency);
  } else {
    std::string why;
    if (is_blob(type.kind)) why = "the controller accepted the damaged blob";
    else if (!d.changes)
      why = "no effect on the closed loop: the true state stays within " + num(k_.loop_tolerance) +
            " of the fault-free run (max " + num(d.effect) + ")";
    else if (run.left_envelope) {
      // Driven out of the envelope (or to readings no longer finite) faster
      // than a model monitor fires: what held, and when.
      constexpr std::uint32_t kState = bit(FaultCode::OutOfEnvelope) | bit(FaultCode::NonFiniteState);
      int held = -1;
      for (std::size_t t = static_cast<std::size_t>(onset); t < run.raised.size() && held < 0; ++t)
        if ((run.raised[t] & kState) != 0u) held = static_cast<int>(t) - onset;
      why = "the true state left the fault envelope before a monitor of this fault fired" +
            (held >= 0 ? "; the envelope or finiteness monitor raised a fault " + std::to_string(held) +
                             " ticks after onset and held the safe state"
                       : std::string()) +
            "; closed-loop deviation " + num(d.effect);
    } else
      why = "below the monitors' thresholds: largest one-tick step " + num(d.step_max) +
            " x spike limit, largest residual " + num(d.residual_max) + " x residual limit (needs " +
            std::to_string(residual_persist_) + " ticks in a row), largest filtered residual " + num(d.bias_max) +
            " x its limit; closed-loop deviation " + num(d.effect);
    if (was_adapted) return;
    if (at_restart)
      why += "; detected " + std::to_string(adapted->restart_latency) + " ticks into the restart at x0 on it";
    ts.undetected.push_back({{"x0", to_vector(x0)},
                             {"onset", onset},
                             {"channel", spec.channel},
                             {"magnitude", spec.magnitude},
                             {"changes_closed_loop", d.changes},
                             {"reason", why}});
  }
}

json Scoreboard::summary() const {
  json per = json::object();
  for (const auto& t : kTypes) {
    const TypeStats& s = stats_.at(t.name);
    if (s.injected == 0) continue;
    per[t.name] = {{"injected", s.injected},
                   {"detected", s.detected},
                   {"changes_closed_loop", s.loop_changing},
                   {"changes_closed_loop_detected", s.loop_changing_detected},
                   {"max_detection_latency_ticks", s.max_latency < 0 ? json(nullptr) : json(s.max_latency)},
                   {"target_latency_ticks", target_latency(t)},
                   {"detected_within_target", s.within_target},
                   {"target_violations", s.violations},
                   {"runs_left_envelope", s.left_envelope},
                   {"magnitude", t.magnitude},
                   {"undetected", s.undetected},
                   {"late", s.late}};
    if (!s.adapted_runs.empty()) {
      per[t.name]["adapted"] = s.adapted;
      per[t.name]["detected_at_restart"] = s.at_restart;
      per[t.name]["max_restart_latency_ticks"] =
          s.max_restart_latency < 0 ? json(nullptr) : json(s.max_restart_latency);
      per[t.name]["silent"] = s.silent;
      per[t.name]["undetected_runs_adaptation"] = s.adapted_runs;
    }
  }
  return {{"runs", runs_},
          {"faults_injected", injected_},
          {"faults_detected", detected_},
          {"max_detection_latency_ticks", max_latency_},
          {"false_positive_ticks", fp_ticks_},
          {"command_out_of_bounds", oob_},
          {"nonfinite_commands", nonfinite_},
          {"crashes", crashes_},
          {"crash_messages", crash_list_},
          {"target_violations", violations_},
          {"faulty_runs_left_envelope", left_envelope_},
          {"fault_free_runs_left_envelope", fault_free_left_envelope_},
          {"ticks", ticks_},
          {"faults_adapted", adapted_},
          {"faults_detected_at_restart", at_restart_},
          {"faults_silent", silent_},
          {"per_fault", per}};
}

}  // namespace adp::cli::faults
