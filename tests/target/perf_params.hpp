// A valid parameter set and its blob for the timing and footprint images,
// built on the target without the host tools: deterministic weights from a
// fixed seed, identity-like scalings, and the inverse table of the paper's
// linear dead-zone (b = +-0.1, unit slope) over |u| <= 2, adaptation on.
// The blob follows blob_layout.hpp through Params::for_each_float and
// AdaptationSettings::for_each_float, and the images refuse to run unless
// blob::load (and the adaptive controller's init) accepts it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "adp/adaptation.hpp"
#include "adp/blob_layout.hpp"
#include "adp/params.hpp"

namespace adp::perf {

// 32-bit LCG (Numerical Recipes constants).
struct Lcg {
  std::uint32_t state;
  std::uint32_t next() noexcept { return state = state * 1664525u + 1013904223u; }
  // Uniform in [-1, 1).
  float symmetric() noexcept { return static_cast<float>(static_cast<std::int32_t>(next())) * (1.0f / 2147483648.0f); }
};

template <class S>
Params<S> make_params(std::uint32_t seed) noexcept {
  Params<S> p{};
  constexpr int n = S::n, m = S::m, L = S::lut_points;
  Lcg rng{seed};
  for (int i = 0; i < n; ++i) {
    p.state_scale[i] = 0.5f;
    p.envelope_min[i] = -4.0f;
    p.envelope_max[i] = 4.0f;
    p.model_out_scale[i] = 1.0f;
    p.residual_limit[i] = 1.0f;
    p.spike_limit[i] = 1.0f;
    p.bias_limit[i] = 1.0f;
    p.q[i * n + i] = 1.0f;
  }
  constexpr float kBand = 0.1f, kOutput = 2.0f, kR = 0.05f;
  for (int j = 0; j < m; ++j) {
    p.action_out_scale[j] = kOutput;
    p.command_min[j] = -1.5f;
    p.command_max[j] = 1.5f;
    p.r[j * m + j] = kR;
    auto& t = p.table[j];
    t.u_min = -kOutput;
    t.u_max = kOutput;
    t.r_diag = kR;
    for (int i = 0; i < L; ++i) {
      const float u = kOutput * static_cast<float>(i) / static_cast<float>(L - 1);
      t.v_pos[i] = kBand + u;
      t.v_neg[i] = -kBand - u;
      t.w_pos[i] = 2.0f * kR * (kBand * u + 0.5f * u * u);
      t.w_neg[i] = t.w_pos[i];
    }
  }
  p.gamma = 0.35f;
  for (auto& w : p.action.layer.w) w = 2.0f * rng.symmetric();
  for (auto& b : p.action.layer.b) b = 0.5f * rng.symmetric();
  for (auto& w : p.action.rest.layer.w) w = 2.0f * rng.symmetric();
  for (auto& b : p.action.rest.layer.b) b = 0.1f * rng.symmetric();
  for (auto& w : p.critic.layer.w) w = 0.5f * rng.symmetric();
  for (auto& b : p.critic.layer.b) b = 0.1f * rng.symmetric();
  for (auto& w : p.critic.rest.layer.w) w = 0.5f * rng.symmetric();
  for (auto& b : p.critic.rest.layer.b) b = 0.1f * rng.symmetric();
  p.critic_out_scale = 10.0f;
  p.critic_out_offset = 0.2f;
  for (int i = 0; i < n + m; ++i) p.model_in_scale[i] = 0.5f;
  for (auto& w : p.model.layer.w) w = 0.5f * rng.symmetric();
  for (auto& b : p.model.layer.b) b = 0.1f * rng.symmetric();
  for (auto& w : p.model.rest.layer.w) w = 0.1f * rng.symmetric();
  for (auto& b : p.model.rest.layer.b) b = 0.01f * rng.symmetric();
  p.monitor_ticks[kResidualPersist] = 3.0f;
  p.monitor_ticks[kFaultClear] = 5.0f;
  p.monitor_ticks[kStuckWindow] = 10.0f;
  p.monitor_ticks[kTickBudget] = 1.0e7f;
  p.monitor_ticks[kBiasWindow] = 8.0f;
  p.fault_report_only = 0.0f;
  p.real_time[kSamplePeriod] = 0.05f;
  p.real_time[kTelemetryDecimation] = 1.0f;
  p.real_time[kLinkBaud] = 115200.0f;
  return p;
}

inline void put_le(std::uint8_t* p, std::uint32_t v, int bytes) noexcept {
  for (int k = 0; k < bytes; ++k) p[k] = static_cast<std::uint8_t>((v >> (8 * k)) & 0xFFu);
}

// Adaptation on for the parameters above (the adaptive images): gains in
// [0.5, 1.5], each breakpoint free to move by half of itself.
template <int M>
AdaptationSettings<M> make_adaptation() noexcept {
  AdaptationSettings<M> a = adaptation_off<M>();
  a.setting(kAdaptEnabled) = 1.0f;
  for (int j = 0; j < M; ++j)
    for (int s = 0; s < 2; ++s) {
      float* r = a.range(j);
      r[kGainMin + 2 * s] = 0.5f;
      r[kGainMax + 2 * s] = 1.5f;
      r[kShiftMin + 2 * s] = -0.05f;
      r[kShiftMax + 2 * s] = 0.05f;
    }
  return a;
}

// Writes the blob of `params` and `adaptation` to out[blob::total_bytes(S::dims())].
template <class S>
void serialise(Params<S> params, AdaptationSettings<S::m> adaptation, std::uint8_t* out) noexcept {
  const blob::Dims d = S::dims();
  const std::size_t total = blob::total_bytes(d);
  put_le(out, blob::kMagic, 4);
  put_le(out + 4, blob::kVersion, 2);
  put_le(out + 6, blob::kHeaderBytes, 2);
  put_le(out + 8, static_cast<std::uint32_t>(total), 4);
  const std::uint16_t dims[6] = {d.n_states,      d.m_inputs,     d.action_hidden,
                                 d.critic_hidden, d.model_hidden, d.lut_points};
  for (int i = 0; i < 6; ++i) put_le(out + 12 + 2 * i, dims[i], 2);
  std::uint8_t* p = out + blob::kHeaderBytes;
  auto put = [&](float& v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    put_le(p, bits, 4);
    p += 4;
  };
  params.for_each_float([&](blob::Section, int, float& v) { put(v); });
  adaptation.for_each_float([&](int, float& v) { put(v); });
  for (std::size_t k = 0; k < blob::kProvenanceBytes; ++k) p[k] = 0;  // no provenance
  put_le(out + total - blob::kCrcBytes, blob::crc32(out, total - blob::kCrcBytes), 4);
}

}  // namespace adp::perf
