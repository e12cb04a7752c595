// Fixed-size float32 multilayer perceptron: a compile-time chain of dense
// layers, each with its own activation policy. Weights live in plain arrays
// inside the struct; forward() is noexcept, allocation-free and does the same
// work for every input.
//
// The sizes are compile-time constants, so forward() is unrolled completely
// (ADP_UNROLL): straight-line code with every weight at a fixed offset and
// the activation inlined once per unit, which lets the compiler keep the
// activation's constants in registers across the units of a layer.
#pragma once

#include <cstddef>

// Full unrolling of the fixed-size loops (GCC 8+, Clang); other compilers
// ignore it.
#if defined(__GNUC__)
#define ADP_PRAGMA(x) _Pragma(#x)
#if defined(__clang__)
#define ADP_UNROLL ADP_PRAGMA(unroll)
#else
#define ADP_UNROLL ADP_PRAGMA(GCC unroll 128)
#endif
#else
#define ADP_UNROLL
#endif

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
    ADP_UNROLL
    for (int o = 0; o < Out; ++o) {
      float s = b[o];
      ADP_UNROLL
      for (int i = 0; i < In; ++i) s += w[o * In + i] * x[i];
      y[o] = Act::apply(s);
    }
  }

  static constexpr std::size_t weight_count = static_cast<std::size_t>(Out) * (In + 1);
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
};

// The three-layer (one hidden layer) networks of the method.
template <int In, int Hidden, int Out, class HiddenAct, class OutAct>
using Mlp = Network<Dense<In, Hidden, HiddenAct>, Dense<Hidden, Out, OutAct>>;

}  // namespace adp
