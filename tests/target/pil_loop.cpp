// Processor in the loop: the firmware Controller on the target, in closed
// loop with the simulated plant and its true dead-zone computed on the
// target in double precision (rdimon runtime, label `pil`).
//
//   pil_loop <params.bin> <plant> <dead-zone> <x0> <steps>
//     params.bin  parameter blob, read from the host through semihosting
//                 (a relative path is relative to QEMU's working directory)
//     plant       example1 | pendulum
//     dead-zone   b_l,b_r,s_l,a_l,c_l,s_r,a_r,c_r of the true actuator
//     x0          x1,x2
//     steps       number of control ticks
//
// Per tick k: the controller ticks (its sensor reads x_k cast to float,
// it writes the command v_k), then u_k = Phi(v_k) in double and
// x_{k+1} = f(x_k) + g(x_k) u_k in double. Prints the trajectory on stdout
// as CSV `k,x1,x2,v,u` (x and u with 17 significant digits, v exactly as
// the float it is), a one-line summary on stderr, and exits 0; on a bad
// argument, an unreadable blob or a refused blob it prints the reason on
// stderr and exits 2, 3 or 4.
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "adp/blob_layout.hpp"
#include "adp/controller.hpp"
#include "adp/fault.hpp"
#include "adp/hal/cortex_m/systick_clock.hpp"
#include "adp/params.hpp"
#include "adp/sim/models.hpp"
#include "adp/telemetry.hpp"

namespace {

using Shape = adp::PaperShape;
constexpr int n = Shape::n, m = Shape::m;
using Record = adp::Telemetry<n, m>;
using adp::hal::cortex_m::SysTickClock;
namespace models = adp::sim::models;

constexpr int kUsage = 2, kBadBlobFile = 3, kRefused = 4;

// The target HAL backend of the loop: the true state lives here in double.
struct PilBackend {
  double x[n] = {};
  float v[m] = {};
  std::uint32_t writes = 0;
  std::uint32_t max_tick_duration = 0;
  std::uint32_t fault_ticks = 0;
  Record last{};

  std::uint32_t now() noexcept { return SysTickClock::now(); }
  void read_state(float* out) noexcept {
    for (int i = 0; i < n; ++i) out[i] = static_cast<float>(x[i]);
  }
  void write_command(const float* cmd) noexcept {
    for (int j = 0; j < m; ++j) v[j] = cmd[j];
    ++writes;
  }
  void record(const Record& t) noexcept {
    last = t;
    max_tick_duration = t.tick_duration > max_tick_duration ? t.tick_duration : max_tick_duration;
    fault_ticks += t.fault != 0u ? 1u : 0u;
  }
};

// pil_loop_adaptive (ADP_PIL_ADAPTIVE): the adaptive controller, learning
// from the model residual; its summary line ends with the final estimates.
#ifdef ADP_PIL_ADAPTIVE
using Adapt = adp::DeadZoneAdaptation;
#else
using Adapt = adp::NoAdaptation;
#endif

PilBackend g_backend;
adp::Controller<Shape, PilBackend, adp::FloatNetworks, Adapt> g_controller{g_backend};
// One byte more than a blob of this shape, so an oversized file is seen.
constexpr std::size_t kBlobBytes = adp::blob::total_bytes(Shape::dims());
std::uint8_t g_blob[kBlobBytes + 1];

// Parses exactly `count` comma-separated numbers.
bool parse_list(const char* text, double* out, int count) {
  const char* p = text;
  for (int i = 0; i < count; ++i) {
    char* end = nullptr;
    errno = 0;
    out[i] = std::strtod(p, &end);
    if (end == p || errno != 0) return false;
    const char want = i + 1 < count ? ',' : '\0';
    if (*end != want) return false;
    p = end + 1;
  }
  return true;
}

bool parse_steps(const char* text, long& steps) {
  char* end = nullptr;
  errno = 0;
  steps = std::strtol(text, &end, 10);
  return end != text && *end == '\0' && errno == 0 && steps >= 0 && steps <= 10000000;
}

template <class Plant>
void run(const models::DeadZoneParams<double>& dead_zone, long steps) {
  static_assert(Plant::n == n && Plant::m == m, "plant shape must match the controller");
  std::printf("k,x1,x2,v,u\n");
  for (long k = 0; k < steps; ++k) {
    g_controller.tick();
    const double u[m] = {models::dead_zone_output(dead_zone, static_cast<double>(g_backend.v[0]))};
    std::printf("%ld,%.17g,%.17g,%.9g,%.17g\n", k, g_backend.x[0], g_backend.x[1], static_cast<double>(g_backend.v[0]),
                u[0]);
    double x_next[n];
    Plant::step(g_backend.x, u, x_next);
    for (int i = 0; i < n; ++i) g_backend.x[i] = x_next[i];
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr,
                 "usage: pil_loop <params.bin> <example1|pendulum> <b_l,b_r,s_l,a_l,c_l,s_r,a_r,c_r> "
                 "<x1,x2> <steps>\n");
    return kUsage;
  }
  const char* path = argv[1];
  const char* plant = argv[2];
  double dz[8];
  if (!parse_list(argv[3], dz, 8)) {
    std::fprintf(stderr, "pil_loop: dead-zone '%s' is not 8 comma-separated numbers\n", argv[3]);
    return kUsage;
  }
  const models::DeadZoneParams<double> dead_zone{dz[0], dz[1], dz[2], dz[3], dz[4], dz[5], dz[6], dz[7]};
  if (!(dead_zone.b_l <= 0.0 && dead_zone.b_r >= 0.0)) {
    std::fprintf(stderr, "pil_loop: dead band [%g, %g] does not contain 0\n", dead_zone.b_l, dead_zone.b_r);
    return kUsage;
  }
  if (!parse_list(argv[4], g_backend.x, n)) {
    std::fprintf(stderr, "pil_loop: x0 '%s' is not %d comma-separated numbers\n", argv[4], n);
    return kUsage;
  }
  long steps = 0;
  if (!parse_steps(argv[5], steps)) {
    std::fprintf(stderr, "pil_loop: steps '%s' is not a count\n", argv[5]);
    return kUsage;
  }
  const bool example1 = std::strcmp(plant, "example1") == 0;
  const bool pendulum = std::strcmp(plant, "pendulum") == 0;
  if (!example1 && !pendulum) {
    std::fprintf(stderr, "pil_loop: unknown plant '%s' (example1, pendulum)\n", plant);
    return kUsage;
  }

  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) {
    std::fprintf(stderr, "pil_loop: cannot open %s\n", path);
    return kBadBlobFile;
  }
  const std::size_t size = std::fread(g_blob, 1, sizeof g_blob, f);
  const bool read_error = std::ferror(f) != 0;
  std::fclose(f);
  if (read_error) {
    std::fprintf(stderr, "pil_loop: cannot read %s\n", path);
    return kBadBlobFile;
  }

  SysTickClock::start();
  const adp::blob::Status status = g_controller.init(g_blob, size);
  if (status != adp::blob::Status::Ok) {
    std::fprintf(stderr, "pil_loop: %s refused: %s (status %u)\n", path, adp::blob::status_name(status),
                 static_cast<unsigned>(status));
    return kRefused;
  }

  if (example1) run<models::Example1>(dead_zone, steps);
  else run<models::Pendulum>(dead_zone, steps);

  std::fflush(stdout);
  std::fprintf(stderr,
               "pil_loop: %ld ticks on %s, %lu commands, tick duration max %lu SysTick counts, "
               "%lu ticks with a fault, last fault: %s\n",
               steps, plant, static_cast<unsigned long>(g_backend.writes),
               static_cast<unsigned long>(g_backend.max_tick_duration),
               static_cast<unsigned long>(g_backend.fault_ticks),
               adp::fault_name(static_cast<adp::FaultCode>(g_backend.last.fault)));
#ifdef ADP_PIL_ADAPTIVE
  // The adapted breakpoints are the table's plus the shifts.
  const auto& a = g_controller.adaptation();
  const auto& t = g_controller.params().table[0];
  std::fprintf(stderr,
               "pil_loop: final estimates gain_l=%.9g gain_r=%.9g b_l=%.9g b_r=%.9g (table b_l=%.9g b_r=%.9g)\n",
               static_cast<double>(a.gain(0, 0)), static_cast<double>(a.gain(0, 1)),
               static_cast<double>(t.v_neg[0]) + static_cast<double>(a.shift(0, 0)),
               static_cast<double>(t.v_pos[0]) + static_cast<double>(a.shift(0, 1)), static_cast<double>(t.v_neg[0]),
               static_cast<double>(t.v_pos[0]));
#endif
  return 0;
}
