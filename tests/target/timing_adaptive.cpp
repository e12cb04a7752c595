// The adaptive controller (adaptation.hpp) in the timing image: its full
// tick on the same blob (adaptation on) and states as the float controller's
// (timing.cpp), in a translation unit of its own so that the other figures
// stay those of the image without it (as timing_fixed.cpp does for the
// fixed-point backend). On Armv6-M (ADP_TIMING_ADAPTIVE_FIXED) it runs the
// fixed-point networks, the adaptive build for a part without an FPU;
// elsewhere the float ones. Its sink keeps the whole record, the estimates
// included.
#include <cstddef>
#include <cstdint>

#include "adp/adaptation.hpp"
#include "adp/controller.hpp"
#include "adp/fixed_networks.hpp"
#include "perf_timing.hpp"

namespace {

constexpr int n = adp::perf::TimingShape::n, m = adp::perf::TimingShape::m;
#if ADP_TIMING_ADAPTIVE_FIXED
using Nets = adp::FixedNetworks;
#else
using Nets = adp::FloatNetworks;
#endif

struct AdaptiveBackend : adp::perf::TimingBackend {
  adp::AdaptationRecord<m> last_adaptation{};
  void record(const adp::AdaptiveTelemetry<n, m>& t) noexcept {
    last = t;
    last_adaptation = t.adaptation;
  }
};

AdaptiveBackend g_backend;
adp::Controller<adp::perf::TimingShape, AdaptiveBackend, Nets, adp::DeadZoneAdaptation> g_controller{g_backend};

}  // namespace

namespace adp::perf::timing_adaptive {

blob::Status init(const std::uint8_t* blob, std::size_t size) noexcept { return g_controller.init(blob, size); }

void set_state(const float* x) noexcept {
  for (int i = 0; i < n; ++i) g_backend.x[i] = x[i];
}

__attribute__((noinline)) void tick_call() noexcept { g_controller.tick(); }

std::size_t controller_bytes() noexcept { return sizeof g_controller; }

// The parameters the controller holds: the blob's, its Adaptation section
// included.
std::size_t params_bytes() noexcept { return sizeof(Params<TimingShape>) + sizeof(AdaptationSettings<m>); }

}  // namespace adp::perf::timing_adaptive
