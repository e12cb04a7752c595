#include "adp/hdp/hdp.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "adp/trainer/dead_zone.hpp"

namespace adp::hdp {

namespace {

Vec normalise(const Vec& x, const Options& o) { return (x - o.state_offset).cwiseProduct(o.state_scale); }

Mat normalise_batch(const Mat& X, const Options& o) {
  return (X.colwise() - o.state_offset).array().colwise() * o.state_scale.array();
}

Vec clamp(const Vec& x, const Vec& lo, const Vec& hi) { return x.cwiseMax(lo).cwiseMin(hi); }

// The fit the options ask for, warm-started from the net's current weights.
trainer::FitReport fit(trainer::Network& net, const trainer::Samples& s, const Options& o, double learning_rate,
                       bool first) {
  switch (o.optimizer) {
    case Optimizer::LevenbergMarquardt: {
      trainer::LevenbergMarquardtOptions lm;
      lm.max_iterations = first ? 60 : 20;
      lm.early_stopping.patience = 0;
      lm.cost_tolerance = 1e-10;
      return trainer::fit_levenberg_marquardt(net, s, lm);
    }
    case Optimizer::Adam: {
      trainer::AdamOptions ad;
      ad.learning_rate = learning_rate;
      ad.epochs = first ? 400 : 100;
      ad.early_stopping.patience = 0;
      return trainer::fit_adam(net, s, ad);
    }
    case Optimizer::Backprop: {
      trainer::GradientDescentOptions gd;
      gd.learning_rate = learning_rate;
      gd.epochs = first ? 40 : 10;
      gd.early_stopping.patience = 0;
      return trainer::fit_gradient_descent(net, s, gd);
    }
  }
  throw std::invalid_argument("unknown optimizer");
}

double quadratic(const Vec& x, const Mat& Q) { return x.dot(Q * x); }

}  // namespace

double utility_w(const IdentifiedPlant& id, const Vec& u, const Vec& r_diag, int n_star) {
  double w = 0.0;
  for (int j = 0; j < id.m; ++j)
    w += trainer::riemann_utility(id.inverse[static_cast<std::size_t>(j)], u(j), r_diag(j), n_star);
  return w;
}

Vec greedy_control(const IdentifiedPlant& id, const Options& o, const std::function<Vec(const Vec&)>& gradV,
                   const Vec& x, const Vec& u_start, int* steps) {
  Vec u = clamp(u_start, id.output_min, id.output_max);
  Mat dfdu(id.n, id.m);
  double damping = 1.0;
  double last_change = std::numeric_limits<double>::infinity();
  int t = 0;
  for (; t < o.fixed_point_iterations; ++t) {
    const Vec x_next = id.model(x, u, &dfdu);
    const Vec v = clamp(-(o.gamma / 2.0) * (dfdu.transpose() * gradV(x_next)).cwiseQuotient(o.r_diag), id.command_min,
                        id.command_max);
    Vec target(id.m);
    for (int j = 0; j < id.m; ++j) target(j) = id.dead_zone[static_cast<std::size_t>(j)](v(j));
    const double change = (target - u).lpNorm<Eigen::Infinity>();
    // A fixed point that oscillates is damped until it contracts.
    if (change > last_change) damping = std::max(0.05, 0.5 * damping);
    last_change = change;
    u = clamp(u + damping * (target - u), id.output_min, id.output_max);
    if (change < o.fixed_point_tolerance) break;
  }
  if (steps != nullptr) *steps = std::min(t + 1, o.fixed_point_iterations);  // t + 1 only after a break
  return u;
}

double Result::value(const Vec& x, const Options& o) const {
  return critic_scale * (critic.forward(normalise(x, o))(0) - critic_offset);
}

Vec Result::policy(const Vec& x, const Options& o) const {
  return action_out_offset + action_out_scale.cwiseProduct(action.forward(normalise(x, o)));
}

Result train(const IdentifiedPlant& id, const Options& o, const Mat& train_states, const Mat& holdout_states,
             const Vec& x0) {
  const int n = id.n, m = id.m;
  if (train_states.rows() != n || holdout_states.rows() != n || x0.size() != n)
    throw std::invalid_argument("HDP: state dimensions do not match the model");
  if (o.Q.rows() != n || o.Q.cols() != n || o.r_diag.size() != m || (o.r_diag.array() <= 0).any())
    throw std::invalid_argument("HDP: Q must be n x n and R's diagonal positive");
  if (!(o.gamma > 0 && o.gamma <= 1)) throw std::invalid_argument("HDP: gamma must be in (0, 1]");
  if (!(o.critic_weight_floor > 0 && std::isfinite(o.critic_weight_floor)))
    throw std::invalid_argument("HDP: the critic's weight floor must be positive and finite");
  const Eigen::Index N = train_states.cols(), H = holdout_states.cols();

  Result r;
  r.critic = trainer::Network(n, o.critic_hidden, 1, trainer::Activation::Logistic);
  r.critic.init_uniform(o.seed);
  r.action = trainer::Network(n, o.action_hidden, m, trainer::Activation::Tanh);
  r.action.init_uniform(o.seed + 1);
  r.action_out_offset = Vec::Zero(m);
  r.action_out_scale = Vec(m);
  for (int j = 0; j < m; ++j) r.action_out_scale(j) = 1.05 * std::max(-id.output_min(j), id.output_max(j));

  const Mat Xn = normalise_batch(train_states, o);
  const Mat Hn = normalise_batch(holdout_states, o);

  // V^i and its gradient; V^0 = 0.
  bool have_critic = false;
  auto V = [&](const Vec& x) { return have_critic ? r.value(x, o) : 0.0; };
  auto gradV = [&](const Vec& x) -> Vec {
    if (!have_critic) return Vec::Zero(n);
    const Mat J = r.critic.input_jacobian(normalise(x, o));  // 1 x n
    return r.critic_scale * J.row(0).transpose().cwiseProduct(o.state_scale);
  };

  Mat U_train = Mat::Zero(m, N), U_hold = Mat::Zero(m, H);
  Mat A_hold_prev = Mat::Zero(m, H);
  double best_residual = std::numeric_limits<double>::infinity();
  int best_at = 0;
  double v_x0_prev = 0.0;
  const int limit = o.until_converged ? std::max(o.max_iterations, o.iterations) : o.iterations;

  for (int i = 0; i < limit; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    Iteration it;
    it.i = i;
    // (28): the greedy control of V^i at every training state.
    Vec targets(N);
    for (Eigen::Index k = 0; k < N; ++k) {
      const Vec x = train_states.col(k);
      int steps = 0;
      const Vec u = greedy_control(id, o, gradV, x, U_train.col(k), &steps);
      it.fixed_point_max_steps = std::max(it.fixed_point_max_steps, steps);
      U_train.col(k) = u;
      // (29): the critic's target.
      targets(k) = quadratic(x, o.Q) + utility_w(id, u, o.r_diag, o.n_star) + o.gamma * V(id.model(x, u, nullptr));
    }
    // Fit V^{i+1}: the logistic output is scaled and offset so a target of 0
    // sits at o.critic_output_floor and the largest 0.3 above it. With no
    // offset V = 0 would need z -> -inf, which a 2-8-1 fit of the bowl
    // cannot reach; the span of 0.3 keeps the valley, where the policy is
    // decided, at a good slope of the logistic (the measurements behind
    // both choices are in docs/design-choices.md).
    r.critic_offset = o.critic_output_floor;
    r.critic_scale = targets.maxCoeff() / 0.3;
    if (!(r.critic_scale > 0)) throw std::runtime_error("HDP: critic targets are not positive");
    // Sample weights mean / (target + f mean), f = o.critic_weight_floor:
    // the valley, where the policy is decided and V is small, counts up to
    // (1 + f) / f times as much as a state of mean target, so the critic's
    // error there is nearer a relative one (docs/design-choices.md has
    // what it changed).
    Vec cw(N);
    const double mean_target = targets.mean();
    for (Eigen::Index k = 0; k < N; ++k) cw(k) = mean_target / (targets(k) + o.critic_weight_floor * mean_target);
    cw *= static_cast<double>(N) / cw.sum();
    trainer::Samples cs{Xn, (targets.transpose() / r.critic_scale).array() + r.critic_offset, cw};
    const auto cfit = fit(r.critic, cs, o, o.critic_learning_rate, i == 0);
    it.critic_fit_rms = cfit.train_rms * r.critic_scale;
    it.critic_scale = r.critic_scale;
    have_critic = true;

    // The action network learns u^i.
    Mat at(m, N);
    for (Eigen::Index k = 0; k < N; ++k)
      at.col(k) = (U_train.col(k) - r.action_out_offset).cwiseQuotient(r.action_out_scale);
    trainer::Samples as{Xn, at, Vec()};
    const auto afit = fit(r.action, as, o, o.action_learning_rate, i == 0);
    it.action_fit_rms = afit.train_rms * r.action_out_scale.maxCoeff();

    // Diagnostics on held-out states.
    it.value_x0 = r.value(x0, o);
    it.nondecreasing = i == 0 || it.value_x0 >= v_x0_prev - 1e-9 * std::abs(v_x0_prev);
    v_x0_prev = it.value_x0;
    double res2 = 0, val2 = 0, pc2 = 0;
    const Mat A_hold = r.action.forward_batch(Hn);
    for (Eigen::Index k = 0; k < H; ++k) {
      const Vec x = holdout_states.col(k);
      const Vec u = greedy_control(id, o, gradV, x, U_hold.col(k));
      U_hold.col(k) = u;
      const double vx = V(x);
      const double rhs =
          quadratic(x, o.Q) + utility_w(id, u, o.r_diag, o.n_star) + o.gamma * V(id.model(x, u, nullptr));
      res2 += (vx - rhs) * (vx - rhs);
      val2 += vx * vx;
      pc2 += (r.action_out_scale.asDiagonal() * (A_hold.col(k) - A_hold_prev.col(k))).squaredNorm();
    }
    A_hold_prev = A_hold;
    it.bellman_residual = std::sqrt(res2 / static_cast<double>(H));
    it.bellman_relative = it.bellman_residual / std::sqrt(std::max(val2 / static_cast<double>(H), 1e-300));
    it.policy_change = std::sqrt(pc2 / static_cast<double>(H));
    it.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.history.push_back(it);
    r.iterations = i + 1;
    if (o.on_iteration) o.on_iteration(i + 1, limit);

    if (it.bellman_residual < 0.99 * best_residual) {
      best_residual = it.bellman_residual;
      best_at = i;
    }
    if (o.until_converged && i + 1 >= o.iterations && i - best_at >= 10) {
      r.stop_reason = "Bellman residual stopped falling";
      break;
    }
  }
  if (r.stop_reason.empty()) r.stop_reason = o.until_converged ? "iteration limit" : "fixed iteration count";

  // A final, tighter fit of the action network to the last greedy controls.
  {
    Mat at(m, N);
    for (Eigen::Index k = 0; k < N; ++k)
      at.col(k) = (U_train.col(k) - r.action_out_offset).cwiseQuotient(r.action_out_scale);
    trainer::Samples as{Xn, at, Vec()};
    fit(r.action, as, o, o.action_learning_rate, true);
  }
  return r;
}

}  // namespace adp::hdp
