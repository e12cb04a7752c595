// Ground truth for `adp verify`: the exact optimal discounted cost V*(x0) of
// the TRUE plant, found by direct trajectory optimisation. The costs a
// learned policy is compared with (J_pi, the zero-control cost J0) are in
// costs.hpp, grids of initial states and eta in grid.hpp.
//
// The problem. For a plant x_{k+1} = f(x_k) + g(x_k) u_k (adp::sim::Plant),
// where u is the actuator OUTPUT (what the plant receives, after the true
// dead-zone), minimise over u_0 .. u_{N-1}
//
//     J(u) = sum_{k=0}^{N-1} gamma^k ( x_k' Q x_k + sum_j W_j(u_kj) )
//
// subject to u_min <= u_k <= u_max per channel (for a dead-zone actuator the
// box is [Phi(v_min), Phi(v_max)]). W_j is the true nonquadratic utility
// W_j(u) = 2 R_jj int_0^u Phi_j^{-1}(s) ds. The horizon N is the smallest with
// gamma^N < 1e-12 (gamma = 0.35: N = 27; gamma = 0.95: N = 539). The tail
// sum_{k>=N} is ignored: it is gamma^N times the cost-to-go from x_N, so it is
// below 1e-12 of that cost-to-go, and for a stabilised state it is far
// smaller still. gamma must lie in (0, 1); gamma = 1 has no finite horizon
// and is rejected.
//
// The method. Differential dynamic programming (a Newton method in u whose
// step is computed in O(N) by a backward Riccati-like pass and applied with
// the pass's feedback gains, which keeps long horizons well conditioned).
// The second-order model is the full one: the costate-weighted curvature
// of the dynamics comes from dg/dx analytically and from forward
// differences of Plant::jacobian_x (relative error ~1e-8, which only slows
// the final quadratic convergence; the gradient itself is exact); where that
// model is not convex (far from the optimum of a nonlinear plant) the
// Gauss-Newton model is used, then Levenberg-Marquardt damping. A dead-band makes W like |u| near 0:
// W'(0+) = 2 R b_r > 0 > 2 R b_l = W'(0-), so J is smooth only within each
// sign orthant. Each stage therefore models W as two quadratic pieces, one
// per side of the kink, and solves its stage problem exactly over the box
// and both pieces (0 is a breakpoint, like an L1 problem); a channel whose
// stage optimum is a bound or exactly 0 gets no feedback and stays there,
// and the forward pass keeps every channel on its chosen piece. Optima with
// exact zeros (the tail of a dead-band problem) come out exactly 0. The
// gradient used for the KKT check is the exact adjoint (backward costate
// recursion), one-sided at u = 0. Stops when the KKT residual (in
// current-value units, see OptimalResult) reaches kkt_tolerance, or when the
// relative cost change has been below relative_tolerance while the residual
// stopped shrinking for several iterations (the rounding floor). Several
// deterministic starts (zero control, shootings of clipped discounted-LQR
// feedbacks) are solved and the cheapest result is kept; starts whose
// trajectories diverge are skipped. For a linear plant the problem is
// convex and the result is its global minimum; for a nonlinear plant it is
// the best of the local minima reached from those starts. No randomness, no
// threads: a rerun is bit-identical.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <string>
#include <vector>

#include "adp/sim/plant.hpp"

namespace adp::verify {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

// One channel's utility at a point: W(u), dW/du and d2W/du2.
struct UtilityPoint {
  double value = 0.0;
  double slope = 0.0;
  double curvature = 0.0;
};

// One channel's utility W_j. W must be convex, continuous, W(0) = 0, smooth
// for u != 0; it may have a kink at 0. `side` (+1 or -1) selects which
// one-sided limit of slope and curvature to return at u = 0 exactly; it is
// ignored for u != 0. The kink is W'(0+) - W'(0-) (0 for a smooth W).
using ChannelUtility = std::function<UtilityPoint(double u, int side)>;

// W(u) = r u^2 (the quadratic utility of LQR; no dead-band).
ChannelUtility quadratic_utility(double r);

// The utility of a piecewise-linear dead-zone Phi(v) = s_r (v - b_r) for
// v >= b_r, 0 inside the band, s_l (v - b_l) for v <= b_l (b_l <= 0 <= b_r):
// W(u) = 2 r int_0^u Phi^{-1} = r u^2 / s_r + 2 r b_r u for u >= 0, and the
// same with s_l, b_l for u < 0. The paper's linear dead-zone (s = 1, b = 0.1)
// gives W(u) = r (u^2 + 0.2 |u|).
ChannelUtility linear_dead_zone_utility(double r, double b_l, double b_r, double s_l = 1.0, double s_r = 1.0);

// The true utility of one of the simulator's dead-zone channels, for command
// limits [v_min, v_max]. Piecewise-linear dead-zones (a = c = 0 on both sides)
// use the closed form above; others use DeadZone::utility for W,
// 2 r DeadZone::inverse for W' and 2 r / Phi'(Phi^{-1}(u)) for W''.
ChannelUtility dead_zone_utility(const sim::DeadZone& dead_zone, double r, double v_min, double v_max);

// The optimal-control problem on top of a plant (the plant is passed alongside).
struct Problem {
  Mat Q;                                // n x n state weight (symmetric PSD)
  std::vector<ChannelUtility> utility;  // m channels
  Vec u_min, u_max;                     // m: box on the actuator output u
  double gamma = 0.0;                   // discount, 0 < gamma < 1
};

// Q, per-channel dead-zone utilities with R = diag(r), and the box
// u in [Phi(v_min), Phi(v_max)] per channel. Throws std::invalid_argument on
// inconsistent sizes or a non-monotone dead-zone on [v_min, v_max].
Problem dead_zone_problem(const Mat& Q, const Vec& r, const std::vector<sim::DeadZone>& dead_zones, const Vec& v_min,
                          const Vec& v_max, double gamma);

// Smallest N with gamma^N < 1e-12. Throws std::invalid_argument unless 0 < gamma < 1.
int horizon(double gamma);

// Cost, trajectory and exact one-sided gradients of J at a control sequence.
struct Evaluation {
  double cost = 0.0;
  Mat states;         // n x (N+1): x_0 .. x_N
  Mat gradient_up;    // m x N: dJ/du_kj from the right (u_kj increasing)
  Mat gradient_down;  // m x N: dJ/du_kj from the left; equal to gradient_up where u_kj != 0
  // m x N: B_k' lambda_{k+1} / gamma^k, the costate term of the first-order
  // condition in current-value units: u_kj = 0 is optimal (inside the box)
  // iff -W'_j(0+) <= costate_term <= -W'_j(0-).
  Mat costate_term;
};

// controls is m x N (column k is u_k), N = horizon(gamma). Throws on size mismatch.
Evaluation evaluate(const sim::Plant& plant, const Problem& problem, const Vec& x0, const Mat& controls);

struct OptimalOptions {
  int max_iterations = 200;  // DDP iterations per start
  // Converged when the KKT residual (the projected subgradient, per stage
  // divided by gamma^k) is at most kkt_tolerance, or when the relative cost
  // change of the last step is below relative_tolerance and the residual has
  // not halved for 5 iterations (the rounding floor).
  double kkt_tolerance = 1e-10;
  double relative_tolerance = 1e-12;
  // Extra starts beyond zero control: shootings of u = clip(-K x) with K the
  // discounted LQR gain of the linearisation at the origin, for R scaled by
  // each factor here (the utility's curvature at 0+ is the nominal R).
  std::vector<double> lqr_start_r_scales = {1.0, 0.1};
};

struct OptimalResult {
  double cost = 0.0;                // V*(x0)
  Mat controls;                     // m x N: u*_0 .. u*_{N-1}
  Vec first_control;                // u*_0
  Mat states;                       // n x (N+1)
  int iterations = 0;               // DDP iterations of the start that won
  int total_iterations = 0;         // over all starts
  int start = 0;                    // index of the winning start (0 = zero control)
  std::vector<double> start_costs;  // final cost of each start (+inf: its trajectory diverges)
  // max over (k, j) of the projected subgradient of minimum norm: raw, and
  // divided by gamma^k (current-value units, comparable across stages).
  double projected_gradient_norm = 0.0;
  double kkt_residual = 0.0;
  bool converged = false;  // relative cost change or KKT residual met the tolerance
};

OptimalResult optimal_cost(const sim::Plant& plant, const Problem& problem, const Vec& x0,
                           const OptimalOptions& options = {});

// The discounted cost of a recorded trajectory: the first N = horizon(gamma)
// stages of states (n x >= N) and controls (m x >= N). Throws if shorter;
// +inf if any of those entries is not finite.
double trajectory_cost(const Problem& problem, const Mat& states, const Mat& controls);

}  // namespace adp::verify
