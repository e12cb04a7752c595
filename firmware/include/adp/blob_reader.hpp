// Reads and validates a parameter blob into Params<S>. Never reads past
// `size` bytes; on any failure the output is left in an unspecified but
// finite-free-of-use state and the caller must not arm.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "adp/blob_layout.hpp"
#include "adp/branchless.hpp"
#include "adp/config.hpp"
#include "adp/fault.hpp"
#include "adp/params.hpp"

namespace adp::blob {

inline std::uint16_t read_u16(const std::uint8_t* p) noexcept { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
inline std::uint32_t read_u32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

// Copies `count` little-endian floats from p to dst; false if any is not
// finite. Out of line: the reader calls it once per section, which keeps the
// boot code small (inlined into every section it was 5.6 KB at -O3).
bool read_floats(const std::uint8_t* p, float* dst, int count) noexcept;

// Header fields only; the caller checks them against what it was built for.
struct Header {
  std::uint32_t magic;
  std::uint16_t version;
  std::uint16_t header_bytes;
  std::uint32_t total_bytes;
  Dims dims;
};

inline Status read_header(const std::uint8_t* data, std::size_t size, Header& h) noexcept {
  if (data == nullptr || size < kHeaderBytes + kCrcBytes) return Status::TooShort;
  h.magic = read_u32(data);
  h.version = read_u16(data + 4);
  h.header_bytes = read_u16(data + 6);
  h.total_bytes = read_u32(data + 8);
  h.dims = Dims{read_u16(data + 12), read_u16(data + 14), read_u16(data + 16),
                read_u16(data + 18), read_u16(data + 20), read_u16(data + 22)};
  if (h.magic != kMagic) return Status::BadMagic;
  if (h.version != kVersion) return Status::BadVersion;
  if (h.header_bytes != kHeaderBytes) return Status::BadHeaderSize;
  if (h.total_bytes != size) return Status::BadLength;
  if (total_bytes(h.dims) != size) return Status::BadLength;
  const std::uint32_t stored = read_u32(data + size - kCrcBytes);
  if (crc32(data, size - kCrcBytes) != stored) return Status::BadCrc;
  return Status::Ok;
}

inline bool same_dims(const Dims& a, const Dims& b) noexcept {
  return a.n_states == b.n_states && a.m_inputs == b.m_inputs && a.action_hidden == b.action_hidden &&
         a.critic_hidden == b.critic_hidden && a.model_hidden == b.model_hidden && a.lut_points == b.lut_points;
}

// Semantic checks on values that all passed the finiteness check.
template <class S>
ADP_BOOT Status check_values(const Params<S>& p) noexcept {
  constexpr int n = S::n, m = S::m, L = S::lut_points;
  for (int i = 0; i < n; ++i) {
    if (!(p.envelope_min[i] < p.envelope_max[i])) return Status::BadRange;
    if (!(p.state_scale[i] > 0.0f)) return Status::BadRange;
    if (!(p.model_out_scale[i] > 0.0f)) return Status::BadRange;
    if (!(p.residual_limit[i] > 0.0f) || !(p.spike_limit[i] > 0.0f) || !(p.bias_limit[i] > 0.0f))
      return Status::BadRange;
    if (!(p.q[i * n + i] >= 0.0f)) return Status::BadRange;
  }
  for (int i = 0; i < n + m; ++i)
    if (!(p.model_in_scale[i] > 0.0f)) return Status::BadRange;
  if (!(p.gamma > 0.0f && p.gamma <= 1.0f)) return Status::BadRange;
  if (!(p.critic_out_scale > 0.0f)) return Status::BadRange;
  if (!(p.critic_out_offset >= 0.0f && p.critic_out_offset < 1.0f)) return Status::BadRange;
  // Only faults whose reading is still usable may keep the loop running:
  // a model mismatch (the actuator or plant changed) and a late tick.
  {
    constexpr std::uint32_t allowed = fault_bit(FaultCode::ModelResidual) | fault_bit(FaultCode::DeadlineMiss);
    const float f = p.fault_report_only;
    if (!(f >= 0.0f && f < 256.0f) || static_cast<float>(static_cast<std::uint32_t>(f)) != f ||
        (static_cast<std::uint32_t>(f) & ~allowed) != 0u)
      return Status::BadRange;
  }
  for (int k = 0; k < kMonitorTickCount; ++k) {
    const float t = p.monitor_ticks[k];
    if (!(t >= 1.0f && t <= 1.0e7f) || static_cast<float>(static_cast<std::int32_t>(t)) != t) return Status::BadRange;
  }
  for (int j = 0; j < m; ++j) {
    const auto& t = p.table[j];
    if (!(p.r[j * m + j] > 0.0f) || t.r_diag != p.r[j * m + j]) return Status::BadRange;
    if (!(t.u_min < 0.0f && t.u_max > 0.0f)) return Status::BadRange;
    if (!(p.command_min[j] < p.command_max[j])) return Status::BadRange;
    if (!(p.action_out_scale[j] > 0.0f)) return Status::BadRange;
    // The dead band [b_l, b_r] contains the neutral command; the tables rise
    // (fall) strictly away from it and end inside the command limits.
    if (!(t.v_neg[0] <= p.command_neutral[j] && p.command_neutral[j] <= t.v_pos[0])) return Status::NotMonotone;
    if (!(t.v_neg[0] <= 0.0f && t.v_pos[0] >= 0.0f)) return Status::NotMonotone;
    if (!(p.command_min[j] <= p.command_neutral[j] && p.command_neutral[j] <= p.command_max[j]))
      return Status::BadRange;
    if (!(t.w_pos[0] == 0.0f && t.w_neg[0] == 0.0f)) return Status::NotMonotone;
    for (int i = 1; i < L; ++i) {
      if (!(t.v_pos[i] > t.v_pos[i - 1]) || !(t.v_neg[i] < t.v_neg[i - 1])) return Status::NotMonotone;
      if (!(t.w_pos[i] >= t.w_pos[i - 1]) || !(t.w_neg[i] >= t.w_neg[i - 1])) return Status::NotMonotone;
    }
  }
  return Status::Ok;
}

// Full load: header, shapes against S, CRC, every float finite, then values.
template <class S>
ADP_BOOT Status load(const std::uint8_t* data, std::size_t size, Params<S>& out) noexcept {
  Header h{};
  const Status hs = read_header(data, size, h);
  if (hs != Status::Ok) return hs;
  if (!same_dims(h.dims, S::dims())) return Status::ShapeMismatch;
  const std::uint8_t* p = data + kHeaderBytes;
  bool finite = true;
  out.for_each_section([&](Section, int, float* dst, int count) {
    finite = read_floats(p, dst, count) && finite;
    p += 4 * static_cast<std::size_t>(count);
  });
  if (!finite) return Status::NonFinite;
  for (int j = 0; j < S::m; ++j) out.table[j].r_diag = out.r[j * S::m + j];
  return check_values(out);
}

}  // namespace adp::blob
