// The controller: init(blob) once, then tick() at the control rate.
//
// A tick reads the state through the HAL, checks it, runs the action network
// (output scaled to the actuator-output range), maps the desired output
// through the dead-zone inverse table, clamps to the command limits, writes
// the command and records telemetry. Every tick runs the same instructions
// whatever the state: a fault only changes which value the final selects
// pick, and the selected command is then the neutral one. A fault the blob
// marks report-only (FaultReportOnly: a model residual or a late tick, for a
// plant that is unstable without control) is latched and reported the same
// way but keeps the policy's command.
//
// Monitors, each raising one FaultCode bit per tick (fault.hpp ranks them):
//   NonFiniteState  a NaN or Inf in the reading
//   OutOfEnvelope   a reading outside [envelope_min, envelope_max]
//   SensorSpike     |x_k - x_{k-1}| > spike_limit in any state
//   StuckSensor     one state's reading bit-identical to the previous one
//                   for stuck-window repeats counted while the model predicts
//                   that state to move by more than half its residual limit
//                   (a plant at rest, or moving less, pauses the count)
//   ModelResidual   |x_k - x^_k| > residual_limit in some state on consecutive
//                   ticks whose ratios max_i |x_k - x^_k|_i / limit_i add up to
//                   residual-persistence P (P ticks just over the limit, or
//                   one tick P times over it), where x^_k is the
//                   model network's prediction from (x_{k-1}, u^_{k-1}):
//                   z = ([x; u] - in_offset) .* in_scale,
//                   x^ = x + out_offset + out_scale .* model(z), and u^ the
//                   previous tick's predicted actuator output (0 when neutral)
//                   Also raised when the residual filtered over the bias
//                   window W, b_k = (1 - 1/W) b_{k-1} + r_k, leaves
//                   [-bias_limit, bias_limit] in some state: a small
//                   persistent mismatch (a weak actuator, a drifting plant)
//                   adds up there, while sensor noise, which enters the
//                   one-step residual of consecutive ticks with opposite
//                   signs, does not
//   DeadlineMiss    the previous tick took longer than tick_budget counts
// Spike and residual compare two valid (finite, inside) readings in a row;
// the previous state kept is the sanitised one, so a bad reading never
// poisons the next tick's checks. The model runs every tick.
//
// Hal is any type with these noexcept members (static polymorphism, see
// hal/include/adp/hal/interfaces.hpp):
//   std::uint32_t now();                      clock counts, wrapping
//   void read_state(float* x);                n floats
//   void write_command(const float* v);       m floats
//   void record(const Telemetry<n, m>& t);    telemetry sink
// and, used by an adaptive controller where present:
//   void read_actuator_output(float* u);      m floats, the last command's output
//
// Adapt chooses at compile time whether the dead-zone inverse adapts online
// (adaptation.hpp): NoAdaptation (the default) is the controller above;
// DeadZoneAdaptation corrects each side of the band per input from what the
// actuator produced, tests the residual left after that correction has
// explained what it can (AdaptationLimit when an estimate keeps pushing
// against its range), records AdaptiveTelemetry and reads the blob's
// Adaptation section at init.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "adp/adaptation.hpp"
#include "adp/blob_reader.hpp"
#include "adp/branchless.hpp"
#include "adp/fault.hpp"
#include "adp/hal/interfaces.hpp"
#include "adp/params.hpp"
#include "adp/telemetry.hpp"

namespace adp {

// The network backend: how the tick evaluates the action and model networks.
// FloatNetworks (the default) calls the blob's float networks in params_;
// FixedNetworks (fixed_networks.hpp) runs quantised integer copies made at
// init. A backend's For<S> has load(params) (a blob::Status, Ok to arm),
// action(params, x, y) and model(params, z, dx), and for an adaptive
// controller model(params, z, dx, dxdu): the same prediction and its
// derivative with respect to the last m inputs (the actuator outputs),
// dxdu[i * m + j] in the network's units, from the same forward pass.
struct FloatNetworks {
  template <class S, bool Gain = false>
  struct For {
    static constexpr blob::Status load(const Params<S>&) noexcept { return blob::Status::Ok; }
    static void action(const Params<S>& p, const float* x, float* y) noexcept { p.action.forward(x, y); }
    static void model(const Params<S>& p, const float* z, float* y) noexcept { p.model.forward(z, y); }
    static void model(const Params<S>& p, const float* z, float* y, float* dydu) noexcept {
      float h[S::model_hidden];
      p.model.forward(z, h, y);
      input_gain<S::n, S::m>(p.model, h, dydu);
    }
  };
};

template <class S, class Hal, class Nets = FloatNetworks, class Adapt = NoAdaptation>
class Controller {
 public:
  static constexpr int n = S::n;
  static constexpr int m = S::m;
  static constexpr bool adaptive = Adapt::active;
  // The HAL measures the actuator output: the estimator learns from it.
  static constexpr bool measured_output = hal::has_actuator_output<Hal>::value;
  using Estimator = typename Adapt::template For<S, measured_output>;
  // The network backend's state; an adaptive controller asks it for the
  // model's input gain too.
  using Networks = typename Nets::template For<S, adaptive>;
  using Record = std::conditional_t<adaptive, AdaptiveTelemetry<n, m>, Telemetry<n, m>>;
  static_assert(hal::is_control_backend<Hal, Record>,
                "Hal must provide noexcept now(), read_state(float*), write_command(const float*) and "
                "record(const Telemetry<n, m>&)");

  explicit Controller(Hal& hal) noexcept : hal_(hal), params_{} { disarm(blob::Status::NotLoaded); }

  // Validates and loads the blob (and, for a fixed-point backend, quantises
  // its networks). On any failure the controller stays disarmed with the
  // BadParams fault latched and commands neutral (0).
  blob::Status init(const std::uint8_t* data, std::size_t size) noexcept {
    params_ = Params<S>{};
    blob::Status s = blob::load(data, size, params_);
    if (s == blob::Status::Ok) s = nets_.load(params_);
    // The estimates restart from the blob's dead-zone.
    if constexpr (adaptive)
      if (s == blob::Status::Ok) s = adapt_.load(data, size, params_);
    if (s != blob::Status::Ok) {
      params_ = Params<S>{};
      nets_ = Networks{};
      disarm(s);
      return s;
    }
    status_ = s;
    armed_ = true;
    for (int j = 0; j < m; ++j) neutral_[j] = params_.command_neutral[j];
    bias_decay_ = 1.0f - 1.0f / params_.monitor_ticks[kBiasWindow];
    report_only_ = static_cast<std::uint32_t>(params_.fault_report_only);
    faults_ = FaultManager{};
    reported_ = FaultManager{};
    reset_monitors();
    return s;
  }

  // Boolean logic below uses & and | rather than && and ||: short-circuit
  // operators compile to branches, and the tick must run the same
  // instructions whatever the readings are (tests/target/timing.cpp).
  void tick() noexcept {
    const std::uint32_t t0 = hal_.now();
    // An adaptive record: the base fields value-initialised as in the
    // default build, the estimates written in full by the estimator (which
    // spares the tick a memset call).
    Record rec;
    static_cast<Telemetry<n, m>&>(rec) = Telemetry<n, m>{};
    hal_.read_state(rec.x);

    // Monitors on the reading itself.
    bool finite = true, inside = true;
    // Sanitised state for the networks, the cost and the stored previous
    // state: non-finite readings replaced by 0, finite ones clamped to the
    // envelope (a reading outside it faults anyway), so no absurd reading
    // overflows x'Qx, leaves the running cost infinite for good, or poisons
    // the next tick's spike and residual checks.
    float xs[n];
    // Stuck: per state, the reading bit-identical to the previous one.
    bool same[n];
    for (int i = 0; i < n; ++i) {
      const float xi = rec.x[i];
      const bool fi = detail::is_finite(xi);
      const bool lo = xi >= params_.envelope_min[i], hi = xi <= params_.envelope_max[i];
      finite = finite & fi;
      inside = inside & lo & hi;
      const float xc = detail::clamp_nan_low(xi, params_.envelope_min[i], params_.envelope_max[i]);
      xs[i] = detail::select(fi, xc, 0.0f);
      std::uint32_t bits;
      std::memcpy(&bits, &rec.x[i], sizeof bits);
      same[i] = bits == prev_bits_[i];
      prev_bits_[i] = bits;
    }
    const bool valid = finite & inside;
    // Checks against the previous tick need two valid readings in a row.
    const bool compare = have_prev_ & prev_valid_ & valid;

    // Spike: a one-tick change larger than any the plant can make.
    bool spike = false;
    for (int i = 0; i < n; ++i) {
      const float d = xs[i] - prev_x_[i];
      const float ad = __builtin_fabsf(d);
      spike = spike | (ad > params_.spike_limit[i]);
    }
    spike = spike & compare;

    // Residual: measured state minus the model's one-step prediction from
    // the previous (sanitised) state and the previous predicted output. The
    // model runs every tick; only the selects depend on the outcome.
    float z[n + m];
    for (int i = 0; i < n; ++i) z[i] = (prev_x_[i] - params_.model_in_offset[i]) * params_.model_in_scale[i];
    for (int j = 0; j < m; ++j)
      z[n + j] = (prev_u_[j] - params_.model_in_offset[n + j]) * params_.model_in_scale[n + j];
    float dx[n];
    float ratio = 0.0f;  // largest |r_i| / limit_i
    bool biased = false;
    bool moving[n];
    if constexpr (adaptive) {
      // The residual, then what the adapted dead-zone explains of it along
      // the model's input direction J = d x'/d u taken out (adaptation.hpp).
      float dxdu[n * m], gain[n * m], r[n], u_read[m];
      nets_.model(params_, z, dx, dxdu);
      for (int i = 0; i < n; ++i) {
        const float step = params_.model_out_offset[i] + params_.model_out_scale[i] * dx[i];
        r[i] = residual(xs[i], prev_x_[i] + step, compare);
        moving[i] = __builtin_fabsf(step) > 0.5f * params_.residual_limit[i];
        for (int j = 0; j < m; ++j)
          gain[i * m + j] = params_.model_out_scale[i] * dxdu[i * m + j] * params_.model_in_scale[n + j];
      }
      if constexpr (measured_output) hal_.read_actuator_output(u_read);
      // Without an output sensor u_read is never read (nor written).
      adapt_.explain(gain, r, prev_u_, measured_output ? u_read : nullptr, compare);
      for (int i = 0; i < n; ++i) monitor_residual(i, r[i], rec, ratio, biased);
    } else {
      nets_.model(params_, z, dx);
      for (int i = 0; i < n; ++i) {
        const float step = params_.model_out_offset[i] + params_.model_out_scale[i] * dx[i];
        const float pred = prev_x_[i] + step;
        float r = xs[i] - pred;
        r = detail::select(compare, r, 0.0f);
        r = detail::select(detail::is_finite(r), r, 0.0f);
        // monitor_residual(i, r, ...) written out: called here it costs the
        // Cortex-M4 full tick 2 instructions of scheduling (1310 -> 1308),
        // and the default build's counts are held as they are.
        rec.residual[i] = r;
        const float ar = __builtin_fabsf(r) / params_.residual_limit[i];
        ratio = detail::select(ar > ratio, ar, ratio);
        bias_[i] = bias_decay_ * bias_[i] + r;
        rec.residual_filtered[i] = bias_[i];
        biased = biased | (__builtin_fabsf(bias_[i]) > params_.bias_limit[i]);
        moving[i] = __builtin_fabsf(step) > 0.5f * params_.residual_limit[i];
      }
    }

    // Stuck: repeats are counted only while the model expects the state to
    // move (the previous valid reading and output predict a step over half
    // the residual limit); a plant at rest pauses the count, so a settled
    // loop read by a noiseless or quantised sensor is not a fault. Any
    // change of reading resets it.
    const auto window = static_cast<std::uint32_t>(params_.monitor_ticks[kStuckWindow]);
    bool stuck = false;
    for (int i = 0; i < n; ++i) {
      const bool repeat = same[i] & have_prev_;
      const bool counts = moving[i] & compare;
      stuck_count_[i] = (stuck_count_[i] + static_cast<std::uint32_t>(counts)) * static_cast<std::uint32_t>(repeat);
      stuck = stuck | (stuck_count_[i] >= window);
    }
    // Over the limit, the excess ratios add up until the run ends: P ticks
    // just over the limit raise it, as does one tick P times over.
    const bool over = ratio > 1.0f;
    residual_score_ = detail::select(over, residual_score_ + ratio, 0.0f);
    const bool residual = (residual_score_ >= params_.monitor_ticks[kResidualPersist]) | biased;

    const bool late = last_duration_ > static_cast<std::uint32_t>(params_.monitor_ticks[kTickBudget]);
    std::uint32_t raised = 0;
    raised |= static_cast<std::uint32_t>(!armed_) * fault_bit(FaultCode::BadParams);
    raised |= static_cast<std::uint32_t>(!finite) * fault_bit(FaultCode::NonFiniteState);
    raised |= static_cast<std::uint32_t>(!inside) * fault_bit(FaultCode::OutOfEnvelope);
    raised |= static_cast<std::uint32_t>(spike) * fault_bit(FaultCode::SensorSpike);
    raised |= static_cast<std::uint32_t>(stuck) * fault_bit(FaultCode::StuckSensor);
    raised |= static_cast<std::uint32_t>(residual) * fault_bit(FaultCode::ModelResidual);
    raised |= static_cast<std::uint32_t>(late) * fault_bit(FaultCode::DeadlineMiss);
    if constexpr (adaptive) raised |= adapt_.raised();

    // Policy: action network on the normalised state.
    float xn[n];
    for (int i = 0; i < n; ++i) xn[i] = (xs[i] - params_.state_offset[i]) * params_.state_scale[i];
    float y[m];
    nets_.action(params_, xn, y);

    // Two latches: faults that hold the safe state, and the report-only ones
    // the blob names. Each clears on its own quiet ticks, so a report-only
    // fault raised every tick neither keeps a held fault from clearing nor
    // hides one raised after it.
    const auto clear = static_cast<std::uint32_t>(params_.monitor_ticks[kFaultClear]);
    faults_.update(raised & ~report_only_, tick_, clear);
    reported_.update(raised & report_only_, tick_, clear);
    const bool ok = armed_ & !faults_.holding();
    // A held fault freezes the estimates; a report-only one does not.
    if constexpr (adaptive) adapt_.update(ok);

    float w_sum = 0.0f;
    for (int j = 0; j < m; ++j) {
      const float u = params_.action_out_offset[j] + params_.action_out_scale[j] * y[j];
      float v, uc, w;
      if constexpr (adaptive) {
        const auto c = adapt_.command(j, params_, u, ok);
        v = c.v;
        uc = c.u;
        w = c.w;
      } else {
        const auto lk = params_.table[j].lookup(u);
        v = detail::clamp_nan_low(lk.v, params_.command_min[j], params_.command_max[j]);
        // The table clamps u to its range: report the output actually aimed for.
        uc = detail::clamp_nan_low(u, params_.table[j].u_min, params_.table[j].u_max);
        w = lk.w;
      }
      // Last line of defence: whatever the networks produced, the command
      // written is finite and inside the limits.
      v = detail::select(detail::is_finite(v), v, neutral_[j]);
      uc = detail::select(detail::is_finite(uc), uc, 0.0f);
      rec.v[j] = detail::select(ok, v, neutral_[j]);
      rec.u_pred[j] = detail::select(ok, uc, 0.0f);
      w_sum += detail::select(ok, w, 0.0f);
      prev_u_[j] = rec.u_pred[j];
    }
    hal_.write_command(rec.v);

    for (int i = 0; i < n; ++i) prev_x_[i] = xs[i];
    prev_valid_ = valid;
    have_prev_ = true;

    // Running cost: x'Qx + W(u) of this tick, discounted from init.
    float xqx = 0.0f;
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < n; ++k) xqx += xs[i] * params_.q[i * n + k] * xs[k];
    rec.utility = xqx + w_sum;
    running_cost_ += discount_ * rec.utility;
    discount_ *= params_.gamma;

    rec.tick = tick_;
    rec.running_cost = running_cost_;
    rec.tick_duration = last_duration_;
    rec.raised = raised;
    // Reported: the held fault while the safe state is held (it explains the
    // command), else the report-only one.
    rec.fault = FaultManager::pick(faults_.holding(), faults_.active, reported_.active);
    rec.fault_since = FaultManager::pick(faults_.holding(), faults_.since, reported_.since);
    rec.armed = static_cast<std::uint8_t>(armed_);
    if constexpr (adaptive) adapt_.record(rec.adaptation);
    hal_.record(rec);
    ++tick_;
    last_duration_ = hal_.now() - t0;
  }

  // As if re-armed at the next reading, with the same parameters: monitor
  // history, fault latches and running cost start afresh (a jump of the
  // state is no spike), the dead-zone estimates are kept. For restarting a
  // plant at a new state (adp sil --warmup).
  void restart() noexcept {
    if (!armed_) return;
    faults_ = FaultManager{};
    reported_ = FaultManager{};
    reset_monitors();
    if constexpr (adaptive) adapt_.forget();
  }

  bool armed() const noexcept { return armed_; }
  blob::Status status() const noexcept { return status_; }
  // The latched fault that holds the safe state, else the report-only one.
  FaultCode fault() const noexcept {
    return static_cast<FaultCode>(FaultManager::pick(faults_.holding(), faults_.active, reported_.active));
  }
  const Params<S>& params() const noexcept { return params_; }
  // The network backend's state (FixedNetworks: the quantised networks).
  const Networks& networks() const noexcept { return nets_; }
  // The dead-zone estimator (adaptive controllers).
  const Estimator& adaptation() const noexcept { return adapt_; }

  // ---- The real-time application's interface (app/). Neither member goes
  // through init(), which starts afresh and clears every fault.
  //
  // adopt: switches to new parameters between two ticks (from the tick's
  // interrupt, before tick(), so no tick sees half of them). `next` must
  // have passed blob::load. What stays: every latched fault, held or
  // report-only (a fault raised before the switch is latched after it and
  // clears only as it would have), the tick count, and the monitor history
  // (previous reading and output, stuck counts, residual score, filtered
  // residual, last tick duration). What restarts: the running cost and its
  // discount, which from this tick are those of the new parameters; an
  // online estimate the controller keeps restarts here too. A controller
  // without parameters (disarmed) arms: BadParams, the parameters' own
  // fault, clears and the monitors start afresh as after init(). The
  // network backend loads from `next` first; if it refuses, nothing changes
  // and its status is returned.
  blob::Status adopt(const Params<S>& next) noexcept {
    Networks nets{};
    blob::Status s = nets.load(next);
    // An adaptive controller keeps its estimator's settings, which must fit
    // the new dead band, and restarts its estimates from the new table.
    if constexpr (adaptive)
      if (s == blob::Status::Ok) s = blob::check_adaptation(next, adapt_.settings());
    if (s != blob::Status::Ok) return s;
    if constexpr (adaptive) adapt_.reset();
    const bool was_armed = armed_;
    params_ = next;
    nets_ = nets;
    status_ = s;
    armed_ = true;
    for (int j = 0; j < m; ++j) neutral_[j] = params_.command_neutral[j];
    bias_decay_ = 1.0f - 1.0f / params_.monitor_ticks[kBiasWindow];
    report_only_ = static_cast<std::uint32_t>(params_.fault_report_only);
    if (!was_armed) {
      const std::uint32_t tick = tick_;
      faults_ = FaultManager{};
      reported_ = FaultManager{};
      reset_monitors();
      tick_ = tick;
    }
    running_cost_ = 0.0f;
    discount_ = 1.0f;
    return s;
  }

  // raise: latches faults detected outside the tick (a fault_bit() mask,
  // e.g. a deadline miss seen by the tick's interrupt) in the same two
  // latches as the tick's monitors, split by the blob's report-only mask;
  // no branch. The tick that follows counts as the first quiet one, so such
  // a fault clears one tick sooner than one the tick raises itself.
  void raise(std::uint32_t mask) noexcept {
    faults_.raise(mask & ~report_only_, tick_);
    reported_.raise(mask & report_only_, tick_);
  }

 private:
  // Measured state minus prediction, 0 unless it compares two valid readings.
  static float residual(float x, float pred, bool compare) noexcept {
    const float r = detail::select(compare, x - pred, 0.0f);
    return detail::select(detail::is_finite(r), r, 0.0f);
  }

  // State i's residual r into the one-tick ratio, the filtered residual and
  // the record (the adaptive tick; the default one has the same lines inline).
  void monitor_residual(int i, float r, Record& rec, float& ratio, bool& biased) noexcept {
    rec.residual[i] = r;
    const float ar = __builtin_fabsf(r) / params_.residual_limit[i];
    ratio = detail::larger(ar, ratio);
    bias_[i] = bias_decay_ * bias_[i] + r;
    rec.residual_filtered[i] = bias_[i];
    biased = biased | (__builtin_fabsf(bias_[i]) > params_.bias_limit[i]);
  }

  void disarm(blob::Status s) noexcept {
    status_ = s;
    armed_ = false;
    report_only_ = 0u;
    for (int j = 0; j < m; ++j) neutral_[j] = 0.0f;
    bias_decay_ = 0.0f;
    faults_ = FaultManager{};
    reported_ = FaultManager{};
    faults_.active = static_cast<std::uint32_t>(FaultCode::BadParams);
    reset_monitors();
  }

  // Fresh monitor history and running cost, as after a reset.
  void reset_monitors() noexcept {
    tick_ = 0;
    discount_ = 1.0f;
    running_cost_ = 0.0f;
    last_duration_ = 0;
    for (int i = 0; i < n; ++i) {
      prev_x_[i] = 0.0f;
      prev_bits_[i] = 0u;
      stuck_count_[i] = 0u;
      bias_[i] = 0.0f;
    }
    for (int j = 0; j < m; ++j) prev_u_[j] = 0.0f;
    have_prev_ = false;
    prev_valid_ = false;
    residual_score_ = 0.0f;
  }

  Hal& hal_;
  // The dead-zone estimator (none for NoAdaptation: no bytes).
  [[no_unique_address]] Estimator adapt_{};
  Params<S> params_;
  blob::Status status_ = blob::Status::NotLoaded;
  bool armed_ = false;
  float neutral_[m] = {};
  FaultManager faults_{};    // faults that hold the safe state
  FaultManager reported_{};  // report-only faults (FaultReportOnly)
  std::uint32_t tick_ = 0;
  float discount_ = 1.0f;
  float running_cost_ = 0.0f;
  std::uint32_t last_duration_ = 0;
  // Monitor history: the previous tick's sanitised state, raw reading bits
  // and predicted actuator output.
  float prev_x_[n] = {};
  std::uint32_t prev_bits_[n] = {};
  float prev_u_[m] = {};
  bool have_prev_ = false;
  bool prev_valid_ = false;
  std::uint32_t stuck_count_[n] = {};  // per state: repeats of the reading while commanding
  float residual_score_ = 0.0f;        // sum of |r|/limit over the current run of ticks over the limit
  float bias_[n] = {};                 // per state: the residual filtered over the bias window
  float bias_decay_ = 0.0f;            // 1 - 1 / bias window
  std::uint32_t report_only_ = 0u;     // fault_bit() mask of faults that do not hold the safe state
  // The network backend's state (none for FloatNetworks: no bytes, last so
  // no other member moves).
  [[no_unique_address]] Networks nets_{};
};

}  // namespace adp
