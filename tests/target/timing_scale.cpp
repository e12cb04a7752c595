// Scale study: exact instruction counts (perf_harness.hpp, method at the top
// of timing.cpp) of the action network and of the full tick for n = 2, 4, 8
// states and hidden sizes 8, 16, 32 (action, critic and model networks all
// that wide; m = 1), each over 64 nominal states. tests/target/perf_report.py
// (`scale`) fits the counts against the number of network weights the tick
// evaluates and writes reports/scale.json.
#include <cstdint>

#include "adp/controller.hpp"
#include "adp/params.hpp"
#include "perf_harness.hpp"
#include "perf_params.hpp"

namespace {

using adp::hal::cortex_m::Console;
using adp::hal::cortex_m::SysTickClock;
namespace harness = adp::perf::harness;

Console g_out;

template <int N>
struct Backend {
  float x[N] = {};
  float v[1] = {};
  adp::Telemetry<N, 1> last{};
  std::uint32_t now() noexcept { return SysTickClock::now(); }
  void read_state(float* out) noexcept {
    for (int i = 0; i < N; ++i) out[i] = x[i];
  }
  void write_command(const float* cmd) noexcept { v[0] = cmd[0]; }
  void record(const adp::Telemetry<N, 1>& t) noexcept { last = t; }
};

template <class S>
struct Case {
  static constexpr int n = S::n;
  static constexpr std::size_t kBlobBytes = adp::blob::total_bytes(S::dims());
  static inline std::uint8_t blob[kBlobBytes];
  static inline Backend<n> backend;
  static inline adp::Controller<S, Backend<n>> controller{backend};
  static inline float xn[n];
  static inline float y[1];

  __attribute__((noinline)) static void network() noexcept { controller.params().action.forward(xn, y); }
  __attribute__((noinline)) static void tick() noexcept { controller.tick(); }

  static bool run() noexcept {
    adp::perf::serialise<S>(adp::perf::make_params<S>(20240607u), adp::perf::make_adaptation<S::m>(), blob);
    if (controller.init(blob, kBlobBytes) != adp::blob::Status::Ok) {
      g_out.put("scale: blob refused for n=").put_uint(n).put('\n');
      return false;
    }
    using P = adp::Params<S>;
    const std::uint32_t action_weights = static_cast<std::uint32_t>(P::Action::weight_count);
    const std::uint32_t model_weights = static_cast<std::uint32_t>(P::Model::weight_count);
    std::uint32_t net_lo = ~0u, net_hi = 0, tick_lo = ~0u, tick_hi = 0;
    adp::perf::Lcg rng{5u};
    for (int k = 0; k < 64; ++k) {
      for (int i = 0; i < n; ++i) {
        backend.x[i] = 0.5f * rng.symmetric();
        xn[i] = 0.5f * backend.x[i];
      }
      const std::uint32_t a = harness::count(network), t = harness::count(tick);
      net_lo = a < net_lo ? a : net_lo;
      net_hi = a > net_hi ? a : net_hi;
      tick_lo = t < tick_lo ? t : tick_lo;
      tick_hi = t > tick_hi ? t : tick_hi;
    }
    g_out.put("scale n=")
        .put_uint(n)
        .put(" hidden=")
        .put_uint(S::action_hidden)
        .put(" action_weights=")
        .put_uint(action_weights)
        .put(" model_weights=")
        .put_uint(model_weights)
        .put(" network_min=")
        .put_uint(net_lo)
        .put(" network_max=")
        .put_uint(net_hi)
        .put(" tick_min=")
        .put_uint(tick_lo)
        .put(" tick_max=")
        .put_uint(tick_hi)
        .put('\n');
    return true;
  }
};

template <int N, int H>
using ScaleShape = adp::Shape<N, 1, H, H, H>;

}  // namespace

int main() {
  SysTickClock::start();
  if (!harness::calibrate(g_out)) {
    g_out.put("scale: calibration failed\n");
    return 1;
  }
  bool ok = true;
  ok = ok && Case<ScaleShape<2, 8>>::run() && Case<ScaleShape<2, 16>>::run() && Case<ScaleShape<2, 32>>::run();
  ok = ok && Case<ScaleShape<4, 8>>::run() && Case<ScaleShape<4, 16>>::run() && Case<ScaleShape<4, 32>>::run();
  ok = ok && Case<ScaleShape<8, 8>>::run() && Case<ScaleShape<8, 16>>::run() && Case<ScaleShape<8, 32>>::run();
  ok = ok && !harness::g_invalid;
  g_out.put(ok ? "DONE\n" : "FAILED\n");
  g_out.flush();
  return ok ? 0 : 1;
}
