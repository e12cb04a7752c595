// labels: unit
// Identification from logged data alone: the dead-zone breakpoints, the
// inverse table with its W nodes (eq 16's Riemann sum) and the model
// network, on data the simulator generates for the paper's two examples;
// the simulator's own dead-zone inverse and utility are the ground truth.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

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
  INFO("inverse table max error " << inv_err << ", W max error " << w_err << ", dead-zone output rms "
                                  << d.output_rms);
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
    CHECK((id.model.model.jacobian_u(x, u) - G).norm() < 0.02 * G.norm());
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
  CHECK(a.model.model.network().params() == b.model.model.network().params());
  CHECK(a.model.model.in_scale() == b.model.model.in_scale());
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
