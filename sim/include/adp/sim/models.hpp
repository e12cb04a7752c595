// The simulated plants' and dead-zones' equations, templated on the scalar
// so the same code runs in the host simulator (double), in the PIL image on
// the target (double, software-emulated where the FPU is single precision),
// and in derivative checks (forward-mode dual numbers, adp/sim/dual.hpp).
// Header-only, no allocation.
//
// Each plant model has n states, m inputs and p coefficients theta, with
// their nominal values in `nominal`. step(x, u, x_next, theta) is the one
// place its equations are written; step(x, u, x_next) runs the nominal plant.
// Every model is affine in u: x_next = f(x) + g(x) u.
#pragma once

#include <cmath>

namespace adp::sim::models {

// Example 1 of the seed paper (after Chen and Jagannathan 2008):
//   x1' = x1 + theta0 x2
//   x2' = theta1 x1 + theta2 x1^3 + x2 + theta3 u
struct Example1 {
  static constexpr int n = 2, m = 1, p = 4;
  static constexpr double nominal[p] = {0.05, -0.0005, -0.0335, 0.05};
  template <class T>
  static void step(const T* x, const T* u, T* x_next, const double* theta) {
    x_next[0] = x[0] + T(theta[0]) * x[1];
    x_next[1] = T(theta[1]) * x[0] + T(theta[2]) * x[0] * x[0] * x[0] + x[1] + T(theta[3]) * u[0];
  }
  template <class T>
  static void step(const T* x, const T* u, T* x_next) {
    step(x, u, x_next, nominal);
  }
};

// Example 2 of the seed paper: the pendulum.
//   x1' = x1 + theta0 x2
//   x2' = theta1 sin(x1) + theta2 x2 + theta3 u
struct Pendulum {
  static constexpr int n = 2, m = 1, p = 4;
  static constexpr double nominal[p] = {0.1, -0.49, 0.8, 0.1};
  template <class T>
  static void step(const T* x, const T* u, T* x_next, const double* theta) {
    using std::sin;
    x_next[0] = x[0] + T(theta[0]) * x[1];
    x_next[1] = T(theta[1]) * sin(x[0]) + T(theta[2]) * x[1] + T(theta[3]) * u[0];
  }
  template <class T>
  static void step(const T* x, const T* u, T* x_next) {
    step(x, u, x_next, nominal);
  }
};

// A three-state chain with a cubic spring, one input at the end of the chain
// (controllable; the linearisation at 0 is stable, eigenvalues inside the
// unit circle):
//   x1' = x1 + theta0 x2
//   x2' = x2 + theta1 x3
//   x3' = theta2 x1 + theta3 x1^3 + theta4 x2 + theta5 x3 + theta6 u
struct Cubic3 {
  static constexpr int n = 3, m = 1, p = 7;
  static constexpr double nominal[p] = {0.05, 0.05, -0.02, -0.03, -0.05, 0.95, 0.05};
  template <class T>
  static void step(const T* x, const T* u, T* x_next, const double* theta) {
    x_next[0] = x[0] + T(theta[0]) * x[1];
    x_next[1] = x[1] + T(theta[1]) * x[2];
    x_next[2] = T(theta[2]) * x[0] + T(theta[3]) * x[0] * x[0] * x[0] + T(theta[4]) * x[1] + T(theta[5]) * x[2] +
                T(theta[6]) * u[0];
  }
  template <class T>
  static void step(const T* x, const T* u, T* x_next) {
    step(x, u, x_next, nominal);
  }
};

// Example 1's oscillator with a second input acting on the first state:
//   x1' = x1 + theta0 x2 + theta1 u1
//   x2' = theta2 x1 + theta3 x1^3 + x2 + theta4 u2
struct TwoInput {
  static constexpr int n = 2, m = 2, p = 5;
  static constexpr double nominal[p] = {0.05, 0.05, -0.0005, -0.0335, 0.05};
  template <class T>
  static void step(const T* x, const T* u, T* x_next, const double* theta) {
    x_next[0] = x[0] + T(theta[0]) * x[1] + T(theta[1]) * u[0];
    x_next[1] = T(theta[2]) * x[0] + T(theta[3]) * x[0] * x[0] * x[0] + x[1] + T(theta[4]) * u[1];
  }
  template <class T>
  static void step(const T* x, const T* u, T* x_next) {
    step(x, u, x_next, nominal);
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

// One side's formula (s + a sin v + c cos v)(v - b), and its slope
// (a cos v - c sin v)(v - b) + (s + a sin v + c cos v), valid for any v.
template <class T>
T dead_zone_side(T s, T a, T c, T b, T v) {
  using std::cos;
  using std::sin;
  return (s + a * sin(v) + c * cos(v)) * (v - b);
}

template <class T>
T dead_zone_side_slope(T s, T a, T c, T b, T v) {
  using std::cos;
  using std::sin;
  return (a * cos(v) - c * sin(v)) * (v - b) + (s + a * sin(v) + c * cos(v));
}

template <class T>
T dead_zone_output(const DeadZoneParams<T>& d, T v) {
  if (v >= d.b_r) return dead_zone_side(d.s_r, d.a_r, d.c_r, d.b_r, v);
  if (v <= d.b_l) return dead_zone_side(d.s_l, d.a_l, d.c_l, d.b_l, v);
  return T(0);
}

// dPhi/dv: 0 inside the band; at v = b_r (b_l) the outer side's slope.
template <class T>
T dead_zone_derivative(const DeadZoneParams<T>& d, T v) {
  if (v >= d.b_r) return dead_zone_side_slope(d.s_r, d.a_r, d.c_r, d.b_r, v);
  if (v <= d.b_l) return dead_zone_side_slope(d.s_l, d.a_l, d.c_l, d.b_l, v);
  return T(0);
}

}  // namespace adp::sim::models
