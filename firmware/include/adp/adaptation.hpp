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
//   P = (P - K psi~' P) / lambda  while trace P <= 2 p0, else without the
//   1 / lambda (the forgetting pauses there),
// then each estimate is clamped to its range (the blob's Adaptation
// section). P starts at p0 I. The ceiling keeps P from winding up while a
// side is not excited (a loop at rest commands outputs near 0, which say
// little about the gain). A gradient step (NLMS) was tried first: with the
// shift's regressor near 1 and the gain's as small as the output, it let the
// shift take up a gain change and run to its edge (Example 1, breakpoints
// +30% and slopes -30%). Only the side the command was on learns; a command
// held at the safe state teaches nothing.
//
// Faults and adaptation kept apart:
//   - What the estimator can explain. For the command it was given, the output
//     error any dead-zone inside the ranges could produce lies in a box
//     [e_lo, e_hi] (the corners of the parameter box, linearised as above).
//     The model-residual monitor tests the residual left after e has been
//     taken out along J when e lies in that box. A residual off the input
//     direction is tested as before, and so is all of e when it lies beyond
//     the box: no dead-zone inside the ranges explains it, so none of it is
//     explained (taking out the part inside, as before, halved a dead
//     actuator's residual when the gain's range reaches 0.5).
//   - A sensor fault along the input direction looks, on its first tick,
//     like a step of the actuator; a dead-zone change comes back on the next
//     command, a wrong reading does not. So without a measured output the
//     error explained is taken out at once but kept pending: on the
//     next tick only what the new error confirms (same sign, the smaller
//     magnitude) counts as explained; the rest is put back into that tick's
//     tested residual (a sensor fault along J is caught one tick later, not
//     missed), and only the confirmed part is learnt from, one tick late.
//   - The edge of a range. Updates that would carry an estimate past its
//     range, the blob's edge ticks of them in a row, raise
//     FaultCode::AdaptationLimit on the next tick: the actuator is outside
//     what the ranges allow. (A held fault freezes the estimates, so the
//     pushes stop and the latch can clear; they resume with the first
//     updates after it.)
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
#include <initializer_list>

#include "adp/blob_layout.hpp"
#include "adp/blob_reader.hpp"
#include "adp/branchless.hpp"
#include "adp/config.hpp"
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
  float value[floats];  // the section's floats in blob order

  constexpr float& setting(int k) noexcept { return value[k]; }
  constexpr float setting(int k) const noexcept { return value[k]; }
  // Input j's ranges, kAdaptRangeCount floats.
  constexpr float* range(int j) noexcept { return value + kAdaptSettingCount + kAdaptRangeCount * j; }
  constexpr const float* range(int j) const noexcept { return value + kAdaptSettingCount + kAdaptRangeCount * j; }

  // f(index in section, float&) in blob order.
  template <class F>
  void for_each_float(F&& f) noexcept {
    for (int k = 0; k < floats; ++k) f(k, value[k]);
  }
};

// Adaptation off, the ranges holding the blob's dead-zone (gains 1, shifts
// 0): valid with any parameters blob::load accepts.
template <int M>
constexpr AdaptationSettings<M> adaptation_off() noexcept {
  AdaptationSettings<M> a{};
  a.setting(kAdaptEnabled) = 0.0f;
  a.setting(kAdaptForgetting) = 0.995f;
  a.setting(kAdaptCovariance) = 1.0f;
  a.setting(kAdaptEdgeTicks) = 3.0f;
  for (int j = 0; j < M; ++j)
    for (int s = 0; s < 2; ++s) {
      float* r = a.range(j);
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
// The closed ranges of the settings and of each input's range entries, in
// section order (0 < x is written as x >= the smallest normal float).
struct AdaptationBound {
  float lo, hi;
};
constexpr float kTiny = 1.17549435e-38f;
constexpr float kHuge = 3.40282347e+38f;
// Settings first, then the entries of one input's ranges.
constexpr AdaptationBound kAdaptBounds[kAdaptSettingCount + kAdaptRangeCount] = {
    {0.0f, 1.0f},   {0.5f, 1.0f},  {kTiny, 1.0e6f}, {1.0f, 1.0e7f},  // settings
    {kTiny, 1.0f},  {1.0f, 16.0f}, {kTiny, 1.0f},   {1.0f, 16.0f},   // gains
    {-kHuge, 0.0f}, {0.0f, kHuge}, {-kHuge, 0.0f},  {0.0f, kHuge}};  // shifts

template <class S>
ADP_BOOT Status check_adaptation(const Params<S>& p, const AdaptationSettings<S::m>& a) noexcept {
  bool ok = true;
  const float* f = a.value;
  for (int k = 0; k < AdaptationSettings<S::m>::floats; ++k) {
    const int b = k < kAdaptSettingCount ? k : kAdaptSettingCount + (k - kAdaptSettingCount) % kAdaptRangeCount;
    ok = ok && f[k] >= kAdaptBounds[b].lo && f[k] <= kAdaptBounds[b].hi;
  }
  // The flag and the edge ticks are integers.
  for (int k : {kAdaptEnabled, kAdaptEdgeTicks})
    ok = ok && static_cast<float>(static_cast<std::int32_t>(a.setting(k))) == a.setting(k);
  for (int j = 0; j < S::m && ok; ++j) {
    const float* r = a.range(j);
    const float b_l = p.table[j].v_neg[0], b_r = p.table[j].v_pos[0], neutral = p.command_neutral[j];
    ok = ok && b_l + r[kShiftMax] <= neutral && neutral <= b_r + r[kShiftMin + 2];
    ok = ok && b_l + r[kShiftMin] >= p.command_min[j] && b_r + r[kShiftMax + 2] <= p.command_max[j];
  }
  return ok ? Status::Ok : Status::BadRange;
}

// Reads the Adaptation section of a blob that blob::load has accepted into p
// (header, size and CRC checked there), then checks it.
template <class S>
ADP_BOOT Status load_adaptation(const std::uint8_t* data, std::size_t size, const Params<S>& p,
                                AdaptationSettings<S::m>& out) noexcept {
  constexpr std::size_t at = section_offset(Section::Adaptation, S::dims());
  constexpr int count = AdaptationSettings<S::m>::floats;
  static_assert(static_cast<std::size_t>(count) == section_size(Section::Adaptation, S::dims()),
                "AdaptationSettings must be the Adaptation section");
  if (data == nullptr || size < at + 4 * static_cast<std::size_t>(count)) return Status::TooShort;
  if (!read_floats(data + at, out.value, count)) return Status::NonFinite;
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
    __attribute__((noinline)) ADP_BOOT blob::Status load(const std::uint8_t* data, std::size_t size,
                                                         const Params<S>& p) noexcept {
      const blob::Status s = blob::load_adaptation(data, size, p, settings_);
      if (s != blob::Status::Ok) settings_ = AdaptationSettings<m>{};
      const float* set = settings_.value;
      enabled_ = s == blob::Status::Ok && set[kAdaptEnabled] == 1.0f;
      edge_ticks_ = s == blob::Status::Ok ? static_cast<std::uint32_t>(set[kAdaptEdgeTicks]) : 1u;
      lambda_ = set[kAdaptForgetting];
      inv_lambda_ = s == blob::Status::Ok ? 1.0f / lambda_ : 1.0f;
      trace_max_ = 2.0f * set[kAdaptCovariance];
      for (int j = 0; j < m; ++j)
        for (int q = 0; q < 2; ++q) {
          const float* r = settings_.range(j);
          half_[j][q][0] = 0.5f * (r[kGainMax + 2 * q] - r[kGainMin + 2 * q]);
          half_[j][q][1] = 0.5f * (r[kShiftMax + 2 * q] - r[kShiftMin + 2 * q]);
        }
      reset();
      return s;
    }

    // The estimates back to the blob's dead-zone (k = 1, d = 0), their
    // covariance to p0 I, nothing pending, the edge score cleared.
    ADP_BOOT void reset() noexcept {
      const float p0 = settings_.setting(kAdaptCovariance);
      for (auto& side : ch_)
        for (auto& q : side) q = Side{1.0f, 0.0f, p0, 0.0f, p0};
      forget();
    }

    // Drops what is pending (the last commands' observation models, an
    // unconfirmed error) and the edge score, keeping the estimates: for a
    // restart of the monitors at a new state.
    ADP_BOOT void forget() noexcept { now_ = Pending{}; }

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
        for (int j = 0; j < m; ++j) {
          const float d = u_read[j] - u_aimed[j];
          e[j] = select(valid & detail::is_finite(d), d, 0.0f);
        }
      } else {
        (void)u_aimed;
        (void)u_read;
        (void)valid;
        // (J'J) e = J'r, with J'J made definite by a floor far below any
        // input's effect (an input without effect explains nothing).
        // (The sums start from their first term: a float add of 0 is a
        // library call on a part without an FPU.)
        float a[m * m], b[m];
        for (int j = 0; j < m; ++j) {
          b[j] = gain[j] * r[0];
          for (int k = 0; k < m; ++k) a[j * m + k] = (j == k ? 1.0e-12f : 0.0f) + gain[j] * gain[k];
          for (int i = 1; i < n; ++i) {
            b[j] += gain[i * m + j] * r[i];
            for (int k = 0; k < m; ++k) a[j * m + k] += gain[i * m + j] * gain[i * m + k];
          }
        }
        // Finite: r is (checked by the controller), J is (a finite network's
        // derivative) and J'J is at least the floor; a NaN or an infinity
        // would clamp to an edge of the finite box whose bits differ from
        // its own, so none of it would be explained (detail::gate below
        // only ever sees the finite clamp).
        solve(a, b);
        for (int j = 0; j < m; ++j) e[j] = b[j];
      }
      float taken[m] = {};  // every element written below (cppcheck cannot tell)
      for (int j = 0; j < m; ++j) {
        now_.error[j] = e[j];
        // Explained: all of e when it lies in the box, none of it beyond
        // (no dead-zone inside the ranges gives that error, so the monitor
        // tests it whole). The clamp returns e itself inside the box.
        const float boxed = clamp_nan_low(e[j], now_.last[j].lo, now_.last[j].hi);
        const float inside = detail::gate(detail::float_bits(boxed) == detail::float_bits(e[j]), boxed);
        if constexpr (Measured) {
          now_.confirmed[j] = inside;
          taken[j] = inside;
        } else {
          // The pending error as this one predicts it: a drift gives errors
          // in proportion to the commands' regressors (a gain change to the
          // output asked for), so this error is scaled by the ratio of
          // their sizes |psi~|_1, by at most 4 (a command that teaches far
          // less than the pending one's confirms little of it).
          const Step& was = now_.prev[j];
          const Observation& now = now_.last[j];
          const float size_was = __builtin_fabsf(was.psi_k) + __builtin_fabsf(was.psi_d);
          const float size_now = __builtin_fabsf(now.psi_k) + __builtin_fabsf(now.psi_d);
          const float conf = confirm(now_.candidate[j], inside * size_was, detail::larger(size_now, 0.25f * size_was));
          now_.confirmed[j] = conf;
          // This tick's candidate out; the last one's unconfirmed part back in.
          taken[j] = inside - (now_.candidate[j] - conf);
          now_.candidate[j] = inside;
        }
      }
      for (int i = 0; i < n; ++i) {
        float t = gain[i * m + 0] * taken[0];
        for (int j = 1; j < m; ++j) t += gain[i * m + j] * taken[j];
        r[i] -= t;
      }
    }

    // FaultCode::AdaptationLimit's bit once the blob's edge ticks of updates
    // in a row have pushed an estimate past an edge.
    std::uint32_t raised() const noexcept {
      return static_cast<std::uint32_t>(now_.edge_score >= edge_ticks_) * fault_bit(FaultCode::AdaptationLimit);
    }

    // Learns from the confirmed error (ok: no held fault; false freezes the
    // estimates).
    ADP_OUT_OF_TICK void update(bool ok) noexcept {
      using detail::clamp_nan_low;
      using detail::select;
      bool pushed = false;
      std::uint32_t adapting = 0u;
      for (int j = 0; j < m; ++j) {
        const Step& o = Measured ? static_cast<const Step&>(now_.last[j]) : now_.prev[j];
        const std::uint32_t s = o.side;
        Side& q = ch_[j][s];
        const float* r = settings_.range(j);
        // psi~ of that command: zero when it teaches nothing or a fault holds.
        const float psi_k = detail::gate(ok, o.psi_k), psi_d = detail::gate(ok, o.psi_d);
        const float pk = q.p_kk * psi_k + q.p_kd * psi_d;
        const float pd = q.p_kd * psi_k + q.p_dd * psi_d;
        const float inv_den = 1.0f / (lambda_ + psi_k * pk + psi_d * pd);
        // P = (P - K (P psi)') / lambda, the forgetting paused at the ceiling.
        const float f = detail::select_le(q.p_kk + q.p_dd, trace_max_, inv_lambda_, 1.0f);
        const float gk = pk * inv_den, gd = pd * inv_den;
        q.p_kk = (q.p_kk - gk * pk) * f;
        q.p_kd = (q.p_kd - gk * pd) * f;
        q.p_dd = (q.p_dd - gd * pd) * f;
        const float e = now_.confirmed[j];
        const float k1 = q.gain + half_[j][s][0] * gk * e;
        const float d1 = q.shift + half_[j][s][1] * gd * e;
        q.gain = clamp_nan_low(k1, r[kGainMin + 2 * s], r[kGainMax + 2 * s]);
        q.shift = clamp_nan_low(d1, r[kShiftMin + 2 * s], r[kShiftMax + 2 * s]);
        if constexpr (!Measured) {
          // The pending error was made under the estimates before this
          // step; the part of it the step explains is no longer pending.
          const Step& next = now_.last[j];
          now_.candidate[j] -= (next.psi_k * gk + next.psi_d * gd) * e;
        }
        pushed = pushed | (q.gain != k1) | (q.shift != d1);
        adapting |= (o.learn & static_cast<std::uint32_t>(ok)) << j;
      }
      // Pushes in a row; any other update, or none, starts the count again.
      now_.edge_score = (now_.edge_score + 1u) * static_cast<std::uint32_t>(pushed);
      now_.adapting = adapting;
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
      const auto& t = p.table[j];
      // The side as the table decides it: u > 0 is the right side.
      const auto s = static_cast<std::uint32_t>(static_cast<std::int32_t>(detail::float_bits(u)) > 0);
      const Side& q = ch_[j][s];
      const float k = q.gain, d = q.shift;
      const auto lk = t.lookup_sloped(u / k);
      const float v_raw = lk.v + d;
      const float v = clamp_nan_low(v_raw, p.command_min[j], p.command_max[j]);
      // Clamped by the command limits, the command gives less: back along
      // the cell's slope to the table argument it does reach.
      const float a = lk.u - (v_raw - v) * lk.du_dv;
      const float u_out = k * a;
      const float w = k * lk.w + 2.0f * t.r_diag * d * u_out;

      // e ~ psi_k dk + psi_d dd around (k, d), psi_d = -k du/dv <= 0 and
      // psi_k = a of the side's sign: the output errors the ranges allow for
      // this command lie between the corners of the parameter box.
      const float mag_d = k * lk.du_dv;
      const bool learn = ok & enabled_;
      const float* r = settings_.range(j);
      const float up_k = r[kGainMax + 2 * s] - k, down_k = k - r[kGainMin + 2 * s];
      const float up_d = r[kShiftMax + 2 * s] - d, down_d = d - r[kShiftMin + 2 * s];
      const float mag_a = __builtin_fabsf(a);
      const bool right = s != 0u;
      if constexpr (!Measured) now_.prev[j] = now_.last[j];
      Observation& o = now_.last[j];
      o.psi_k = detail::gate(learn, a * half_[j][s][0]);
      o.psi_d = detail::gate(learn, -(mag_d * half_[j][s][1]));
      o.lo = detail::gate(learn, -(mag_a * select(right, down_k, up_k) + mag_d * up_d));
      o.hi = detail::gate(learn, mag_a * select(right, up_k, down_k) + mag_d * down_d);
      o.side = s;
      o.learn = static_cast<std::uint32_t>(learn);
      return Command{v, u_out, w};
    }

    // The estimates for the telemetry record (every field written).
    void record(AdaptationRecord<m>& out) const noexcept {
      for (int j = 0; j < m; ++j) {
        for (int s = 0; s < 2; ++s) {
          out.gain[j][s] = ch_[j][s].gain;
          out.shift[j][s] = ch_[j][s].shift;
        }
        out.output_error[j] = now_.error[j];
      }
      out.adapting = now_.adapting;
    }

    // Estimates of input j, side s (0 left, 1 right).
    float gain(int j, int s) const noexcept { return ch_[j][s].gain; }
    float shift(int j, int s) const noexcept { return ch_[j][s].shift; }
    const AdaptationSettings<m>& settings() const noexcept { return settings_; }

   private:
    // One side of one input: its estimates and their covariance (in units
    // of the ranges' half-widths).
    struct Side {
      float gain, shift;
      float p_kk, p_kd, p_dd;
    };
    // What a command teaches: its regressor psi~ (zero when nothing), its
    // side, whether it teaches, and the output errors the ranges allow for
    // it.
    struct Step {
      float psi_k, psi_d;
      std::uint32_t side, learn;
    };
    struct Observation : Step {
      float lo, hi;
    };

    // The part of a that b / den confirms: the smaller of the two when both
    // have the same sign, else 0; as a times b / (a den) clamped to [0, 1]
    // (a = 0 or den = 0 gives 0 / 0, a NaN, which the clamp takes to 0).
    static float confirm(float a, float b, float den) noexcept {
      return a * detail::clamp_nan_low(b / (a * den), 0.0f, 1.0f);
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

    // Zero until load() (a disarmed controller never learns), so a
    // controller in static storage needs no initialising code for them.
    // What the ticks carry from one to the next besides the estimates.
    struct Pending {
      Observation last[m];       // the last command's
      Step prev[m];              // no output sensor: the one before, learnt from once confirmed
      float candidate[m];        // no output sensor: last tick's error if inside the box (else 0), unconfirmed
      float confirmed[m];        // this tick's error, the part to learn from
      float error[m];            // this tick's output error (telemetry)
      std::uint32_t edge_score;  // updates in a row that pushed past an edge
      std::uint32_t adapting;
    };

    // Zero until load() (a disarmed controller never learns), so a
    // controller in static storage needs no initialising code for them.
    AdaptationSettings<m> settings_{};
    Side ch_[m][2]{};
    Pending now_{};
    float half_[m][2][2]{};  // half-widths of each side's gain and shift ranges
    float lambda_{}, inv_lambda_{}, trace_max_{};
    std::uint32_t edge_ticks_{};
    bool enabled_{};
  };
};

}  // namespace adp
