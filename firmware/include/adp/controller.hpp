// The controller: init(blob) once, then tick() at the control rate.
//
// A tick reads the state through the HAL, checks it, runs the action network
// (output scaled to the actuator-output range), maps the desired output
// through the dead-zone inverse table, clamps to the command limits, writes
// the command and records telemetry. Every tick runs the same instructions
// whatever the state: a fault only changes which value the final selects
// pick, and the selected command is then the neutral one.
//
// Hal is any type with these noexcept members (static polymorphism, see
// hal/include/adp/hal/interfaces.hpp):
//   std::uint32_t now();                      clock counts, wrapping
//   void read_state(float* x);                n floats
//   void write_command(const float* v);       m floats
//   void record(const Telemetry<n, m>& t);    telemetry sink
#pragma once

#include <cstddef>
#include <cstdint>

#include "adp/blob_reader.hpp"
#include "adp/fault.hpp"
#include "adp/params.hpp"
#include "adp/hal/interfaces.hpp"
#include "adp/telemetry.hpp"

namespace adp {

template <class S, class Hal>
class Controller {
 public:
  static constexpr int n = S::n;
  static constexpr int m = S::m;
  using Record = Telemetry<n, m>;
  static_assert(hal::is_control_backend<Hal>, "Hal must provide now(), read_state() and write_command()");

  explicit Controller(Hal& hal) noexcept : hal_(hal), params_{} { disarm(blob::Status::NotLoaded); }

  // Validates and loads the blob. On any failure the controller stays
  // disarmed with the BadParams fault latched and commands neutral (0).
  blob::Status init(const std::uint8_t* data, std::size_t size) noexcept {
    params_ = Params<S>{};
    const blob::Status s = blob::load(data, size, params_);
    if (s != blob::Status::Ok) {
      params_ = Params<S>{};
      disarm(s);
      return s;
    }
    status_ = s;
    armed_ = true;
    for (int j = 0; j < m; ++j) neutral_[j] = params_.command_neutral[j];
    faults_ = FaultManager{};
    tick_ = 0;
    discount_ = 1.0f;
    running_cost_ = 0.0f;
    last_duration_ = 0;
    return s;
  }

  void tick() noexcept {
    const std::uint32_t t0 = hal_.now();
    Record rec{};
    hal_.read_state(rec.x);

    // Monitors.
    bool finite = true, inside = true;
    // Sanitised state for the network and the cost: non-finite readings
    // replaced by 0, finite ones clamped to the envelope (a reading outside
    // it faults anyway), so no absurd reading overflows x'Qx and leaves the
    // running cost infinite for good.
    float xs[n];
    for (int i = 0; i < n; ++i) {
      const float xi = rec.x[i];
      const bool fi = blob::is_finite(xi);
      const bool lo = xi >= params_.envelope_min[i], hi = xi <= params_.envelope_max[i];
      finite = finite && fi;
      inside = inside && lo && hi;
      const float xc = lo ? (hi ? xi : params_.envelope_max[i]) : params_.envelope_min[i];
      xs[i] = fi ? xc : 0.0f;
    }
    const bool late = last_duration_ > static_cast<std::uint32_t>(params_.monitor_ticks[kTickBudget]);
    std::uint32_t raised = 0;
    raised |= armed_ ? 0u : fault_bit(FaultCode::BadParams);
    raised |= finite ? 0u : fault_bit(FaultCode::NonFiniteState);
    raised |= inside ? 0u : fault_bit(FaultCode::OutOfEnvelope);
    raised |= late ? fault_bit(FaultCode::DeadlineMiss) : 0u;

    // Policy: action network on the normalised state.
    float xn[n];
    for (int i = 0; i < n; ++i) xn[i] = (xs[i] - params_.state_offset[i]) * params_.state_scale[i];
    float y[m];
    params_.action.forward(xn, y);

    faults_.update(raised, tick_, static_cast<std::uint32_t>(params_.monitor_ticks[kFaultClear]));
    const bool ok = armed_ && !faults_.holding();

    float w_sum = 0.0f;
    for (int j = 0; j < m; ++j) {
      const float u = params_.action_out_offset[j] + params_.action_out_scale[j] * y[j];
      const auto lk = params_.table[j].lookup(u);
      float v = lk.v;
      v = v >= params_.command_min[j] ? v : params_.command_min[j];
      v = v <= params_.command_max[j] ? v : params_.command_max[j];
      // The table clamps u to its range: report the output actually aimed for.
      float uc = u >= params_.table[j].u_min ? u : params_.table[j].u_min;
      uc = uc <= params_.table[j].u_max ? uc : params_.table[j].u_max;
      rec.v[j] = ok ? v : neutral_[j];
      rec.u_pred[j] = ok ? uc : 0.0f;
      w_sum += ok ? lk.w : 0.0f;
    }
    hal_.write_command(rec.v);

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
    rec.fault = faults_.active;
    rec.fault_since = faults_.since;
    rec.armed = armed_ ? 1u : 0u;
    hal_.record(rec);
    ++tick_;
    last_duration_ = hal_.now() - t0;
  }

  bool armed() const noexcept { return armed_; }
  blob::Status status() const noexcept { return status_; }
  FaultCode fault() const noexcept { return static_cast<FaultCode>(faults_.active); }
  const Params<S>& params() const noexcept { return params_; }

 private:
  void disarm(blob::Status s) noexcept {
    status_ = s;
    armed_ = false;
    for (int j = 0; j < m; ++j) neutral_[j] = 0.0f;
    faults_ = FaultManager{};
    faults_.active = static_cast<std::uint32_t>(FaultCode::BadParams);
    tick_ = 0;
    discount_ = 1.0f;
    running_cost_ = 0.0f;
    last_duration_ = 0;
  }

  Hal& hal_;
  Params<S> params_;
  blob::Status status_ = blob::Status::NotLoaded;
  bool armed_ = false;
  float neutral_[m] = {};
  FaultManager faults_{};
  std::uint32_t tick_ = 0;
  float discount_ = 1.0f;
  float running_cost_ = 0.0f;
  std::uint32_t last_duration_ = 0;
};

}  // namespace adp
