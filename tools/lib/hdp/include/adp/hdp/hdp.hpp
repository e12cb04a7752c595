// Iterative HDP for x_{k+1} = F(x_k, u_k) with u = Phi(v) and the utility
// U(x, u) = x'Qx + W(u), W(u) = 2 sum_j R_jj int_0^{u_j} Phi_j^{-1}(s) ds:
//
//   V^0 = 0;  for i = 0, 1, ...
//     u^i(x)     = Phi(v),  v = -(gamma/2) R^{-1} (dF/du)' dV^i/dx (F(x, u^i))   (28)
//                  solved as a fixed point in u per sample
//     V^{i+1}(x) = x'Qx + W(u^i) + gamma V^i(F(x, u^i))                         (29)
//
// F is the identified model network, Phi its identified dead-zone, W the
// Riemann sum (16) over the identified inverse. The critic V^i is a network
// with a logistic output scaled by a positive factor and offset, the action network a
// tanh output scaled to the actuator-output range; both are refitted every
// iteration, warm-started from the previous one.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "adp/trainer/network.hpp"
#include "adp/trainer/optimise.hpp"

namespace adp::hdp {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

// What HDP knows about the plant: only identified models.
struct IdentifiedPlant {
  int n = 0, m = 0;
  // x_next = F(x, u); if dfdu is not null it receives dF/du (n x m).
  std::function<Vec(const Vec& x, const Vec& u, Mat* dfdu)> model;
  // Per channel: u = Phi_hat_j(v) for v within the command limits.
  std::vector<std::function<double(double)>> dead_zone;
  // Per channel: v = Phi_hat_j^{-1}(u) (the identified inverse, u = 0 -> 0).
  std::vector<std::function<double(double)>> inverse;
  Vec command_min, command_max;  // v limits
  Vec output_min, output_max;    // u range: Phi_hat(command_min), Phi_hat(command_max)
};

// How each HDP iteration refits the critic and action networks.
enum class Optimizer { LevenbergMarquardt, Adam, Backprop };

// The names configs and reports use: "lm", "adam", "backprop"; parse
// throws std::invalid_argument naming the known ones.
inline std::string to_string(Optimizer o) {
  switch (o) {
    case Optimizer::LevenbergMarquardt: return "lm";
    case Optimizer::Adam: return "adam";
    case Optimizer::Backprop: return "backprop";
  }
  return "?";
}

inline Optimizer parse_optimizer(const std::string& name) {
  for (Optimizer o : {Optimizer::LevenbergMarquardt, Optimizer::Adam, Optimizer::Backprop})
    if (to_string(o) == name) return o;
  throw std::invalid_argument("unknown optimizer '" + name + "' (lm, adam, backprop)");
}

struct Options {
  double gamma = 0.35;
  Mat Q;
  Vec r_diag;  // R is diagonal (one W per channel)
  int n_star = 1000;
  int critic_hidden = 8, action_hidden = 8;
  double critic_output_floor = 0.2;  // the logistic's value at V = 0
  // The critic's sample weights are mean / (target + critic_weight_floor *
  // mean), mean the targets' mean: smaller floors weight the valley more.
  double critic_weight_floor = 1.0;
  Optimizer optimizer = Optimizer::LevenbergMarquardt;
  double critic_learning_rate = 0.05, action_learning_rate = 0.05;
  int iterations = 50;
  bool until_converged = false;
  int max_iterations = 50;
  std::uint64_t seed = 1;
  // Network input normalisation: (x - offset) .* scale.
  Vec state_offset, state_scale;
  int fixed_point_iterations = 60;
  double fixed_point_tolerance = 1e-11;
  // Called after each HDP iteration with its number (1-based) and the most
  // there can be (progress reports; it does not change the training).
  std::function<void(int iteration, int limit)> on_iteration;
};

struct Iteration {
  int i = 0;
  double value_x0 = 0;          // V^{i+1}(x0) after fitting
  bool nondecreasing = true;    // V^{i+1}(x0) >= V^i(x0) (Theorem 1) up to 1e-9 relative
  double bellman_residual = 0;  // RMS over held-out states of V - (U + gamma V(F)) under the greedy u
  double bellman_relative = 0;  // the same over the RMS of V
  double policy_change = 0;     // RMS change of the action network's u on held-out states
  double critic_fit_rms = 0;    // of the targets of this iteration
  double action_fit_rms = 0;
  double critic_scale = 0;
  double seconds = 0;
  int fixed_point_max_steps = 0;  // worst fixed-point steps over the samples
};

struct Result {
  trainer::Network critic{1, 1, 1, trainer::Activation::Logistic};
  double critic_scale = 1;
  double critic_offset = 0;  // V = critic_scale * (critic(x) - critic_offset)
  trainer::Network action{1, 1, 1, trainer::Activation::Tanh};
  Vec action_out_offset, action_out_scale;
  std::vector<Iteration> history;
  int iterations = 0;
  std::string stop_reason;

  double value(const Vec& x, const Options& o) const;  // critic V(x)
  Vec policy(const Vec& x, const Options& o) const;    // action u(x), before the output-range clamp
};

// W(u) = sum_j riemann_utility(inverse_j, u_j, R_jj, n_star).
double utility_w(const IdentifiedPlant& id, const Vec& u, const Vec& r_diag, int n_star);

// Greedy control of (28) for a critic V(x) with gradient gradV(x), solved as
// a fixed point from u_start. Returns u; steps receives the count used.
Vec greedy_control(const IdentifiedPlant& id, const Options& o, const std::function<Vec(const Vec&)>& gradV,
                   const Vec& x, const Vec& u_start, int* steps = nullptr);

Result train(const IdentifiedPlant& id, const Options& o, const Mat& train_states, const Mat& holdout_states,
             const Vec& x0);

}  // namespace adp::hdp
