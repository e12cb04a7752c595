// Dead-zone inverse as a lookup table over the actuator output u.
//
// Each side of the dead band has its own uniform grid of L nodes starting at
// u = 0: node 0 of the positive side holds b_r (the command where the output
// starts to rise), node 0 of the negative side holds b_l. u = 0 itself maps to
// the command 0. Lookup is O(1): one division for the cell index, one linear
// interpolation; both sides are handled by selecting a table pointer, so the
// work does not depend on u. Every select and clamp is branch-free
// (detail::select and detail::clamp_nan_low, activation.hpp): the same
// instructions run for every u, NaN included.
//
// The same grid carries W(u) = 2 R_jj int_0^u Phi^-1(s) ds. Between nodes the
// inverse is linear, so W is integrated exactly as a quadratic in the cell.
#pragma once

#include <cstdint>

#include "adp/branchless.hpp"

namespace adp {

template <int L>
struct InverseTable {
  static_assert(L >= 2, "an inverse table needs at least two nodes per side");
  static constexpr int points = L;

  float u_min;   // < 0: most negative output covered
  float u_max;   // > 0
  float r_diag;  // R_jj of this input, for the in-cell W integral
  float v_pos[L], v_neg[L];
  float w_pos[L], w_neg[L];

  struct Lookup {
    float v;  // command that makes the dead-zone output u
    float w;  // W(u)
  };

  // The lookup and the slope du/dv of the dead-zone (the inverse of the
  // table's slope) in u's cell, > 0 on both sides of a validated table: the
  // adaptive inverse (adaptation.hpp) needs it; lookup() does not compute it.
  struct SlopedLookup {
    float v;
    float w;
    float du_dv;
    float u;  // u as clamped to [u_min, u_max] (a NaN as u_min)
  };

  // u is clamped to [u_min, u_max] (a NaN becomes u_min; callers flag it).
  Lookup lookup(float u) const noexcept {
    const Cell c = cell<false>(u);
    return Lookup{c.v, c.w};
  }
  SlopedLookup lookup_sloped(float u) const noexcept {
    const Cell c = cell<true>(u);
    return SlopedLookup{c.v, c.w, c.du_dv, c.u};
  }

 private:
  struct Cell {
    float v, w, du_dv, u;
  };

  template <bool Slope>
  Cell cell(float u) const noexcept {
    using detail::clamp_nan_low;
    using detail::select;
    constexpr float kLast = static_cast<float>(L - 1);
    constexpr float kInvLast = 1.0f / kLast;
    u = clamp_nan_low(u, u_min, u_max);
    // The sign and zero tests on the bit pattern: integer compares.
    const std::int32_t ub = bits_of(u);
    const bool pos = ub > 0;                   // u > 0
    const bool zero = (ub & 0x7fffffff) == 0;  // u == +-0
    const float step = select(pos, u_max, -u_min) * kInvLast;
    const float mag = select(pos, u, -u);
    // step > 0 for a validated table; 0 / 0 (an all-zero table) gives NaN,
    // which the clamp turns into cell 0.
    const float a = clamp_nan_low(mag / step, 0.0f, kLast);
    int i = static_cast<int>(a);
    i = i < L - 2 ? i : L - 2;
    const float t = a - static_cast<float>(i);
    const float* vt = pos ? v_pos : v_neg;
    const float* wt = pos ? w_pos : w_neg;
    const float v0 = vt[i], dv = vt[i + 1] - v0;
    const float v = v0 + t * dv;
    // dW/du = 2 R v on the positive side; on the negative side u decreases
    // as the grid index grows, so the cell integral changes sign.
    const float scale = select(pos, 2.0f, -2.0f) * r_diag * step;
    const float w = wt[i] + scale * (t * v0 + 0.5f * t * t * dv);
    float du_dv = 0.0f;
    // v rises with the grid index on the positive side and falls on the
    // negative one, where u falls too: du/dv = step / |dv| on both.
    if constexpr (Slope) du_dv = step / __builtin_fabsf(dv);
    return Cell{select(zero, 0.0f, v), select(zero, 0.0f, w), du_dv, u};
  }

  static std::int32_t bits_of(float f) noexcept { return static_cast<std::int32_t>(detail::float_bits(f)); }
};

}  // namespace adp
