// Fixed-point counterpart of the float networks (mlp.hpp) for parts without
// an FPU: the same one-hidden-layer Mlp<In, Hidden, Out, HiddenAct, OutAct>,
// quantised once at init from the float network, evaluated in integer
// arithmetic with float in and float out at the boundary.
//
// Format (integers two's complement; a right shift of a negative value is
// arithmetic, a floor division: GCC and Clang define it so, C++20 requires
// it):
//   layer inputs  Q16-style fixed point: the network input x * 2^F with F
//                 from the input bound given at quantisation (the largest F
//                 with bound * 2^F <= 65536), hidden activations tanh or
//                 logistic in Q16 (value * 2^16); every layer input is
//                 saturated to |x| <= 65535 (kInputLimit)
//   weights       W = round(w 2^Fw), |W| < 2^30, one power-of-two scale per
//                 output unit (row): the largest for which the row's weights
//                 fit and its accumulator bound (below) holds; stored as
//                 W = w_hi 2^15 + w_lo (int16, and 0 <= w_lo < 2^15), so that
//                 each half times a 17-bit input is a 32-bit product (MULS on
//                 Armv6-M: no 64-bit multiply there). int16 weights alone
//                 (one multiply) missed the 1e-3 target on the trained
//                 Example 1 action network, from weight rounding
//                 (docs/performance.md).
//   accumulator   int32: acc = B + sum_i (w_hi_i X_i >> P) + (w_lo_i X_i >> (15 + P)),
//                 i.e. W X 2^-(15 + P), P per layer (product_shift:
//                 1 + ceil(log2 In)); the bias B carries the rounding
//                 constant of the activation shift
//   activation    argument acc >> r (r per row) in Q16; tanh from a table of
//                 385 Q16 nodes on [0, 6] (step 1/64) by linear interpolation,
//                 exactly odd (sign applied to |x|'s value), clamped beyond 6;
//                 logistic(x) = (1 + tanh(x/2)) / 2 with the 1/2 folded into r;
//                 identity (output layer only) converts acc * 2^-e to float
//
// No overflow, for every input: |w_hi| <= 32768, w_lo < 2^15 and |X| <= 65535
// make each product at most 32768 * 65535 < 2^31; an arithmetic shift is a
// floor division, so a term shifted by s has magnitude at most
// ((|h| * 65535) >> s) + 1 for its weight half h; quantise() accepts a row
// only if
//   |B| + sum_i [((|w_hi_i| 65535) >> P) + 1 + ((w_lo_i 65535) >> (15 + P)) + 1] <= 2^31 - 1,
// which bounds every partial sum in any order. P leaves about 2^30 of the
// range to the bias (In terms of at most 2^(31 - P) <= 2^30 / In each).
// The saturating input conversion makes the bound hold for any float input,
// NaN and Inf included (they saturate; the controller never passes them).
// tests/test_fixed_mlp.cpp drives the rows of networks built near the limits
// (large weights and bias, and nearly dead units at a narrow input bound,
// where the activation shift is 31) to their largest sums and compares them
// with exact int64 sums; tests/fuzz/fuzz_quantise.cpp does the same for
// arbitrary networks and input bounds under the sanitizers.
//
// Constant work: every select is arithmetic (masks from sign shifts), the
// float conversions are done on the bit patterns here (no libgcc call, no
// CLZ: Armv6-M has none), and the loops are unrolled (ADP_UNROLL), so the
// instruction count does not depend on the input (tests/target/timing.cpp
// measures min and max on the Cortex-M0+).
//
// Accuracy, printed and held to budgets by tests/test_fixed_mlp.cpp (the
// tanh here within 3e-5 of tanh; random 2-8-1 action networks, |w| <= 2 and
// inputs +-2, within 1e-3 of their float originals; random 3-12-2 model
// networks within 5e-4) and tests/test_fixed_sil.cpp (the trained Example 1
// action network within 1e-3 and its model network within 6e-4, normalised
// units, over the fault envelope); adp run measures every blob it exports
// (report.json fixed_point, docs/results.md).
#pragma once

#include <cstdint>

#include "adp/branchless.hpp"
#include "adp/mlp.hpp"

namespace adp::fx {

constexpr int kActivationFrac = 16;          // hidden activations and tanh arguments: Q16
constexpr std::int32_t kInputLimit = 65535;  // |layer input| after saturation
constexpr std::int32_t kAccumulatorLimit = 0x7FFFFFFF;

// clang-format off: generated, compared line by line with its generator
namespace tanh_table {
constexpr int step_bits = 10;  // Q16 argument: 2^10 per step of 1/64
constexpr int points = 385;    // nodes 0 .. 384 cover [0, 6]
constexpr std::int32_t argument_max = (points - 1) * (1 << step_bits) - 1;
inline constexpr std::uint16_t value[points] = {
    0,     1024,  2047,  3070,  4091,  5110,  6126,  7140,  8150,  9156,  10158, 11155, 12146, 13132, 14112, 15085,
    16051, 17010, 17961, 18904, 19839, 20765, 21681, 22588, 23486, 24373, 25251, 26117, 26973, 27818, 28652, 29475,
    30286, 31086, 31873, 32649, 33413, 34165, 34904, 35632, 36347, 37050, 37740, 38419, 39085, 39738, 40380, 41009,
    41626, 42231, 42824, 43404, 43973, 44530, 45076, 45610, 46132, 46643, 47143, 47631, 48109, 48576, 49032, 49477,
    49912, 50337, 50752, 51157, 51552, 51938, 52314, 52681, 53039, 53388, 53728, 54059, 54382, 54697, 55004, 55303,
    55594, 55877, 56153, 56421, 56683, 56937, 57185, 57426, 57661, 57889, 58111, 58327, 58537, 58741, 58939, 59132,
    59320, 59503, 59680, 59852, 60020, 60183, 60341, 60494, 60644, 60789, 60930, 61067, 61200, 61329, 61454, 61576,
    61694, 61809, 61921, 62029, 62134, 62236, 62335, 62431, 62524, 62615, 62703, 62788, 62871, 62952, 63030, 63105,
    63179, 63250, 63319, 63386, 63451, 63514, 63576, 63635, 63693, 63749, 63803, 63856, 63907, 63956, 64004, 64051,
    64096, 64140, 64182, 64224, 64264, 64302, 64340, 64376, 64412, 64446, 64479, 64512, 64543, 64573, 64603, 64631,
    64659, 64686, 64712, 64737, 64761, 64785, 64808, 64830, 64852, 64873, 64893, 64913, 64932, 64950, 64968, 64986,
    65003, 65019, 65035, 65050, 65065, 65079, 65093, 65107, 65120, 65133, 65145, 65157, 65169, 65180, 65191, 65202,
    65212, 65222, 65232, 65241, 65250, 65259, 65267, 65275, 65283, 65291, 65299, 65306, 65313, 65320, 65327, 65333,
    65339, 65345, 65351, 65357, 65362, 65368, 65373, 65378, 65383, 65387, 65392, 65396, 65401, 65405, 65409, 65413,
    65417, 65420, 65424, 65427, 65431, 65434, 65437, 65440, 65443, 65446, 65449, 65451, 65454, 65456, 65459, 65461,
    65464, 65466, 65468, 65470, 65472, 65474, 65476, 65478, 65480, 65481, 65483, 65485, 65486, 65488, 65489, 65491,
    65492, 65493, 65495, 65496, 65497, 65498, 65500, 65501, 65502, 65503, 65504, 65505, 65506, 65507, 65508, 65508,
    65509, 65510, 65511, 65512, 65512, 65513, 65514, 65515, 65515, 65516, 65516, 65517, 65518, 65518, 65519, 65519,
    65520, 65520, 65521, 65521, 65522, 65522, 65523, 65523, 65523, 65524, 65524, 65525, 65525, 65525, 65526, 65526,
    65526, 65526, 65527, 65527, 65527, 65528, 65528, 65528, 65528, 65529, 65529, 65529, 65529, 65529, 65530, 65530,
    65530, 65530, 65530, 65531, 65531, 65531, 65531, 65531, 65531, 65532, 65532, 65532, 65532, 65532, 65532, 65532,
    65532, 65533, 65533, 65533, 65533, 65533, 65533, 65533, 65533, 65533, 65533, 65533, 65534, 65534, 65534, 65534,
    65534, 65534, 65534, 65534, 65534, 65534, 65534, 65534, 65534, 65534, 65534, 65534, 65534, 65535, 65535, 65535,
    65535, 65535, 65535, 65535, 65535, 65535, 65535, 65535, 65535, 65535, 65535, 65535, 65535, 65535, 65535, 65535,
    65535,
};
}  // namespace tanh_table
// clang-format on

namespace detail {

inline std::uint32_t bits_of(float f) noexcept { return adp::detail::float_bits(f); }

inline float float_of(std::uint32_t u) noexcept { return adp::detail::float_from_bits(u); }

// -1 if v < 0, else 0 (one arithmetic shift once compiled).
inline std::int32_t sign_mask(std::int32_t v) noexcept {
  return -static_cast<std::int32_t>(static_cast<std::uint32_t>(v) >> 31);
}

// min(a, b), max(a, b) without a branch; b - a must not overflow.
inline std::int32_t min_of(std::int32_t a, std::int32_t b) noexcept {
  const std::int32_t d = b - a;
  return a + (d & sign_mask(d));
}
inline std::int32_t max_of(std::int32_t a, std::int32_t b) noexcept {
  const std::int32_t d = b - a;
  return a + (d & ~sign_mask(d));
}

// 2^e as a float, e in [-126, 127].
inline float pow2(int e) noexcept { return float_of(static_cast<std::uint32_t>(e + 127) << 23); }

// round(x * 2^F) saturated to [-kInputLimit, kInputLimit], from the bit
// pattern: x = m 2^(e - 150) with the 24-bit significand m, so x 2^F is m
// shifted right by r = (150 - F) - e; exp_bias holds 150 - F. Zero and
// subnormals give 0, Inf and NaN saturate (sign of the pattern).
inline std::int32_t to_fixed(float x, std::int32_t exp_bias) noexcept {
  const std::uint32_t u = bits_of(x);
  const std::int32_t neg = -static_cast<std::int32_t>(u >> 31);
  const auto e = static_cast<std::int32_t>((u >> 23) & 0xFFu);
  const auto m = static_cast<std::int32_t>((u & 0x7FFFFFu) | 0x800000u);
  const std::int32_t r = exp_bias - e;
  const std::int32_t over = sign_mask(r - 1);  // r < 1: |x 2^F| >= 2^23
  const std::int32_t rc = min_of(max_of(r, 1), 31);
  std::int32_t q = ((m >> (rc - 1)) + 1) >> 1;  // round half up
  q = min_of(q | (over & kInputLimit), kInputLimit);
  return (q ^ neg) - neg;
}

// v * 2^-frac as a float, |v| <= 2^31 - 1, frac in [0, 120]: the magnitude
// normalised by five shift steps, the significand truncated to 24 bits
// (relative error below 2^-23; exact for |v| < 2^24).
inline float to_float(std::int32_t v, std::int32_t frac) noexcept {
  const std::int32_t neg = sign_mask(v);
  auto a = static_cast<std::uint32_t>((v ^ neg) - neg);
  std::uint32_t n = 0;
  std::uint32_t s = (((a >> 16) - 1u) >> 31) << 4;
  a <<= s;
  n += s;
  s = (((a >> 24) - 1u) >> 31) << 3;
  a <<= s;
  n += s;
  s = (((a >> 28) - 1u) >> 31) << 2;
  a <<= s;
  n += s;
  s = (((a >> 30) - 1u) >> 31) << 1;
  a <<= s;
  n += s;
  s = ((a >> 31) - 1u) >> 31;
  a <<= s;
  n += s;
  const std::uint32_t nonzero = 0u - (a >> 31);
  const std::uint32_t exponent = 158u - n - static_cast<std::uint32_t>(frac);
  const std::uint32_t b = (static_cast<std::uint32_t>(neg) << 31) | (exponent << 23) | ((a >> 8) & 0x7FFFFFu);
  return float_of(b & nonzero);
}

}  // namespace detail

// tanh of a Q16 argument, in Q16: |x| clamped to just under 6, the table
// interpolated linearly, the sign put back (exactly odd). |s| <= 2^31 - 1.
inline std::int32_t tanh_q16(std::int32_t s) noexcept {
  namespace t = tanh_table;
  const std::int32_t sign = detail::sign_mask(s);
  const std::int32_t a = detail::min_of((s ^ sign) - sign, t::argument_max);
  const std::int32_t i = a >> t::step_bits;
  const std::int32_t f = a & ((1 << t::step_bits) - 1);
  const std::int32_t y0 = t::value[i];
  const std::int32_t y1 = t::value[i + 1];
  const std::int32_t y = y0 + (((y1 - y0) * f + (1 << (t::step_bits - 1))) >> t::step_bits);
  return (y ^ sign) - sign;
}

// logistic(2 h) = (1 + tanh(h)) / 2 in Q16 for a Q16 argument h (the layer
// halves its argument by one more bit of shift); in [0, 65535].
inline std::int32_t logistic_q16_of_half(std::int32_t h) noexcept { return (65536 + tanh_q16(h)) >> 1; }

// The fixed-point side of each float activation policy (activation.hpp).
template <class FloatAct>
struct Activation;

template <>
struct Activation<adp::act::Tanh> {
  static constexpr bool bounded = true;  // output in Q16, |y| <= 65535
  static constexpr int argument_halvings = 0;
  static std::int32_t apply(std::int32_t s) noexcept { return tanh_q16(s); }
};

template <>
struct Activation<adp::act::Logistic> {
  static constexpr bool bounded = true;
  static constexpr int argument_halvings = 1;
  static std::int32_t apply(std::int32_t h) noexcept { return logistic_q16_of_half(h); }
};

template <>
struct Activation<adp::act::Identity> {
  static constexpr bool bounded = false;  // output layer only: acc * 2^-e as a float
  static constexpr int argument_halvings = 0;
};

// 1 + ceil(log2 In): In products of at most 2^31 each, shifted, sum to at
// most 2^30.
constexpr int product_shift(int in) noexcept {
  int k = 1;
  while ((1 << (k - 1)) < in) ++k;
  return k;
}

template <int In, int Out, class Act>
struct Dense {
  static_assert(In > 0 && Out > 0 && In <= 1024, "layer sizes must be positive (and modest)");
  static constexpr int in = In;
  static constexpr int out = Out;
  static constexpr int kProductShift = product_shift(In);
  using activation = Activation<Act>;

  // Weight W = w 2^Fw (row o at its own Fw), |W| < 2^30, in two halves
  // W = w_hi 2^15 + w_lo with 0 <= w_lo < 2^15, each multiplied by the
  // 17-bit input in 32 bits: W X 2^-(15 + P) = (w_hi X >> P) + (w_lo X >> (15 + P)).
  std::int16_t w_hi[Out * In];  // row-major
  std::uint16_t w_lo[Out * In];
  std::int32_t b[Out];      // bias at the accumulator's scale, plus the rounding constant of the shift
  std::uint8_t shift[Out];  // bounded activation: argument = acc >> shift; identity: value = acc 2^-shift

  std::int32_t accumulate(const std::int32_t* x, int o) const noexcept {
    std::int32_t acc = b[o];
    ADP_UNROLL
    for (int i = 0; i < In; ++i) {
      const int k = o * In + i;
      acc += (static_cast<std::int32_t>(w_hi[k]) * x[i]) >> kProductShift;
      acc += (static_cast<std::int32_t>(w_lo[k]) * x[i]) >> (15 + kProductShift);
    }
    return acc;
  }

  // Bounded activation: y in Q16.
  void forward(const std::int32_t* x, std::int32_t* y) const noexcept {
    static_assert(activation::bounded, "a hidden layer needs a bounded activation (tanh, logistic)");
    ADP_UNROLL
    for (int o = 0; o < Out; ++o) y[o] = activation::apply(accumulate(x, o) >> shift[o]);
  }

  // Output layer: float values.
  void forward(const std::int32_t* x, float* y) const noexcept {
    ADP_UNROLL
    for (int o = 0; o < Out; ++o) {
      if constexpr (activation::bounded) {
        y[o] = detail::to_float(activation::apply(accumulate(x, o) >> shift[o]), kActivationFrac);
      } else {
        y[o] = detail::to_float(accumulate(x, o), shift[o]);
      }
    }
  }
};

// The fixed-point network of adp::Mlp<In, Hidden, Out, HiddenAct, OutAct>.
template <int In, int Hidden, int Out, class HiddenAct, class OutAct>
struct QuantisedMlp {
  static constexpr int in = In;
  static constexpr int out = Out;
  std::int32_t input_exp_bias;  // 150 - input fraction bits (detail::to_fixed)
  Dense<In, Hidden, HiddenAct> hidden;
  Dense<Hidden, Out, OutAct> output;

  // One conversion per input and per output, integer arithmetic between.
  void forward(const float* x, float* y) const noexcept {
    std::int32_t h[Hidden];
    forward(x, h, y);
  }
  // The same, handing back the hidden activations (Q16).
  void forward(const float* x, std::int32_t* h, float* y) const noexcept {
    std::int32_t xq[In];
    ADP_UNROLL
    for (int i = 0; i < In; ++i) xq[i] = detail::to_fixed(x[i], input_exp_bias);
    hidden.forward(xq, h);
    output.forward(h, y);
  }
};

// The derivative of a quantised tanh-hidden, identity-output network with
// respect to its inputs First .. First + Count - 1, from the Q16 hidden
// activations h of a forward pass and the network's own integer weights (the
// fixed-point counterpart of adp::input_gain, mlp.hpp; no second pass, no
// copy of the weights): g[o * Count + c] = sum_k W2[o][k] (1 - h_k^2) W1[k][c].
//   1 - h^2   tau_k in Q16 from |h_k|^2 in 32 unsigned bits, saturated to
//             kInputLimit (1 - 2^-16 at h = 0: an error of 1.5e-5)
//   W1 tau    the hidden row's two weight halves times tau, as the layer's
//             accumulator forms a product: w tau at the row's own scale,
//             then shifted by (row shift - smallest row shift + extra[c]) to
//             one scale for every row, |x_k| <= kInputLimit (extra[c] is the
//             smallest shift that guarantees it for this column's weights)
//   W2 x      the output layer's accumulator without its bias, converted to
//             float at frac[c] + the row's output shift
// prepare() computes the shifts and refuses (false) a network whose
// column would need a conversion outside to_float's range. Precision: the
// column's largest weight keeps 15 bits; a weight 2^-b of it keeps 15 - b.
// That is plenty for a direction (the estimator needs J to about 1%).
template <int First, int Count, int In, int Hidden, int Out>
struct QuantisedInputGain {
  static_assert(First >= 0 && Count > 0 && First + Count <= In, "input columns out of range");
  using Net = QuantisedMlp<In, Hidden, Out, adp::act::Tanh, adp::act::Identity>;
  std::uint8_t extra[Count];  // per column: extra right shift to bring every row under kInputLimit
  std::int8_t frac[Count];    // per column: to_float fraction bits less the output row's shift
  std::uint8_t min_shift;     // smallest hidden-row activation shift

  bool prepare(const Net& net) noexcept {
    constexpr int p1 = Dense<In, Hidden, adp::act::Tanh>::kProductShift;
    constexpr auto limit = static_cast<std::uint32_t>(kInputLimit);
    int lowest = 255, highest = 0;
    for (int k = 0; k < Hidden; ++k) {
      lowest = net.hidden.shift[k] < lowest ? net.hidden.shift[k] : lowest;
      highest = net.hidden.shift[k] > highest ? net.hidden.shift[k] : highest;
    }
    min_shift = static_cast<std::uint8_t>(lowest);
    const int in_frac = 150 - net.input_exp_bias;
    for (int c = 0; c < Count; ++c) {
      int e = 0;
      for (; e <= 31; ++e) {
        bool fits = true;
        for (int k = 0; k < Hidden; ++k) {
          const int idx = k * In + First + c;
          const auto hi =
              static_cast<std::uint32_t>(net.hidden.w_hi[idx] < 0 ? -net.hidden.w_hi[idx] : net.hidden.w_hi[idx]);
          const std::uint32_t bound = ((hi * limit) >> p1) + 1u + ((net.hidden.w_lo[idx] * limit) >> (15 + p1)) + 1u;
          const int sh = net.hidden.shift[k] - lowest + e;
          fits = fits && (sh > 31 ? 0u : bound >> sh) <= limit;
        }
        if (fits) break;
      }
      if (e > 31) return false;
      extra[c] = static_cast<std::uint8_t>(e);
      const int f = 16 - in_frac + lowest - e;
      if (f < -128 || f > 127) return false;
      frac[c] = static_cast<std::int8_t>(f);
      for (int o = 0; o < Out; ++o) {
        const int total = net.output.shift[o] + f;
        if (total < 0 || total > 120) return false;
      }
      if (highest - lowest + e > 255) return false;
    }
    return true;
  }

  void apply(const Net& net, const std::int32_t* h, float* g) const noexcept {
    constexpr int p1 = Dense<In, Hidden, adp::act::Tanh>::kProductShift;
    std::int32_t tau[Hidden] = {};  // every element set below (cppcheck reads the loop as possibly empty)
    ADP_UNROLL
    for (int k = 0; k < Hidden; ++k) {
      const std::int32_t sign = detail::sign_mask(h[k]);
      const auto a = static_cast<std::uint32_t>((h[k] ^ sign) - sign);
      tau[k] = detail::min_of(65536 - static_cast<std::int32_t>((a * a) >> 16), kInputLimit);
    }
    ADP_UNROLL
    for (int c = 0; c < Count; ++c) {
      std::int32_t x[Hidden];
      ADP_UNROLL
      for (int k = 0; k < Hidden; ++k) {
        const int idx = k * In + First + c;
        const std::int32_t q = ((static_cast<std::int32_t>(net.hidden.w_hi[idx]) * tau[k]) >> p1) +
                               ((static_cast<std::int32_t>(net.hidden.w_lo[idx]) * tau[k]) >> (15 + p1));
        const int sh = net.hidden.shift[k] - min_shift + extra[c];
        const std::int32_t v = q >> (sh < 31 ? sh : 31);
        x[k] = detail::max_of(detail::min_of(v, kInputLimit), -kInputLimit);
      }
      ADP_UNROLL
      for (int o = 0; o < Out; ++o)
        g[o * Count + c] =
            detail::to_float(net.output.accumulate(x, o) - net.output.b[o], net.output.shift[o] + frac[c]);
    }
  }
};

// The fixed-point type of a float network.
template <class FloatNet>
struct Quantised;
template <int In, int Hidden, int Out, class HiddenAct, class OutAct>
struct Quantised<adp::Mlp<In, Hidden, Out, HiddenAct, OutAct>> {
  using type = QuantisedMlp<In, Hidden, Out, HiddenAct, OutAct>;
};
template <class FloatNet>
using QuantisedT = typename Quantised<FloatNet>::type;

namespace detail {

// round(v), half away from zero up to the rounding of v +- 0.5 itself (it
// takes 0.49999997 to 1, and odd values in [2^23, 2^24) to even: one step of
// W either way); |v| < 2^31 - 128 checked by the caller.
inline std::int32_t round_to_int(float v) noexcept { return static_cast<std::int32_t>(v + (v < 0.0f ? -0.5f : 0.5f)); }

// One float layer into the fixed one, the layer input at 2^in_frac with
// |X| <= kInputLimit. Per row, the largest weight scale that keeps the
// weights under 2^30, the activation shift in [0, 31] (identity: the output
// exponent in [0, 120]) and the accumulator bound of the file comment.
template <int In, int Out, class Act>
bool quantise_layer(const adp::Dense<In, Out, Act>& f, int in_frac, Dense<In, Out, Act>& q) noexcept {
  using A = Activation<Act>;
  constexpr int k = Dense<In, Out, Act>::kProductShift;
  constexpr auto limit = static_cast<std::uint32_t>(kInputLimit);
  for (int o = 0; o < Out; ++o) {
    bool done = false;
    for (int fw = 45; fw >= 7 && !done; --fw) {
      const int acc_frac = in_frac + fw - 15 - k;  // the accumulator holds value * 2^acc_frac
      const int r = acc_frac - kActivationFrac - A::argument_halvings;
      if (A::bounded ? (r < 0 || r > 31) : (acc_frac < 0 || acc_frac > 120)) continue;
      if (acc_frac > 126) continue;
      const float ws = pow2(fw);
      std::uint32_t terms = 0;  // sum of the terms' largest magnitudes (file comment)
      bool fits = true;
      for (int i = 0; i < In; ++i) {
        const float v = f.w[o * In + i] * ws;
        if (!(__builtin_fabsf(v) <= 1073700000.0f)) {  // w_hi stays within int16
          fits = false;
          break;
        }
        const std::int32_t wi = round_to_int(v);
        const std::int32_t hi = wi >> 15;
        const auto lo = static_cast<std::uint32_t>(wi & 0x7FFF);
        q.w_hi[o * In + i] = static_cast<std::int16_t>(hi);
        q.w_lo[o * In + i] = static_cast<std::uint16_t>(lo);
        const auto ah = static_cast<std::uint32_t>(hi < 0 ? -hi : hi);
        terms += ((ah * limit) >> k) + 1u + ((lo * limit) >> (15 + k)) + 1u;
      }
      if (!fits) continue;
      const float bv = f.b[o] * pow2(acc_frac);
      if (!(__builtin_fabsf(bv) <= 2147483520.0f - 128.0f)) continue;
      // Half the activation shift's step (r in [0, 31]: 1 << 31 would not fit).
      const std::int32_t rounding = A::bounded && r > 0 ? static_cast<std::int32_t>(1u << (r - 1)) : 0;
      const std::int32_t bi = round_to_int(bv);
      const auto ab = static_cast<std::uint32_t>(bi < 0 ? -bi : bi) + static_cast<std::uint32_t>(rounding);
      if (terms > static_cast<std::uint32_t>(kAccumulatorLimit) ||
          ab > static_cast<std::uint32_t>(kAccumulatorLimit) - terms)
        continue;
      q.b[o] = bi + rounding;
      q.shift[o] = static_cast<std::uint8_t>(A::bounded ? r : acc_frac);
      done = true;
    }
    if (!done) return false;
  }
  return true;
}

}  // namespace detail

// Quantises net for inputs with |x_i| <= input_bound (larger inputs
// saturate there). Fails, leaving out zeroed, when input_bound is not a
// positive normal float of at most 32768, or a row cannot be represented:
// a weight or bias non-finite, or too large for the weight format and the
// accumulator at every weight scale (2^45 down to 2^7, W < 2^30) that still
// resolves a tanh or logistic argument to 2^-16 (input fraction bits +
// weight scale bits - 15 - product shift P >= 16, plus 1 for logistic):
// |w| * input_bound must stay under 2^(15 - P - h), h = 1 for logistic and
// 0 for tanh, or under half that when the bound is just over a power of
// two (for 2 inputs, P = 2: 2^12 to 2^13).
//
// Representable is not accurate: every input gets the same 17 bits over
// [-input_bound, input_bound], so a wide bound costs resolution. The
// budgets above are for the shipped configs' bound, 2; how the error grows
// with the bound is measured in docs/performance.md.
template <int In, int Hidden, int Out, class HiddenAct, class OutAct>
bool quantise(const adp::Mlp<In, Hidden, Out, HiddenAct, OutAct>& net, float input_bound,
              QuantisedMlp<In, Hidden, Out, HiddenAct, OutAct>& out) noexcept {
  out = QuantisedMlp<In, Hidden, Out, HiddenAct, OutAct>{};
  const std::uint32_t u = detail::bits_of(input_bound);
  const auto e = static_cast<int>((u >> 23) & 0xFFu);
  if ((u >> 31) != 0u || e == 0 || e == 0xFF) return false;  // negative, zero, subnormal, Inf, NaN
  // ceil(log2 bound): the exponent, plus one unless a power of two.
  const int ceil_log2 = e - 127 + ((u & 0x7FFFFFu) != 0u ? 1 : 0);
  const int in_frac = 16 - ceil_log2;  // bound * 2^in_frac <= 65536
  if (in_frac < 1 || in_frac > 60) return false;
  out.input_exp_bias = 150 - in_frac;
  const bool ok = detail::quantise_layer(net.layer, in_frac, out.hidden) &&
                  detail::quantise_layer(net.rest.layer, kActivationFrac, out.output);
  if (!ok) out = QuantisedMlp<In, Hidden, Out, HiddenAct, OutAct>{};
  return ok;
}

}  // namespace adp::fx
