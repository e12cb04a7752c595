// What the timing image's translation units share (timing.cpp, and on
// Armv6-M timing_fixed.cpp): the HAL of the measured tick, the fixed-point
// backend's policy path and its measured calls. The fixed-point controller is measured in its own translation unit
// so that its code does not change the compiler's inlining choices for the
// float controller's (the float figures stay those of the image without it).
#pragma once

#include <cstddef>
#include <cstdint>

#include "adp/blob_layout.hpp"
#include "adp/blob_reader.hpp"
#include "adp/controller.hpp"
#include "adp/hal/cortex_m/systick_clock.hpp"
#include "adp/params.hpp"
#include "adp/telemetry.hpp"

namespace adp::perf {

using TimingShape = PaperShape;

// The backend and the policy path have internal linkage (an unnamed
// namespace, one copy per translation unit), as the image's own types had
// before the header: a controller instantiated on a local type is a local
// function, which GCC inlines and lays out differently from an external one
// (seen as an 84-instruction change of the float full tick on Armv6-M).
namespace {

// The HAL of the measured tick: the state from an array, the command and the
// telemetry record kept, the clock the SysTick counter.
struct TimingBackend {
  static constexpr int n = TimingShape::n, m = TimingShape::m;
  float x[n] = {};
  float v[m] = {};
  Telemetry<n, m> last{};
  std::uint32_t now() noexcept { return hal::cortex_m::SysTickClock::now(); }
  void read_state(float* out) noexcept {
    for (int i = 0; i < n; ++i) out[i] = x[i];
  }
  void write_command(const float* cmd) noexcept {
    for (int j = 0; j < m; ++j) v[j] = cmd[j];
  }
  void record(const Telemetry<n, m>& t) noexcept { last = t; }
};

// The policy path of timing.cpp's policy_call (see there) for controller c
// with the fixed-point network backend on backend b (globals named at
// compile time, as there). timing.cpp keeps its own text of the float path:
// GCC schedules a template instantiation of the same code differently (seen
// as 2 to 11 instructions on the Armv6-M float figures), and those figures
// are to stay as they were.
template <auto& b, auto& c>
inline void fixed_policy_path() noexcept {
  using detail::clamp_nan_low;
  using detail::select;
  constexpr int n = TimingShape::n, m = TimingShape::m;
  const Params<TimingShape>& p = c.params();
  float x[n], xn[n];
  b.read_state(x);
  bool ok = c.armed();
  for (int i = 0; i < n; ++i) {
    const float xi = x[i];
    const bool fi = detail::is_finite(xi);
    const float xc = clamp_nan_low(xi, p.envelope_min[i], p.envelope_max[i]);
    ok = ok & fi & (xc == xi);  // finite and inside the envelope
    xn[i] = (select(fi, xc, 0.0f) - p.state_offset[i]) * p.state_scale[i];
  }
  float y[m], v[m];
  c.networks().action_network().forward(xn, y);
  for (int j = 0; j < m; ++j) {
    const float u = p.action_out_offset[j] + p.action_out_scale[j] * y[j];
    const float vj = clamp_nan_low(p.table[j].lookup(u).v, p.command_min[j], p.command_max[j]);
    v[j] = select(ok, vj, p.command_neutral[j]);
  }
  b.write_command(v);
}

}  // namespace

// The fixed-point network backend's measurements (timing_fixed.cpp): the
// controller booted from the same blob, the state and the network input set
// as for the float one, the three measured calls.
namespace timing_fixed {
blob::Status init(const std::uint8_t* blob, std::size_t size) noexcept;
void set_state(const float* x, const float* xn) noexcept;
void network_call() noexcept;
void policy_call() noexcept;
void tick_call() noexcept;
std::size_t controller_bytes() noexcept;
}  // namespace timing_fixed

// The adaptive controller's measurement (timing_adaptive.cpp): booted from
// the same blob, its state set as the float controller's, the full tick.
namespace timing_adaptive {
blob::Status init(const std::uint8_t* blob, std::size_t size) noexcept;
void set_state(const float* x) noexcept;
void tick_call() noexcept;
std::size_t controller_bytes() noexcept;
std::size_t params_bytes() noexcept;
}  // namespace timing_adaptive

}  // namespace adp::perf
