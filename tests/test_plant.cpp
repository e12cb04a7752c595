// labels: unit
// The simulated plants: steps against hand-computed values, f/g/Jacobians
// against finite differences for every registered plant, the registry and
// the coefficient (drift) interface.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "adp/sim/plant.hpp"

using adp::sim::Mat;
using adp::sim::Vec;

namespace {

Vec vec(std::initializer_list<double> v) {
  Vec out(static_cast<int>(v.size()));
  int i = 0;
  for (double x : v) out(i++) = x;
  return out;
}

// Deterministic points in [-scale, scale]^k (a fixed linear congruential
// stream: the test does not depend on the standard library's distributions).
struct Points {
  std::uint64_t s = 12345;
  double next(double scale) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return scale * (static_cast<double>(s >> 11) * 0x1.0p-52 - 1.0);
  }
  Vec vec(int k, double scale) {
    Vec v(k);
    for (int i = 0; i < k; ++i) v(i) = next(scale);
    return v;
  }
};

double max_abs(const Mat& a) { return a.cwiseAbs().maxCoeff(); }

}  // namespace

TEST_CASE("plant registry lists the four plants and rejects unknown names") {
  const std::vector<std::string> names = adp::sim::plant_names();
  REQUIRE(names == std::vector<std::string>{"example1", "pendulum", "cubic3", "twoinput"});
  for (const auto& nm : names) {
    const auto p = adp::sim::make_plant(nm);
    CHECK(p->name() == nm);
    CHECK(p->parameters() == adp::sim::nominal_parameters(nm));
  }
  try {
    adp::sim::make_plant("cartpole");
    FAIL("make_plant accepted an unknown name");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()) == "unknown plant 'cartpole' (known: example1, pendulum, cubic3, twoinput)");
  }
  CHECK_THROWS_AS(adp::sim::make_plant("Example1"), std::invalid_argument);
}

TEST_CASE("plant dimensions") {
  CHECK(adp::sim::make_plant("example1")->n() == 2);
  CHECK(adp::sim::make_plant("example1")->m() == 1);
  CHECK(adp::sim::make_plant("pendulum")->n() == 2);
  CHECK(adp::sim::make_plant("pendulum")->m() == 1);
  CHECK(adp::sim::make_plant("cubic3")->n() == 3);
  CHECK(adp::sim::make_plant("cubic3")->m() == 1);
  CHECK(adp::sim::make_plant("twoinput")->n() == 2);
  CHECK(adp::sim::make_plant("twoinput")->m() == 2);
}

TEST_CASE("plant steps match hand-computed values") {
  const double tol = 1e-14;
  {
    // x1' = 1 + 0.05 (-1) = 0.95; x2' = -0.0005 - 0.0335 - 1 + 0.05 * 0.5 = -1.009
    const Vec x = adp::sim::make_plant("example1")->step(vec({1.0, -1.0}), vec({0.5}));
    CHECK(x(0) == Approx(0.95).margin(tol));
    CHECK(x(1) == Approx(-1.009).margin(tol));
  }
  {
    // x1' = 0.5 + 0.1 * 0.2 = 0.52; x2' = -0.49 sin 0.5 + 0.8 * 0.2 + 0.1 * 1
    const Vec x = adp::sim::make_plant("pendulum")->step(vec({0.5, 0.2}), vec({1.0}));
    CHECK(x(0) == Approx(0.52).margin(tol));
    CHECK(x(1) == Approx(0.025081486083940563).margin(tol));
  }
  {
    // x1' = 1 + 0.05 * 2 = 1.1; x2' = 2 + 0.05 (-1) = 1.95;
    // x3' = -0.02 - 0.03 - 0.05 * 2 + 0.95 (-1) + 0.05 * 2 = -1.0
    const Vec x = adp::sim::make_plant("cubic3")->step(vec({1.0, 2.0, -1.0}), vec({2.0}));
    CHECK(x(0) == Approx(1.1).margin(tol));
    CHECK(x(1) == Approx(1.95).margin(tol));
    CHECK(x(2) == Approx(-1.0).margin(tol));
  }
  {
    // x1' = 2 + 0.05 + 0.05 = 2.1; x2' = -0.001 - 0.0335 * 8 + 1 + 0.05 (-2) = 0.631
    const Vec x = adp::sim::make_plant("twoinput")->step(vec({2.0, 1.0}), vec({1.0, -2.0}));
    CHECK(x(0) == Approx(2.1).margin(tol));
    CHECK(x(1) == Approx(0.631).margin(tol));
  }
}

TEST_CASE("Plant::step reproduces the models' equations") {
  Points pts;
  for (int trial = 0; trial < 20; ++trial) {
    const Vec x = pts.vec(2, 2.0), u = pts.vec(1, 1.5);
    double y[2];
    adp::sim::models::Example1::step(x.data(), u.data(), y);
    const Vec s = adp::sim::make_plant("example1")->step(x, u);
    CHECK(s(0) == Approx(y[0]).margin(1e-15));
    CHECK(s(1) == Approx(y[1]).margin(1e-15));
    adp::sim::models::Pendulum::step(x.data(), u.data(), y);
    const Vec t = adp::sim::make_plant("pendulum")->step(x, u);
    CHECK(t(0) == Approx(y[0]).margin(1e-15));
    CHECK(t(1) == Approx(y[1]).margin(1e-15));
  }
}

TEST_CASE("f, g and the Jacobians agree with finite differences for every plant") {
  Points pts;
  const double h = 1e-5;
  for (const auto& name : adp::sim::plant_names()) {
    INFO("plant " << name);
    const auto p = adp::sim::make_plant(name);
    const int n = p->n(), m = p->m();
    for (int trial = 0; trial < 10; ++trial) {
      const Vec x = pts.vec(n, 1.5), u = pts.vec(m, 1.0);
      const Mat g = p->g(x);
      REQUIRE(g.rows() == n);
      REQUIRE(g.cols() == m);
      // Affine in u: step = f + g u, and g is the derivative in u.
      CHECK(max_abs(p->step(x, u) - p->f(x) - g * u) < 1e-14);
      Mat g_fd(n, m);
      for (int j = 0; j < m; ++j) {
        Vec up = u, um = u;
        up(j) += h;
        um(j) -= h;
        g_fd.col(j) = (p->step(x, up) - p->step(x, um)) / (2 * h);
      }
      CHECK(max_abs(g - g_fd) < 1e-8);

      // df/dx, dg/dx and jacobian_x by central differences.
      const Mat df = p->df_dx(x);
      const std::vector<Mat> dg = p->dg_dx(x);
      REQUIRE(df.rows() == n);
      REQUIRE(df.cols() == n);
      REQUIRE(dg.size() == static_cast<std::size_t>(m));
      Mat df_fd(n, n), jac_fd(n, n);
      std::vector<Mat> dg_fd(static_cast<std::size_t>(m), Mat(n, n));
      for (int k = 0; k < n; ++k) {
        Vec xp = x, xm = x;
        xp(k) += h;
        xm(k) -= h;
        df_fd.col(k) = (p->f(xp) - p->f(xm)) / (2 * h);
        jac_fd.col(k) = (p->step(xp, u) - p->step(xm, u)) / (2 * h);
        const Mat gp = p->g(xp), gm = p->g(xm);
        for (int j = 0; j < m; ++j) dg_fd[static_cast<std::size_t>(j)].col(k) = (gp.col(j) - gm.col(j)) / (2 * h);
      }
      CHECK(max_abs(df - df_fd) < 1e-8);
      CHECK(max_abs(p->jacobian_x(x, u) - jac_fd) < 1e-8);
      for (int j = 0; j < m; ++j) {
        REQUIRE(dg[static_cast<std::size_t>(j)].rows() == n);
        REQUIRE(dg[static_cast<std::size_t>(j)].cols() == n);
        CHECK(max_abs(dg[static_cast<std::size_t>(j)] - dg_fd[static_cast<std::size_t>(j)]) < 1e-8);
      }
    }
  }
}

TEST_CASE("the example plants' Jacobians have their closed forms") {
  const Vec x = vec({0.7, -0.3});
  const Mat a = adp::sim::make_plant("example1")->df_dx(x);
  CHECK(a(0, 0) == 1.0);
  CHECK(a(0, 1) == 0.05);
  CHECK(a(1, 0) == Approx(-0.0005 - 3 * 0.0335 * 0.49).margin(1e-15));
  CHECK(a(1, 1) == 1.0);
  const Mat b = adp::sim::make_plant("pendulum")->df_dx(x);
  CHECK(b(1, 0) == Approx(-0.49 * std::cos(0.7)).margin(1e-15));
  CHECK(b(1, 1) == 0.8);
  // Constant input gains: dg/dx is zero for all four plants.
  for (const auto& name : adp::sim::plant_names()) {
    const auto p = adp::sim::make_plant(name);
    for (const Mat& d : p->dg_dx(Vec::Constant(p->n(), 0.4))) CHECK(max_abs(d) == 0.0);
  }
}

TEST_CASE("cubic3 is stable at the origin and controllable; twoinput is fully actuated") {
  const auto p = adp::sim::make_plant("cubic3");
  const Vec zero = Vec::Zero(3);
  const Mat A = p->df_dx(zero), B = p->g(zero);
  const double rho = A.eigenvalues().cwiseAbs().maxCoeff();
  CHECK(rho < 1.0);
  CHECK(rho > 0.9);  // slow: the chain is lightly damped
  Mat C(3, 3);
  C << B, A * B, A * A * B;
  CHECK(Eigen::FullPivLU<Mat>(C).rank() == 3);

  const auto q = adp::sim::make_plant("twoinput");
  CHECK(Eigen::FullPivLU<Mat>(q->g(Vec::Zero(2))).rank() == 2);
}

TEST_CASE("plant coefficients: drift scales them, explicit vectors are checked") {
  const auto nominal = adp::sim::make_plant("pendulum");
  const auto same = adp::sim::make_plant("pendulum", 0.0);
  const auto drifted = adp::sim::make_plant("pendulum", 0.1);
  const std::vector<double> theta = nominal->parameters();
  REQUIRE(theta.size() == 4);
  CHECK(same->parameters() == theta);
  for (std::size_t i = 0; i < theta.size(); ++i) CHECK(drifted->parameters()[i] == Approx(1.1 * theta[i]));
  const Vec x = vec({0.4, -0.2}), u = vec({0.3});
  CHECK((same->step(x, u).array() == nominal->step(x, u).array()).all());
  // x2' = 1.1 (-0.49 sin 0.4 + 0.8 (-0.2) + 0.1 * 0.3)
  CHECK(drifted->step(x, u)(1) == Approx(1.1 * (-0.49 * std::sin(0.4) - 0.16 + 0.03)).margin(1e-14));

  std::vector<double> custom = adp::sim::nominal_parameters("example1");
  custom[2] = 0.0;  // no cubic spring
  const auto linear = adp::sim::make_plant_with_parameters("example1", custom);
  CHECK(linear->step(vec({2.0, 0.0}), vec({0.0}))(1) == Approx(-0.001).margin(1e-15));
  CHECK_THROWS_AS(adp::sim::make_plant_with_parameters("example1", {0.05, 0.1}), std::invalid_argument);
  CHECK_THROWS_AS(adp::sim::make_plant_with_parameters("example1", {0.05, NAN, 0.0, 0.05}), std::invalid_argument);
  CHECK_THROWS_AS(adp::sim::make_plant("example1", INFINITY), std::invalid_argument);
}

TEST_CASE("a state of the wrong size is refused") {
  const auto p = adp::sim::make_plant("cubic3");
  CHECK_THROWS_AS(p->f(Vec::Zero(2)), std::invalid_argument);
  CHECK_THROWS_AS(p->df_dx(Vec::Zero(4)), std::invalid_argument);
}
