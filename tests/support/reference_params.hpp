// A valid, deterministic parameter set for tests that need a controller to
// boot: small pseudo-random network weights from a seed, and an inverse
// table built from a true dead-zone (so the table is exact at its nodes).
// Passes every check of blob::load.
//
//   auto p = adp::test::reference_params<adp::PaperShape>(dz, -2.0, 2.0, 7);
//   std::vector<std::uint8_t> blob = adp::test::reference_blob(p);
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "blob_io.hpp"

namespace adp::test {

// splitmix64: the same stream on every platform and standard library.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [-1, 1), exactly representable (53-bit grid).
  double symmetric() { return static_cast<double>(next() >> 11) * 0x1.0p-52 - 1.0; }

 private:
  std::uint64_t s_;
};

// The largest float <= x, and the smallest float >= x.
inline float float_at_most(double x) {
  float f = static_cast<float>(x);
  if (static_cast<double>(f) > x) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}
inline float float_at_least(double x) {
  float f = static_cast<float>(x);
  if (static_cast<double>(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

// Fills one input's inverse table from the true dead-zone dz on the command
// range [v_lo, v_hi] (floats, so the range the firmware can command is the
// range the table covers): u_max = Phi(v_hi) and u_min = Phi(v_lo) rounded
// inward, nodes v = Phi^-1(u_i), W nodes from DeadZone::utility with r.
template <int L>
void fill_inverse_table(InverseTable<L>& t, const sim::DeadZone& dz, float v_lo, float v_hi, float r) {
  const double lo = v_lo, hi = v_hi;
  if (!(dz.b_l <= 0.0 && dz.b_r >= 0.0)) throw std::invalid_argument("reference table: dead band must contain 0");
  if (!(lo < dz.b_l && dz.b_r < hi)) throw std::invalid_argument("reference table: range must span the band");
  if (!dz.monotone_on(lo, hi)) throw std::invalid_argument("reference table: dead-zone not monotone on the range");
  t.u_max = float_at_most(dz.output(hi));
  t.u_min = float_at_least(dz.output(lo));
  t.r_diag = r;
  t.v_pos[0] = static_cast<float>(dz.b_r);
  t.v_neg[0] = static_cast<float>(dz.b_l);
  t.w_pos[0] = 0.0f;
  t.w_neg[0] = 0.0f;
  for (int i = 1; i < L; ++i) {
    const double up = static_cast<double>(t.u_max) * i / (L - 1);
    const double un = static_cast<double>(t.u_min) * i / (L - 1);
    t.v_pos[i] = static_cast<float>(dz.inverse(up, lo, hi));
    t.v_neg[i] = static_cast<float>(dz.inverse(un, lo, hi));
    t.w_pos[i] = static_cast<float>(dz.utility(up, r, lo, hi));
    t.w_neg[i] = static_cast<float>(dz.utility(un, r, lo, hi));
  }
}

// The seed paper's cost (gamma = 0.35, Q = I, R = 0.05 I), state envelope
// [-5, 5]^n, unit normalisation, command limits [v_min, v_max] (rounded
// inward to float) on every input, all inputs with the same dead-zone dz.
// Weights are uniform pseudo-random from `seed`, scaled small (0.5 for
// weights, 0.1 for biases); the action network also leans every output
// against the last state (a damping term), so closed loops move. Monitors
// are set loose (residual and spike limits 1e3) so that the random model
// network does not trip them: tests of the monitors set their own.
template <class S>
Params<S> reference_params(const sim::DeadZone& dz, double v_min, double v_max, std::uint32_t seed) {
  constexpr int n = S::n, m = S::m, ha = S::action_hidden, hc = S::critic_hidden, hm = S::model_hidden;
  Params<S> p{};
  SplitMix64 rng(seed);
  auto fill = [&](float* a, int count, double scale) {
    for (int i = 0; i < count; ++i) a[i] = static_cast<float>(scale * rng.symmetric());
  };
  for (int i = 0; i < n; ++i) {
    p.state_offset[i] = 0.0f;
    p.state_scale[i] = 1.0f;
    p.envelope_min[i] = -5.0f;
    p.envelope_max[i] = 5.0f;
    p.model_out_offset[i] = 0.0f;
    p.model_out_scale[i] = 0.1f;
    p.residual_limit[i] = 1.0e3f;
    p.spike_limit[i] = 1.0e3f;
    p.bias_limit[i] = 1.0e3f;
  }
  p.gamma = 0.35f;
  for (int i = 0; i < n * n; ++i) p.q[i] = (i % (n + 1) == 0) ? 1.0f : 0.0f;
  for (int i = 0; i < m * m; ++i) p.r[i] = (i % (m + 1) == 0) ? 0.05f : 0.0f;

  const float v_lo = float_at_least(v_min), v_hi = float_at_most(v_max);
  for (int j = 0; j < m; ++j) {
    p.command_min[j] = v_lo;
    p.command_max[j] = v_hi;
    p.command_neutral[j] = 0.0f;
    fill_inverse_table(p.table[j], dz, v_lo, v_hi, p.r[j * m + j]);
    const float reach = p.table[j].u_max < -p.table[j].u_min ? p.table[j].u_max : -p.table[j].u_min;
    p.action_out_offset[j] = 0.0f;
    p.action_out_scale[j] = 0.8f * reach;
  }

  fill(p.action.layer.w, ha * n, 0.5);
  fill(p.action.layer.b, ha, 0.1);
  fill(p.action.rest.layer.w, m * ha, 0.5);
  fill(p.action.rest.layer.b, m, 0.1);
  for (int j = 0; j < m && j < ha; ++j) {
    p.action.layer.w[j * n + (n - 1)] += 1.0f;  // hidden unit j follows the last state
    p.action.rest.layer.w[j * ha + j] -= 1.5f;  // output j pushes against it
  }

  fill(p.critic.layer.w, hc * n, 0.5);
  fill(p.critic.layer.b, hc, 0.1);
  fill(p.critic.rest.layer.w, hc, 0.5);
  fill(p.critic.rest.layer.b, 1, 0.1);
  p.critic_out_scale = 1.0f;
  p.critic_out_offset = 0.2f;

  for (int i = 0; i < n + m; ++i) {
    p.model_in_offset[i] = 0.0f;
    p.model_in_scale[i] = 1.0f;
  }
  fill(p.model.layer.w, hm * (n + m), 0.5);
  fill(p.model.layer.b, hm, 0.1);
  fill(p.model.rest.layer.w, n * hm, 0.5);
  fill(p.model.rest.layer.b, n, 0.1);

  p.monitor_ticks[kResidualPersist] = 3.0f;
  p.monitor_ticks[kFaultClear] = 5.0f;
  p.monitor_ticks[kStuckWindow] = 50.0f;
  p.monitor_ticks[kTickBudget] = 100.0f;
  p.monitor_ticks[kBiasWindow] = 8.0f;
  p.fault_report_only = 0.0f;
  p.real_time[kSamplePeriod] = 0.05f;
  p.real_time[kTelemetryDecimation] = 1.0f;
  p.real_time[kLinkBaud] = 115200.0f;
  return p;
}

template <class S>
std::vector<std::uint8_t> reference_blob(const Params<S>& p) {
  return blobio::write(S::dims(), blobio::sections_of(p));
}

}  // namespace adp::test
