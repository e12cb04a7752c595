// Forward-mode dual numbers a + b eps (eps^2 = 0), nestable: Dual<Dual<double>>
// carries two independent directions and their mixed second derivative.
// The plant models are templated on the scalar, so running them on duals
// gives f, g and their Jacobians from the one written copy of the equations.
#pragma once

#include <cmath>

namespace adp::sim::ad {

template <class T>
struct Dual {
  T a;  // value
  T b;  // derivative along the seeded direction

  Dual() : a(0.0), b(0.0) {}
  explicit Dual(double value) : a(value), b(0.0) {}
  Dual(T value, T derivative) : a(value), b(derivative) {}
};

template <class T>
Dual<T> operator+(const Dual<T>& x, const Dual<T>& y) {
  return Dual<T>(x.a + y.a, x.b + y.b);
}
template <class T>
Dual<T> operator-(const Dual<T>& x, const Dual<T>& y) {
  return Dual<T>(x.a - y.a, x.b - y.b);
}
template <class T>
Dual<T> operator-(const Dual<T>& x) {
  return Dual<T>(-x.a, -x.b);
}
template <class T>
Dual<T> operator*(const Dual<T>& x, const Dual<T>& y) {
  return Dual<T>(x.a * y.a, x.a * y.b + x.b * y.a);
}
template <class T>
Dual<T> operator/(const Dual<T>& x, const Dual<T>& y) {
  return Dual<T>(x.a / y.a, (x.b * y.a - x.a * y.b) / (y.a * y.a));
}

template <class T>
Dual<T> sin(const Dual<T>& x) {
  using std::cos;
  using std::sin;
  return Dual<T>(sin(x.a), cos(x.a) * x.b);
}
template <class T>
Dual<T> cos(const Dual<T>& x) {
  using std::cos;
  using std::sin;
  return Dual<T>(cos(x.a), -(sin(x.a) * x.b));
}

}  // namespace adp::sim::ad
