// labels: unit
// The dead-zone inverse table (adp/inverse_table.hpp), built in double from a
// true dead-zone and checked against it: round trip, the dead-band edges,
// clamping, monotonicity, and the W(u) integral it carries.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "adp/inverse_table.hpp"
#include "adp/sim/models.hpp"
#include "adp/sim/plant.hpp"

namespace {

constexpr int kL = 97;  // the firmware's default (adp::Shape)
using Table = adp::InverseTable<kL>;
constexpr double kR = 0.05;  // the paper's R

// The table for one channel: nodes v at u = +-i * range / (L-1) from the
// true inverse; node 0 carries the band edge; W accumulated cell by cell as
// the exact integral of the linear interpolant of v (trapezoid), so the
// table's own in-cell quadratic continues it without a seam.
Table build(double u_min, double u_max, double b_l, double b_r, double r,
            const std::function<double(double)>& inverse) {
  Table t{};
  t.u_min = static_cast<float>(u_min);
  t.u_max = static_cast<float>(u_max);
  t.r_diag = static_cast<float>(r);
  // The nodes sit on the grid the firmware computes from its float limits.
  const double up = static_cast<double>(t.u_max), un = -static_cast<double>(t.u_min);
  double vp_prev = b_r, vn_prev = b_l, wp = 0.0, wn = 0.0;
  t.v_pos[0] = static_cast<float>(b_r);
  t.v_neg[0] = static_cast<float>(b_l);
  t.w_pos[0] = t.w_neg[0] = 0.0f;
  for (int i = 1; i < kL; ++i) {
    const double vp = inverse(up * i / (kL - 1));
    const double vn = inverse(-un * i / (kL - 1));
    wp += 2.0 * r * (up / (kL - 1)) * 0.5 * (vp_prev + vp);
    wn += 2.0 * r * (un / (kL - 1)) * 0.5 * (-(vn_prev + vn));
    t.v_pos[i] = static_cast<float>(vp);
    t.v_neg[i] = static_cast<float>(vn);
    t.w_pos[i] = static_cast<float>(wp);
    t.w_neg[i] = static_cast<float>(wn);
    vp_prev = vp;
    vn_prev = vn;
  }
  return t;
}

struct Case {
  const char* name;
  adp::sim::models::DeadZoneParams<double> dz;
  double v_min, v_max;
  std::function<double(double)> inverse;
};

double phi(const Case& c, double v) { return adp::sim::models::dead_zone_output(c.dz, v); }

// The paper's linear dead-zone, u = v -+ 0.1 outside |v| < 0.1, with its
// closed-form inverse (independent of the simulator's Newton inverse).
Case linear_case() {
  adp::sim::models::DeadZoneParams<double> dz{-0.1, 0.1, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0};
  return Case{"paper linear", dz, -2.1, 2.1, [](double u) { return u > 0.0 ? u + 0.1 : (u < 0.0 ? u - 0.1 : 0.0); }};
}

// The paper's nonlinear dead-zone, inverted by the simulator.
Case nonlinear_case() {
  const adp::sim::DeadZone dz = adp::sim::DeadZone::paper_nonlinear();
  const double v_min = -2.33, v_max = 2.58;
  return Case{"paper nonlinear", dz, v_min, v_max,
              [dz, v_min, v_max](double u) { return dz.inverse(u, v_min, v_max); }};
}

// The output range [Phi(v_min), Phi(v_max)], rounded inward to float so
// every node lies inside what the commands can reach.
Table build(const Case& c, double r = kR) {
  const double lo = phi(c, c.v_min), hi = phi(c, c.v_max);
  float u_min = static_cast<float>(lo), u_max = static_cast<float>(hi);
  if (static_cast<double>(u_min) < lo) u_min = std::nextafter(u_min, 0.0f);
  if (static_cast<double>(u_max) > hi) u_max = std::nextafter(u_max, 0.0f);
  return build(u_min, u_max, c.dz.b_l, c.dz.b_r, r, c.inverse);
}

// A dense grid over [a, b] with both ends included.
template <class F>
void for_grid(double a, double b, int points, F&& f) {
  for (int k = 0; k < points; ++k) f(a + (b - a) * k / (points - 1));
}

constexpr int kGrid = 40001;

}  // namespace

TEST_CASE("Nonlinear dead-zone parameters are the paper's", "[inverse_table]") {
  const auto dz = adp::sim::DeadZone::paper_nonlinear();
  // u = (1 - 0.3 sin v)(v - 0.2) for v >= 0.2, (0.8 - 0.2 cos v)(v + 0.2) for v <= -0.2.
  for (double v : {0.2, 0.7, 1.5, 2.5})
    CHECK(dz.output(v) == Approx((1.0 - 0.3 * std::sin(v)) * (v - 0.2)).margin(1e-12));
  for (double v : {-0.2, -0.9, -2.3})
    CHECK(dz.output(v) == Approx((0.8 - 0.2 * std::cos(v)) * (v + 0.2)).margin(1e-12));
  CHECK(dz.output(0.0) == 0.0);
  CHECK(dz.b_l == -0.2);
  CHECK(dz.b_r == 0.2);
}

TEST_CASE("Inverse table round trip Phi(lookup(u).v) = u", "[inverse_table]") {
  // Linear dead-zone: the inverse is linear on each side, so interpolation
  // is exact and only float rounding remains.
  {
    const Case c = linear_case();
    const Table t = build(c);
    double worst = 0.0;
    for_grid(t.u_min, t.u_max, kGrid, [&](double u) {
      const float uf = static_cast<float>(u);
      worst = std::max(worst, std::abs(phi(c, static_cast<double>(t.lookup(uf).v)) - static_cast<double>(uf)));
    });
    INFO("linear: max |Phi(lookup(u).v) - u| = " << worst);
    CHECK(worst <= 1e-4);
    CHECK(worst <= 1e-6);
  }
  // Nonlinear dead-zone: in each cell of width h the linear interpolant of
  // g = Phi^-1 is off by at most h^2/8 max|g''| in v, i.e. that times
  // max Phi' in u. Check every cell against its own bound (g'' estimated by
  // central differences of the true inverse, 10% margin, plus 2e-6 of float
  // rounding). The curvature near v = 1.5 (Phi' = 0.67, g'' = -1.1) sets
  // the largest cell error: 1.1e-4 with 65 nodes per side, which is why the
  // firmware's default is 97 nodes (about 5e-5), inside the 1e-4 required.
  {
    const Case c = nonlinear_case();
    const Table t = build(c);
    double worst = 0.0, worst_bound = 0.0;
    for (int side = 0; side < 2; ++side) {
      const double end = side == 0 ? static_cast<double>(t.u_max) : static_cast<double>(t.u_min);
      const double h = end / (kL - 1);  // signed cell width
      for (int i = 0; i < kL - 1; ++i) {
        double g2 = 0.0, dphi = 0.0;
        const double d = h / 32.0;
        for (int k = 0; k < 8; ++k) {
          const double u = h * (i + (k + 0.5) / 8.0);
          const double gm = c.inverse(u - d), g0 = c.inverse(u), gp = c.inverse(u + d);
          g2 = std::max(g2, std::abs((gp - 2.0 * g0 + gm) / (d * d)));
          dphi = std::max(dphi, std::abs(2.0 * d / (gp - gm)));  // Phi' = 1 / g'
        }
        const double bound = 1.1 * h * h / 8.0 * g2 * dphi + 2e-6;
        double cell_worst = 0.0;
        for_grid(h * i, h * (i + 1), 201, [&](double u) {
          const float uf = static_cast<float>(u);
          cell_worst =
              std::max(cell_worst, std::abs(phi(c, static_cast<double>(t.lookup(uf).v)) - static_cast<double>(uf)));
        });
        INFO("side " << (side == 0 ? "+" : "-") << " cell " << i << ": error " << cell_worst << ", bound " << bound);
        CHECK(cell_worst <= bound);
        worst = std::max(worst, cell_worst);
        worst_bound = std::max(worst_bound, bound);
      }
    }
    INFO("nonlinear: max |Phi(lookup(u).v) - u| = " << worst << " (largest cell bound " << worst_bound << ")");
    CHECK(worst <= 1e-4);
  }
}

TEST_CASE("Inverse table dead-band edges and clamping", "[inverse_table]") {
  for (const Case& c : {linear_case(), nonlinear_case()}) {
    INFO(c.name);
    const Table t = build(c);
    const float tiny = std::numeric_limits<float>::denorm_min();
    const float inf = std::numeric_limits<float>::infinity();
    CHECK(t.lookup(0.0f).v == 0.0f);
    CHECK(t.lookup(-0.0f).v == 0.0f);
    CHECK(t.lookup(0.0f).w == 0.0f);
    for (float eps : {tiny, 1e-30f, 1e-9f}) {
      CHECK(t.lookup(eps).v == Approx(c.dz.b_r).margin(1e-6));
      CHECK(t.lookup(-eps).v == Approx(c.dz.b_l).margin(1e-6));
      CHECK(t.lookup(eps).w >= 0.0f);
      CHECK(t.lookup(-eps).w >= 0.0f);
    }
    // The range ends map to the command range ends.
    CHECK(t.lookup(t.u_max).v == Approx(c.v_max).margin(1e-5));
    CHECK(t.lookup(t.u_min).v == Approx(c.v_min).margin(1e-5));
    // Beyond the range: clamped to the end value, bit for bit.
    const auto top = t.lookup(t.u_max), bottom = t.lookup(t.u_min);
    for (float u : {t.u_max * 1.0001f, t.u_max + 1.0f, 1e30f, std::numeric_limits<float>::max(), inf}) {
      CHECK(t.lookup(u).v == top.v);
      CHECK(t.lookup(u).w == top.w);
    }
    for (float u : {t.u_min * 1.0001f, t.u_min - 1.0f, -1e30f, std::numeric_limits<float>::lowest(), -inf}) {
      CHECK(t.lookup(u).v == bottom.v);
      CHECK(t.lookup(u).w == bottom.w);
    }
  }
}

TEST_CASE("Inverse table is monotone; the only jump is b_l -> 0 -> b_r at u = 0", "[inverse_table]") {
  for (const Case& c : {linear_case(), nonlinear_case()}) {
    INFO(c.name);
    const Table t = build(c);
    float prev_v = -std::numeric_limits<float>::infinity();
    float prev_u = 0.0f;
    int violations = 0;
    for_grid(t.u_min, t.u_max, kGrid, [&](double u) {
      const float uf = static_cast<float>(u);
      const float v = t.lookup(uf).v;
      // Sides of the band: negative outputs need commands at or below b_l,
      // positive ones at or above b_r.
      if (uf < 0.0f && !(v <= static_cast<float>(c.dz.b_l) + 1e-7f)) ++violations;
      if (uf > 0.0f && !(v >= static_cast<float>(c.dz.b_r) - 1e-7f)) ++violations;
      if (uf > prev_u && !(v >= prev_v)) ++violations;
      prev_v = v;
      prev_u = uf;
    });
    CHECK(violations == 0);
    // W is zero at 0 and grows away from it on both sides.
    float prev_w = t.lookup(0.0f).w;
    for_grid(0.0, t.u_max, kGrid / 2, [&](double u) {
      const float w = t.lookup(static_cast<float>(u)).w;
      CHECK(w >= prev_w);
      prev_w = w;
    });
    prev_w = 0.0f;
    for_grid(0.0, t.u_min, kGrid / 2, [&](double u) {
      const float w = t.lookup(static_cast<float>(u)).w;
      CHECK(w >= prev_w);
      prev_w = w;
    });
  }
}

TEST_CASE("Table W(u) matches the closed form R(u^2 + 0.2|u|) of the linear dead-zone", "[inverse_table]") {
  // Phi^-1(s) = s + 0.1 sign(s), so W(u) = 2R int_0^u Phi^-1 = R(u^2 + 0.2|u|).
  // The inverse is exactly linear between nodes, so the table's in-cell
  // quadratic is the exact integral and only float rounding remains: W is at
  // most R(4 + 0.4) = 0.22 here, whose float spacing is 1.5e-8; allow 8 ulp.
  const Case c = linear_case();
  const Table t = build(c);
  double worst = 0.0;
  for_grid(t.u_min, t.u_max, kGrid, [&](double u) {
    const float uf = static_cast<float>(u);
    const double ud = static_cast<double>(uf);
    const double exact = kR * (ud * ud + 0.2 * std::abs(ud));
    worst = std::max(worst, std::abs(static_cast<double>(t.lookup(uf).w) - exact));
  });
  INFO("max |W_table - W| = " << worst);
  CHECK(worst <= 1.2e-7);
}

TEST_CASE("Table W(u) of the nonlinear dead-zone matches the simulator's quadrature", "[inverse_table]") {
  // Here the inverse is curved between nodes: the table integrates its linear
  // interpolant, whose error the round-trip bound (1e-4 in v) limits to
  // 2R |u| 1e-4 = 2e-5 over |u| <= 2.
  const auto dz = adp::sim::DeadZone::paper_nonlinear();
  const Case c = nonlinear_case();
  const Table t = build(c);
  double worst = 0.0;
  for_grid(t.u_min, t.u_max, 2001, [&](double u) {
    const float uf = static_cast<float>(u);
    const double exact = dz.utility(static_cast<double>(uf), kR, c.v_min, c.v_max);
    worst = std::max(worst, std::abs(static_cast<double>(t.lookup(uf).w) - exact));
  });
  INFO("max |W_table - W_true| = " << worst);
  CHECK(worst <= 2e-5);
}

TEST_CASE("NaN output request gives a finite command and cost", "[inverse_table]") {
  for (const Case& c : {linear_case(), nonlinear_case()}) {
    INFO(c.name);
    const Table t = build(c);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const auto lk = t.lookup(nan);
    CHECK(std::isfinite(lk.v));
    CHECK(std::isfinite(lk.w));
    // Documented: a NaN is clamped to u_min.
    CHECK(lk.v == t.lookup(t.u_min).v);
    CHECK(lk.w == t.lookup(t.u_min).w);
    const auto lk2 = t.lookup(-nan);
    CHECK(std::isfinite(lk2.v));
    CHECK(std::isfinite(lk2.w));
  }
}
