// Fixed-size float32 multilayer perceptron: a compile-time chain of dense
// layers, each with its own activation policy. Weights live in plain arrays
// inside the struct; forward() is noexcept, allocation-free and does the same
// work for every input.
//
// The sizes are compile-time constants, so forward() is unrolled completely
// (ADP_UNROLL): straight-line code with every weight at a fixed offset and
// the activation inlined once per unit, which lets the compiler keep the
// activation's constants in registers across the units of a layer.
//
// On hosts with 128-bit SIMD (ADP_SIMD, activation.hpp) a layer of a
// multiple of four units runs four units at a time: the same sums in the
// same order and fast_tanh lane by lane, so its output is the scalar loop's
// bit for bit (tests/test_mlp.cpp) and host results do not depend on it; it
// only makes the host faster (tests/bench/bench_tick.cpp, figures in
// docs/performance.md). Other layers, and every layer on the Cortex-M
// targets, run the scalar loop.
#pragma once

#include <cstddef>
#include <cstring>

#include "adp/activation.hpp"
#include "adp/config.hpp"

namespace adp {

template <int In, int Out, class Act>
struct Dense {
  static_assert(In > 0 && Out > 0, "layer sizes must be positive");
  static constexpr int in = In;
  static constexpr int out = Out;
  using activation = Act;

  float w[Out * In];  // row-major: w[o * In + i] multiplies input i into output o
  float b[Out];

  void forward(const float* x, float* y) const noexcept {
#ifdef ADP_SIMD
    if constexpr (Out % 4 == 0) {
      forward_by_four(x, y);
      return;
    }
#endif
    ADP_UNROLL
    for (int o = 0; o < Out; ++o) {
      float s = b[o];
      ADP_UNROLL
      for (int i = 0; i < In; ++i) s += w[o * In + i] * x[i];
      y[o] = Act::apply(s);
    }
  }

  static constexpr std::size_t weight_count = static_cast<std::size_t>(Out) * (In + 1);

 private:
#ifdef ADP_SIMD
  // Four units at a time: the same sums in the same order and the same
  // activation per lane, so y is bit for bit the scalar loop's.
  void forward_by_four(const float* x, float* y) const noexcept {
    ADP_UNROLL
    for (int o = 0; o < Out; o += 4) {
      f32x4 s;
      std::memcpy(&s, b + o, sizeof s);
#ifdef ADP_SHUFFLE
      if constexpr (In == 2) {
        // Rows o .. o+3 are 8 consecutive floats: two loads, and a
        // shuffle per column.
        f32x4 lo, hi;
        std::memcpy(&lo, w + o * In, sizeof lo);
        std::memcpy(&hi, w + o * In + 4, sizeof hi);
        s += __builtin_shufflevector(lo, hi, 0, 2, 4, 6) * x[0];
        s += __builtin_shufflevector(lo, hi, 1, 3, 5, 7) * x[1];
      } else
#endif
      {
        ADP_UNROLL
        for (int i = 0; i < In; ++i)
          s += f32x4{w[o * In + i], w[(o + 1) * In + i], w[(o + 2) * In + i], w[(o + 3) * In + i]} * x[i];
      }
      s = Act::apply(s);
      std::memcpy(y + o, &s, sizeof s);
    }
  }
#endif
};

template <class... Layers>
struct Network;

template <class L>
struct Network<L> {
  static constexpr int in = L::in;
  static constexpr int out = L::out;
  static constexpr std::size_t weight_count = L::weight_count;
  L layer;
  void forward(const float* x, float* y) const noexcept { layer.forward(x, y); }
};

template <class L, class Next, class... Rest>
struct Network<L, Next, Rest...> {
  using Tail = Network<Next, Rest...>;
  static_assert(L::out == Tail::in, "consecutive layer sizes must agree");
  static constexpr int in = L::in;
  static constexpr int out = Tail::out;
  static constexpr std::size_t weight_count = L::weight_count + Tail::weight_count;
  L layer;
  Tail rest;
  void forward(const float* x, float* y) const noexcept {
    float h[L::out];
    layer.forward(x, h);
    rest.forward(h, y);
  }
  // The same, handing back the first layer's outputs (L::out floats).
  void forward(const float* x, float* h, float* y) const noexcept {
    layer.forward(x, h);
    rest.forward(h, y);
  }
};

// The three-layer (one hidden layer) networks of the method.
template <int In, int Hidden, int Out, class HiddenAct, class OutAct>
using Mlp = Network<Dense<In, Hidden, HiddenAct>, Dense<Hidden, Out, OutAct>>;

// The derivative of a tanh-hidden, identity-output network's outputs with
// respect to its inputs First .. First + Count - 1, at the hidden activations
// h of a forward pass (h = tanh(W1 x + b1), so dh/ds = 1 - h^2): no second
// forward pass. g[o * Count + c] = sum_k W2[o][k] (1 - h_k^2) W1[k][First + c].
// (h is fast_tanh's, so 1 - h^2 is the derivative of the exact tanh at the
// same argument to within fast_tanh's error, 3.2e-7.)
template <int First, int Count, int In, int Hidden, int Out>
__attribute__((always_inline)) inline void input_gain(const Mlp<In, Hidden, Out, act::Tanh, act::Identity>& net,
                                                      const float* h, float* g) noexcept {
  static_assert(First >= 0 && Count > 0 && First + Count <= In, "input columns out of range");
  const float* w1 = net.layer.w;
  const float* w2 = net.rest.layer.w;
  // Sums in locals (g may alias the weights, which would force a store per
  // term), and w (1 - h^2) as w - (w h) h: no copy of the constant 1.
  float sum[Out * Count] = {};
  ADP_UNROLL
  for (int k = 0; k < Hidden; ++k) {
    ADP_UNROLL
    for (int c = 0; c < Count; ++c) {
      const float w = w1[k * In + First + c];
      const float t = w - (w * h[k]) * h[k];
      ADP_UNROLL
      for (int o = 0; o < Out; ++o) sum[o * Count + c] += w2[o * Hidden + k] * t;
    }
  }
  ADP_UNROLL
  for (int i = 0; i < Out * Count; ++i) g[i] = sum[i];
}

}  // namespace adp
