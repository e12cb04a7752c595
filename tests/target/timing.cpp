// Instruction counts of the control tick on the target, under QEMU with
// -icount shift=0 (label `pil`; tests/target/perf_report.py turns the output
// into reports/timing.json and checks the budgets).
//
// How an instruction count is measured. With -icount shift=0 QEMU advances
// virtual time by 1 ns per executed instruction and serves every device read
// at its exact instruction; the MPS2 SysTick, fed by the 25 MHz processor
// clock, steps once per k = 40 instructions: too coarse to count a tick
// directly. So each measurement is a window between two SysTick steps,
// read to the instruction by spin loops of known length (adp_perf_sync,
// adp_perf_count in perf_harness.hpp):
//
//   1. sync: spin (3 instructions a turn) until CVR steps at instruction S;
//      34 nops later four loads on consecutive instructions straddle the
//      next step, S + 40: the first load that sees it fixes S exactly;
//   2. call the code under test once, through a function pointer;
//   3. count: spin s turns (4 instructions a turn) until CVR steps at E;
//      five loads 32 nops later straddle E + 40 and fix E exactly.
//
// The window holds exactly k D instructions (D = steps from S to E), of
// which 4 s and the load offsets are the spin and the rest a fixed harness.
// The same window around an empty function (one instruction, `bx lr`)
// cancels the harness, so
//
//   count = 1 + (k D - 4 s + a - b) - (the same for the empty function)
//
// exactly, for one call, with no averaging: a state that takes another path
// shows up as another count. The empty window is measured from 64 start
// phases and must not move; k is calibrated first with a loop of known
// length (subs, bne: 2 instructions a turn, 2^20 turns) against one turn,
// and must come out as exactly 40.

// Measured, each over the same 10^4 states (seed fixed): nominal states
// inside the envelope, states outside it, NaN and +-Inf components:
//   network      the action network alone (normalised, sanitised input)
//   policy_tick  the policy path of a tick: read the state, sanitise and
//                normalise it, the action network, the output scaling, the
//                inverse table, the command limits, the fault select and the
//                command write (the same firmware calls as Controller::tick)
//   full_tick    Controller::tick() with every monitor, the running cost and
//                the telemetry record
// and the fast_tanh alone, for the arithmetic lower bound of the network:
//   multiply-adds (weights) + activations x (fast_tanh count - 1 for bx lr).
// With ADP_TIMING_FIXED (the Cortex-M0+ image) the same three again, as
// fixed_network, fixed_policy_tick and fixed_full_tick, for a second
// controller with the fixed-point network backend (fixed_networks.hpp,
// measured in timing_fixed.cpp) on the same blob and states.
//
// And adaptive_full_tick (adaptive_fixed_full_tick on the Cortex-M0+, with
// the fixed-point networks): Controller::tick() of the adaptive controller
// (adaptation.hpp, measured in timing_adaptive.cpp) on the same blob, its
// Adaptation section on, and states.
//
// Arguments: none (measure), `blob` (print the blob of the parameter set as
// C initialiser lines, for the footprint image) or `sizes` (the byte sizes
// of the parameters and of the controller object; `sizes fixed`, `sizes
// adaptive`: those of the fixed-point or the adaptive controller).
#include <cstdint>
#include <cstring>

#include "adp/activation.hpp"
#include "adp/blob_reader.hpp"
#include "adp/controller.hpp"
#include "adp/hal/cortex_m/console.hpp"
#include "adp/hal/cortex_m/registers.hpp"
#include "adp/hal/cortex_m/systick_clock.hpp"
#include "adp/params.hpp"
#include "perf_harness.hpp"
#include "perf_params.hpp"
#include "perf_timing.hpp"

namespace {

using adp::hal::cortex_m::Console;
using adp::hal::cortex_m::SysTickClock;
using Shape = adp::PaperShape;
using Params = adp::Params<Shape>;
constexpr int n = Shape::n, m = Shape::m;
constexpr std::size_t kBlobBytes = adp::blob::total_bytes(Shape::dims());
constexpr std::uint32_t kStates = 10000;
constexpr std::uint32_t kSeed = 20240607u;

Console g_out;
using adp::perf::harness::count;
using adp::perf::harness::Fn;

using Backend = adp::perf::TimingBackend;

std::uint8_t g_blob[kBlobBytes];
Backend g_backend;
adp::Controller<Shape, Backend> g_controller{g_backend};
float g_xn[n];
float g_y[m];
volatile float g_tanh_in = 0.5f;
volatile float g_tanh_out;

// The code under test, each an out-of-line function reached through a
// pointer (harness::g_fn) so that the harness around it is the same for all.
__attribute__((noinline)) void tanh_call() noexcept { g_tanh_out = adp::fast_tanh(g_tanh_in); }
__attribute__((noinline)) void copy_call() noexcept { g_tanh_out = g_tanh_in; }

__attribute__((noinline)) void network_call() noexcept { g_controller.params().action.forward(g_xn, g_y); }

// The policy path, written branch-free with the firmware's selects
// (perf_timing.hpp has the same for the fixed-point backend).
__attribute__((noinline)) void policy_call() noexcept {
  using adp::detail::clamp_nan_low;
  using adp::detail::select;
  const Params& p = g_controller.params();
  float x[n], xn[n];
  g_backend.read_state(x);
  bool ok = g_controller.armed();
  for (int i = 0; i < n; ++i) {
    const float xi = x[i];
    const bool fi = adp::detail::is_finite(xi);
    const float xc = clamp_nan_low(xi, p.envelope_min[i], p.envelope_max[i]);
    ok = ok & fi & (xc == xi);  // finite and inside the envelope
    xn[i] = (select(fi, xc, 0.0f) - p.state_offset[i]) * p.state_scale[i];
  }
  float y[m], v[m];
  p.action.forward(xn, y);
  for (int j = 0; j < m; ++j) {
    const float u = p.action_out_offset[j] + p.action_out_scale[j] * y[j];
    const float vj = clamp_nan_low(p.table[j].lookup(u).v, p.command_min[j], p.command_max[j]);
    v[j] = select(ok, vj, p.command_neutral[j]);
  }
  g_backend.write_command(v);
}

__attribute__((noinline)) void tick_call() noexcept { g_controller.tick(); }

struct Range {
  std::uint32_t min = 0xFFFFFFFFu, max = 0;
  std::uint32_t min_state = 0, max_state = 0;
  void add(std::uint32_t v, std::uint32_t state) noexcept {
    if (v < min) min = v, min_state = state;
    if (v > max) max = v, max_state = state;
  }
};

const char* kClassNames[] = {"nominal", "out_of_envelope", "nan", "inf"};

// State i of the fixed sequence: class i % 4.
void make_state(adp::perf::Lcg& rng, std::uint32_t i, float* x) noexcept {
  for (int k = 0; k < n; ++k) x[k] = 3.9f * rng.symmetric();  // inside the envelope +-4
  const int which = static_cast<int>(rng.next() >> 31);       // component to corrupt
  switch (i % 4u) {
    case 1: x[which] = (x[which] < 0.0f ? -1.0f : 1.0f) * (4.5f + 100.0f * (rng.symmetric() + 1.0f)); break;
    case 2: x[which] = __builtin_nanf(""); break;
    case 3: x[which] = (rng.next() & 1u) ? __builtin_inff() : -__builtin_inff(); break;
    default: break;
  }
}

void put_range(const char* name, const Range& r, const float (*states)[n]) {
  g_out.put(name)
      .put(" min=")
      .put_uint(r.min)
      .put(" max=")
      .put_uint(r.max)
      .put(" min_class=")
      .put(kClassNames[r.min_state % 4u])
      .put(" max_class=")
      .put(kClassNames[r.max_state % 4u])
      .put('\n');
  (void)states;
}

int measure() {
  if (!adp::perf::harness::calibrate(g_out)) {
    g_out.put("timing: calibration failed (expected 40 instructions per SysTick step under -icount shift=0)\n");
    return 1;
  }
  // fast_tanh's own instructions: the same loads and stores without it cancel.
  std::uint32_t tanh_lo = 0xFFFFFFFFu, tanh_hi = 0;
  adp::perf::Lcg targ{7u};
  for (int i = 0; i < 64; ++i) {
    g_tanh_in = 12.0f * targ.symmetric();
    const std::uint32_t c = count(tanh_call) - count(copy_call);
    tanh_lo = c < tanh_lo ? c : tanh_lo;
    tanh_hi = c > tanh_hi ? c : tanh_hi;
  }
  const std::uint32_t tanh_count = tanh_lo + 1u;  // as an out-of-line function with its bx lr
  // Action network 2-8-1: multiply-adds = weights without the biases.
  constexpr std::uint32_t kMacs = Shape::action_hidden * n + m * Shape::action_hidden;
  constexpr std::uint32_t kActivations = Shape::action_hidden + m;
  const std::uint32_t lower_bound = kMacs + kActivations * (tanh_count - 1u);
  g_out.put("fast_tanh instructions=")
      .put_uint(tanh_count)
      .put(" inline_min=")
      .put_uint(tanh_lo)
      .put(" inline_max=")
      .put_uint(tanh_hi)
      .put('\n');
  g_out.put("lower_bound network=")
      .put_uint(lower_bound)
      .put(" multiply_adds=")
      .put_uint(kMacs)
      .put(" activations=")
      .put_uint(kActivations)
      .put(" activation_instructions=")
      .put_uint(tanh_count - 1u)
      .put('\n');

  Range network, policy, tick, tick_class[4], adaptive_tick;
#if ADP_TIMING_FIXED
  Range fixed_network, fixed_policy, fixed_tick;
#endif
  adp::perf::Lcg rng{kSeed};
  std::uint32_t differing = 0, first_tick = 0;
  for (std::uint32_t i = 0; i < kStates; ++i) {
    make_state(rng, i, g_backend.x);
    // The network's input as the tick forms it.
    const Params& p = g_controller.params();
    for (int k = 0; k < n; ++k) {
      const float xi = g_backend.x[k];
      const float xc = xi >= p.envelope_min[k] ? (xi <= p.envelope_max[k] ? xi : p.envelope_max[k]) : p.envelope_min[k];
      g_xn[k] = ((adp::detail::is_finite(xi) ? xc : 0.0f) - p.state_offset[k]) * p.state_scale[k];
    }
    network.add(count(network_call), i);
    policy.add(count(policy_call), i);
    const std::uint32_t t = count(tick_call);
    if (i == 0) first_tick = t;
    differing += t != first_tick;
    tick.add(t, i);
    tick_class[i % 4u].add(t, i);
    adp::perf::timing_adaptive::set_state(g_backend.x);
    adaptive_tick.add(count(adp::perf::timing_adaptive::tick_call), i);
#if ADP_TIMING_FIXED
    adp::perf::timing_fixed::set_state(g_backend.x, g_xn);
    fixed_network.add(count(adp::perf::timing_fixed::network_call), i);
    fixed_policy.add(count(adp::perf::timing_fixed::policy_call), i);
    fixed_tick.add(count(adp::perf::timing_fixed::tick_call), i);
#endif
  }
  g_out.put("states count=")
      .put_uint(kStates)
      .put(" seed=")
      .put_uint(kSeed)
      .put(" classes=nominal,out_of_envelope,nan,inf")
      .put(" full_tick_differing_from_first=")
      .put_uint(differing)
      .put('\n');
  put_range("network", network, nullptr);
  put_range("policy_tick", policy, nullptr);
  put_range("full_tick", tick, nullptr);
#if ADP_TIMING_ADAPTIVE_FIXED
  put_range("adaptive_fixed_full_tick", adaptive_tick, nullptr);
#else
  put_range("adaptive_full_tick", adaptive_tick, nullptr);
#endif
#if ADP_TIMING_FIXED
  put_range("fixed_network", fixed_network, nullptr);
  put_range("fixed_policy_tick", fixed_policy, nullptr);
  put_range("fixed_full_tick", fixed_tick, nullptr);
#endif
  for (int c = 0; c < 4; ++c)
    g_out.put("full_tick_class ")
        .put(kClassNames[c])
        .put(" min=")
        .put_uint(tick_class[c].min)
        .put(" max=")
        .put_uint(tick_class[c].max)
        .put('\n');
  if (adp::perf::harness::g_invalid) {
    g_out.put("timing: a window's phase could not be read\n");
    return 1;
  }
  g_out.put("DONE\n");
  g_out.flush();
  return 0;
}

void print_blob() {
  for (std::size_t i = 0; i < kBlobBytes; ++i) {
    g_out.put_uint(g_blob[i]).put(i + 1 == kBlobBytes ? "\n" : ((i % 16u) == 15u ? ",\n" : ","));
  }
  g_out.flush();
}

}  // namespace

int main(int argc, char** argv) {
  adp::perf::serialise<Shape>(adp::perf::make_params<Shape>(kSeed), adp::perf::make_adaptation<m>(), g_blob);
  if (argc > 1 && std::strcmp(argv[1], "blob") == 0) {
    print_blob();
    return 0;
  }
  if (argc > 1 && std::strcmp(argv[1], "sizes") == 0) {
    std::size_t controller_bytes = sizeof(g_controller), params_bytes = sizeof(Params);
    // `sizes adaptive`: the adaptive controller (target_footprint_adaptive), whose parameters include
    // the blob's Adaptation section
    if (argc > 2 && std::strcmp(argv[2], "adaptive") == 0) {
      controller_bytes = adp::perf::timing_adaptive::controller_bytes();
      params_bytes = adp::perf::timing_adaptive::params_bytes();
    }
#if ADP_TIMING_FIXED
    // `sizes fixed`: the controller with the fixed-point backend (target_footprint_fixed)
    if (argc > 2 && std::strcmp(argv[2], "fixed") == 0) controller_bytes = adp::perf::timing_fixed::controller_bytes();
#endif
    g_out.put("sizes params_bytes=")
        .put_uint(params_bytes)
        .put(" controller_bytes=")
        .put_uint(controller_bytes)
        .put(" blob_bytes=")
        .put_uint(kBlobBytes)
        .put('\n');
    g_out.flush();
    return 0;
  }
  if (argc > 1) {
    g_out.put("timing: unknown argument '").put(argv[1]).put("' (none, blob or sizes [fixed|adaptive])\n");
    return 2;
  }
  const adp::blob::Status s = g_controller.init(g_blob, kBlobBytes);
  if (s != adp::blob::Status::Ok) {
    g_out.put("timing: blob refused: ").put(adp::blob::status_name(s)).put('\n');
    return 1;
  }
  const adp::blob::Status sa = adp::perf::timing_adaptive::init(g_blob, kBlobBytes);
  if (sa != adp::blob::Status::Ok) {
    g_out.put("timing: blob refused by the adaptive controller: ").put(adp::blob::status_name(sa)).put('\n');
    return 1;
  }
#if ADP_TIMING_FIXED
  const adp::blob::Status sf = adp::perf::timing_fixed::init(g_blob, kBlobBytes);
  if (sf != adp::blob::Status::Ok) {
    g_out.put("timing: blob refused by the fixed-point backend: ").put(adp::blob::status_name(sf)).put('\n');
    return 1;
  }
#endif
  SysTickClock::start();
  return measure();
}
