// The fixed-point network backend in the timing image (Armv6-M; see
// timing.cpp and perf_timing.hpp): a controller with FixedNetworks and the
// three measured calls, in a translation unit of their own.
#include <cstddef>
#include <cstdint>

#include "adp/controller.hpp"
#include "adp/fixed_networks.hpp"
#include "perf_timing.hpp"

namespace {

constexpr int n = adp::perf::TimingShape::n, m = adp::perf::TimingShape::m;
adp::perf::TimingBackend g_backend;
adp::Controller<adp::perf::TimingShape, adp::perf::TimingBackend, adp::FixedNetworks> g_controller{g_backend};
float g_xn[n];
float g_y[m];

}  // namespace

namespace adp::perf::timing_fixed {

blob::Status init(const std::uint8_t* blob, std::size_t size) noexcept { return g_controller.init(blob, size); }

void set_state(const float* x, const float* xn) noexcept {
  for (int i = 0; i < n; ++i) {
    g_backend.x[i] = x[i];
    g_xn[i] = xn[i];
  }
}

__attribute__((noinline)) void network_call() noexcept { g_controller.networks().action_network().forward(g_xn, g_y); }

__attribute__((noinline)) void policy_call() noexcept { adp::perf::fixed_policy_path<g_backend, g_controller>(); }

__attribute__((noinline)) void tick_call() noexcept { g_controller.tick(); }

std::size_t controller_bytes() noexcept { return sizeof g_controller; }

}  // namespace adp::perf::timing_fixed
