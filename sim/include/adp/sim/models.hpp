// The simulated plants' and dead-zones' equations, templated on the scalar
// so the same code runs in the host simulator (double), in the PIL image on
// the target (double, software-emulated where the FPU is single precision),
// and in derivative checks. Header-only, no allocation.
#pragma once

#include <cmath>

namespace adp::sim::models {

// Example 1 of the seed paper (after Chen and Jagannathan 2008).
struct Example1 {
  static constexpr int n = 2, m = 1;
  template <class T>
  static void step(const T* x, const T* u, T* x_next) {
    x_next[0] = x[0] + T(0.05) * x[1];
    x_next[1] = T(-0.0005) * x[0] - T(0.0335) * x[0] * x[0] * x[0] + x[1] + T(0.05) * u[0];
  }
};

// Example 2 of the seed paper: the pendulum.
struct Pendulum {
  static constexpr int n = 2, m = 1;
  template <class T>
  static void step(const T* x, const T* u, T* x_next) {
    using std::sin;
    x_next[0] = x[0] + T(0.1) * x[1];
    x_next[1] = T(-0.49) * sin(x[0]) + T(0.8) * x[1] + T(0.1) * u[0];
  }
};

// One channel of the parametric dead-zone family
//   Phi(v) = (s_r + a_r sin v + c_r cos v)(v - b_r)  for v >= b_r
//          = 0                                      for b_l < v < b_r
//          = (s_l + a_l sin v + c_l cos v)(v - b_l)  for v <= b_l
template <class T>
struct DeadZoneParams {
  T b_l, b_r;
  T s_l, a_l, c_l;
  T s_r, a_r, c_r;
};

template <class T>
T dead_zone_output(const DeadZoneParams<T>& d, T v) {
  using std::cos;
  using std::sin;
  if (v >= d.b_r) return (d.s_r + d.a_r * sin(v) + d.c_r * cos(v)) * (v - d.b_r);
  if (v <= d.b_l) return (d.s_l + d.a_l * sin(v) + d.c_l * cos(v)) * (v - d.b_l);
  return T(0);
}

}  // namespace adp::sim::models
