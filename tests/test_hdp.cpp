// labels: unit
// Iterative HDP against the closed form: on a linear plant x' = A x + B u
// with no dead-zone (Phi and its inverse the identity, so W(u) = R u^2) and a
// quadratic cost, value iteration is the discounted Riccati recursion
//
//   P_0 = 0,  P_{i+1} = Q + g A'P_i A - g^2 A'P_i B (R + g B'P_i B)^-1 B'P_i A
//
// with V^i(x) = x'P_i x, greedy control u^i = -K_i x, K_i = g (R + g B'P_i B)^-1 B'P_i A,
// and the fixed point P of the discounted DARE. adp::hdp::train only sees
// the plant through the IdentifiedPlant functions, exactly as it sees the
// identified networks in the pipeline.
//
// How close HDP gets is set by the critic's output layer. The paper's
// logistic output with no offset cannot represent the quadratic bowl near its
// floor (V = 0 needs z -> -inf): measured over seeds 1-8, |V/V* - 1| up to
// 3.3% at |x| ~ 0.8 and 7.7% at |x| ~ 0.36, greedy control up to 10% off.
// The trainer's logistic output is offset so that V = 0 sits at 0.2
// (hdp::Options::critic_output_floor); with it this seed measures
// |V/V* - 1| <= 0.36% everywhere below, 0.12% RMS, and the greedy control
// within 0.33% of -Kx. The tolerances are the 1% in V and a 1% RMS
// in the control.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "adp/hdp/hdp.hpp"

namespace {

using adp::hdp::Mat;
using adp::hdp::Vec;

// The test problem: a lightly damped oscillator sampled at 0.1 s, driven
// through the second state. The control matters: the optimal discounted cost
// at x0 is well below the zero-control cost (checked below).
struct Linear {
  Mat A{2, 2}, B{2, 1}, Q{2, 2}, R{1, 1};
  double gamma = 0.35;
  double u_limit = 4.0;  // |u| limit; never active for the optimal control on the envelope
  Linear() {
    A << 1.0, 0.1, -0.3, 0.95;
    B << 0.0, 0.4;
    Q = Mat::Identity(2, 2);
    R << 0.1;
  }
};

// One step of the discounted Riccati recursion.
Mat riccati_step(const Linear& p, const Mat& P) {
  const Mat S = p.R + p.gamma * p.B.transpose() * P * p.B;
  const Mat BtPA = p.B.transpose() * P * p.A;
  return p.Q + p.gamma * p.A.transpose() * P * p.A - p.gamma * p.gamma * BtPA.transpose() * S.ldlt().solve(BtPA);
}

Mat riccati_gain(const Linear& p, const Mat& P) {
  const Mat S = p.R + p.gamma * p.B.transpose() * P * p.B;
  return p.gamma * S.ldlt().solve(p.B.transpose() * P * p.A);
}

// The fixed point of the recursion, to machine precision.
Mat dare(const Linear& p) {
  Mat P = Mat::Zero(2, 2);
  for (int i = 0; i < 10000; ++i) {
    const Mat next = riccati_step(p, P);
    const double change = (next - P).norm();
    P = next;
    if (change < 1e-14 * P.norm()) return P;
  }
  FAIL("the discounted Riccati recursion did not converge");
  return P;
}

adp::hdp::IdentifiedPlant linear_identified(const Linear& p) {
  adp::hdp::IdentifiedPlant id;
  id.n = 2;
  id.m = 1;
  id.model = [p](const Vec& x, const Vec& u, Mat* dfdu) -> Vec {
    if (dfdu != nullptr) *dfdu = p.B;
    return p.A * x + p.B * u;
  };
  id.dead_zone = {[](double v) { return v; }};
  id.inverse = {[](double u) { return u; }};
  id.command_min = Vec::Constant(1, -p.u_limit);
  id.command_max = Vec::Constant(1, p.u_limit);
  id.output_min = id.command_min;
  id.output_max = id.command_max;
  return id;
}

// States uniform on [-1, 1]^2 from a fixed linear congruential sequence, so
// the test does not depend on any library's distribution.
Mat uniform_states(int count, std::uint64_t seed) {
  Mat X(2, count);
  std::uint64_t s = seed;
  for (int k = 0; k < count; ++k)
    for (int i = 0; i < 2; ++i) {
      s = s * 6364136223846793005ULL + 1442695040888963407ULL;
      X(i, k) = -1.0 + 2.0 * static_cast<double>(s >> 11) * (1.0 / 9007199254740992.0);
    }
  return X;
}

adp::hdp::Options linear_options(const Linear& p, int iterations) {
  adp::hdp::Options o;
  o.gamma = p.gamma;
  o.Q = p.Q;
  o.r_diag = p.R.diagonal();
  o.n_star = 1000;
  o.critic_hidden = 16;
  o.action_hidden = 8;
  o.optimizer = adp::hdp::Optimizer::LevenbergMarquardt;
  o.iterations = iterations;
  o.seed = 3;
  o.state_offset = Vec::Zero(2);
  o.state_scale = Vec::Ones(2);  // the envelope is [-1, 1]^2 already
  return o;
}

Vec vec2(double a, double b) {
  Vec v(2);
  v << a, b;
  return v;
}

double quad(const Vec& x, const Mat& P) { return x.dot(P * x); }

// One HDP run shared by the tests below (it is the expensive part).
struct Trained {
  Linear p;
  adp::hdp::IdentifiedPlant id = linear_identified(p);
  adp::hdp::Options o = linear_options(p, 30);
  Vec x0 = vec2(0.6, -0.5);
  adp::hdp::Result r = adp::hdp::train(id, o, uniform_states(400, 11), uniform_states(100, 12), x0);
};

const Trained& trained() {
  static const Trained t;
  return t;
}

// Relative tolerances (see the top of the file).
struct Tolerance {
  double value;       // |V/V* - 1| at x0 and three states with |x| ~ 0.8
  double value_near;  // the same at a state near the origin (|x| = 0.36)
  double value_rms;   // RMS of V/V* - 1 over the grid states with 0.5 <= |x| <= 1
  double greedy_rms;  // RMS of u - u* over RMS of u* there, greedy control of the critic
  double action_rms;  // the same for the action network
  double track;       // |V^i(x0) / exact V^i(x0) - 1| at every iteration
  double drop;        // largest fall of V^i(x0) per iteration, over V*(x0)
};

Tolerance tolerance(const adp::hdp::Result&) { return {0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 1e-3}; }

std::string critic_output(const adp::hdp::Result& r) { return adp::trainer::to_string(r.critic.output_activation()); }

}  // namespace

TEST_CASE("utility_w of the identity inverse is R u^2 (the Riemann sum is exact for a linear inverse)") {
  const Linear p;
  const auto id = linear_identified(p);
  for (double u : {-3.7, -1.0, -0.25, 0.0, 1e-3, 0.5, 2.0, 4.0}) {
    const double w = adp::hdp::utility_w(id, Vec::Constant(1, u), p.R.diagonal(), 1000);
    CHECK(w == Approx(p.R(0, 0) * u * u).epsilon(1e-12).margin(1e-15));
    // The sub-interval count does not matter for a linear integrand.
    CHECK(adp::hdp::utility_w(id, Vec::Constant(1, u), p.R.diagonal(), 7) == Approx(w).epsilon(1e-12).margin(1e-15));
  }
}

TEST_CASE("greedy_control of an exact quadratic critic is the Riccati gain") {
  const Linear p;
  const auto id = linear_identified(p);
  const auto o = linear_options(p, 1);
  const Mat P = dare(p);
  const Mat K = riccati_gain(p, P);
  const auto gradV = [&](const Vec& x) -> Vec { return 2.0 * P * x; };
  for (const Vec& x : {vec2(1.0, 0.0), vec2(-0.4, 0.9), vec2(0.3, -0.7), vec2(0.05, 0.02)}) {
    int steps = 0;
    const Vec u = adp::hdp::greedy_control(id, o, gradV, x, Vec::Zero(1), &steps);
    CHECK(u(0) == Approx((-K * x)(0)).margin(1e-9));
    CHECK(steps >= 1);
    CHECK(steps <= o.fixed_point_iterations);
  }
  // A cheap input (R = 0.005): the plain iteration u <- -g R^-1 B'P(Ax + Bu)
  // has slope -g B'PB / R < -1 and oscillates outwards; the damping must
  // still find the fixed point.
  {
    Linear cheap;
    cheap.R << 0.005;
    const Mat Pc = dare(cheap);
    const Mat Kc = riccati_gain(cheap, Pc);
    const double slope = cheap.gamma * (cheap.B.transpose() * Pc * cheap.B)(0, 0) / cheap.R(0, 0);
    REQUIRE(slope > 1.0);
    const auto idc = linear_identified(cheap);
    const auto oc = linear_options(cheap, 1);
    const auto gradVc = [&](const Vec& x) -> Vec { return 2.0 * Pc * x; };
    for (const Vec& x : {vec2(0.5, 0.0), vec2(-0.2, 0.4)}) {
      int steps = 0;
      const Vec u = adp::hdp::greedy_control(idc, oc, gradVc, x, Vec::Zero(1), &steps);
      std::printf("greedy_control: slope %.2f, %d steps, u = %+.9f, -Kx = %+.9f\n", slope, steps, u(0), (-Kc * x)(0));
      CHECK(u(0) == Approx((-Kc * x)(0)).margin(1e-6));
    }
  }
  // And of the zero critic V^0 = 0: u^0 = Phi(0) = 0.
  const auto zero = [](const Vec&) -> Vec { return Vec::Zero(2); };
  CHECK(adp::hdp::greedy_control(id, o, zero, vec2(0.7, -0.2), Vec::Constant(1, 0.5))(0) == Approx(0.0).margin(1e-12));
}

TEST_CASE("HDP on a linear plant reaches the discounted Riccati value and gain") {
  const Trained& t = trained();
  const Linear& p = t.p;
  const Mat P = dare(p);
  const Mat K = riccati_gain(p, P);
  const Tolerance tol = tolerance(t.r);
  REQUIRE(t.r.iterations == 30);

  // The problem is not trivial: control lowers the cost well below zero control.
  Mat Pz = Mat::Zero(2, 2);  // zero-control value: Pz = Q + g A'Pz A
  for (int i = 0; i < 2000; ++i) Pz = p.Q + p.gamma * p.A.transpose() * Pz * p.A;
  std::printf("hdp linear (critic output %s): V*(x0) = %.6f, zero control %.6f, K = [%.5f %.5f]\n",
              critic_output(t.r).c_str(), quad(t.x0, P), quad(t.x0, Pz), K(0, 0), K(0, 1));
  CHECK(quad(t.x0, P) < 0.9 * quad(t.x0, Pz));

  const auto gradV = [&](const Vec& x) -> Vec {
    const Mat J = t.r.critic.input_jacobian((x - t.o.state_offset).cwiseProduct(t.o.state_scale));
    return t.r.critic_scale * J.row(0).transpose().cwiseProduct(t.o.state_scale);
  };
  const std::vector<Vec> states{t.x0, vec2(-0.8, 0.3), vec2(0.4, 0.7), vec2(-0.5, -0.6), vec2(0.3, 0.2)};
  for (const Vec& x : states) {
    const double v = t.r.value(x, t.o), vs = quad(x, P);
    const double want = (-K * x)(0);
    const double greedy = adp::hdp::greedy_control(t.id, t.o, gradV, x, Vec::Zero(1))(0);
    const double action = t.r.policy(x, t.o)(0);
    std::printf(
        "hdp linear: x = [%+.2f %+.2f]  V/V* - 1 = %+.4f%%  -Kx = %+.5f  greedy %+.5f (%+.2f%%)  action %+.5f "
        "(%+.2f%%)\n",
        x(0), x(1), 100.0 * (v / vs - 1.0), want, greedy, 100.0 * (greedy / want - 1.0), action,
        100.0 * (action / want - 1.0));
    CHECK(std::abs(v / vs - 1.0) <= (x.norm() < 0.5 ? tol.value_near : tol.value));
  }

  // Over the grid states of the annulus 0.5 <= |x| <= 1 (step 0.1).
  double v2 = 0, g2 = 0, a2 = 0, u2 = 0;
  int count = 0;
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j) {
      const Vec x = vec2(0.1 * i, 0.1 * j);
      if (x.norm() < 0.5 || x.norm() > 1.0) continue;
      const double vs = quad(x, P), want = (-K * x)(0);
      v2 += std::pow(t.r.value(x, t.o) / vs - 1.0, 2);
      g2 += std::pow(adp::hdp::greedy_control(t.id, t.o, gradV, x, Vec::Zero(1))(0) - want, 2);
      a2 += std::pow(t.r.policy(x, t.o)(0) - want, 2);
      u2 += want * want;
      ++count;
    }
  REQUIRE(count > 200);
  const double v_rms = std::sqrt(v2 / count), g_rms = std::sqrt(g2 / u2), a_rms = std::sqrt(a2 / u2);
  std::printf(
      "hdp linear: over %d states with 0.5 <= |x| <= 1: V/V* - 1 RMS %.3f%%, greedy control error %.3f%%, "
      "action error %.3f%% (RMS relative to u*)\n",
      count, 100.0 * v_rms, 100.0 * g_rms, 100.0 * a_rms);
  CHECK(v_rms <= tol.value_rms);
  CHECK(g_rms <= tol.greedy_rms);
  CHECK(a_rms <= tol.action_rms);
}

TEST_CASE("HDP's V^i(x0) follows the exact value iteration and is nondecreasing (Theorem 1)") {
  const Trained& t = trained();
  const Linear& p = t.p;
  const Tolerance tol = tolerance(t.r);
  const double vstar = quad(t.x0, dare(p));
  REQUIRE(t.r.history.size() == 30);
  Mat Pi = Mat::Zero(2, 2);
  double prev = 0.0, prev_exact = 0.0, worst_track = 0.0, worst_drop = 0.0;
  int decreases = 0;
  for (const auto& it : t.r.history) {
    Pi = riccati_step(p, Pi);  // exact V^{i+1}
    const double exact = quad(t.x0, Pi);
    const double track = it.value_x0 / exact - 1.0;
    worst_track = std::max(worst_track, std::abs(track));
    CHECK(std::abs(track) <= tol.track);
    // While the exact value still rises by more than the fit tolerance, the
    // learned one rises too; afterwards it may only fall by fit noise.
    if (exact - prev_exact > 2.0 * tol.track * vstar) CHECK(it.value_x0 > prev);
    const double drop = prev - it.value_x0;
    worst_drop = std::max(worst_drop, drop);
    CHECK(drop <= tol.drop * vstar);
    if (drop > 0) ++decreases;
    // The flag the report carries agrees with the values.
    CHECK(it.nondecreasing == (it.i == 0 || it.value_x0 >= prev - 1e-9 * std::abs(prev)));
    prev = it.value_x0;
    prev_exact = exact;
  }
  std::printf(
      "hdp linear (critic output %s): V^i(x0) within %.3f%% of the exact recursion; %d decreases over %zu "
      "iterations, the largest %.3f%% of V*\n",
      critic_output(t.r).c_str(), 100.0 * worst_track, decreases, t.r.history.size(), 100.0 * worst_drop / vstar);
}

// The critic's sample weights, mean / (target + f mean): a smaller floor f
// weighs the valley more, so the critic's relative error there falls. On
// the linear plant, mean |V/V* - 1| over the states of the grid (step 0.05)
// with 0.1 <= |x| <= 0.35, the valley, against the run with f = 1.
TEST_CASE("HDP's critic weight floor weighs the valley and must be positive") {
  const Linear p;
  const Mat P = dare(p);
  const auto valley_error = [&](double floor) {
    adp::hdp::Options o = linear_options(p, 30);
    o.critic_weight_floor = floor;
    const adp::hdp::Result r =
        adp::hdp::train(linear_identified(p), o, uniform_states(400, 11), uniform_states(100, 12), vec2(0.6, -0.5));
    double sum = 0;
    int count = 0;
    for (int i = -7; i <= 7; ++i)
      for (int j = -7; j <= 7; ++j) {
        const Vec x = vec2(0.05 * i, 0.05 * j);
        if (x.norm() < 0.1 || x.norm() > 0.35) continue;
        sum += std::abs(r.value(x, o) / quad(x, P) - 1.0);
        ++count;
      }
    return sum / count;
  };
  const double at_one = valley_error(1.0), at_tenth = valley_error(0.1);
  std::printf("hdp linear: valley mean |V/V* - 1| %.3f%% with weight floor 1, %.3f%% with 0.1\n", 100 * at_one,
              100 * at_tenth);
  CHECK(at_tenth < at_one);
  adp::hdp::Options o = linear_options(p, 1);
  for (const double bad : {0.0, -1.0, std::nan("")}) {
    o.critic_weight_floor = bad;
    CHECK_THROWS_WITH(adp::hdp::train(linear_identified(p), o, uniform_states(40, 11), uniform_states(10, 12),
                                      vec2(0.6, -0.5)),
                      Catch::Matchers::Contains("weight floor must be positive"));
  }
}
