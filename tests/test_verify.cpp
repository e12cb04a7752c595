// labels: unit
// The ground-truth optimiser of `adp verify`: V* against the discounted
// Riccati value, the adjoint gradient against finite differences, KKT with
// active bounds and with the dead-band kink, policy / zero-control costs,
// grids and eta.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>

#include "adp/verify/costs.hpp"
#include "adp/verify/grid.hpp"
#include "adp/verify/optimal.hpp"

namespace {

using adp::verify::Mat;
using adp::verify::Problem;
using adp::verify::Vec;
namespace verify = adp::verify;

// x' = A x + B u.
class LinearPlant : public adp::sim::Plant {
 public:
  LinearPlant(Mat A, Mat B) : A_(std::move(A)), B_(std::move(B)) {}
  int n() const override { return static_cast<int>(A_.rows()); }
  int m() const override { return static_cast<int>(B_.cols()); }
  std::string name() const override { return "linear"; }
  Vec f(const Vec& x) const override { return A_ * x; }
  Mat g(const Vec&) const override { return B_; }
  Mat df_dx(const Vec&) const override { return A_; }
  std::vector<Mat> dg_dx(const Vec&) const override {
    return std::vector<Mat>(static_cast<std::size_t>(m()), Mat::Zero(n(), n()));
  }

 private:
  Mat A_, B_;
};

// Example-1-like: x1' = x1 + 0.05 x2, x2' = -0.0005 x1 - 0.0335 x1^3 + x2 + 0.05 u.
class CubicPlant : public adp::sim::Plant {
 public:
  int n() const override { return 2; }
  int m() const override { return 1; }
  std::string name() const override { return "cubic"; }
  Vec f(const Vec& x) const override {
    Vec y(2);
    y << x(0) + 0.05 * x(1), -0.0005 * x(0) - 0.0335 * x(0) * x(0) * x(0) + x(1);
    return y;
  }
  Mat g(const Vec&) const override { return (Mat(2, 1) << 0.0, 0.05).finished(); }
  Mat df_dx(const Vec& x) const override {
    return (Mat(2, 2) << 1.0, 0.05, -0.0005 - 3.0 * 0.0335 * x(0) * x(0), 1.0).finished();
  }
  std::vector<Mat> dg_dx(const Vec&) const override { return {Mat::Zero(2, 2)}; }
};

// Two inputs whose gains depend on the state, so d g / d x and the
// second-order terms of the dynamics are exercised:
// x1' = x1 + 0.1 x2 + 0.1 (1 + 0.3 sin x2) u2
// x2' = -0.3 sin x1 + 0.9 x2 + 0.1 (1 + 0.5 x1^2) u1
class InputGainPlant : public adp::sim::Plant {
 public:
  int n() const override { return 2; }
  int m() const override { return 2; }
  std::string name() const override { return "input-gain"; }
  Vec f(const Vec& x) const override {
    Vec y(2);
    y << x(0) + 0.1 * x(1), -0.3 * std::sin(x(0)) + 0.9 * x(1);
    return y;
  }
  Mat g(const Vec& x) const override {
    return (Mat(2, 2) << 0.0, 0.1 * (1.0 + 0.3 * std::sin(x(1))), 0.1 * (1.0 + 0.5 * x(0) * x(0)), 0.0).finished();
  }
  Mat df_dx(const Vec& x) const override { return (Mat(2, 2) << 1.0, 0.1, -0.3 * std::cos(x(0)), 0.9).finished(); }
  std::vector<Mat> dg_dx(const Vec& x) const override {
    Mat d1 = Mat::Zero(2, 2), d2 = Mat::Zero(2, 2);
    d1(1, 0) = 0.1 * x(0);             // d g_{1,0} / d x1
    d2(0, 1) = 0.03 * std::cos(x(1));  // d g_{0,1} / d x2
    return {d1, d2};
  }
};

// Discounted DARE by fixed-point iteration.
Mat discounted_riccati(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, double gamma, Mat* K = nullptr) {
  Mat P = Q;
  for (int i = 0; i < 200000; ++i) {
    const Mat G = R + gamma * B.transpose() * P * B;
    const Mat BtPA = B.transpose() * P * A;
    const Mat Pn = Q + gamma * A.transpose() * P * A - gamma * gamma * BtPA.transpose() * G.inverse() * BtPA;
    const double change = (Pn - P).cwiseAbs().maxCoeff();
    P = 0.5 * (Pn + Pn.transpose());
    if (change < 1e-14 * P.cwiseAbs().maxCoeff()) break;
  }
  if (K) *K = gamma * (R + gamma * B.transpose() * P * B).inverse() * B.transpose() * P * A;
  return P;
}

Mat example_A() { return (Mat(2, 2) << 1.0, 0.1, -0.05, 0.98).finished(); }
Mat example_B() { return (Mat(2, 1) << 0.0, 0.1).finished(); }

Problem quadratic_problem(const Mat& Q, const Vec& r, double bound, double gamma) {
  Problem p;
  p.Q = Q;
  for (Eigen::Index j = 0; j < r.size(); ++j) p.utility.push_back(verify::quadratic_utility(r(j)));
  p.u_min = Vec::Constant(r.size(), -bound);
  p.u_max = Vec::Constant(r.size(), bound);
  p.gamma = gamma;
  return p;
}

// The linear dead-zone's W(u) = R (u^2 + 0.2 |u|), R = 0.05, Q = I, u in [-2, 2].
Problem dead_band_problem(double gamma, int m = 1) {
  Problem p;
  p.Q = Mat::Identity(2, 2);
  for (int j = 0; j < m; ++j) p.utility.push_back(verify::linear_dead_zone_utility(0.05, -0.1, 0.1));
  p.u_min = Vec::Constant(m, -2.0);
  p.u_max = Vec::Constant(m, 2.0);
  p.gamma = gamma;
  return p;
}

Vec x_start() { return (Vec(2) << 1.0, -1.0).finished(); }

// First-order conditions at every variable, in current-value units: for an
// interior nonzero u the gradient vanishes; at a bound it points outward; at
// u = 0 both one-sided derivatives point away from 0.
void require_kkt(const adp::sim::Plant& plant, const Problem& p, const Vec& x0, const Mat& U, double tol) {
  const verify::Evaluation e = verify::evaluate(plant, p, x0, U);
  double d = 1.0;
  for (Eigen::Index k = 0; k < U.cols(); ++k, d *= p.gamma) {
    for (Eigen::Index j = 0; j < U.rows(); ++j) {
      const double u = U(j, k), up = e.gradient_up(j, k) / d, down = e.gradient_down(j, k) / d;
      INFO("k = " << k << ", j = " << j << ", u = " << u << ", dJ+ = " << up << ", dJ- = " << down);
      if (u == p.u_min(j)) {
        REQUIRE(up >= -tol);
      } else if (u == p.u_max(j)) {
        REQUIRE(down <= tol);
      } else if (u == 0.0) {
        REQUIRE(up >= -tol);
        REQUIRE(down <= tol);
      } else {
        REQUIRE(std::abs(up) <= tol);
      }
    }
  }
}

}  // namespace

TEST_CASE("horizon is the smallest N with gamma^N < 1e-12", "[verify]") {
  CHECK(verify::horizon(0.35) == 27);
  CHECK(verify::horizon(0.95) == 539);
  for (double gamma : {0.1, 0.5, 0.9, 0.99}) {
    const int N = verify::horizon(gamma);
    CHECK(std::pow(gamma, N) < 1e-12);
    CHECK(std::pow(gamma, N - 1) >= 1e-12);
  }
  CHECK_THROWS_AS(verify::horizon(1.0), std::invalid_argument);
  CHECK_THROWS_AS(verify::horizon(0.0), std::invalid_argument);
  CHECK_THROWS_AS(verify::horizon(1.2), std::invalid_argument);
}

TEST_CASE("linear plant, quadratic cost: V* equals the discounted Riccati value", "[verify]") {
  SECTION("one input, gamma = 0.95") {
    const LinearPlant plant(example_A(), example_B());
    const Mat Q = Mat::Identity(2, 2);
    const Problem p = quadratic_problem(Q, Vec::Constant(1, 0.05), 1e3, 0.95);
    Mat K;
    const Mat P = discounted_riccati(example_A(), example_B(), Q, Mat::Constant(1, 1, 0.05), 0.95, &K);
    for (const Vec& x0 : {x_start(), Vec((Vec(2) << -0.3, 1.2).finished())}) {
      const verify::OptimalResult r = verify::optimal_cost(plant, p, x0);
      const double riccati = x0.dot(P * x0);
      CHECK(r.converged);
      CHECK(r.cost == Approx(riccati).epsilon(1e-6));
      CHECK(r.first_control(0) == Approx((-K * x0)(0)).epsilon(1e-6));
      CHECK(r.controls.cols() == 539);
      CHECK(r.states.cols() == 540);
      CHECK(r.kkt_residual < 1e-8);
      // The LQR policy is optimal here, and its cost agrees on equal terms.
      const double jpi = verify::policy_cost(plant, p, x0, [&K](const Vec& x) { return Vec(-K * x); }).cost;
      CHECK(jpi == Approx(r.cost).epsilon(1e-9));
    }
  }
  SECTION("two inputs, three states, gamma = 0.35") {
    const Mat A = (Mat(3, 3) << 1.1, 0.2, 0.0, 0.0, 0.9, 0.3, -0.2, 0.0, 1.05).finished();
    const Mat B = (Mat(3, 2) << 0.5, 0.0, 0.0, 0.2, 0.1, 0.4).finished();
    const LinearPlant plant(A, B);
    const Mat Q = (Mat(3, 3) << 2.0, 0.3, 0.0, 0.3, 1.0, 0.1, 0.0, 0.1, 0.5).finished();
    const Vec r = (Vec(2) << 0.05, 0.2).finished();
    const Problem p = quadratic_problem(Q, r, 1e3, 0.35);
    const Mat P = discounted_riccati(A, B, Q, Mat(r.asDiagonal()), 0.35);
    const Vec x0 = (Vec(3) << 1.0, -2.0, 0.5).finished();
    const verify::OptimalResult r0 = verify::optimal_cost(plant, p, x0);
    CHECK(r0.converged);
    CHECK(r0.cost == Approx(x0.dot(P * x0)).epsilon(1e-6));
  }
}

TEST_CASE("the adjoint gradient matches finite differences", "[verify]") {
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> mag(0.05, 1.0);
  std::bernoulli_distribution negative(0.5);

  auto check_plant = [&](const adp::sim::Plant& plant, const Problem& p, const Vec& x0) {
    const int N = verify::horizon(p.gamma);
    Mat U(plant.m(), N);
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < plant.m(); ++j) U(j, k) = (negative(rng) ? -1.0 : 1.0) * mag(rng);
    // A few exact zeros: there the gradient is one-sided.
    for (int k = 3; k < N; k += 7) U(0, k) = 0.0;
    const verify::Evaluation e = verify::evaluate(plant, p, x0, U);
    const double scale = e.gradient_up.cwiseAbs().maxCoeff();
    auto cost = [&](const Mat& V) { return verify::evaluate(plant, p, x0, V).cost; };
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < plant.m(); ++j) {
        INFO("k = " << k << ", j = " << j);
        if (U(j, k) != 0.0) {
          const double h = 1e-6;
          Mat Up = U, Um = U;
          Up(j, k) += h;
          Um(j, k) -= h;
          const double fd = (cost(Up) - cost(Um)) / (2 * h);
          REQUIRE(e.gradient_up(j, k) == e.gradient_down(j, k));
          REQUIRE(std::abs(fd - e.gradient_up(j, k)) <= 1e-6 * scale);
        } else {
          // One-sided second-order differences: (-3 J0 + 4 J(h) - J(2h)) / 2h.
          const double h = 1e-5;
          Mat U1 = U, U2 = U;
          const double J0 = cost(U);
          U1(j, k) = h;
          U2(j, k) = 2 * h;
          const double right = (-3 * J0 + 4 * cost(U1) - cost(U2)) / (2 * h);
          U1(j, k) = -h;
          U2(j, k) = -2 * h;
          const double left = -(-3 * J0 + 4 * cost(U1) - cost(U2)) / (2 * h);
          REQUIRE(std::abs(right - e.gradient_up(j, k)) <= 1e-6 * scale);
          REQUIRE(std::abs(left - e.gradient_down(j, k)) <= 1e-6 * scale);
          REQUIRE(e.gradient_up(j, k) > e.gradient_down(j, k));  // the kink
        }
      }
  };

  SECTION("cubic plant, dead-band utility") { check_plant(CubicPlant(), dead_band_problem(0.35), x_start()); }
  SECTION("state-dependent input gains, two inputs") {
    const InputGainPlant plant;
    check_plant(plant, dead_band_problem(0.6, 2), x_start());
  }
}

TEST_CASE("with bounds active the optimum satisfies KKT and no feasible move improves it", "[verify]") {
  const LinearPlant plant(example_A(), example_B());
  const Problem p = quadratic_problem(Mat::Identity(2, 2), Vec::Constant(1, 0.05), 0.5, 0.95);
  const Vec x0 = (Vec(2) << 2.0, 1.5).finished();
  const verify::OptimalResult r = verify::optimal_cost(plant, p, x0);
  REQUIRE(r.converged);
  const Eigen::Index at_bound = (r.controls.array().abs() == 0.5).count();
  CHECK(at_bound >= 5);
  CHECK(r.kkt_residual < 1e-8);
  require_kkt(plant, p, x0, r.controls, 1e-8);

  // Linear dynamics, convex cost, a box: KKT means the global minimum, so
  // no feasible perturbation may lower the cost.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1e-3);
  for (int trial = 0; trial < 20; ++trial) {
    Mat U = r.controls;
    for (Eigen::Index k = 0; k < U.cols(); ++k) U(0, k) = std::clamp(U(0, k) + noise(rng), -0.5, 0.5);
    CHECK(verify::evaluate(plant, p, x0, U).cost >= r.cost);
  }
  // Better than the clipped LQR feedback.
  Mat K;
  discounted_riccati(example_A(), example_B(), p.Q, Mat::Constant(1, 1, 0.05), 0.95, &K);
  const double clipped = verify::policy_cost(plant, p, x0, [&K](const Vec& x) {
                           return Vec::Constant(1, std::clamp((-K * x)(0), -0.5, 0.5)).eval();
                         }).cost;
  INFO("V* " << r.cost << ", clipped LQR " << clipped);
  CHECK(r.cost < clipped - 1e-3);
}

TEST_CASE(
    "with the dead-band utility the optimum has exact zeros where the costate is inside "
    "the kink",
    "[verify]") {
  const double kink = 2 * 0.05 * 0.1;  // W'(0+) = -W'(0-) = 2 R b
  auto check = [&](const adp::sim::Plant& plant, const Problem& p, const Vec& x0) {
    const verify::OptimalResult r = verify::optimal_cost(plant, p, x0);
    REQUIRE(r.converged);
    CHECK(r.kkt_residual < 1e-8);
    const verify::Evaluation e = verify::evaluate(plant, p, x0, r.controls);
    CHECK(e.cost == r.cost);
    int zeros = 0, nonzeros = 0;
    for (Eigen::Index k = 0; k < r.controls.cols(); ++k) {
      const double u = r.controls(0, k), c = e.costate_term(0, k);
      INFO("k = " << k << ", u = " << u << ", costate term = " << c);
      if (std::abs(c) < kink * (1 - 1e-6)) REQUIRE(u == 0.0);
      if (u == 0.0) {
        REQUIRE(std::abs(c) <= kink * (1 + 1e-6));
        ++zeros;
      } else if (std::abs(u) < 2.0) {
        // Stationary: c + W'(u) = 0 with W'(u) = 2 R (u + 0.1 sign u).
        REQUIRE(std::abs(c + 2 * 0.05 * (u + (u > 0 ? 0.1 : -0.1))) <= 1e-8);
        ++nonzeros;
      }
    }
    CHECK(zeros > 0);
    CHECK(nonzeros > 0);
    require_kkt(plant, p, x0, r.controls, 1e-8);
  };
  SECTION("linear plant, gamma = 0.95") {
    check(LinearPlant(example_A(), example_B()), dead_band_problem(0.95), x_start());
  }
  SECTION("cubic plant, gamma = 0.35") { check(CubicPlant(), dead_band_problem(0.35), x_start()); }
  SECTION("cubic plant, gamma = 0.95") { check(CubicPlant(), dead_band_problem(0.95), x_start()); }
}

TEST_CASE("nonlinear plants: the best start wins, KKT holds, results are deterministic", "[verify]") {
  const InputGainPlant plant;
  const Problem p = dead_band_problem(0.9, 2);
  const Vec x0 = (Vec(2) << 1.2, 0.8).finished();
  const verify::OptimalResult a = verify::optimal_cost(plant, p, x0);
  const verify::OptimalResult b = verify::optimal_cost(plant, p, x0);
  REQUIRE(a.converged);
  CHECK(a.cost == b.cost);
  CHECK(a.controls == b.controls);
  CHECK(a.start_costs.size() == 3);
  for (double c : a.start_costs) CHECK(a.cost <= c);
  CHECK(a.cost < verify::zero_control_cost(plant, p, x0));
  require_kkt(plant, p, x0, a.controls, 1e-7);
  // V* is a lower bound on any policy's cost.
  const double jpi = verify::policy_cost(plant, p, x0, [](const Vec& x) {
                       return Vec((Vec(2) << -0.8 * x(1), -1.5 * x(0)).finished());
                     }).cost;
  CHECK(a.cost <= jpi);
}

TEST_CASE("the simulator's dead-zones give the true utility W", "[verify]") {
  using adp::sim::DeadZone;
  SECTION("linear dead-zone: W(u) = R (u^2 + 0.2 |u|)") {
    const DeadZone dz = DeadZone::paper_linear();
    const verify::ChannelUtility w = verify::dead_zone_utility(dz, 0.05, -2.0, 2.0);
    for (double u : {-1.9, -0.7, -0.2, 0.05, 0.3, 1.2, 1.9}) {
      const verify::UtilityPoint p = w(u, 1);
      CHECK(p.value == Approx(0.05 * (u * u + 0.2 * std::abs(u))).epsilon(1e-13));
      CHECK(p.value == Approx(dz.utility(u, 0.05, -2.0, 2.0)).epsilon(1e-12));
      CHECK(p.slope == Approx(0.1 * (u + (u > 0 ? 0.1 : -0.1))).epsilon(1e-13));
      CHECK(p.curvature == Approx(0.1).epsilon(1e-13));
    }
    CHECK(w(0.0, 1).slope == Approx(0.01));
    CHECK(w(0.0, -1).slope == Approx(-0.01));
    CHECK(w(0.0, 1).value == 0.0);
  }
  SECTION("nonlinear dead-zone: slope and curvature are the derivatives of W") {
    const DeadZone dz = DeadZone::paper_nonlinear();
    const double v_min = -1.5, v_max = 1.5, r = 0.05;
    REQUIRE(dz.monotone_on(v_min, v_max));
    const verify::ChannelUtility w = verify::dead_zone_utility(dz, r, v_min, v_max);
    const double h = 1e-5;
    for (double u : {-0.9, -0.3, -0.01, 0.02, 0.4, 0.85}) {
      INFO("u = " << u);
      const verify::UtilityPoint p = w(u, 1);
      CHECK(p.value == Approx(dz.utility(u, r, v_min, v_max)).epsilon(1e-14));
      CHECK(p.slope == Approx(dz.utility_derivative(u, r, v_min, v_max)).epsilon(1e-14));
      CHECK(p.slope == Approx((w(u + h, 1).value - w(u - h, 1).value) / (2 * h)).epsilon(1e-8));
      CHECK(p.curvature == Approx((w(u + h, 1).slope - w(u - h, 1).slope) / (2 * h)).epsilon(1e-6));
    }
    // One-sided at the kink: W'(0+) = 2 r b_r, W'(0-) = 2 r b_l.
    CHECK(w(0.0, 1).slope == Approx(2 * r * dz.b_r));
    CHECK(w(0.0, -1).slope == Approx(2 * r * dz.b_l));
    CHECK(w(0.0, 1).curvature == Approx((w(2 * h, 1).slope - w(h, 1).slope) / h).epsilon(1e-4));
    CHECK(w(0.0, -1).curvature == Approx((w(-h, 1).slope - w(-2 * h, 1).slope) / h).epsilon(1e-4));
  }
  SECTION("the problem's box is [Phi(v_min), Phi(v_max)]") {
    const DeadZone dz = DeadZone::paper_nonlinear();
    const Problem p = verify::dead_zone_problem(Mat::Identity(2, 2), Vec::Constant(1, 0.05), {dz},
                                                Vec::Constant(1, -1.5), Vec::Constant(1, 1.5), 0.95);
    CHECK(p.u_min(0) == dz.output(-1.5));
    CHECK(p.u_max(0) == dz.output(1.5));
    CHECK(p.u_min(0) < 0.0);
    CHECK(p.u_max(0) > 0.0);
    CHECK_THROWS_AS(verify::dead_zone_problem(Mat::Identity(2, 2), Vec::Constant(2, 0.05), {dz}, Vec::Constant(1, -1.5),
                                              Vec::Constant(1, 1.5), 0.95),
                    std::invalid_argument);
    CHECK_THROWS_AS(verify::dead_zone_problem(Mat::Identity(2, 2), Vec::Constant(1, 0.05), {dz}, Vec::Constant(1, -1.5),
                                              Vec::Constant(1, 1.5), 1.0),
                    std::invalid_argument);
  }
}

TEST_CASE("V* on the simulator's plants", "[verify]") {
  using adp::sim::DeadZone;
  SECTION("example 1 with the linear dead-zone equals the same equations written here") {
    const auto plant = adp::sim::make_plant("example1");
    const Problem p = verify::dead_zone_problem(Mat::Identity(2, 2), Vec::Constant(1, 0.05), {DeadZone::paper_linear()},
                                                Vec::Constant(1, -2.1), Vec::Constant(1, 2.1), 0.35);
    CHECK(p.u_min(0) == Approx(-2.0));
    CHECK(p.u_max(0) == Approx(2.0));
    const verify::OptimalResult sim = verify::optimal_cost(*plant, p, x_start());
    const verify::OptimalResult here = verify::optimal_cost(CubicPlant(), dead_band_problem(0.35), x_start());
    REQUIRE(sim.converged);
    CHECK(sim.cost == Approx(here.cost).epsilon(1e-12));
    CHECK(sim.first_control(0) == Approx(here.first_control(0)).epsilon(1e-9));
    require_kkt(*plant, p, x_start(), sim.controls, 1e-8);
  }
  SECTION("pendulum with the nonlinear dead-zone") {
    const auto plant = adp::sim::make_plant("pendulum");
    const Problem p =
        verify::dead_zone_problem(Mat::Identity(2, 2), Vec::Constant(1, 0.05), {DeadZone::paper_nonlinear()},
                                  Vec::Constant(1, -1.5), Vec::Constant(1, 1.5), 0.95);
    const verify::OptimalResult r = verify::optimal_cost(*plant, p, x_start());
    REQUIRE(r.converged);
    CHECK(r.kkt_residual < 1e-8);
    require_kkt(*plant, p, x_start(), r.controls, 1e-8);
    CHECK((r.controls.array() == 0.0).count() > 0);
    CHECK(r.cost < verify::zero_control_cost(*plant, p, x_start()));
  }
}

TEST_CASE("a start or a zero-control run that diverges is handled", "[verify]") {
  // Example 1's forward-Euler oscillator escapes to infinity from here when
  // left alone for 539 steps.
  const CubicPlant plant;
  const Problem p = dead_band_problem(0.95);
  const Vec far = (Vec(2) << 1.5, 1.5).finished();
  CHECK(std::isinf(verify::zero_control_cost(plant, p, far)));
  const verify::OptimalResult r = verify::optimal_cost(plant, p, far);
  REQUIRE(r.converged);
  REQUIRE(r.start_costs.size() == 3);
  CHECK(std::isinf(r.start_costs[0]));
  CHECK(r.start > 0);
  CHECK(std::isfinite(r.cost));
  require_kkt(plant, p, far, r.controls, 1e-7);
  const verify::Policy policy = [](const Vec& x) {
    return Vec::Constant(1, std::clamp(-2.0 * x(0) - 3.0 * x(1), -2.0, 2.0));
  };
  const verify::GridResult g = verify::evaluate_grid(plant, p, {x_start(), far}, policy);
  CHECK(g.eta_points == 1);
  const double j0 = g.points[0].zero_control_cost;
  CHECK(g.eta == Approx((j0 - g.points[0].policy_cost) / (j0 - g.points[0].optimal.cost)));
  CHECK(g.points[1].optimal.cost <= g.points[1].policy_cost);
  CHECK(verify::eta({1.0}, {std::numeric_limits<double>::infinity()}, {0.5}) < 0.0);
  CHECK_THROWS_AS(verify::eta({std::numeric_limits<double>::infinity()}, {1.0}, {0.5}), std::invalid_argument);
}

TEST_CASE("policy, trajectory and zero-control costs", "[verify]") {
  const CubicPlant plant;
  const Problem p = dead_band_problem(0.35);
  const Vec x0 = x_start();
  // J0 by hand.
  double j0 = 0.0, d = 1.0;
  Vec x = x0;
  for (int k = 0; k < 27; ++k, d *= 0.35) {
    j0 += d * x.squaredNorm();
    x = plant.f(x);
  }
  CHECK(verify::zero_control_cost(plant, p, x0) == Approx(j0).epsilon(1e-14));
  const verify::Rollout r = verify::policy_cost(plant, p, x0, [](const Vec& s) { return Vec::Constant(1, -s(1)); });
  double jpi = 0.0;
  d = 1.0;
  for (int k = 0; k < 27; ++k, d *= 0.35) {
    const double u = r.controls(0, k);
    jpi += d * (r.states.col(k).squaredNorm() + 0.05 * (u * u + 0.2 * std::abs(u)));
  }
  CHECK(r.cost == Approx(jpi).epsilon(1e-14));
  CHECK(verify::trajectory_cost(p, r.states, r.controls) == r.cost);
  CHECK_THROWS_AS(verify::trajectory_cost(p, r.states.leftCols(26), r.controls.leftCols(26)), std::invalid_argument);
  CHECK_THROWS_AS(verify::policy_cost(plant, p, x0, [](const Vec&) { return Vec::Zero(2).eval(); }),
                  std::invalid_argument);
}

TEST_CASE("grid of initial states and eta", "[verify]") {
  const std::vector<Vec> g = verify::grid_initial_states(7, 2);
  REQUIRE(g.size() == 49);
  CHECK(g.front() == (Vec(2) << -1.5, -1.5).finished());
  CHECK(g[1] == (Vec(2) << -1.5, -1.0).finished());
  CHECK(g[24] == Vec::Zero(2));
  CHECK(g.back() == (Vec(2) << 1.5, 1.5).finished());
  const std::vector<Vec> g3 = verify::grid_initial_states(3, 3);
  REQUIRE(g3.size() == 9);
  for (const Vec& s : g3) CHECK(s(2) == 0.0);
  CHECK(verify::grid_initial_states(5, 1).size() == 5);
  CHECK(verify::grid_initial_states(1, 2).front() == Vec::Zero(2));
  CHECK_THROWS_AS(verify::grid_initial_states(0, 2), std::invalid_argument);

  CHECK(verify::eta({10, 20}, {4, 12}, {2, 10}) == Approx(14.0 / 18.0));
  CHECK_THROWS_AS(verify::eta({1, 2}, {1}, {1, 2}), std::invalid_argument);
  CHECK_THROWS_AS(verify::eta({1}, {1}, {1}), std::invalid_argument);
  // eta_defined says beforehand whether eta would refuse J0 and V*.
  CHECK(verify::eta_defined({10, 20}, {2, 10}));
  CHECK(!verify::eta_defined({1}, {1}));
  CHECK(!verify::eta_defined({1, 1}, {1, 2}));
  CHECK(!verify::eta_defined({}, {}));
  CHECK(!verify::eta_defined({1, 2}, {1}));
  CHECK(!verify::eta_defined({std::numeric_limits<double>::infinity()}, {0.5}));

  // Linear-quadratic: the LQR policy is optimal, so eta = 1; u = 0 gives 0.
  const LinearPlant plant(example_A(), example_B());
  const Problem p = quadratic_problem(Mat::Identity(2, 2), Vec::Constant(1, 0.05), 1e3, 0.95);
  Mat K;
  discounted_riccati(example_A(), example_B(), p.Q, Mat::Constant(1, 1, 0.05), 0.95, &K);
  const std::vector<Vec> x0s = verify::grid_initial_states(3, 2);
  const verify::GridResult lqr = verify::evaluate_grid(plant, p, x0s, [&K](const Vec& s) { return Vec(-K * s); });
  CHECK(lqr.eta == Approx(1.0).epsilon(1e-6));
  REQUIRE(lqr.points.size() == 9);
  CHECK(lqr.points[0].policy_first_control(0) == Approx(lqr.points[0].optimal.first_control(0)).epsilon(1e-6));
  const verify::GridResult none = verify::evaluate_grid(plant, p, x0s, [](const Vec&) { return Vec::Zero(1).eval(); });
  CHECK(none.eta == Approx(0.0).margin(1e-12));
}

TEST_CASE("from the origin nothing is to be gained", "[verify]") {
  const CubicPlant plant;
  const Problem p = dead_band_problem(0.95);
  const verify::OptimalResult r = verify::optimal_cost(plant, p, Vec::Zero(2));
  CHECK(r.converged);
  CHECK(r.cost == 0.0);
  CHECK(r.iterations == 0);
  CHECK((r.controls.array() == 0.0).all());
  CHECK(verify::zero_control_cost(plant, p, Vec::Zero(2)) == 0.0);
}

TEST_CASE("invalid problems are rejected", "[verify]") {
  const CubicPlant plant;
  Problem p = dead_band_problem(0.35);
  const Vec x0 = x_start();
  Problem bad = p;
  bad.Q = Mat::Identity(3, 3);
  CHECK_THROWS_AS(verify::optimal_cost(plant, bad, x0), std::invalid_argument);
  bad = p;
  bad.u_min(0) = 3.0;
  CHECK_THROWS_AS(verify::optimal_cost(plant, bad, x0), std::invalid_argument);
  bad = p;
  bad.gamma = 1.0;
  CHECK_THROWS_AS(verify::optimal_cost(plant, bad, x0), std::invalid_argument);
  bad = p;
  bad.utility.clear();
  CHECK_THROWS_AS(verify::zero_control_cost(plant, bad, x0), std::invalid_argument);
  CHECK_THROWS_AS(verify::optimal_cost(plant, p, Vec::Zero(3)), std::invalid_argument);
  CHECK_THROWS_AS(verify::evaluate(plant, p, x0, Mat::Zero(1, 26)), std::invalid_argument);
  CHECK_THROWS_AS(verify::quadratic_utility(0.0), std::invalid_argument);
  CHECK_THROWS_AS(verify::linear_dead_zone_utility(0.05, 0.1, 0.2), std::invalid_argument);
}

// Timings for the report; run explicitly with `test_verify "[bench]"`.
TEST_CASE("timing of V* on the cubic plant and of a 7 x 7 grid", "[.][bench]") {
  const CubicPlant plant;
  using clock = std::chrono::steady_clock;
  for (double gamma : {0.35, 0.95}) {
    const Problem p = dead_band_problem(gamma);
    const auto t0 = clock::now();
    const verify::OptimalResult r = verify::optimal_cost(plant, p, x_start());
    const double ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
    REQUIRE(r.converged);
    std::cout << "gamma " << gamma << ": N " << r.controls.cols() << ", V* " << r.cost << ", u*_0 "
              << r.first_control(0) << ", iterations " << r.iterations << " (all starts " << r.total_iterations
              << "), start " << r.start << ", KKT " << r.kkt_residual << ", time " << ms << " ms\n";
  }
  const Problem p = dead_band_problem(0.95);
  const std::vector<Vec> x0s = verify::grid_initial_states(7, 2);
  const auto t0 = clock::now();
  const verify::GridResult grid = verify::evaluate_grid(plant, p, x0s, [](const Vec& x) {
    return Vec::Constant(1, std::clamp(-2.0 * x(0) - 3.0 * x(1), -2.0, 2.0));
  });
  const double ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
  int iterations = 0, max_iterations = 0;
  double worst_kkt = 0.0;
  for (const verify::GridPoint& pt : grid.points) {
    REQUIRE(pt.optimal.converged);
    REQUIRE(pt.optimal.cost <= pt.policy_cost);
    iterations += pt.optimal.total_iterations;
    max_iterations = std::max(max_iterations, pt.optimal.total_iterations);
    worst_kkt = std::max(worst_kkt, pt.optimal.kkt_residual);
  }
  std::cout << "7x7 grid, gamma 0.95: " << ms << " ms, iterations " << iterations << " (max per point "
            << max_iterations << "), worst KKT " << worst_kkt << ", eta of u = -2 x1 - 3 x2: " << grid.eta << " over "
            << grid.eta_points << " states with finite J0\n";

  // The simulator's pendulum with the nonlinear dead-zone (W by quadrature).
  const auto pendulum = adp::sim::make_plant("pendulum");
  const Problem pn =
      verify::dead_zone_problem(Mat::Identity(2, 2), Vec::Constant(1, 0.05), {adp::sim::DeadZone::paper_nonlinear()},
                                Vec::Constant(1, -1.5), Vec::Constant(1, 1.5), 0.95);
  const auto t1 = clock::now();
  const verify::GridResult pg = verify::evaluate_grid(*pendulum, pn, x0s, [](const Vec& x) {
    return Vec::Constant(1, std::clamp(-1.0 * x(0) - 1.0 * x(1), -0.9, 0.9));
  });
  const double ms1 = std::chrono::duration<double, std::milli>(clock::now() - t1).count();
  int it1 = 0;
  double kkt1 = 0.0;
  for (const verify::GridPoint& pt : pg.points) {
    REQUIRE(pt.optimal.converged);
    REQUIRE(pt.optimal.cost <= pt.policy_cost);
    it1 += pt.optimal.total_iterations;
    kkt1 = std::max(kkt1, pt.optimal.kkt_residual);
  }
  std::cout << "pendulum, nonlinear dead-zone, 7x7 grid, gamma 0.95: " << ms1 << " ms, iterations " << it1
            << ", worst KKT " << kkt1 << "\n";
}
