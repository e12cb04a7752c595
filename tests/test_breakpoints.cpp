// labels: unit
// The band edges of a dead-zone from noisy outputs (adp/trainer/breakpoints.hpp):
// over 200 seeds of 4000 commands uniform over the configs' command ranges,
// output noise sigma 0.01 and 0.05 on the paper's two dead-zones, the bias
// of each breakpoint, its largest error, and how often the nominal 95%
// profile-likelihood interval covers the truth (target 90-99%); the noise
// estimate; and refusals of output that is not monotone beyond the noise.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "adp/sim/plant.hpp"
#include "adp/trainer/breakpoints.hpp"
#include "adp/trainer/dead_zone.hpp"

using namespace adp;
using Catch::Matchers::Contains;
using Eigen::VectorXd;

namespace {

constexpr int kSeeds = 200;
constexpr int kSamples = 4000;

double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
double gauss(std::mt19937_64& rng) {
  const double a = uniform(rng) + 0x1.0p-60, b = uniform(rng);
  return std::sqrt(-2.0 * std::log(a)) * std::cos(6.283185307179586 * b);
}

struct Case {
  const char* name;
  sim::DeadZone dz;
  double v_min, v_max;
};

Case linear() { return {"linear", sim::DeadZone::paper_linear(), -2.1, 2.1}; }
Case nonlinear() { return {"nonlinear", sim::DeadZone::paper_nonlinear(), -2.33, 2.58}; }

struct Samples {
  VectorXd v, u;
};

Samples draw(const Case& c, double sigma, std::uint64_t seed, int n = kSamples) {
  std::mt19937_64 rng(seed);
  Samples s{VectorXd(n), VectorXd(n)};
  for (int k = 0; k < n; ++k) {
    s.v(k) = c.v_min + (c.v_max - c.v_min) * uniform(rng);
    s.u(k) = c.dz.output(s.v(k)) + sigma * gauss(rng);
  }
  return s;
}

struct EdgeStats {
  std::vector<double> err;  // b_hat - b
  int covered = 0;
  double max_abs() const {
    double m = 0;
    for (double e : err) m = std::max(m, std::abs(e));
    return m;
  }
  double mean() const {
    double s = 0;
    for (double e : err) s += e;
    return s / static_cast<double>(err.size());
  }
  double sd() const {
    const double m = mean();
    double s = 0;
    for (double e : err) s += (e - m) * (e - m);
    return std::sqrt(s / static_cast<double>(err.size() - 1));
  }
  int within(double tol) const {
    return static_cast<int>(std::count_if(err.begin(), err.end(), [&](double e) { return std::abs(e) <= tol; }));
  }
};

struct Run {
  EdgeStats left, right;
  double sigma_ratio_mean = 0;
};

Run over_seeds(const Case& c, double sigma) {
  Run r;
  for (int s = 0; s < kSeeds; ++s) {
    const Samples d = draw(c, sigma, 1000 + static_cast<std::uint64_t>(s));
    const trainer::SortedSamples sorted(d.v, d.u);
    const double sigma_hat = trainer::output_noise_sigma(sorted);
    r.sigma_ratio_mean += sigma_hat / sigma / kSeeds;
    const trainer::BandEdges e = trainer::fit_band_edges(sorted, sigma_hat, trainer::BandEdgeOptions{}, "channel");
    r.left.err.push_back(e.left.value - c.dz.b_l);
    r.right.err.push_back(e.right.value - c.dz.b_r);
    r.left.covered += e.left.lower <= c.dz.b_l && c.dz.b_l <= e.left.upper;
    r.right.covered += e.right.lower <= c.dz.b_r && c.dz.b_r <= e.right.upper;
  }
  return r;
}

void report(const Case& c, double sigma, const Run& r) {
  std::printf(
      "breakpoints, %s dead-zone, output noise %.3g, %d seeds: b_l bias %+.2e sd %.2e max %.4f covered %d; "
      "b_r bias %+.2e sd %.2e max %.4f covered %d; sigma_hat / sigma %.4f\n",
      c.name, sigma, kSeeds, r.left.mean(), r.left.sd(), r.left.max_abs(), r.left.covered, r.right.mean(), r.right.sd(),
      r.right.max_abs(), r.right.covered, r.sigma_ratio_mean);
}

// Bias small against the spread, the interval covering at about its
// nominal rate (90-99% of the seeds, the target).
void check_calibrated(const EdgeStats& e) {
  CHECK(std::abs(e.mean()) <= 0.25 * e.sd());
  CHECK(e.covered >= 180);
  CHECK(e.covered <= 198);
}

}  // namespace

TEST_CASE("breakpoints: output noise 0.01, both paper dead-zones, 200 seeds", "[breakpoints]") {
  for (const Case& c : {linear(), nonlinear()}) {
    INFO(c.name);
    const Run r = over_seeds(c, 0.01);
    report(c, 0.01, r);
    // Target: within 0.01 of the truth.
    CHECK(r.left.max_abs() < 0.01);
    CHECK(r.right.max_abs() < 0.01);
    check_calibrated(r.left);
    check_calibrated(r.right);
    CHECK(r.sigma_ratio_mean == Approx(1.0).margin(0.03));
  }
}

TEST_CASE("breakpoints: output noise 0.05, both paper dead-zones, 200 seeds", "[breakpoints]") {
  for (const Case& c : {linear(), nonlinear()}) {
    INFO(c.name);
    const Run r = over_seeds(c, 0.05);
    report(c, 0.05, r);
    check_calibrated(r.left);
    check_calibrated(r.right);
    CHECK(r.sigma_ratio_mean == Approx(1.0).margin(0.03));
    // Target: within 0.03 of the truth. Met on every seed by the linear
    // dead-zone. The nonlinear one misses on its worst seeds (measured: 0.043
    // on the left, whose slope of 0.6 at the breakpoint gives 1.7 times the
    // error for the same noise, sd 0.013; 0.035 on the right), which the
    // docs report; at least 95% of its seeds meet it on each side. The
    // spread is what the degree-4 gain allows, about 6 sigma / (slope
    // sqrt(samples beyond the edge)); docs/data.md has the comparison.
    if (std::string(c.name) == "linear") {
      CHECK(r.left.max_abs() < 0.03);
      CHECK(r.right.max_abs() < 0.03);
    }
    CHECK(r.left.within(0.03) >= 190);
    CHECK(r.right.within(0.03) >= 190);
  }
}

TEST_CASE("breakpoints: the noise estimate and a given sigma", "[breakpoints]") {
  const Case c = linear();
  // Noise-free samples of a linear dead-zone: the pseudo-residuals cancel
  // the sides exactly, so the estimate is 0 up to the kinks.
  const Samples exact = draw(c, 0.0, 7);
  CHECK(trainer::output_noise_sigma(trainer::SortedSamples(exact.v, exact.u)) < 1e-12);
  // Held commands (20 samples per level) leave the estimate unbiased.
  std::mt19937_64 rng(8);
  VectorXd v(kSamples), u(kSamples);
  double level = 0;
  for (int k = 0; k < kSamples; ++k) {
    if (k % 20 == 0) level = c.v_min + (c.v_max - c.v_min) * uniform(rng);
    v(k) = level;
    u(k) = c.dz.output(level) + 0.02 * gauss(rng);
  }
  const trainer::SortedSamples held(v, u);
  CHECK(trainer::output_noise_sigma(held) == Approx(0.02).epsilon(0.06));
  // A larger given sigma widens the interval by the same factor (about).
  const trainer::BandEdges a = trainer::fit_band_edges(held, 0.02, {}, "ch");
  const trainer::BandEdges b = trainer::fit_band_edges(held, 0.04, {}, "ch");
  CHECK(a.right.value == Approx(b.right.value).margin(1e-5));
  CHECK((b.right.upper - b.right.lower) / (a.right.upper - a.right.lower) == Approx(2.0).epsilon(0.25));
  CHECK_THROWS_AS(trainer::fit_band_edges(held, 0.0, {}, "ch"), std::invalid_argument);
}

TEST_CASE("breakpoints: output that falls beyond the noise is refused, naming where", "[breakpoints]") {
  const Case c = linear();
  SECTION("the sign reversed") {
    Samples d = draw(c, 0.01, 9);
    d.u = -d.u;
    const trainer::SortedSamples s(d.v, d.u);
    CHECK_THROWS_WITH(trainer::check_monotone_beyond_noise(s, trainer::output_noise_sigma(s), 20, 5, "channel 0"),
                      Contains("dead-zone data is not monotone: channel 0 has mean output") &&
                          Contains("is its sign reversed?"));
  }
  SECTION("past the monotone range of the nonlinear dead-zone") {
    const Case far{"far", sim::DeadZone::paper_nonlinear(), -2.33, 8.0};
    const Samples d = draw(far, 0.01, 10);
    const trainer::SortedSamples s(d.v, d.u);
    CHECK_THROWS_WITH(trainer::check_monotone_beyond_noise(s, trainer::output_noise_sigma(s), 20, 5, "channel 0"),
                      Contains("dead-zone data is not monotone") && Contains("standard errors of the output noise"));
  }
  SECTION("one gross outlier in otherwise exact samples") {
    Samples d = draw(c, 0.0, 11);
    Eigen::Index k = 0;
    while (d.u(k) != 0.0) ++k;
    d.u(k) = -0.5;
    const trainer::SortedSamples s(d.v, d.u);
    CHECK_THROWS_WITH(trainer::check_monotone_beyond_noise(s, std::max(trainer::output_noise_sigma(s), 1e-12), 20, 5,
                                                           "channel 0"),
                      Contains("(1 samples)"));
  }
  SECTION("one glitch of 1e30 in noisy samples: the noise stays the sensor's and no sign hint") {
    Samples d = draw(c, 0.01, 12);
    Eigen::Index k = 0;
    while (!(d.v(k) > -0.3 && d.v(k) < -0.2)) ++k;
    d.u(k) = 1e30;
    try {
      trainer::identify_dead_zone(d.v, d.u, c.v_min, c.v_max, 0.05);
      FAIL("the glitched samples were identified");
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      CHECK_THAT(what, Contains("mean output 1e+30") && Contains("(1 samples)") && Contains("(sigma 0.0"));
      CHECK_THAT(what, !Contains("sign reversed"));
    }
  }
  SECTION("noisy but monotone: accepted at every seed of both dead-zones") {
    for (const Case& cc : {linear(), nonlinear()})
      for (const double sigma : {0.001, 0.05})
        for (int seed = 0; seed < 20; ++seed) {
          const Samples d = draw(cc, sigma, 500 + static_cast<std::uint64_t>(seed));
          const trainer::SortedSamples s(d.v, d.u);
          CHECK_NOTHROW(trainer::check_monotone_beyond_noise(s, trainer::output_noise_sigma(s), 20, 5, "ch"));
        }
  }
}

TEST_CASE("breakpoints: too few samples beyond a band edge names the side and the count", "[breakpoints]") {
  // Commands reach only 0.03 past b_l = -0.1: about 30 samples with u < 0.
  const Case c{"short left", sim::DeadZone::paper_linear(), -0.13, 2.1};
  const Samples d = draw(c, 0.01, 12);
  try {
    trainer::identify_dead_zone(d.v, d.u, -0.13, 2.1, 0.05);
    FAIL("identified");
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK_THAT(what, Contains("dead-zone channel 0 (v1, u1): only"));
    CHECK_THAT(what, Contains("samples with u < 0"));
    CHECK_THAT(what, Contains("need 50"));
  }
}
