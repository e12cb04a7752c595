// labels: unit
// The true dead-zone: output, slope, inverse, the utility W and the
// monotonicity check, for the paper's two dead-zones and a parametric one.
#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "adp/sim/plant.hpp"

using adp::sim::DeadZone;

namespace {

DeadZone parametric() {
  DeadZone d{};
  d.b_l = -0.25;
  d.b_r = 0.15;
  d.s_l = 0.9;
  d.a_l = -0.05;
  d.c_l = 0.1;
  d.s_r = 1.2;
  d.a_r = 0.1;
  d.c_r = 0.05;
  return d;
}

struct Case {
  const char* name;
  DeadZone dz;
  double v_min, v_max;
};

std::vector<Case> cases() {
  return {{"paper linear", DeadZone::paper_linear(), -2.0, 2.0},
          {"paper nonlinear", DeadZone::paper_nonlinear(), -4.0, 4.5},
          {"parametric", parametric(), -3.0, 3.0}};
}

// Composite 5-point Gauss-Legendre with the textbook nodes (independent of
// the library's own quadrature).
template <class F>
double gauss5(F&& f, double a, double b, int panels) {
  static const double x[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640};
  static const double w[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                              0.2369268850561891};
  const double h = (b - a) / panels;
  double sum = 0.0;
  for (int p = 0; p < panels; ++p) {
    const double mid = a + (p + 0.5) * h;
    for (int i = 0; i < 5; ++i) sum += 0.5 * h * w[i] * f(mid + 0.5 * h * x[i]);
  }
  return sum;
}

}  // namespace

TEST_CASE("dead-zone outputs of the paper's two actuators") {
  const DeadZone lin = DeadZone::paper_linear();
  CHECK(lin.output(0.5) == Approx(0.4).margin(1e-15));
  CHECK(lin.output(-0.5) == Approx(-0.4).margin(1e-15));
  CHECK(lin.output(0.1) == 0.0);
  CHECK(lin.output(-0.1) == 0.0);
  CHECK(lin.output(0.05) == 0.0);
  CHECK(lin.output(-0.0999) == 0.0);
  const DeadZone non = DeadZone::paper_nonlinear();
  CHECK(non.output(1.0) == Approx((1.0 - 0.3 * std::sin(1.0)) * 0.8).margin(1e-15));
  CHECK(non.output(-1.0) == Approx((0.8 - 0.2 * std::cos(-1.0)) * (-0.8)).margin(1e-15));
  CHECK(non.output(0.19) == 0.0);
  CHECK(non.output(-0.19) == 0.0);
  CHECK(non.derivative(0.0) == 0.0);
  CHECK(non.derivative(0.2) == Approx(1.0 - 0.3 * std::sin(0.2)).margin(1e-15));
}

TEST_CASE("dead-zone slope agrees with finite differences on both sides") {
  for (const Case& c : cases()) {
    INFO(c.name);
    const double h = 1e-6;
    for (double v = c.v_min + 0.01; v < c.v_max - 0.01; v += 0.037) {
      if (v > c.dz.b_l - 2 * h && v < c.dz.b_r + 2 * h) {
        CHECK(c.dz.derivative(v) == 0.0);
        continue;
      }
      const double fd = (c.dz.output(v + h) - c.dz.output(v - h)) / (2 * h);
      CHECK(c.dz.derivative(v) == Approx(fd).margin(1e-8));
    }
  }
}

TEST_CASE("inverse round trips over the whole monotone range") {
  for (const Case& c : cases()) {
    INFO(c.name);
    const int k = 400;
    for (int i = 0; i <= k; ++i) {
      const double v = c.v_min + (c.v_max - c.v_min) * i / k;
      const double u = c.dz.output(v);
      const double back = c.dz.inverse(u, c.v_min, c.v_max);
      // Phi(inverse(u)) = u to the stated tolerance...
      CHECK(std::fabs(c.dz.output(back) - u) < 1e-13);
      // ...and outside the band the command itself comes back.
      if (v > c.dz.b_r || v < c.dz.b_l) {
        INFO("v = " << v);
        CHECK(std::fabs(back - v) < 1e-12);
      } else {
        CHECK(back == 0.0);
      }
    }
    // Output side: a fine grid of u over [Phi(v_min), Phi(v_max)].
    const double u_lo = c.dz.output(c.v_min), u_hi = c.dz.output(c.v_max);
    for (int i = 0; i <= k; ++i) {
      const double u = u_lo + (u_hi - u_lo) * i / k;
      const double v = c.dz.inverse(u, c.v_min, c.v_max);
      CHECK(v >= c.v_min);
      CHECK(v <= c.v_max);
      CHECK(std::fabs(c.dz.output(v) - u) < 1e-13);
      if (u > 0.0) CHECK(v > c.dz.b_r);
      if (u < 0.0) CHECK(v < c.dz.b_l);
    }
    // Tiny outputs just beside the band.
    for (double u : {1e-300, 1e-15, 1e-9, -1e-9, -1e-15, -1e-300}) {
      const double v = c.dz.inverse(u, c.v_min, c.v_max);
      CHECK(std::fabs(c.dz.output(v) - u) < 1e-13);
      CHECK(std::fabs(v - (u > 0 ? c.dz.b_r : c.dz.b_l)) < 1e-8);
    }
    CHECK(c.dz.inverse(u_hi, c.v_min, c.v_max) == c.v_max);
    CHECK(c.dz.inverse(u_lo, c.v_min, c.v_max) == c.v_min);
  }
}

TEST_CASE("inverse refuses outputs outside the range and ranges without the band") {
  const DeadZone d = DeadZone::paper_nonlinear();
  const double hi = d.output(4.5), lo = d.output(-4.0);
  CHECK_THROWS_AS(d.inverse(std::nextafter(hi, 10.0), -4.0, 4.5), std::domain_error);
  CHECK_THROWS_AS(d.inverse(std::nextafter(lo, -10.0), -4.0, 4.5), std::domain_error);
  CHECK_THROWS_AS(d.inverse(NAN, -4.0, 4.5), std::domain_error);
  CHECK_THROWS_AS(d.utility(100.0, 0.05, -4.0, 4.5), std::domain_error);
  CHECK_THROWS_AS(d.inverse(0.1, 0.0, 4.5), std::invalid_argument);   // v_min inside the band
  CHECK_THROWS_AS(d.inverse(0.1, -4.0, 0.1), std::invalid_argument);  // v_max inside the band
  try {
    d.inverse(50.0, -4.0, 4.5);
    FAIL("no exception");
  } catch (const std::domain_error& e) {
    CHECK(std::string(e.what()).find("outside") != std::string::npos);
  }
}

TEST_CASE("W of the linear dead-zone equals its closed form R (u^2 + 0.2 |u|)") {
  const DeadZone d = DeadZone::paper_linear();
  const double r = 0.05;
  const double u_hi = d.output(2.0), u_lo = d.output(-2.0);
  for (int i = 0; i <= 200; ++i) {
    const double u = u_lo + (u_hi - u_lo) * i / 200;
    const double exact = r * (u * u + 0.2 * std::fabs(u));
    INFO("u = " << u);
    CHECK(std::fabs(d.utility(u, r, -2.0, 2.0) - exact) < 1e-12);
    CHECK(d.utility_derivative(u, r, -2.0, 2.0) ==
          Approx(u == 0.0 ? 0.0 : 2 * r * (u + (u > 0 ? 0.1 : -0.1))).margin(1e-13));
  }
  CHECK(d.utility(0.0, r, -2.0, 2.0) == 0.0);
}

TEST_CASE("W of nonlinear dead-zones matches direct quadrature of the inverse") {
  for (const Case& c : cases()) {
    INFO(c.name);
    const double r = 0.05;
    const double u_hi = c.dz.output(c.v_max), u_lo = c.dz.output(c.v_min);
    for (double frac : {0.001, 0.1, 0.37, 0.8, 1.0}) {
      for (double u : {frac * u_hi, frac * u_lo}) {
        // int_0^u Phi^-1(s) ds directly in s (Phi^-1 is smooth on each side).
        const double direct = 2 * r * gauss5([&](double s) { return c.dz.inverse(s, c.v_min, c.v_max); }, 0.0, u, 200);
        INFO("u = " << u);
        CHECK(std::fabs(c.dz.utility(u, r, c.v_min, c.v_max) - direct) < 1e-12);
      }
    }
  }
}

TEST_CASE("W is zero at zero, positive, increasing in |u|, and dW/du = 2 r Phi^-1(u)") {
  for (const Case& c : cases()) {
    INFO(c.name);
    const double r = 0.2;
    const double u_hi = c.dz.output(c.v_max), u_lo = c.dz.output(c.v_min);
    double prev_pos = 0.0, prev_neg = 0.0;
    for (int i = 1; i <= 50; ++i) {
      const double wp = c.dz.utility(u_hi * i / 50, r, c.v_min, c.v_max);
      const double wn = c.dz.utility(u_lo * i / 50, r, c.v_min, c.v_max);
      CHECK(wp > prev_pos);
      CHECK(wn > prev_neg);
      prev_pos = wp;
      prev_neg = wn;
    }
    const double h = 1e-6;
    for (double u : {0.3 * u_hi, 0.9 * u_hi, 0.3 * u_lo, 0.9 * u_lo}) {
      const double fd = (c.dz.utility(u + h, r, c.v_min, c.v_max) - c.dz.utility(u - h, r, c.v_min, c.v_max)) / (2 * h);
      CHECK(c.dz.utility_derivative(u, r, c.v_min, c.v_max) == Approx(fd).margin(1e-8));
    }
  }
}

TEST_CASE("monotone_on: the pendulum's dead-zone is monotone on [-4, 4.5], not on [-6, 6]") {
  const DeadZone d = DeadZone::paper_nonlinear();
  CHECK(d.monotone_on(-4.0, 4.5));
  CHECK_FALSE(d.monotone_on(-6.0, 6.0));
  // Each side on its own: the right side turns over before 2 pi, the left
  // side between -4 and -5.
  CHECK_FALSE(d.monotone_on(-4.0, 6.0));
  CHECK_FALSE(d.monotone_on(-5.0, 4.5));
  CHECK(d.monotone_on(-1.0, 1.0));
  // The turning points bracket where the slope changes sign.
  CHECK(d.derivative(4.5) > 0.0);
  CHECK(d.derivative(6.0) < 0.0);
  CHECK(d.derivative(-4.0) > 0.0);
  CHECK(d.derivative(-5.0) < 0.0);

  CHECK(DeadZone::paper_linear().monotone_on(-100.0, 100.0));
  CHECK(parametric().monotone_on(-3.0, 3.0));
  CHECK_FALSE(d.monotone_on(1.0, 1.0));   // empty range
  CHECK_FALSE(d.monotone_on(2.0, -2.0));  // reversed
  CHECK_FALSE(d.monotone_on(-4.0, INFINITY));
  // Ranges far wider than 0.01 x INT_MAX (found by fuzz_config: the cell
  // count overflowed an int): a linear dead-zone is still proved monotone,
  // the nonlinear one still refused, both with at most 10^5 starting cells.
  CHECK(DeadZone::paper_linear().monotone_on(-2e74, 2.1));
  CHECK(DeadZone::paper_linear().monotone_on(-1e9, 1e9));
  CHECK_FALSE(d.monotone_on(-2e74, 2.1));
  CHECK_FALSE(d.monotone_on(-1e9, 1e9));
}

TEST_CASE("monotone_on finds a narrow dip that sparse sampling would miss") {
  // Right side slope 1 + a cos v (v - b) + a sin v with a chosen so the slope
  // just dips below zero in a short interval: tune s so the minimum of the
  // slope on [b_r, 7] is slightly negative.
  DeadZone d = DeadZone::paper_nonlinear();
  double v_at_min = 0.0, slope_min = 1e9;
  for (double v = 3.0; v < 7.0; v += 1e-5) {
    const double s = d.derivative(v);
    if (s < slope_min) {
      slope_min = s;
      v_at_min = v;
    }
  }
  REQUIRE(slope_min < 0.0);
  // Shift s_r so the minimum slope is -1e-6: the slope is negative only on
  // an interval of width ~1e-3 around v_at_min.
  d.s_r -= slope_min + 1e-6;
  CHECK(d.derivative(v_at_min) < 0.0);
  CHECK(d.derivative(v_at_min + 0.01) > 0.0);
  CHECK(d.derivative(v_at_min - 0.01) > 0.0);
  CHECK_FALSE(d.monotone_on(-1.0, 7.0));
  // Lift it to +1e-6: now strictly increasing, and provably so.
  d.s_r += 2e-6;
  CHECK(d.monotone_on(-1.0, 7.0));
}
