// On-target self-test of the firmware, run under QEMU (label `unit`).
//
// Minimal runtime: no printf, no heap; output through the semihosting
// console, pass/fail as the exit code. Groups, chosen by the arguments
// (none: all of them):
//   blob        the controller refuses each kind of corrupted blob with its
//               status code, stays disarmed and commands neutral; a valid
//               blob arms
//   limits      for random states, NaN and Inf included, every command is
//               finite and inside the command limits, and faults go neutral
//   fast_tanh   adp::fast_tanh on the target FPU against libm's tanh in
//               double on a grid of [-10, 10]: max error < 5e-7
//   clamps      the branch-free clamps (activation.hpp) as this core
//               compiles them: NaN, infinities, bounds, interior
//   fixed       the fixed-point networks (fixed_mlp.hpp) as this core
//               compiles them, against the float ones: action within 3e-4,
//               model within 3e-5 (about 3x the 9.6e-5 and 7e-6 measured on
//               these networks; the fixed path is integer arithmetic and
//               bit-level conversions, the same on every core, so a fault
//               of one core's code shows as a jump)
//   clock       the SysTick clock counts up monotonically across wraps
#include <cmath>
#include <cstdint>
#include <cstring>

#include "adp/activation.hpp"
#include "adp/blob_layout.hpp"
#include "adp/blob_reader.hpp"
#include "adp/controller.hpp"
#include "adp/fixed_mlp.hpp"
#include "adp/hal/cortex_m/console.hpp"
#include "adp/hal/cortex_m/systick_clock.hpp"
#include "adp/params.hpp"
#include "perf_params.hpp"

namespace {

using adp::blob::Status;
using adp::hal::cortex_m::Console;
using adp::hal::cortex_m::SysTickClock;
using Shape = adp::PaperShape;
using Params = adp::Params<Shape>;
using adp::perf::Lcg;

Console g_out;
std::uint32_t g_checks = 0;
std::uint32_t g_failures = 0;

bool check(bool ok, const char* what) {
  ++g_checks;
  if (!ok) {
    ++g_failures;
    g_out.put("FAIL: ").put(what).put('\n');
  }
  return ok;
}

bool check_status(Status got, Status want, const char* what) {
  ++g_checks;
  if (got != want) {
    ++g_failures;
    g_out.put("FAIL: ")
        .put(what)
        .put(": got ")
        .put(adp::blob::status_name(got))
        .put(" (")
        .put_uint(static_cast<std::uint32_t>(got))
        .put("), want ")
        .put(adp::blob::status_name(want))
        .put('\n');
    return false;
  }
  return true;
}

// Deterministic 32-bit LCG (Numerical Recipes constants), fixed seed.
// A valid parameter set (tests/target/perf_params.hpp: small random weights,
// identity scalings, the paper's linear dead-zone as the inverse table) with
// the state monitors off: the sweeps below jump between random states.
Params make_params() {
  Params p = adp::perf::make_params<Shape>(12345u);
  for (int i = 0; i < Shape::n; ++i) {
    p.residual_limit[i] = 1.0e3f;
    p.spike_limit[i] = 1.0e3f;
    p.bias_limit[i] = 1.0e3f;
  }
  return p;
}

constexpr std::size_t kBlobBytes = adp::blob::total_bytes(Shape::dims());
constexpr std::size_t kHeader = adp::blob::kHeaderBytes;

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFFu);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) p[k] = static_cast<std::uint8_t>((v >> (8 * k)) & 0xFFu);
}
void reseal(std::uint8_t* blob, std::size_t size) {
  put_u32(blob + size - adp::blob::kCrcBytes, adp::blob::crc32(blob, size - adp::blob::kCrcBytes));
}

// The blob layout of blob_layout.hpp: header, floats in section order
// (adaptation on, perf_params.hpp), provenance, CRC.
void serialise(const Params& params, std::uint8_t* out) {
  const adp::blob::Dims d = Shape::dims();
  put_u32(out, adp::blob::kMagic);
  put_u16(out + 4, adp::blob::kVersion);
  put_u16(out + 6, adp::blob::kHeaderBytes);
  put_u32(out + 8, static_cast<std::uint32_t>(kBlobBytes));
  const std::uint16_t dims[6] = {d.n_states,      d.m_inputs,     d.action_hidden,
                                 d.critic_hidden, d.model_hidden, d.lut_points};
  for (int i = 0; i < 6; ++i) put_u16(out + 12 + 2 * i, dims[i]);
  Params copy = params;
  auto adaptation = adp::perf::make_adaptation<Shape::m>();
  std::uint8_t* p = out + kHeader;
  auto put = [&](float& v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    put_u32(p, bits);
    p += 4;
  };
  copy.for_each_float([&](adp::blob::Section, int, float& v) { put(v); });
  adaptation.for_each_float([&](int, float& v) { put(v); });
  for (std::size_t k = 0; k < adp::blob::kProvenanceBytes; ++k) p[k] = 0;  // no provenance
  reseal(out, kBlobBytes);
}

// Byte offset of element `index` of section `s` in the blob.
std::size_t offset_of(adp::blob::Section s, int index) {
  std::size_t floats = 0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(s); ++i)
    floats += adp::blob::section_size(static_cast<adp::blob::Section>(i), Shape::dims());
  return kHeader + 4 * (floats + static_cast<std::size_t>(index));
}

void put_float(std::uint8_t* blob, adp::blob::Section s, int index, float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  put_u32(blob + offset_of(s, index), bits);
}

// The target HAL shape for the tests: the state comes from a caller-set
// array, commands and telemetry are kept for inspection.
struct TestBackend {
  float x[Shape::n] = {};
  float v[Shape::m] = {};
  adp::Telemetry<Shape::n, Shape::m> last{};
  std::uint32_t writes = 0;
  std::uint32_t now() noexcept { return SysTickClock::now(); }
  void read_state(float* out) noexcept {
    for (int i = 0; i < Shape::n; ++i) out[i] = x[i];
  }
  void write_command(const float* cmd) noexcept {
    for (int j = 0; j < Shape::m; ++j) v[j] = cmd[j];
    ++writes;
  }
  void record(const adp::Telemetry<Shape::n, Shape::m>& t) noexcept { last = t; }
};

using TestController = adp::Controller<Shape, TestBackend>;

std::uint8_t g_valid[kBlobBytes];
std::uint8_t g_work[kBlobBytes];
TestBackend g_backend;
TestController g_controller{g_backend};

void fresh() { std::memcpy(g_work, g_valid, kBlobBytes); }

// Init must refuse with `want`, leave the controller disarmed and make the
// next tick command neutral with BadParams latched.
void expect_refused(const std::uint8_t* blob, std::size_t size, Status want, const char* what) {
  // Arm first, so a refusal must also disarm.
  g_controller.init(g_valid, kBlobBytes);
  const Status got = g_controller.init(blob, size);
  check_status(got, want, what);
  check(!g_controller.armed(), "refused blob leaves the controller disarmed");
  check(g_controller.status() == want, "status() reports the refusal");
  g_backend.x[0] = 0.5f;
  g_backend.x[1] = -0.5f;
  g_backend.v[0] = 123.0f;
  g_controller.tick();
  check(g_backend.v[0] == 0.0f, "disarmed controller commands neutral 0");
  check(g_controller.fault() == adp::FaultCode::BadParams, "disarmed controller holds BadParams");
  check(g_backend.last.armed == 0u, "telemetry reports disarmed");
}

void test_blob() {
  g_out.put("blob: refusals and arming\n");
  fresh();
  check_status(g_controller.init(g_work, kBlobBytes), Status::Ok, "valid blob loads");
  check(g_controller.armed(), "valid blob arms");
  g_backend.x[0] = 0.5f;
  g_backend.x[1] = -0.5f;
  g_controller.tick();
  check(g_controller.fault() == adp::FaultCode::None, "armed controller in envelope has no fault");
  check(g_backend.last.armed == 1u, "telemetry reports armed");
  check(g_backend.v[0] >= -1.5f && g_backend.v[0] <= 1.5f, "armed command inside limits");

  expect_refused(nullptr, 0, Status::TooShort, "null blob");
  expect_refused(g_valid, adp::blob::kHeaderBytes, Status::TooShort, "header-only blob");

  fresh();
  g_work[0] ^= 0x01u;
  expect_refused(g_work, kBlobBytes, Status::BadMagic, "flipped magic");

  fresh();
  put_u16(g_work + 4, adp::blob::kVersion + 1);
  expect_refused(g_work, kBlobBytes, Status::BadVersion, "future version");

  fresh();
  put_u16(g_work + 6, adp::blob::kHeaderBytes + 4);
  expect_refused(g_work, kBlobBytes, Status::BadHeaderSize, "header size");

  expect_refused(g_valid, kBlobBytes - 4, Status::BadLength, "truncated blob");

  fresh();
  put_u32(g_work + 8, static_cast<std::uint32_t>(kBlobBytes + 4));
  expect_refused(g_work, kBlobBytes, Status::BadLength, "header length disagrees");

  // Same total size, other shapes: action and critic both cost 4 floats per
  // hidden unit for n = 2, m = 1.
  fresh();
  put_u16(g_work + 16, Shape::action_hidden + 1);
  put_u16(g_work + 18, Shape::critic_hidden - 1);
  reseal(g_work, kBlobBytes);
  expect_refused(g_work, kBlobBytes, Status::ShapeMismatch, "network shapes");

  fresh();
  g_work[offset_of(adp::blob::Section::ActionW1, 3)] ^= 0x10u;
  expect_refused(g_work, kBlobBytes, Status::BadCrc, "payload bit flip");

  fresh();
  g_work[kBlobBytes - 1] ^= 0x80u;
  expect_refused(g_work, kBlobBytes, Status::BadCrc, "CRC bit flip");

  const float nan = __builtin_nanf("");
  const float inf = __builtin_inff();
  fresh();
  put_float(g_work, adp::blob::Section::CriticB1, 2, nan);
  reseal(g_work, kBlobBytes);
  expect_refused(g_work, kBlobBytes, Status::NonFinite, "NaN weight");

  fresh();
  put_float(g_work, adp::blob::Section::LutWNeg, 7, -inf);
  reseal(g_work, kBlobBytes);
  expect_refused(g_work, kBlobBytes, Status::NonFinite, "-Inf table entry");

  fresh();
  put_float(g_work, adp::blob::Section::Gamma, 0, 1.5f);
  reseal(g_work, kBlobBytes);
  expect_refused(g_work, kBlobBytes, Status::BadRange, "gamma above 1");

  fresh();
  put_float(g_work, adp::blob::Section::CommandMin, 0, 2.0f);
  reseal(g_work, kBlobBytes);
  expect_refused(g_work, kBlobBytes, Status::BadRange, "command_min above command_max");

  fresh();
  put_float(g_work, adp::blob::Section::EnvelopeMax, 1, -5.0f);
  reseal(g_work, kBlobBytes);
  expect_refused(g_work, kBlobBytes, Status::BadRange, "empty envelope");

  fresh();
  put_float(g_work, adp::blob::Section::LutVPos, 5, 0.1f);
  reseal(g_work, kBlobBytes);
  expect_refused(g_work, kBlobBytes, Status::NotMonotone, "inverse table not increasing");

  fresh();
  put_float(g_work, adp::blob::Section::LutWPos, 0, 0.25f);
  reseal(g_work, kBlobBytes);
  expect_refused(g_work, kBlobBytes, Status::NotMonotone, "W table not 0 at u = 0");

  // The untouched blob still loads after all that.
  check_status(g_controller.init(g_valid, kBlobBytes), Status::Ok, "valid blob loads again");
  check(g_controller.armed(), "valid blob re-arms");
}

// A state from the LCG: mostly ordinary values, some far outside the
// envelope, some subnormal, some NaN or Inf.
float random_state(Lcg& rng) {
  const std::uint32_t kind = rng.next() >> 28;  // 0..15
  const float r = rng.symmetric();
  switch (kind) {
    case 0: return __builtin_nanf("");
    case 1: return __builtin_inff();
    case 2: return -__builtin_inff();
    case 3: return r * 3.0e38f;
    case 4: return r * 1.0e-40f;  // subnormal
    case 5: return r * 100.0f;
    default: return r * 4.5f;  // mostly inside the +-4 envelope
  }
}

void test_limits() {
  g_out.put("limits: commands for random states\n");
  check_status(g_controller.init(g_valid, kBlobBytes), Status::Ok, "valid blob loads");
  const Params& p = g_controller.params();
  Lcg rng{2024u};
  constexpr std::uint32_t kTicks = 4000;
  std::uint32_t outside = 0, nonfinite_cmd = 0, faulted_not_neutral = 0, at_limit = 0, interior = 0;
  std::uint32_t bad_state_not_faulted = 0, writes_before = g_backend.writes;
  for (std::uint32_t k = 0; k < kTicks; ++k) {
    // First half: any state; second half: inside the envelope only, so the
    // controller runs unfaulted long enough to cover the interior and the clamp.
    const bool any = k < kTicks / 2;
    g_backend.x[0] = any ? random_state(rng) : 3.9f * rng.symmetric();
    g_backend.x[1] = any ? random_state(rng) : 3.9f * rng.symmetric();
    const bool finite = std::isfinite(g_backend.x[0]) && std::isfinite(g_backend.x[1]);
    const bool inside = finite && g_backend.x[0] >= p.envelope_min[0] && g_backend.x[0] <= p.envelope_max[0] &&
                        g_backend.x[1] >= p.envelope_min[1] && g_backend.x[1] <= p.envelope_max[1];
    g_controller.tick();
    const float v = g_backend.v[0];
    if (!std::isfinite(v)) ++nonfinite_cmd;
    if (!(v >= p.command_min[0] && v <= p.command_max[0])) ++outside;
    if (g_controller.fault() != adp::FaultCode::None && v != p.command_neutral[0]) ++faulted_not_neutral;
    if (!inside && g_backend.last.fault == 0u) ++bad_state_not_faulted;
    if (g_controller.fault() == adp::FaultCode::None) {
      if (v == p.command_min[0] || v == p.command_max[0]) ++at_limit;
      else if (v != p.command_neutral[0]) ++interior;
    }
  }
  check(g_backend.writes - writes_before == kTicks, "one command written per tick");
  check(nonfinite_cmd == 0, "every command finite");
  check(outside == 0, "every command inside [command_min, command_max]");
  check(faulted_not_neutral == 0, "a held fault commands neutral");
  check(bad_state_not_faulted == 0, "a non-finite or out-of-envelope state raises a fault");
  // The sweep must exercise both the clamp and the interior.
  check(at_limit > 0, "some commands clamped at a limit");
  check(interior > 0, "some commands strictly inside the limits");
  g_out.put("  ")
      .put_uint(kTicks)
      .put(" ticks: clamped ")
      .put_uint(at_limit)
      .put(", interior ")
      .put_uint(interior)
      .put('\n');
}

void test_fast_tanh() {
  g_out.put("fast_tanh: error against tanh on [-10, 10]\n");
  constexpr int kSteps = 1 << 14;  // grid step 10 / 8192 (exact in float)
  float worst = 0.0f, worst_x = 0.0f;
  std::uint32_t unbounded = 0, asymmetric = 0;
  for (int i = -kSteps; i <= kSteps; ++i) {
    const float x = 10.0f * static_cast<float>(i) / static_cast<float>(kSteps);
    const float y = adp::fast_tanh(x);
    const float e = static_cast<float>(std::fabs(static_cast<double>(y) - std::tanh(static_cast<double>(x))));
    if (!(e <= worst)) {
      worst = e;
      worst_x = x;
    }
    if (!(y >= -1.0f && y <= 1.0f)) ++unbounded;
    if (adp::fast_tanh(-x) != -y) ++asymmetric;
  }
  check(unbounded == 0, "fast_tanh within [-1, 1]");
  check(asymmetric == 0, "fast_tanh odd");
  check(worst < 5e-7f, "fast_tanh max error < 5e-7");
  check(adp::fast_tanh(__builtin_inff()) == 1.0f && adp::fast_tanh(-__builtin_inff()) == -1.0f,
        "fast_tanh(+-Inf) = +-1");
  g_out.put("  max |fast_tanh - tanh| = ").put_sci(worst).put(" at x = ").put_sci(worst_x, 5).put('\n');
}

void test_clock() {
  g_out.put("clock: SysTick up count\n");
  SysTickClock::start();
  check(SysTickClock::running(), "SysTick running after start");
  std::uint32_t previous = SysTickClock::now();
  std::uint32_t backwards = 0;
  volatile std::uint32_t sink = 0;
  for (int i = 0; i < 2000; ++i) {
    sink = sink + static_cast<std::uint32_t>(i);
    const std::uint32_t t = SysTickClock::now();
    if (static_cast<std::int32_t>(t - previous) < 0) ++backwards;
    previous = t;
  }
  check(backwards == 0, "now() never steps back");
  const std::uint32_t start = SysTickClock::now();
  check(start != 0u || previous != 0u, "the count advances");
  // Sleep through three wraps: each WFI returns after the wrap interrupt
  // (under QEMU -icount ...,sleep=off the idle time is skipped at once).
  constexpr std::uint32_t kPeriod = SysTickClock::kReload + 1u;
  std::uint32_t last = start;
  bool steady = true;
  for (int wrap = 1; wrap <= 3; ++wrap) {
    const std::uint32_t before = SysTickClock::now();
    std::uint32_t t = before;
    // Other interrupts could wake the core early: wait for the period to change.
    while ((t >> SysTickClock::kPeriodBits) == (before >> SysTickClock::kPeriodBits)) {
      asm volatile("wfi");
      t = SysTickClock::now();
    }
    steady = steady && static_cast<std::int32_t>(t - last) > 0;
    last = t;
  }
  const std::uint32_t elapsed = last - start;
  check(steady, "now() increases across wraps");
  check(elapsed >= 2u * kPeriod && elapsed <= 3u * kPeriod + (kPeriod >> 4),
        "three wraps span between 2 and 3 periods");
  g_out.put("  three wraps: ").put_uint(elapsed).put(" counts\n");

  // A wrap whose interrupt cannot run yet (PRIMASK set): WFI still wakes on
  // the pending SysTick, and now() must count the wrap from PENDSTSET.
  asm volatile("cpsid i" ::: "memory");
  const std::uint32_t masked_before = SysTickClock::now();
  std::uint32_t masked_after = masked_before;
  while ((masked_after >> SysTickClock::kPeriodBits) == (masked_before >> SysTickClock::kPeriodBits)) {
    asm volatile("wfi");
    masked_after = SysTickClock::now();
    if (static_cast<std::int32_t>(masked_after - masked_before) < 0) break;
  }
  const std::uint32_t again = SysTickClock::now();
  asm volatile("cpsie i\n\tisb" ::: "memory");
  const std::uint32_t unmasked = SysTickClock::now();
  check(static_cast<std::int32_t>(masked_after - masked_before) > 0, "a masked wrap is counted (no step back)");
  check(masked_after - masked_before <= kPeriod, "a masked wrap adds one period, not two");
  check(static_cast<std::int32_t>(again - masked_after) >= 0, "readings while masked stay monotonic");
  check(static_cast<std::int32_t>(unmasked - again) >= 0 && unmasked - again < (kPeriod >> 4),
        "the late interrupt does not count the wrap twice");
}

// Hides a value from the optimiser, so the clamps run on the target's code
// path rather than being folded at compile time.
float opaque(float x) {
  volatile float v = x;
  return v;
}

void test_clamps() {
  g_out.put("clamps: clamp_nan_low and clamp_nan_through\n");
  using adp::detail::clamp_nan_low;
  using adp::detail::clamp_nan_through;
  using adp::detail::float_bits;
  const float nan = __builtin_nanf(""), inf = __builtin_inff();
  check(clamp_nan_low(opaque(nan), -2.0f, 3.0f) == -2.0f, "clamp_nan_low: NaN gives lo");
  check(clamp_nan_low(opaque(-inf), -2.0f, 3.0f) == -2.0f, "clamp_nan_low: -Inf gives lo");
  check(clamp_nan_low(opaque(inf), -2.0f, 3.0f) == 3.0f, "clamp_nan_low: +Inf gives hi");
  check(clamp_nan_low(opaque(0.25f), -2.0f, 3.0f) == 0.25f, "clamp_nan_low: interior unchanged");
  check(clamp_nan_low(opaque(-2.5f), -2.0f, 3.0f) == -2.0f && clamp_nan_low(opaque(3.5f), -2.0f, 3.0f) == 3.0f,
        "clamp_nan_low: outside gives the bound");
  check(float_bits(clamp_nan_low(opaque(-0.0f), 0.0f, 1.0f)) == float_bits(0.0f) &&
            float_bits(clamp_nan_low(opaque(0.0f), -1.0f, -0.0f)) == float_bits(-0.0f),
        "clamp_nan_low: at a bound the bound itself");
  check(clamp_nan_through(opaque(nan), -1.0f, 1.0f) != clamp_nan_through(opaque(nan), -1.0f, 1.0f),
        "clamp_nan_through: NaN goes through");
  check(clamp_nan_through(opaque(-inf), -1.0f, 1.0f) == -1.0f && clamp_nan_through(opaque(inf), -1.0f, 1.0f) == 1.0f,
        "clamp_nan_through: infinities give the bounds");
  check(clamp_nan_through(opaque(0.5f), -1.0f, 1.0f) == 0.5f, "clamp_nan_through: interior unchanged");
}

// The target's own sweep (no <random>, no double), not tools/cli's
// fixed_point_errors, which the host tools use.
template <class Net>
float fixed_error(const Net& net, float bound, Lcg& rng, const char* what) {
  static adp::fx::QuantisedT<Net> q{};
  if (!check(adp::fx::quantise(net, bound, q), what)) return 1.0f;
  float worst = 0.0f;
  for (int k = 0; k < 2000; ++k) {
    float x[Net::in], yf[Net::out], yq[Net::out];
    for (float& v : x) v = bound * rng.symmetric();
    net.forward(x, yf);
    q.forward(x, yq);
    for (int o = 0; o < Net::out; ++o) worst = std::fmax(worst, std::fabs(yq[o] - yf[o]));
  }
  return worst;
}

void test_fixed() {
  g_out.put("fixed: fixed-point networks against the float ones\n");
  static const Params p = make_params();
  Lcg rng{777u};
  const float action = fixed_error(p.action, 2.0f, rng, "the action network quantises");
  const float model = fixed_error(p.model, 2.0f, rng, "the model network quantises");
  check(action < 3e-4f, "fixed action network within 3e-4 of the float one");
  check(model < 3e-5f, "fixed model network within 3e-5 of the float one");
  g_out.put("  max |fixed - float|: action ").put_sci(action).put(", model ").put_sci(model).put('\n');
}

bool wanted(int argc, char** argv, const char* group) {
  if (argc <= 1) return true;
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], group) == 0) return true;
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  static const char* const kGroups[] = {"blob", "limits", "fast_tanh", "clamps", "fixed", "clock"};
  for (int i = 1; i < argc; ++i) {
    bool known = false;
    for (const char* g : kGroups) known = known || std::strcmp(argv[i], g) == 0;
    if (!known) {
      g_out.put("selftest: unknown group '").put(argv[i]).put("' (blob, limits, fast_tanh, clamps, fixed, clock)\n");
      return 2;
    }
  }
  serialise(make_params(), g_valid);
  if (wanted(argc, argv, "blob")) test_blob();
  if (wanted(argc, argv, "limits")) test_limits();
  if (wanted(argc, argv, "fast_tanh")) test_fast_tanh();
  if (wanted(argc, argv, "clamps")) test_clamps();
  if (wanted(argc, argv, "fixed")) test_fixed();
  if (wanted(argc, argv, "clock")) test_clock();
  g_out.put(g_failures == 0 ? "PASS" : "FAIL")
      .put(": ")
      .put_uint(g_checks - g_failures)
      .put(" of ")
      .put_uint(g_checks)
      .put(" checks passed\n");
  g_out.flush();
  return g_failures == 0 ? 0 : 1;
}
