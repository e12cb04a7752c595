// The true actuator dead-zone: output, inverse, the nonquadratic utility W
// and the monotonicity check, in double precision.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "adp/format.hpp"
#include "adp/sim/plant.hpp"

namespace adp::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInverseTolerance = 1e-13;

// Nine significant digits: enough to tell a bound from its float.
std::string num(double x) { return number_text(x, 9); }

void check_range(const DeadZone& d, double v_min, double v_max) {
  if (!(d.b_l <= d.b_r))
    throw std::invalid_argument("dead-zone band edges out of order: b_l " + num(d.b_l) + " > b_r " + num(d.b_r));
  if (!(v_min <= d.b_l && d.b_r <= v_max))
    throw std::invalid_argument("command range [" + num(v_min) + ", " + num(v_max) +
                                "] does not contain the dead band [" + num(d.b_l) + ", " + num(d.b_r) + "]");
}

// Nodes and weights of n-point Gauss-Legendre quadrature on [-1, 1], by
// Newton's method on the Legendre polynomial (converged to machine precision).
template <int N>
struct GaussLegendre {
  std::array<double, N> x{}, w{};
  GaussLegendre() {
    for (int i = 0; i < N; ++i) {
      double z = std::cos(kPi * (i + 0.75) / (N + 0.5));
      double dp = 0.0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1.0, p1 = z;
        for (int k = 2; k <= N; ++k) {
          const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = N * (z * p1 - p0) / (z * z - 1.0);
        const double dz = p1 / dp;
        z -= dz;
        if (std::fabs(dz) < 1e-16) break;
      }
      // Recompute the derivative at the converged node for the weight.
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= N; ++k) {
        const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = N * (z * p1 - p0) / (z * z - 1.0);
      x[static_cast<std::size_t>(i)] = z;
      w[static_cast<std::size_t>(i)] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
  }
};

const GaussLegendre<10>& gauss10() {
  static const GaussLegendre<10> rule;
  return rule;
}

// int_a^b Phi(v) dv on one side of the band, where Phi is smooth: composite
// 10-point Gauss-Legendre on panels no longer than 0.5 (error far below
// 1e-15 relative for this family).
double integrate_output(const DeadZone& d, double a, double b) {
  if (a == b) return 0.0;
  const auto& gl = gauss10();
  const int panels = std::max(1, static_cast<int>(std::ceil(std::fabs(b - a) / 0.5)));
  const double h = (b - a) / panels;
  double sum = 0.0;
  for (int p = 0; p < panels; ++p) {
    const double lo = a + p * h;
    const double mid = lo + 0.5 * h;
    double s = 0.0;
    for (std::size_t i = 0; i < gl.x.size(); ++i) s += gl.w[i] * d.output(mid + 0.5 * h * gl.x[i]);
    sum += 0.5 * h * s;
  }
  return sum;
}

// Slope of one side's formula, whatever side of the band v is on.
double side_slope(const DeadZone& d, bool right, double v) {
  return right ? models::dead_zone_side_slope(d.s_r, d.a_r, d.c_r, d.b_r, v)
               : models::dead_zone_side_slope(d.s_l, d.a_l, d.c_l, d.b_l, v);
}

// Proves dPhi/dv > 0 on [lo, hi] for one side: with
// Phi = (s + a sin v + c cos v)(v - b), |Phi''| <= sqrt(a^2 + c^2) (|v - b| + 2).
bool side_increasing(const DeadZone& d, bool right, double lo, double hi) {
  if (!(lo < hi)) return true;  // empty or single point: nothing to violate
  const double a = right ? d.a_r : d.a_l, c = right ? d.c_r : d.c_l, b = right ? d.b_r : d.b_l;
  const double k = std::hypot(a, c);
  const double reach = std::max(std::fabs(lo - b), std::fabs(hi - b));
  const double lip = k * (reach + 2.0);
  // Cells of 0.01 to start with, at most 10^5 of them (a wider range starts
  // coarser and is refined where the bound needs it; an absurd one, say
  // 1e74 wide, fails the proof instead of overflowing the count).
  constexpr double kMaxCells = 1e5;
  const double want = std::ceil((hi - lo) / 0.01);
  const int cells = want < kMaxCells ? std::max(1, static_cast<int>(want)) : static_cast<int>(kMaxCells);
  const double h = (hi - lo) / cells;
  // Explicit stack of cells to refine; a cell is proved when the lower bound
  // (p0 + p1)/2 - lip * width / 2 of the slope on it is positive.
  struct Cell {
    double lo, hi, p_lo, p_hi;
    int depth;
  };
  std::vector<Cell> todo;
  double prev = side_slope(d, right, lo);
  if (!(prev > 0.0)) return false;
  for (int i = 0; i < cells; ++i) {
    const double c_lo = lo + i * h;
    const double c_hi = i + 1 == cells ? hi : lo + (i + 1) * h;
    const double p_hi = side_slope(d, right, c_hi);
    if (!(p_hi > 0.0)) return false;
    todo.push_back(Cell{c_lo, c_hi, prev, p_hi, 0});
    prev = p_hi;
    while (!todo.empty()) {
      const Cell cell = todo.back();
      todo.pop_back();
      const double width = cell.hi - cell.lo;
      if (0.5 * (cell.p_lo + cell.p_hi) - 0.5 * lip * width > 0.0) continue;
      if (cell.depth >= 40) return false;  // slope indistinguishable from 0
      const double mid = cell.lo + 0.5 * width;
      const double p_mid = side_slope(d, right, mid);
      if (!(p_mid > 0.0)) return false;
      todo.push_back(Cell{cell.lo, mid, cell.p_lo, p_mid, cell.depth + 1});
      todo.push_back(Cell{mid, cell.hi, p_mid, cell.p_hi, cell.depth + 1});
    }
  }
  return true;
}

}  // namespace

double DeadZone::output(double v) const { return models::dead_zone_output<double>(*this, v); }

double DeadZone::derivative(double v) const { return models::dead_zone_derivative<double>(*this, v); }

double DeadZone::inverse(double u, double v_min, double v_max) const {
  check_range(*this, v_min, v_max);
  const double u_lo = output(v_min), u_hi = output(v_max);
  if (!(u >= u_lo && u <= u_hi))
    throw std::domain_error("dead-zone output " + num(u) + " outside [" + num(u_lo) + ", " + num(u_hi) +
                            "], the range reached on commands [" + num(v_min) + ", " + num(v_max) + "]");
  if (u == 0.0) return 0.0;
  if (u == u_hi) return v_max;
  if (u == u_lo) return v_min;
  // Bracket [a, b] with Phi(a) - u < 0 < Phi(b) - u on the side holding u.
  double a = u > 0.0 ? b_r : v_min;
  double b = u > 0.0 ? v_max : b_l;
  const double ra = output(a) - u, rb = output(b) - u;
  // Start from the chord (false position), then Newton, falling back to
  // bisection whenever a Newton step leaves the bracket.
  double v = a - ra * (b - a) / (rb - ra);
  if (!(v > a && v < b)) v = 0.5 * (a + b);
  double best = std::fabs(ra) < std::fabs(rb) ? a : b;
  double best_r = std::min(std::fabs(ra), std::fabs(rb));
  double step_old = b - a, step = step_old;
  for (int it = 0; it < 200; ++it) {
    const double r = output(v) - u;
    if (std::fabs(r) < best_r) {
      best_r = std::fabs(r);
      best = v;
    }
    if (std::fabs(r) < kInverseTolerance) return v;
    if (r < 0.0) a = v;
    else b = v;
    const double slope = derivative(v);
    // Bisect when Newton would leave the bracket or would not halve the
    // step before last (slow convergence).
    double next = v - r / slope;
    const bool newton_ok = slope > 0.0 && next > a && next < b && std::fabs(2.0 * r) <= std::fabs(step_old * slope);
    if (!newton_ok) next = 0.5 * (a + b);
    if (!(next > a && next < b)) break;  // bracket down to adjacent doubles
    step_old = step;
    step = next - v;
    v = next;
  }
  return best;
}

double DeadZone::utility(double u, double r, double v_min, double v_max) const {
  if (u == 0.0) {
    check_range(*this, v_min, v_max);
    return 0.0;
  }
  const double V = inverse(u, v_min, v_max);
  // int_0^u Phi^-1(s) ds = u V - int_{b_r}^{V} Phi  (u > 0)
  //                      = u V + int_{V}^{b_l} Phi  (u < 0)
  const double integral = u > 0.0 ? u * V - integrate_output(*this, b_r, V) : u * V + integrate_output(*this, V, b_l);
  return 2.0 * r * integral;
}

double DeadZone::utility_derivative(double u, double r, double v_min, double v_max) const {
  return 2.0 * r * inverse(u, v_min, v_max);
}

bool DeadZone::monotone_on(double v_min, double v_max) const {
  if (!(v_min < v_max) || !std::isfinite(v_min) || !std::isfinite(v_max)) return false;
  // Right side: [max(b_r, v_min), v_max]; left side: [v_min, min(b_l, v_max)].
  if (v_max > b_r && !side_increasing(*this, true, std::max(b_r, v_min), v_max)) return false;
  if (v_min < b_l && !side_increasing(*this, false, v_min, std::min(b_l, v_max))) return false;
  return true;
}

DeadZone DeadZone::paper_linear() {
  DeadZone d{};
  d.b_l = -0.1;
  d.b_r = 0.1;
  d.s_l = 1.0;
  d.a_l = 0.0;
  d.c_l = 0.0;
  d.s_r = 1.0;
  d.a_r = 0.0;
  d.c_r = 0.0;
  return d;
}

DeadZone DeadZone::paper_nonlinear() {
  DeadZone d{};
  d.b_l = -0.2;
  d.b_r = 0.2;
  d.s_l = 0.8;
  d.a_l = 0.0;
  d.c_l = -0.2;
  d.s_r = 1.0;
  d.a_r = -0.3;
  d.c_r = 0.0;
  return d;
}

}  // namespace adp::sim
