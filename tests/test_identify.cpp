// labels: unit
// Identification from logged data alone: the dead-zone breakpoints, the
// inverse table with its W nodes (eq 16's Riemann sum) and the model
// network, on data the simulator generates for the paper's two examples;
// the simulator's own dead-zone inverse and utility are the ground truth.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "adp/sim/plant.hpp"
#include "adp/trainer/dead_zone.hpp"
#include "adp/trainer/identify.hpp"

using namespace adp;
using Catch::Matchers::Contains;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr double kR = 0.05;  // the paper's R

struct Log {
  MatrixXd X, V, U, Xnext;
};

double uniform(std::mt19937_64& rng, double a, double b) {
  return a + (b - a) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

// N transitions with x uniform over the envelope [-2, 2]^2 and the command v
// uniform over [v_min, v_max], passed through the true dead-zone.
Log collect(const std::string& plant_name, const sim::DeadZone& dz, int N, double v_min, double v_max,
            std::uint64_t seed) {
  const auto plant = sim::make_plant(plant_name);
  std::mt19937_64 rng(seed);
  Log log{MatrixXd(2, N), MatrixXd(1, N), MatrixXd(1, N), MatrixXd(2, N)};
  for (int k = 0; k < N; ++k) {
    VectorXd x(2), u(1);
    x << uniform(rng, -2, 2), uniform(rng, -2, 2);
    const double v = uniform(rng, v_min, v_max);
    u(0) = dz.output(v);
    log.X.col(k) = x;
    log.V(0, k) = v;
    log.U(0, k) = u(0);
    log.Xnext.col(k) = plant->step(x, u);
  }
  return log;
}

trainer::IdentifyOptions options(double v_min, double v_max) {
  trainer::IdentifyOptions opt;
  opt.r_diag = VectorXd::Constant(1, kR);
  opt.command_min = VectorXd::Constant(1, v_min);
  opt.command_max = VectorXd::Constant(1, v_max);
  return opt;
}

struct Case {
  const char* plant;
  sim::DeadZone dz;
  double v_min, v_max;
};

void check_identification(const Case& c, const Log& log) {
  const trainer::Identification id = trainer::identify(log.X, log.V, log.U, log.Xnext, options(c.v_min, c.v_max));
  REQUIRE(id.dead_zone.size() == 1);
  const trainer::DeadZoneIdentification& d = id.dead_zone[0];
  const trainer::InverseTableData& t = d.table;

  // Breakpoints from the data, inside the brackets the samples give.
  INFO("b_l " << d.model.b_l() << " (true " << c.dz.b_l << "), b_r " << d.model.b_r() << " (true " << c.dz.b_r << ")");
  CHECK(std::abs(d.model.b_l() - c.dz.b_l) < 0.01);
  CHECK(std::abs(d.model.b_r() - c.dz.b_r) < 0.01);
  CHECK(d.b_l_bracket[0] <= d.model.b_l());
  CHECK(d.model.b_l() <= d.b_l_bracket[1]);
  CHECK(d.b_r_bracket[0] <= d.model.b_r());
  CHECK(d.model.b_r() <= d.b_r_bracket[1]);
  CHECK(d.band_samples + d.positive_samples + d.negative_samples == log.V.cols());

  // Output range: Phi_hat at the command limits, close to the truth.
  const double u_min = c.dz.output(c.v_min), u_max = c.dz.output(c.v_max);
  CHECK(t.u_min == d.model.output(c.v_min));
  CHECK(t.u_max == d.model.output(c.v_max));
  CHECK(std::abs(t.u_min - u_min) < 1e-3);
  CHECK(std::abs(t.u_max - u_max) < 1e-3);

  // Table layout: node 0 holds the breakpoint, commands rise with |u|, W starts at 0 and rises.
  REQUIRE(t.points() == 65);
  CHECK(t.v_pos(0) == d.model.b_r());
  CHECK(t.v_neg(0) == d.model.b_l());
  CHECK(t.w_pos(0) == 0.0);
  CHECK(t.w_neg(0) == 0.0);
  for (int i = 1; i < t.points(); ++i) {
    CHECK(t.v_pos(i) > t.v_pos(i - 1));
    CHECK(t.v_neg(i) < t.v_neg(i - 1));
    CHECK(t.w_pos(i) > t.w_pos(i - 1));
    CHECK(t.w_neg(i) > t.w_neg(i - 1));
  }
  CHECK(t.v_pos(64) == Approx(c.v_max).margin(1e-9));
  CHECK(t.v_neg(64) == Approx(c.v_min).margin(1e-9));

  // Inverse and W through the table against the true dead-zone, on a dense
  // grid of the output range both the truth and the table cover.
  double inv_err = 0, w_err = 0;
  const double lo = std::max(u_min, t.u_min), hi = std::min(u_max, t.u_max);
  for (int i = 0; i <= 4000; ++i) {
    const double u = lo + (hi - lo) * i / 4000.0;
    if (u == 0) continue;
    inv_err = std::max(inv_err, std::abs(t.command(u) - c.dz.inverse(u, c.v_min, c.v_max)));
    w_err = std::max(w_err, std::abs(t.utility(u) - c.dz.utility(u, kR, c.v_min, c.v_max)));
  }
  INFO("inverse table max error " << inv_err << ", W max error " << w_err << ", dead-zone output rms " << d.output_rms);
  CHECK(inv_err < 1e-3);
  CHECK(w_err < 1e-4);
  CHECK(d.output_rms < 1e-3);

  // Model: one-step error on held-out samples, against the size of a step.
  const trainer::ModelIdentification& m = id.model;
  INFO("model held-out rms " << m.holdout_rms_total << " vs increment rms " << m.increment_rms_total << " (x1 "
                             << m.holdout_rms(0) << "/" << m.increment_rms(0) << ", x2 " << m.holdout_rms(1) << "/"
                             << m.increment_rms(1) << "), " << m.fit.iterations << " iterations");
  CHECK(m.train_samples + m.holdout_samples == log.X.cols());
  CHECK(m.holdout_samples == Approx(0.2 * log.X.cols()).margin(1));
  CHECK(m.holdout_rms_total <= 0.01 * m.increment_rms_total);
  CHECK(m.holdout_rms(0) <= 0.01 * m.increment_rms(0));
  CHECK(m.holdout_rms(1) <= 0.01 * m.increment_rms(1));

  // The model's input Jacobian d x_next / d u is what HDP differentiates: it
  // must match the plant's g(x) (0.05 for Example 1, 0.1 for the pendulum).
  const auto plant = sim::make_plant(c.plant);
  for (const double x1 : {-1.5, 0.0, 1.2}) {
    VectorXd x(2), u(1);
    x << x1, 0.5;
    u << 0.3;
    const MatrixXd G = plant->g(x);
    CHECK((id.model.net.jacobian_u(x, u) - G).norm() < 0.02 * G.norm());
  }
}

}  // namespace

TEST_CASE("Riemann W of the linear dead-zone matches its closed form", "[identify]") {
  // Phi^-1(s) = s + 0.1 sign(s) and W(u) = 2R int_0^u Phi^-1 = R (u^2 + 0.2 |u|).
  const auto inverse = [](double s) { return s + (s > 0 ? 0.1 : -0.1); };
  // The midpoint rule's error is 2R |u| h^2 / 24 max|Phi^-1''| with h = u / n*:
  // zero for this integrand, linear on (0, u]. What remains is the rounding
  // of n* = 1000 additions: at most n* eps 2R |u| max|Phi^-1|.
  constexpr int kNStar = 1000;
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  for (const double u : {-2.0, -0.731, -1e-3, 1e-3, 0.25, 1.3, 2.0}) {
    INFO("u = " << u);
    const double exact = kR * (u * u + 0.2 * std::abs(u));
    const double bound = kNStar * kEps * 2 * kR * std::abs(u) * (std::abs(u) + 0.1);
    CHECK(std::abs(trainer::riemann_utility(inverse, u, kR, kNStar) - exact) <= bound);
  }
  CHECK(trainer::riemann_utility(inverse, 0.0, kR, kNStar) == 0.0);
}

TEST_CASE("Riemann W is the midpoint rule with its h^2 error", "[identify]") {
  // For s^2 the midpoint error is exactly 2r u h^2 / 12 (f'' = 2 everywhere),
  // the bound attained: a left or right sum would be off by O(h) instead.
  const auto square = [](double s) { return s * s; };
  for (const int n : {1, 10, 1000}) {
    for (const double u : {-1.5, 0.8, 2.0}) {
      INFO("n* = " << n << ", u = " << u);
      const double h = u / n;
      const double exact = 2 * kR * u * u * u / 3;
      const double midpoint_error = 2 * kR * u * h * h / 12;
      CHECK(trainer::riemann_utility(square, u, kR, n) == Approx(exact - midpoint_error).epsilon(1e-12));
    }
  }
  CHECK_THROWS_AS(trainer::riemann_utility(square, 1.0, kR, 0), std::invalid_argument);
  CHECK_THROWS_AS(trainer::riemann_utility(square, std::nan(""), kR, 10), std::invalid_argument);
}

TEST_CASE("Example 1 with the linear dead-zone is identified from data", "[identify]") {
  const Case c{"example1", sim::DeadZone::paper_linear(), -2.1, 2.1};
  check_identification(c, collect(c.plant, c.dz, 4000, c.v_min, c.v_max, 1));
}

TEST_CASE("the pendulum with the nonlinear dead-zone is identified from data", "[identify]") {
  const Case c{"pendulum", sim::DeadZone::paper_nonlinear(), -2.33, 2.58};
  REQUIRE(c.dz.monotone_on(c.v_min, c.v_max));
  check_identification(c, collect(c.plant, c.dz, 4000, c.v_min, c.v_max, 2));
}

TEST_CASE("identification is bit-identical on rerun", "[identify]") {
  const sim::DeadZone dz = sim::DeadZone::paper_nonlinear();
  const Log log = collect("pendulum", dz, 600, -2.33, 2.58, 3);
  trainer::IdentifyOptions opt;  // command limits: the logged range
  opt.r_diag = VectorXd::Constant(1, kR);
  opt.model.lm.max_iterations = 30;
  opt.dead_zone.lm.max_iterations = 30;
  const trainer::Identification a = trainer::identify(log.X, log.V, log.U, log.Xnext, opt);
  const trainer::Identification b = trainer::identify(log.X, log.V, log.U, log.Xnext, opt);
  CHECK(a.model.net.network().params() == b.model.net.network().params());
  CHECK(a.model.net.in_scale() == b.model.net.in_scale());
  CHECK(a.model.holdout_rms_total == b.model.holdout_rms_total);
  const auto &ta = a.dead_zone[0].table, &tb = b.dead_zone[0].table;
  CHECK(a.dead_zone[0].model.gain_network().params() == b.dead_zone[0].model.gain_network().params());
  CHECK(a.dead_zone[0].model.b_r() == b.dead_zone[0].model.b_r());
  CHECK(ta.v_pos == tb.v_pos);
  CHECK(ta.v_neg == tb.v_neg);
  CHECK(ta.w_pos == tb.w_pos);
  CHECK(ta.w_neg == tb.w_neg);
  CHECK(a.dead_zone[0].model.command_max() == log.V.maxCoeff());
}

TEST_CASE("a dead-zone beyond its monotone range is refused", "[identify]") {
  // The paper's nonlinear dead-zone turns over past v = 5 or so.
  const sim::DeadZone dz = sim::DeadZone::paper_nonlinear();
  REQUIRE_FALSE(dz.monotone_on(-2.33, 8.0));
  const Log log = collect("pendulum", dz, 2000, -2.33, 8.0, 4);
  CHECK_THROWS_WITH(trainer::identify_dead_zone(log.V.row(0).transpose(), log.U.row(0).transpose(), -2.33, 8.0, kR),
                    Contains("dead-zone data is not monotone"));

  // Samples out of order across the band: an output where the band should be.
  Log bad = collect("example1", sim::DeadZone::paper_linear(), 500, -2.1, 2.1, 5);
  Eigen::Index in_band = 0;
  while (bad.U(0, in_band) != 0.0) ++in_band;
  bad.U(0, in_band) = -0.5;
  CHECK_THROWS_WITH(trainer::identify_dead_zone(bad.V.row(0).transpose(), bad.U.row(0).transpose(), -2.1, 2.1, kR),
                    Contains("dead-zone data is not monotone"));
}

TEST_CASE("quantised outputs: their step is found and the intervals widened by it", "[identify]") {
  // A sensor of resolution q, with and without noise below it: rounding
  // moves each edge by up to q / 2 over its slope. With noise the samples
  // used to be refused as not monotone (the noise estimate of equal
  // neighbours is 0); without, they took the exact path, whose interval
  // left out the truth (-0.139 [-0.160, -0.139] at q = 0.1).
  for (const double q : {0.1, 0.05}) {
    for (const double noise : {0.0, 0.01}) {
      INFO("q " << q << " noise " << noise);
      Log l = collect("example1", sim::DeadZone::paper_linear(), 4000, -2.1, 2.1, 8);
      for (Eigen::Index k = 0; k < l.U.cols(); ++k)
        l.U(0, k) = q * std::round((l.U(0, k) + noise * std::sin(37.0 * static_cast<double>(k))) / q);
      const trainer::DeadZoneIdentification d =
          trainer::identify_dead_zone(l.V.row(0).transpose(), l.U.row(0).transpose(), -2.1, 2.1, kR);
      CHECK_FALSE(d.exact);
      CHECK(d.output_step == Approx(q).epsilon(1e-9));
      CHECK(d.noise_sigma >= (1 - 1e-9) * q / std::sqrt(12.0));
      CHECK(d.b_l_bracket[0] <= -0.1);
      CHECK(d.b_l_bracket[1] >= -0.1);
      CHECK(d.b_r_bracket[0] <= 0.1);
      CHECK(d.b_r_bracket[1] >= 0.1);
      CHECK(std::abs(d.model.b_r() - 0.1) <= q / 2);
    }
  }
  // Held commands repeat outputs too, but not on a lattice: still exact.
  Log held = collect("example1", sim::DeadZone::paper_linear(), 4000, -2.1, 2.1, 9);
  for (Eigen::Index k = 0; k < held.V.cols(); ++k) {
    held.V(0, k) = held.V(0, k - k % 20);
    held.U(0, k) = held.U(0, k - k % 20);
  }
  const trainer::DeadZoneIdentification e =
      trainer::identify_dead_zone(held.V.row(0).transpose(), held.U.row(0).transpose(), -2.1, 2.1, kR);
  CHECK(e.exact);
  CHECK(e.output_step == 0);
}

TEST_CASE("an output noise given as 0 on noisy outputs is refused saying so", "[identify]") {
  Log noisy = collect("example1", sim::DeadZone::paper_linear(), 500, -2.1, 2.1, 7);
  for (Eigen::Index k = 0; k < noisy.U.cols(); ++k) noisy.U(0, k) += 0.01 * std::sin(37.0 * static_cast<double>(k));
  trainer::DeadZoneIdentifyOptions o;
  o.output_noise = 0;
  CHECK_THROWS_WITH(trainer::identify_dead_zone(noisy.V.row(0).transpose(), noisy.U.row(0).transpose(), -2.1, 2.1, kR,
                                                o),
                    Contains("the output noise is given as 0 ([identify] output_noise)") &&
                        Contains("leave output_noise out to estimate it"));
  // Estimated, the same samples identify.
  o.output_noise = -1;
  CHECK(trainer::identify_dead_zone(noisy.V.row(0).transpose(), noisy.U.row(0).transpose(), -2.1, 2.1, kR, o)
            .noise_sigma > 0);
}

TEST_CASE("identification refuses bad logs with a clear message", "[identify]") {
  const Log good = collect("example1", sim::DeadZone::paper_linear(), 300, -2.1, 2.1, 6);
  trainer::IdentifyOptions opt = options(-2.1, 2.1);
  const auto run = [&](const Log& l, const trainer::IdentifyOptions& o) {
    return trainer::identify(l.X, l.V, l.U, l.Xnext, o);
  };
  Log l = good;
  l.X(1, 17) = std::nan("");
  CHECK_THROWS_WITH(run(l, opt), Contains("X has a NaN or Inf at row 1, sample 17"));
  l = good;
  l.Xnext(0, 3) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(run(l, opt), Contains("Xnext has a NaN or Inf"));
  l = good;
  l.V(0, 0) = -std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(run(l, opt), Contains("V has a NaN or Inf"));
  l = good;
  l.U.conservativeResize(1, 299);
  CHECK_THROWS_WITH(run(l, opt), Contains("U is 1 x 299"));
  l = good;
  l.Xnext.conservativeResize(3, 300);
  CHECK_THROWS_AS(run(l, opt), std::invalid_argument);
  l = good;
  l.V.conservativeResize(2, 300);
  CHECK_THROWS_WITH(run(l, opt), Contains("V is 2 x 300"));
  trainer::IdentifyOptions few = opt;
  few.min_samples = 301;
  CHECK_THROWS_WITH(run(good, few), Contains("300 samples, need at least 301"));
  trainer::IdentifyOptions no_r = opt;
  no_r.r_diag.resize(0);
  CHECK_THROWS_WITH(run(good, no_r), Contains("r_diag"));
  trainer::IdentifyOptions wide = opt;
  wide.command_max(0) = 3.0;
  CHECK_THROWS_WITH(run(good, wide), Contains("reach beyond the logged commands"));
  // A log with hardly any output on one side cannot place that breakpoint.
  Log one_sided = collect("example1", sim::DeadZone::paper_linear(), 300, -0.15, 2.1, 7);
  CHECK_THROWS_WITH(run(one_sided, options(-0.15, 2.1)), Contains("samples with u < 0"));
}

namespace {

// The command at which the true dead-zone puts out `target` (nonzero), by
// bisection outward from the breakpoint on the target's side.
double preimage(const sim::DeadZone& dz, double target) {
  const double dir = target > 0 ? 1.0 : -1.0;
  double near = target > 0 ? dz.b_r : dz.b_l, far = near + dir;
  while (std::abs(dz.output(far)) < std::abs(target)) far += dir;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (near + far);
    (std::abs(dz.output(mid)) < std::abs(target) ? near : far) = mid;
  }
  return 0.5 * (near + far);
}

// What linear interpolation between L nodes of the exact inverse can reach:
// the largest midpoint error over the cells of both sides, the nodes evenly
// spaced in u as in the table. The identified table cannot do better.
double table_floor(const sim::DeadZone& dz, double v_min, double v_max, int L) {
  double worst = 0;
  for (const double u_end : {dz.output(v_min), dz.output(v_max)}) {
    const auto node = [&](double i) {
      return i == 0 ? (u_end > 0 ? dz.b_r : dz.b_l) : dz.inverse(u_end * i / (L - 1), v_min, v_max);
    };
    for (int i = 0; i + 1 < L; ++i) worst = std::max(worst, std::abs(0.5 * (node(i) + node(i + 1)) - node(i + 0.5)));
  }
  return worst;
}

struct DeadZoneErrors {
  double b_l, b_r;    // |b_hat - b|
  double range;       // output range at the command limits
  double model_inv;   // Phi_hat^-1 against Phi^-1
  double table_inv;   // inverse table against Phi^-1
  double table_w;     // W table against the true W
  double output_rms;  // Phi_hat against the samples
};

// One channel identified from N (v, u) samples alone, v uniform over the
// preimage of [-2, 2] under the true dead-zone (as the configs choose their
// command limits), measured against the truth on a dense grid of u.
DeadZoneErrors identify_channel(const sim::DeadZone& dz, int N, std::uint64_t seed) {
  const double v_min = preimage(dz, -2.0), v_max = preimage(dz, 2.0);
  REQUIRE(dz.monotone_on(v_min, v_max));
  std::mt19937_64 rng(seed);
  VectorXd v(N), u(N);
  for (int k = 0; k < N; ++k) {
    v(k) = uniform(rng, v_min, v_max);
    u(k) = dz.output(v(k));
  }
  const trainer::DeadZoneIdentification d = trainer::identify_dead_zone(v, u, v_min, v_max, kR);
  const trainer::InverseTableData& t = d.table;
  const double u_min = dz.output(v_min), u_max = dz.output(v_max);
  DeadZoneErrors e{std::abs(d.model.b_l() - dz.b_l),
                   std::abs(d.model.b_r() - dz.b_r),
                   std::max(std::abs(t.u_min - u_min), std::abs(t.u_max - u_max)),
                   0,
                   0,
                   0,
                   d.output_rms};
  const double lo = std::max(u_min, t.u_min), hi = std::min(u_max, t.u_max);
  for (int i = 0; i <= 2000; ++i) {
    const double s = std::clamp(lo + (hi - lo) * i / 2000.0, lo, hi);
    if (s == 0) continue;
    const double truth = dz.inverse(s, v_min, v_max);
    e.model_inv = std::max(e.model_inv, std::abs(d.model.inverse(s) - truth));
    e.table_inv = std::max(e.table_inv, std::abs(t.command(s) - truth));
    e.table_w = std::max(e.table_w, std::abs(t.utility(s) - dz.utility(s, kR, v_min, v_max)));
  }
  return e;
}

void check_channel(const sim::DeadZone& dz, int N, std::uint64_t seed) {
  const DeadZoneErrors e = identify_channel(dz, N, seed);
  INFO("b_l " << dz.b_l << " b_r " << dz.b_r << " s_l " << dz.s_l << " a_l " << dz.a_l << " c_l " << dz.c_l << " s_r "
              << dz.s_r << " a_r " << dz.a_r << " c_r " << dz.c_r);
  INFO("breakpoint errors " << e.b_l << ", " << e.b_r << "; output range error " << e.range << "; inverse error: model "
                            << e.model_inv << ", table " << e.table_inv << "; W error " << e.table_w << "; output rms "
                            << e.output_rms);
  CHECK(e.b_l < 0.01);
  CHECK(e.b_r < 0.01);
  CHECK(e.range < 1e-3);
  CHECK(e.model_inv < 5e-4);
  CHECK(e.table_inv < 1e-3);
  CHECK(e.table_w < 1e-4);
  CHECK(e.output_rms < 1e-3);
}

// Field i of b_l, b_r, s_l, a_l, c_l, s_r, a_r, c_r.
double& field(sim::DeadZone& dz, int i) {
  double* f[] = {&dz.b_l, &dz.b_r, &dz.s_l, &dz.a_l, &dz.c_l, &dz.s_r, &dz.a_r, &dz.c_r};
  return *f[i];
}

sim::DeadZone scaled(sim::DeadZone dz, int i, double factor) {
  field(dz, i) *= factor;
  return dz;
}

}  // namespace

TEST_CASE("the monotonicity check takes each side's slope at its breakpoint", "[identify]") {
  // The two-input config's second channel: b_l = -0.15 with the command
  // limit -2.15. The evenly spaced point a + (b - a) (n-1)/(n-1) from the
  // limit a lands one rounding above b, inside the band where the slope is
  // 0; the check must evaluate the breakpoint itself, by the side's formula.
  const double v_min = -2.15, b_l = -0.15, b_r = 0.2, v_max = 2.2;
  REQUIRE(v_min + (b_l - v_min) * 2000 / 2000 > b_l);
  trainer::Network flat(1, 12, 1, trainer::Activation::Identity);  // gain 1 + 0.5 * 0
  const trainer::DeadZoneModel dz(flat, 0.0, 1.0, 1.0, 0.5, b_l, b_r, v_min, v_max);
  CHECK(dz.derivative(b_l) == 1.0);
  CHECK(dz.derivative(b_r) == 1.0);
  CHECK_NOTHROW(dz.check_monotone(2001, 1));
  CHECK(dz.output_min() == Approx(-2.0).epsilon(1e-15));
  CHECK(dz.output_max() == Approx(2.0).epsilon(1e-15));
  // Phi_hat = -(v - b_l)^2 (nearly) on the left: increasing, but with slope
  // 0 at the breakpoint alone. With z = v - b_l the gain is
  // 3 + 3 tanh(K (z - z_mid)) + 10 tanh(-0.1 z): the step is exactly 0 left
  // of the band and 6 right of it, the last unit exactly 0 at z = 0; the
  // right side rises throughout.
  trainer::Network valley(1, 2, 1, trainer::Activation::Identity);
  const double z_mid = 0.5 * (b_r - b_l), K = 20 / z_mid;
  VectorXd p(valley.parameter_count());
  p << K, -0.1, -K * z_mid, 0.0, 3.0, 10.0, 3.0;  // W1 | b1 | W2 | b2
  valley.set_params(p);
  const trainer::DeadZoneModel touch(valley, b_l, 1.0, 0.0, 1.0, b_l, b_r, v_min, v_max);
  CHECK(touch.gain(b_l) == 0.0);
  CHECK(touch.derivative(b_l - 1e-3) > 0);
  CHECK(touch.derivative(b_r) > 0);
  CHECK_THROWS_WITH(touch.check_monotone(2001, 1), Contains("slope 0 at v = -0.15 on its negative side"));
}

TEST_CASE("the asymmetric linear dead-zone of the two-input config is identified", "[identify]") {
  // u = v - 0.2 (v >= 0.2), 0 inside, v + 0.15 (v <= -0.15): the data puts u
  // exactly 0 up to each breakpoint, and the command limits [-2.15, 2.2].
  sim::DeadZone dz = sim::DeadZone::paper_linear();
  dz.b_l = -0.15;
  dz.b_r = 0.2;
  REQUIRE(preimage(dz, -2.0) == Approx(-2.15).epsilon(1e-12));
  REQUIRE(preimage(dz, 2.0) == Approx(2.2).epsilon(1e-12));
  check_channel(dz, 4000, 21);
}

TEST_CASE("dead-zones with breakpoints and slopes moved by 30% are identified", "[identify]") {
  // Each nonzero field of the paper's two dead-zones (b_l, b_r and the side
  // coefficients s, a, c of (s + a sin v + c cos v)(v - b)) alone scaled by
  // 0.7 and by 1.3, then twice all of them at once by factors drawn from
  // [0.7, 1.3]. Each must be a dead-zone a 65-node table can represent to
  // within the target (the table interpolates the inverse linearly).
  std::mt19937_64 rng(31);
  int n = 0;
  for (sim::DeadZone base : {sim::DeadZone::paper_linear(), sim::DeadZone::paper_nonlinear()}) {
    std::vector<sim::DeadZone> cases;
    for (int i = 0; i < 8; ++i)
      if (field(base, i) != 0)  // a zero coefficient stays zero
        for (const double factor : {0.7, 1.3}) cases.push_back(scaled(base, i, factor));
    for (int draw = 0; draw < 2; ++draw) {
      sim::DeadZone dz = base;
      for (int i = 0; i < 8; ++i) dz = scaled(dz, i, uniform(rng, 0.7, 1.3));
      cases.push_back(dz);
    }
    for (const sim::DeadZone& dz : cases) {
      const double v_min = preimage(dz, -2.0), v_max = preimage(dz, 2.0);
      INFO("case " << n << ": b_l " << dz.b_l << " b_r " << dz.b_r << " s_l " << dz.s_l << " c_l " << dz.c_l << " s_r "
                   << dz.s_r << " a_r " << dz.a_r);
      REQUIRE(table_floor(dz, v_min, v_max, 65) < 0.9e-3);
      check_channel(dz, 2000, 100 + n++);
    }
  }
  CHECK(n == 8 + 2 + 12 + 2);
}

TEST_CASE("noisy outputs: breakpoints, inverse table and W against the truth", "[identify]") {
  // 4000 commands uniform over each config's command range, the output read
  // with noise of sigma 0.01 and 0.05 everywhere (no exact zeros in the
  // band). Targets: breakpoints within 0.01 and 0.03; the inverse table,
  // whose first node is the breakpoint, within 5e-3 and 2e-2 of the true
  // inverse for |u| >= 0.1.
  struct Noisy {
    const char* name;
    sim::DeadZone dz;
    double v_min, v_max;
  };
  const Noisy cases[] = {{"linear", sim::DeadZone::paper_linear(), -2.1, 2.1},
                         {"nonlinear", sim::DeadZone::paper_nonlinear(), -2.33, 2.58}};
  for (const Noisy& c : cases)
    for (const double sigma : {0.01, 0.05})
      for (std::uint64_t seed = 41; seed < 43; ++seed) {
        std::mt19937_64 rng(seed);
        VectorXd v(4000), u(4000);
        for (int k = 0; k < 4000; ++k) {
          v(k) = uniform(rng, c.v_min, c.v_max);
          const double a = uniform(rng, 0x1.0p-60, 1.0), b = uniform(rng, 0.0, 1.0);
          u(k) = c.dz.output(v(k)) + sigma * std::sqrt(-2 * std::log(a)) * std::cos(6.283185307179586 * b);
        }
        const trainer::DeadZoneIdentification d = trainer::identify_dead_zone(v, u, c.v_min, c.v_max, kR);
        const trainer::InverseTableData& t = d.table;
        double inv = 0, inv_near = 0;
        const double u_lo = std::max(c.dz.output(c.v_min), t.u_min), u_hi = std::min(c.dz.output(c.v_max), t.u_max);
        for (int i = 0; i <= 4000; ++i) {
          const double s = u_lo + (u_hi - u_lo) * i / 4000.0;
          if (s == 0) continue;
          const double e = std::abs(t.command(s) - c.dz.inverse(s, c.v_min, c.v_max));
          (std::abs(s) >= 0.1 ? inv : inv_near) = std::max(std::abs(s) >= 0.1 ? inv : inv_near, e);
        }
        const double bp = std::max(std::abs(d.model.b_l() - c.dz.b_l), std::abs(d.model.b_r() - c.dz.b_r));
        INFO(c.name << ", sigma " << sigma << ", seed " << seed << ": breakpoint error " << bp << ", inverse error "
                    << inv << " for |u| >= 0.1, " << inv_near << " below; sigma estimate " << d.noise_sigma
                    << ", gain fit " << d.fit.iterations << " steps");
        std::printf(
            "noisy identification, %s, sigma %.2g, seed %d: breakpoint error %.4f, inverse error %.2e "
            "(|u| >= 0.1), %.2e (|u| < 0.1)\n",
            c.name, sigma, static_cast<int>(seed), bp, inv, inv_near);
        CHECK_FALSE(d.exact);
        CHECK(d.noise_estimated);
        CHECK(d.noise_sigma == Approx(sigma).epsilon(0.05));
        CHECK(d.output_rms == Approx(sigma).epsilon(0.05));
        CHECK(bp < (sigma < 0.02 ? 0.01 : 0.03));
        CHECK(inv < (sigma < 0.02 ? 5e-3 : 2e-2));
        // Near u = 0 the table starts at the identified breakpoint.
        CHECK(inv_near < bp + (sigma < 0.02 ? 5e-3 : 2e-2));
        CHECK(t.v_pos(0) == d.model.b_r());
        CHECK(d.b_l_bracket[0] <= d.model.b_l());
        CHECK(d.model.b_l() <= d.b_l_bracket[1]);
      }
}

TEST_CASE("Model identification: a glitch of the sensor inside the envelope is left out and the model fitted again",
          "[identify]") {
  // x' = A x + B u on uniform states and outputs, readings with noise 1e-3.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1e-3);
  const int N = 1500;
  MatrixXd X(2, N), U(1, N), Xn(2, N);
  for (int k = 0; k < N; ++k) {
    X.col(k) << uni(rng), uni(rng);
    U(0, k) = uni(rng);
    Xn(0, k) = X(0, k) + 0.05 * X(1, k) + noise(rng);
    Xn(1, k) = 0.95 * X(1, k) - 0.05 * X(0, k) + 0.1 * U(0, k) + noise(rng);
  }
  trainer::ModelIdentifyOptions o;
  o.hidden = 6;
  const trainer::ModelIdentification clean = trainer::identify_model(X, U, Xn, o);
  CHECK(clean.outliers.empty());
  MatrixXd spiked = Xn;
  spiked(0, 700) = 3.0;  // one reading of 3 where the state moves by about 0.05 a tick
  const trainer::ModelIdentification fit = trainer::identify_model(X, U, spiked, o);
  CHECK(fit.outliers == std::vector<Eigen::Index>{700});
  CHECK(fit.holdout_rms.maxCoeff() < 1.5 * clean.holdout_rms.maxCoeff());
  // Without the second fit the one reading sets the held-out error.
  o.outlier_sigmas = 0;
  const trainer::ModelIdentification kept = trainer::identify_model(X, U, spiked, o);
  CHECK(kept.outliers.empty());
  CHECK(kept.holdout_rms.maxCoeff() > 3 * clean.holdout_rms.maxCoeff());
  std::printf("model with one glitch: held-out RMS %.2e left out, %.2e kept, %.2e clean\n", fit.holdout_rms.maxCoeff(),
              kept.holdout_rms.maxCoeff(), clean.holdout_rms.maxCoeff());
}
