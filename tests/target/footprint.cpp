// The minimal controller image whose size is the footprint budget: startup,
// the HAL (SysTick clock, semihosting exit), the controller and its blob in
// flash. No printf, no heap. It loads the blob and runs ticks on a fixed
// state sequence; the exit code says whether the controller armed (0) or
// refused the blob (1), so the image is checked to work, not only to link.
//
// With ADP_FOOTPRINT_FIXED (target_footprint_fixed) the controller runs the
// fixed-point network backend; with ADP_FOOTPRINT_ADAPTIVE
// (target_footprint_adaptive, target_footprint_adaptive_fixed) it adapts its
// dead-zone inverse online (adaptation.hpp).
//
// The blob comes from footprint_blob.inc, generated at build time by the
// timing image (`target_timing blob`), so no host tool is needed.
#include <cstdint>

#include "adp/controller.hpp"
#include "adp/hal/cortex_m/systick_clock.hpp"
#include "adp/params.hpp"
#if ADP_FOOTPRINT_FIXED
#include "adp/fixed_networks.hpp"
#endif

namespace {

using Shape = adp::PaperShape;
constexpr int n = Shape::n, m = Shape::m;

// The blob, in flash (.rodata).
extern "C" const std::uint8_t adp_footprint_blob[] = {
#include "footprint_blob.inc"
};

struct Backend {
  volatile float x[n] = {};
  volatile float v[m] = {};
  std::uint32_t now() noexcept { return adp::hal::cortex_m::SysTickClock::now(); }
  void read_state(float* out) noexcept {
    for (int i = 0; i < n; ++i) out[i] = x[i];
  }
  void write_command(const float* cmd) noexcept {
    for (int j = 0; j < m; ++j) v[j] = cmd[j];
  }
  void record(const adp::Telemetry<n, m>&) noexcept {}
};

Backend g_backend;
#if ADP_FOOTPRINT_FIXED
using Nets = adp::FixedNetworks;  // target_footprint_fixed, target_footprint_adaptive_fixed
#else
using Nets = adp::FloatNetworks;
#endif
#if ADP_FOOTPRINT_ADAPTIVE
adp::Controller<Shape, Backend, Nets, adp::DeadZoneAdaptation> g_controller{g_backend};
#else
adp::Controller<Shape, Backend, Nets> g_controller{g_backend};
#endif

}  // namespace

// The tick as the application calls it: the root of the stack measurement.
extern "C" __attribute__((noinline)) void adp_footprint_tick() noexcept { g_controller.tick(); }

int main() {
  adp::hal::cortex_m::SysTickClock::start();
  const auto s = g_controller.init(adp_footprint_blob, sizeof adp_footprint_blob);
  if (s != adp::blob::Status::Ok) return 1;
  float x = 0.5f;
  for (int k = 0; k < 100; ++k) {
    g_backend.x[0] = x;
    g_backend.x[1] = -x;
    x = 0.9f * x;
    adp_footprint_tick();
  }
  return g_controller.armed() ? 0 : 1;
}
