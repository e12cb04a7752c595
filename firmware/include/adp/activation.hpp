// Activation policies for the fixed-size networks. Branch-free, no libm.
//
// fast_tanh is an odd rational approximation x * P(x^2) / Q(x^2) on a clamped
// argument; its coefficients are fitted by tools/fit_tanh.py (see there for
// the method) and its error bound is tested in tests/test_activation.cpp.
#pragma once

namespace adp {

// PROVISIONAL coefficients (Pade [7/6]); replaced by the fitted set.
inline float fast_tanh(float x) noexcept {
  constexpr float kClamp = 9.0f;
  x = x > kClamp ? kClamp : x;
  x = x < -kClamp ? -kClamp : x;
  const float x2 = x * x;
  const float p = x * (135135.0f + x2 * (17325.0f + x2 * (378.0f + x2)));
  const float q = 135135.0f + x2 * (62370.0f + x2 * (3150.0f + x2 * 28.0f));
  const float y = p / q;
  return y > 1.0f ? 1.0f : (y < -1.0f ? -1.0f : y);
}

namespace act {

struct Identity {
  static float apply(float x) noexcept { return x; }
};

struct Tanh {
  static float apply(float x) noexcept { return fast_tanh(x); }
};

// logistic(x) = 1 / (1 + exp(-x)) = (1 + tanh(x / 2)) / 2
struct Logistic {
  static float apply(float x) noexcept { return 0.5f + 0.5f * fast_tanh(0.5f * x); }
};

}  // namespace act
}  // namespace adp
