// Online estimation of the actuator's dead-zone: the adaptive inverse.
//
// The policy asks for an actuator output u and the blob's inverse table
// (identified offline) turns it into a command. When the dead-zone drifts
// after training (wear, temperature, load move the band's edges and the side
// gains), the firmware follows it with a small correction of each side of
// the band, per input:
//
//   Phi(v) ~ k_s Phi0(v - d_s),   s = left (v below the band) or right,
//
// Phi0 the identified dead-zone, k_s the side's gain and d_s its shift
// (command units; the adapted breakpoints are b_s + d_s). The inverse stays
// the table lookup plus two operations per side:
//
//   v = Phi0^-1(u / k_s) + d_s,   W(u) = k_s W0(u / k_s) + 2 R d_s u.
//
// What the estimator learns from: the actuator output the last command
// produced, u. Where the HAL measures it (read_actuator_output, see
// hal/include/adp/hal/interfaces.hpp) that reading is used. Otherwise it is
// inferred from the model network's residual r = x_k - x^_k and the model's
// derivative with respect to u, J = d x' / d u (n x m, from the same forward
// pass: input_gain in mlp.hpp): the output error e = u - u^ of the last
// command is the least-squares explanation of r along J,
// e = (J'J)^-1 J' r.
//
// Update: recursive least squares with forgetting and projection, one per
// side. Around the current estimates the error is linear in the
// corrections, e ~ psi' (dk, dd) with psi = (a, -k du/dv), a = u^ / k the
// table's argument and du/dv the identified dead-zone's slope there
// (InverseTable::lookup_sloped). In units of each range's half-width
// (w_k, w_d: the estimates' prior spread; a range of width 0 learns
// nothing), psi~ = (a w_k, -k du/dv w_d), with the side's covariance P
// (2 x 2) and the forgetting factor lambda:
//   K = P psi~ / (lambda + psi~' P psi~),  (k, d) += (w_k K_1, w_d K_2) e,
//   P = (P - K psi~' P) / lambda, scaled down to trace <= 2 p0,
// then each estimate is clamped to its range (the blob's Adaptation
// section). P starts at p0 I. The trace bound keeps P from winding up while
// a side is not excited (a loop at rest commands outputs near 0, which say
// little about the gain). A gradient step (NLMS) was tried first: with the
// shift's regressor near 1 and the gain's as small as the output, it let the
// shift take up a gain change and run to its edge (Example 1, breakpoints
// +30% and slopes -30%). Only the side the command was on learns; a command
// held at the safe state teaches nothing.
//
// Faults and adaptation kept apart:
//   - What the estimator can explain. For the command it was given, the output
//     error any dead-zone inside the ranges could produce lies in a box
//     [e_lo, e_hi] (the corners of the parameter box, linearised as above,
//     and no output of the wrong sign). The model-residual monitor tests the
//     residual left after the part of e inside that box has been taken out
//     along J: a residual off the input direction, or beyond what the
//     ranges allow, is tested as before.
//   - A sensor fault along the input direction looks, on its first tick,
//     like a step of the actuator; a dead-zone change comes back on the next
//     command, a wrong reading does not. So without a measured output the
//     part of e inside the box is taken out at once but kept pending: on the
//     next tick only what the new error confirms (same sign, the smaller
//     magnitude) counts as explained; the rest is put back into that tick's
//     tested residual (a sensor fault along J is caught one tick later, not
//     missed), and only the confirmed part is learnt from, one tick late.
//   - The edge of a range. An update that would carry an estimate past its
//     range adds to a score (an update that does not takes one off); each
//     such push with the score at the blob's edge ticks or above raises
//     FaultCode::AdaptationLimit on the next tick: the actuator is outside
//     what the ranges allow. (A held fault freezes the estimates, so the
//     pushes stop and the latch can clear; they resume with the first
//     update after it.)
//   - A held fault freezes the estimates (the controller passes ok = false);
//     a report-only one does not.
//   - init() (and a new blob through load()) restarts the estimates from the
//     blob's dead-zone: k = 1, d = 0.
//
// Constant work: every branch of the above is a select (detail::select,
// clamp_nan_low), indexed loads and stores pick the side, the loops are over
// n and m, so each tick runs the same instructions (tests/target/timing.cpp).
//
// Adaptation is a compile-time choice of the controller:
// Controller<S, Hal, Nets, DeadZoneAdaptation>. The default, NoAdaptation,
// has none of this code or state, and ignores the blob's Adaptation section.
#pragma once

#include <cstddef>
#include <cstdint>

#include "adp/blob_layout.hpp"
#include "adp/blob_reader.hpp"
#include "adp/branchless.hpp"
#include "adp/fault.hpp"
#include "adp/mlp.hpp"
#include "adp/params.hpp"
#include "adp/telemetry.hpp"

namespace adp {

// The blob's Adaptation section, in its order: the settings, then per input
// the ranges. Side 0 is the left (negative) side of the band, side 1 the
// right; range index = base + 2 * side.
enum AdaptSetting : int { kAdaptEnabled = 0, kAdaptForgetting = 1, kAdaptCovariance = 2, kAdaptEdgeTicks = 3 };
constexpr int kAdaptSettingCount = 4;
enum AdaptRange : int { kGainMin = 0, kGainMax = 1, kShiftMin = 4, kShiftMax = 5 };
constexpr int kAdaptRangeCount = 8;

template <int M>
struct AdaptationSettings {
  static constexpr int floats = kAdaptSettingCount + M * kAdaptRangeCount;
  float setting[kAdaptSettingCount];
  float range[M][kAdaptRangeCount];

  // f(index in section, float&) in blob order.
  template <class F>
  void for_each_float(F&& f) noexcept {
    int k = 0;
    for (float& v : setting) f(k++, v);
    for (auto& row : range)
      for (float& v : row) f(k++, v);
  }
};

// Adaptation off, the ranges holding the blob's dead-zone (gains 1, shifts
// 0): valid with any parameters blob::load accepts.
template <int M>
constexpr AdaptationSettings<M> adaptation_off() noexcept {
  AdaptationSettings<M> a{};
  a.setting[kAdaptEnabled] = 0.0f;
  a.setting[kAdaptForgetting] = 0.995f;
  a.setting[kAdaptCovariance] = 1.0f;
  a.setting[kAdaptEdgeTicks] = 3.0f;
  for (auto& r : a.range)
    for (int s = 0; s < 2; ++s) {
      r[kGainMin + 2 * s] = r[kGainMax + 2 * s] = 1.0f;
      r[kShiftMin + 2 * s] = r[kShiftMax + 2 * s] = 0.0f;
    }
  return a;
}

namespace blob {

// The Adaptation section against the parameters it goes with: the flag 0 or
// 1; the forgetting factor in [0.5, 1]; the initial covariance p0 in
// (0, 1e6]; the edge ticks an
// integer in [1, 1e7]; per input and side 0 < gain min <= 1 <= gain max <=
// 16 and shift min <= 0 <= shift max; every adapted band inside the command
// limits and around the neutral command (b_l + its largest shift <= neutral
// <= b_r + its smallest), so the safe command is inside the band of every
// dead-zone the ranges allow.
template <class S>
Status check_adaptation(const Params<S>& p, const AdaptationSettings<S::m>& a) noexcept {
  const float enabled = a.setting[kAdaptEnabled];
  if (!(enabled == 0.0f || enabled == 1.0f)) return Status::BadRange;
  const float lambda = a.setting[kAdaptForgetting], p0 = a.setting[kAdaptCovariance];
  if (!(lambda >= 0.5f && lambda <= 1.0f) || !(p0 > 0.0f && p0 <= 1.0e6f)) return Status::BadRange;
  const float edge = a.setting[kAdaptEdgeTicks];
  if (!(edge >= 1.0f && edge <= 1.0e7f) || static_cast<float>(static_cast<std::int32_t>(edge)) != edge)
    return Status::BadRange;
  for (int j = 0; j < S::m; ++j) {
    const float* r = a.range[j];
    for (int s = 0; s < 2; ++s) {
      if (!(r[kGainMin + 2 * s] > 0.0f && r[kGainMin + 2 * s] <= 1.0f)) return Status::BadRange;
      if (!(r[kGainMax + 2 * s] >= 1.0f && r[kGainMax + 2 * s] <= 16.0f)) return Status::BadRange;
      if (!(r[kShiftMin + 2 * s] <= 0.0f && r[kShiftMax + 2 * s] >= 0.0f)) return Status::BadRange;
    }
    const float b_l = p.table[j].v_neg[0], b_r = p.table[j].v_pos[0];
    const float neutral = p.command_neutral[j];
    if (!(b_l + r[kShiftMax] <= neutral && neutral <= b_r + r[kShiftMin + 2])) return Status::BadRange;
    if (!(b_l + r[kShiftMin] >= p.command_min[j] && b_r + r[kShiftMax + 2] <= p.command_max[j]))
      return Status::BadRange;
  }
  return Status::Ok;
}

// Reads the Adaptation section of a blob that blob::load has accepted into p
// (header, size and CRC checked there), then checks it.
template <class S>
Status load_adaptation(const std::uint8_t* data, std::size_t size, const Params<S>& p,
                       AdaptationSettings<S::m>& out) noexcept {
  constexpr std::size_t at = section_offset(Section::Adaptation, S::dims());
  constexpr int count = AdaptationSettings<S::m>::floats;
  static_assert(static_cast<std::size_t>(count) == section_size(Section::Adaptation, S::dims()),
                "AdaptationSettings must be the Adaptation section");
  if (data == nullptr || size < at + 4 * static_cast<std::size_t>(count)) return Status::TooShort;
  if (!read_floats(data + at, out.setting, count)) return Status::NonFinite;
  return check_adaptation(p, out);
}

}  // namespace blob

// The controller without adaptation: no state, no code.
struct NoAdaptation {
  static constexpr bool active = false;
  template <class S, bool Measured>
  struct For {};
};

struct DeadZoneAdaptation {
  static constexpr bool active = true;

  // Measured: the HAL measures the actuator output (no pending confirmation).
  template <class S, bool Measured>
  class For {
   public:
    static constexpr int n = S::n, m = S::m;

    // Reads and checks the blob's Adaptation section (the blob as accepted
    // by blob::load into p), then restarts the estimates from the blob's
    // dead-zone. This is the one call a new parameter set needs.
    blob::Status load(const std::uint8_t* data, std::size_t size, const Params<S>& p) noexcept {
      const blob::Status s = blob::load_adaptation(data, size, p, settings_);
      if (s != blob::Status::Ok) {
        settings_ = AdaptationSettings<m>{};
        reset();
        return s;
      }
      enabled_ = settings_.setting[kAdaptEnabled] == 1.0f;
      edge_ticks_ = static_cast<std::uint32_t>(settings_.setting[kAdaptEdgeTicks]);
      for (int j = 0; j < m; ++j) {
        const float width = p.table[j].v_pos[0] - p.table[j].v_neg[0];
        inv_width_[j] = width > 0.0f ? 1.0f / width : 0.0f;
      }
      reset();
      return s;
    }

    // The estimates back to the blob's dead-zone (k = 1, d = 0), nothing
    // pending, the edge score cleared.
    void reset() noexcept {
      const float p0 = settings_.setting[kAdaptCovariance];
      for (auto& c : ch_) {
        c = Channel{};
        for (int s = 0; s < 2; ++s) {
          c.p_kk[s] = c.p_dd[s] = p0;
          c.p_kd[s] = 0.0f;
        }
      }
      forget();
    }

    // Drops what is pending (the last commands' observation models, an
    // unconfirmed error) and the edge score, keeping the estimates: for a
    // restart of the monitors at a new state.
    void forget() noexcept {
      for (auto& c : ch_) {
        for (int q = 0; q < 2; ++q) c.psi_last[q] = c.psi_prev[q] = 0.0f;
        c.learn_last = c.learn_prev = false;
        c.box_lo = c.box_hi = 0.0f;
        c.candidate = 0.0f;
        c.side_last = c.side_prev = 0u;
      }
      for (int j = 0; j < m; ++j) confirmed_[j] = error_[j] = 0.0f;
      edge_score_ = 0u;
      pushed_ = false;
      adapting_ = 0u;
    }

    // Explains what it can of the model residual r (n floats, in place: on
    // return r is the residual the monitor tests). gain: J = d x'/d u, n x m
    // row-major; u_aimed: the output the last command aimed for (0 when it
    // was the safe one); u_read: the measured outputs (Measured only);
    // valid: r compares two valid readings (r is 0 otherwise).
    void explain(const float* gain, float* r, const float* u_aimed, const float* u_read, bool valid) noexcept {
      using detail::clamp_nan_low;
      using detail::select;
      float e[m];
      if constexpr (Measured) {
        (void)r;
        for (int j = 0; j < m; ++j) {
          const float d = u_read[j] - u_aimed[j];
          e[j] = select(valid & detail::is_finite(d), d, 0.0f);
        }
      } else {
        (void)u_aimed;
        (void)u_read;
        // (J'J) e = J'r, with J'J made definite by a floor far below any
        // input's effect (an input without effect explains nothing).
        float a[m * m], b[m];
        for (int j = 0; j < m; ++j) {
          b[j] = 0.0f;
          for (int k = 0; k < m; ++k) a[j * m + k] = j == k ? 1.0e-12f : 0.0f;
          for (int i = 0; i < n; ++i) {
            b[j] += gain[i * m + j] * r[i];
            for (int k = 0; k < m; ++k) a[j * m + k] += gain[i * m + j] * gain[i * m + k];
          }
        }
        solve(a, b);
        for (int j = 0; j < m; ++j) e[j] = select(detail::is_finite(b[j]), b[j], 0.0f);
      }
      float taken[m];
      for (int j = 0; j < m; ++j) {
        Channel& c = ch_[j];
        error_[j] = e[j];
        const float inside = clamp_nan_low(e[j], c.box_lo, c.box_hi);
        if constexpr (Measured) {
          confirmed_[j] = inside;
          taken[j] = inside;
        } else {
          const float conf = confirm(c.candidate, inside);
          confirmed_[j] = conf;
          // This tick's candidate out; the last one's unconfirmed part back in.
          taken[j] = inside - (c.candidate - conf);
          c.candidate = inside;
        }
      }
      for (int i = 0; i < n; ++i) {
        float t = 0.0f;
        for (int j = 0; j < m; ++j) t += gain[i * m + j] * taken[j];
        r[i] -= t;
      }
    }

    // FaultCode::AdaptationLimit's bit when the last update pushed past an
    // edge with the edge score at the blob's edge ticks.
    std::uint32_t raised() const noexcept {
      return static_cast<std::uint32_t>(pushed_ & (edge_score_ >= edge_ticks_)) * fault_bit(FaultCode::AdaptationLimit);
    }

    // Learns from the confirmed error (ok: no held fault; false freezes the
    // estimates).
    void update(bool ok) noexcept {
      using detail::clamp_nan_low;
      using detail::select;
      const float lambda = settings_.setting[kAdaptForgetting];
      const float inv_lambda = 1.0f / lambda;
      const float trace_max = 2.0f * settings_.setting[kAdaptCovariance];
      bool pushed = false, stepped = false;
      std::uint32_t adapting = 0u;
      for (int j = 0; j < m; ++j) {
        Channel& c = ch_[j];
        const float* psi = Measured ? c.psi_last : c.psi_prev;
        const std::uint32_t s = Measured ? c.side_last : c.side_prev;
        const bool learn = ok & (Measured ? c.learn_last : c.learn_prev);
        const float e = confirmed_[j];
        const float* r = settings_.range[j];
        // psi holds psi~, in units of the ranges' half-widths.
        const float pk = c.p_kk[s] * psi[0] + c.p_kd[s] * psi[1];
        const float pd = c.p_kd[s] * psi[0] + c.p_dd[s] * psi[1];
        const float den = lambda + psi[0] * pk + psi[1] * pd;
        const float kk = pk / den, kd = pd / den;
        const float wk = 0.5f * (r[kGainMax + 2 * s] - r[kGainMin + 2 * s]);
        const float wd = 0.5f * (r[kShiftMax + 2 * s] - r[kShiftMin + 2 * s]);
        const float dk = select(learn, wk * kk * e, 0.0f), dd = select(learn, wd * kd * e, 0.0f);
        // P = (P - K (P psi)') / lambda, the trace held to 2 p0.
        float qkk = (c.p_kk[s] - kk * pk) * inv_lambda;
        float qkd = (c.p_kd[s] - kk * pd) * inv_lambda;
        float qdd = (c.p_dd[s] - kd * pd) * inv_lambda;
        const float trace = qkk + qdd;
        const float shrink = select(trace > trace_max, trace_max / trace, 1.0f);
        qkk *= shrink;
        qkd *= shrink;
        qdd *= shrink;
        c.p_kk[s] = select(learn, qkk, c.p_kk[s]);
        c.p_kd[s] = select(learn, qkd, c.p_kd[s]);
        c.p_dd[s] = select(learn, qdd, c.p_dd[s]);
        const float k1 = c.gain[s] + dk, d1 = c.shift[s] + dd;
        const float k2 = clamp_nan_low(k1, r[kGainMin + 2 * s], r[kGainMax + 2 * s]);
        const float d2 = clamp_nan_low(d1, r[kShiftMin + 2 * s], r[kShiftMax + 2 * s]);
        pushed = pushed | (k2 != k1) | (d2 != d1);
        const bool moved = (dk != 0.0f) | (dd != 0.0f);
        stepped = stepped | moved;
        adapting |= static_cast<std::uint32_t>(moved) << j;
        c.gain[s] = k2;
        c.shift[s] = d2;
      }
      // +1 on a push past an edge, -1 (not below 0) on an update inside.
      const std::uint32_t down = static_cast<std::uint32_t>(stepped & !pushed & (edge_score_ > 0u));
      edge_score_ = edge_score_ + static_cast<std::uint32_t>(pushed) - down;
      pushed_ = pushed;
      adapting_ = adapting;
    }

    struct Command {
      float v;  // command, inside the command limits
      float u;  // the output the adapted dead-zone gives for it
      float w;  // W(u) of the adapted dead-zone
    };

    // The adapted inverse for input j's desired output u, and the
    // observation model of this command for the next ticks (nothing to learn
    // from it unless ok: a held fault commands the safe state instead).
    Command command(int j, const Params<S>& p, float u, bool ok) noexcept {
      using detail::clamp_nan_low;
      using detail::select;
      Channel& c = ch_[j];
      const auto& t = p.table[j];
      // The side as the table decides it: u > 0 is the right side.
      const auto s = static_cast<std::uint32_t>(static_cast<std::int32_t>(detail::float_bits(u)) > 0);
      const float k = c.gain[s], d = c.shift[s];
      const float a = clamp_nan_low(u / k, t.u_min, t.u_max);
      const auto lk = t.lookup_sloped(a);
      const bool zero = (detail::float_bits(a) & 0x7fffffffu) == 0u;
      const float v_raw = lk.v + select(zero, 0.0f, d);
      const float v = clamp_nan_low(v_raw, p.command_min[j], p.command_max[j]);
      // Clamped by the command limits, the command gives less: back along
      // the cell's slope to the table argument it does reach.
      const float a_eff = a - (v_raw - v) * lk.du_dv;
      const float u_out = k * a_eff;
      const float w = k * lk.w + 2.0f * t.r_diag * d * u_out;

      // e ~ psi_k dk + psi_d dd around (k, d).
      const float psi_k = a_eff, psi_d = -k * lk.du_dv;
      const bool learn = ok & enabled_;
      // The output errors the ranges allow for this command: the corners of
      // the parameter box, and on the right side no negative output (on the
      // left no positive one).
      const float* r = settings_.range[j];
      const float pk1 = psi_k * (r[kGainMax + 2 * s] - k), pk2 = psi_k * (r[kGainMin + 2 * s] - k);
      const float pd1 = psi_d * (r[kShiftMax + 2 * s] - d), pd2 = psi_d * (r[kShiftMin + 2 * s] - d);
      float lo = smaller(pk1, pk2) + smaller(pd1, pd2);
      float hi = larger(pk1, pk2) + larger(pd1, pd2);
      const bool right = s != 0u;
      lo = select(right, larger(lo, -u_out), lo);
      hi = select(right, hi, smaller(hi, -u_out));
      if constexpr (!Measured) {
        c.psi_prev[0] = c.psi_last[0];
        c.psi_prev[1] = c.psi_last[1];
        c.side_prev = c.side_last;
        c.learn_prev = c.learn_last;
      }
      c.psi_last[0] = psi_k * 0.5f * (r[kGainMax + 2 * s] - r[kGainMin + 2 * s]);
      c.psi_last[1] = psi_d * 0.5f * (r[kShiftMax + 2 * s] - r[kShiftMin + 2 * s]);
      c.side_last = s;
      c.learn_last = learn;
      c.box_lo = select(learn, lo, 0.0f);
      c.box_hi = select(learn, hi, 0.0f);
      return Command{v, u_out, w};
    }

    // The estimates for the telemetry record.
    void record(const Params<S>& p, AdaptationRecord<m>& out) const noexcept {
      for (int j = 0; j < m; ++j) {
        const Channel& c = ch_[j];
        const float b[2] = {p.table[j].v_neg[0], p.table[j].v_pos[0]};
        float moved = 0.0f;
        for (int s = 0; s < 2; ++s) {
          out.gain[j][s] = c.gain[s];
          out.breakpoint[j][s] = b[s] + c.shift[s];
          moved = larger(moved, __builtin_fabsf(c.gain[s] - 1.0f));
          moved = larger(moved, __builtin_fabsf(c.shift[s]) * inv_width_[j]);
        }
        out.output_error[j] = error_[j];
        out.moved[j] = moved;
      }
      out.adapting = adapting_;
    }

    // Estimates of input j, side s (0 left, 1 right).
    float gain(int j, int s) const noexcept { return ch_[j].gain[s]; }
    float shift(int j, int s) const noexcept { return ch_[j].shift[s]; }
    const AdaptationSettings<m>& settings() const noexcept { return settings_; }

   private:
    struct Channel {
      float gain[2] = {1.0f, 1.0f};   // k per side
      float shift[2] = {0.0f, 0.0f};  // d per side, command units
      float p_kk[2] = {}, p_kd[2] = {}, p_dd[2] = {};  // each side's covariance of (k, d)
      // The last command's observation model: its regressor, side and
      // whether it teaches anything, the box of output errors the ranges
      // allow; and the command's before it (no output sensor: its error is
      // learnt from once confirmed, a tick later).
      float psi_last[2] = {0.0f, 0.0f};
      float psi_prev[2] = {0.0f, 0.0f};
      float box_lo = 0.0f, box_hi = 0.0f;
      std::uint32_t side_last = 0u, side_prev = 0u;
      bool learn_last = false, learn_prev = false;
      float candidate = 0.0f;  // no output sensor: last tick's error inside the box, unconfirmed
    };

    static float smaller(float a, float b) noexcept { return detail::select(a < b, a, b); }
    static float larger(float a, float b) noexcept { return detail::select(a > b, a, b); }

    // The part of a that b confirms: the smaller of the two when both have
    // the same sign, else 0.
    static float confirm(float a, float b) noexcept {
      const bool same = a * b > 0.0f;
      const float least = detail::select(__builtin_fabsf(a) < __builtin_fabsf(b), a, b);
      return detail::select(same, least, 0.0f);
    }

    // a x = b for the m x m symmetric positive definite a, in place (b
    // becomes x): elimination without pivoting, unrolled.
    static void solve(float (&a)[m * m], float (&b)[m]) noexcept {
      for (int k = 0; k < m; ++k) {
        const float inv = 1.0f / a[k * m + k];
        for (int i = k + 1; i < m; ++i) {
          const float f = a[i * m + k] * inv;
          for (int q = k; q < m; ++q) a[i * m + q] -= f * a[k * m + q];
          b[i] -= f * b[k];
        }
      }
      for (int k = m - 1; k >= 0; --k) {
        float s = b[k];
        for (int q = k + 1; q < m; ++q) s -= a[k * m + q] * b[q];
        b[k] = s / a[k * m + k];
      }
    }

    AdaptationSettings<m> settings_{};
    Channel ch_[m];
    float confirmed_[m] = {};  // this tick's error, the part to learn from
    float error_[m] = {};      // this tick's output error (telemetry)
    float inv_width_[m] = {};  // 1 / (b_r - b_l), for the telemetry's distance
    std::uint32_t edge_score_ = 0u;
    std::uint32_t edge_ticks_ = 1u;
    std::uint32_t adapting_ = 0u;
    bool pushed_ = false;  // the last update pushed an estimate past an edge
    bool enabled_ = false;
  };
};

}  // namespace adp
