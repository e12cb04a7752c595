#include "adp/trainer/optimise.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

namespace adp::trainer {

namespace {

double total_weight(const Samples& s) {
  return s.weights.size() == 0 ? static_cast<double>(s.size()) : s.weights.sum();
}

// Fisher-Yates with an explicit draw, so the order depends on the seed only.
void shuffle(std::vector<Eigen::Index>& order, std::mt19937_64& rng) {
  for (std::size_t i = order.size(); i > 1; --i) {
    const std::size_t j = static_cast<std::size_t>(rng() % i);
    std::swap(order[i - 1], order[j]);
  }
}

std::vector<Eigen::Index> identity_order(Eigen::Index n) {
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  return order;
}

void check_cost(double c, const char* who) {
  if (!std::isfinite(c)) throw std::runtime_error(std::string(who) + ": cost became non-finite (diverged)");
}

// Held-out bookkeeping shared by the optimisers.
class Stopper {
 public:
  Stopper(const Network& net, const Samples* holdout, const EarlyStopping& es)
      : holdout_(holdout), es_(es), best_params_(net.params()) {
    if (es.check_every <= 0) throw std::invalid_argument("early stopping: check_every must be positive");
    if (holdout_) best_rms_ = reference_rms_ = rms_error(net, *holdout_);
  }
  bool active() const { return holdout_ != nullptr && es_.patience > 0; }

  // Call after update number `count`; true when the fit should stop, and
  // then the report says so (StopReason::EarlyStopping).
  bool stops(const Network& net, int count, FitReport& r) {
    if (!check(net, count)) return false;
    r.stop = StopReason::EarlyStopping;
    return true;
  }

  // Fills the report's RMS figures, restoring the best held-out weights first.
  void finish(Network& net, const Samples& train, FitReport& r) const {
    if (active()) {
      const double now = rms_error(net, *holdout_);
      if (best_rms_ < now) net.set_params(best_params_);
    }
    r.train_rms = rms_error(net, train);
    r.holdout_rms = holdout_ ? rms_error(net, *holdout_) : -1.0;
  }

 private:
  bool check(const Network& net, int count) {
    if (!active() || count % es_.check_every != 0) return false;
    const double rms = rms_error(net, *holdout_);
    if (rms < best_rms_) {
      best_rms_ = rms;
      best_params_ = net.params();
    }
    if (rms < reference_rms_ * (1.0 - es_.min_improvement)) {
      reference_rms_ = rms;
      bad_checks_ = 0;
    } else {
      ++bad_checks_;
    }
    return bad_checks_ >= es_.patience;
  }

  const Samples* holdout_;
  EarlyStopping es_;
  Eigen::VectorXd best_params_;
  double best_rms_ = 0, reference_rms_ = 0;
  int bad_checks_ = 0;
};

// One sample's backpropagation on a raw parameter vector, without
// allocating: p -= step * d(0.5||y - t||^2)/dp.
class OnlineStep {
 public:
  explicit OnlineStep(const Network& net)
      : in_(net.in()),
        hid_(net.hidden()),
        out_(net.out()),
        act_(net.output_activation()),
        w1_(net.w1_offset()),
        b1_(net.b1_offset()),
        w2_(net.w2_offset()),
        b2_(net.b2_offset()),
        h_(hid_),
        d1_(hid_),
        d2_(out_) {}

  void operator()(Eigen::VectorXd& p, const double* x, const double* t, double step) {
    double* P = p.data();
    for (int h = 0; h < hid_; ++h) {
      double s = P[b1_ + h];
      for (int i = 0; i < in_; ++i) s += P[w1_ + h * in_ + i] * x[i];
      h_[h] = std::tanh(s);
    }
    for (int o = 0; o < out_; ++o) {
      double s = P[b2_ + o];
      for (int h = 0; h < hid_; ++h) s += P[w2_ + o * hid_ + h] * h_[h];
      double y, slope;
      switch (act_) {
        case Activation::Tanh:
          y = std::tanh(s);
          slope = 1 - y * y;
          break;
        case Activation::Logistic:
          y = 0.5 + 0.5 * std::tanh(0.5 * s);
          slope = y * (1 - y);
          break;
        default:
          y = s;
          slope = 1;
          break;
      }
      d2_[o] = (y - t[o]) * slope;
    }
    for (int h = 0; h < hid_; ++h) {
      double s = 0;
      for (int o = 0; o < out_; ++o) s += P[w2_ + o * hid_ + h] * d2_[o];
      d1_[h] = s * (1 - h_[h] * h_[h]);
    }
    for (int o = 0; o < out_; ++o) {
      for (int h = 0; h < hid_; ++h) P[w2_ + o * hid_ + h] -= step * d2_[o] * h_[h];
      P[b2_ + o] -= step * d2_[o];
    }
    for (int h = 0; h < hid_; ++h) {
      for (int i = 0; i < in_; ++i) P[w1_ + h * in_ + i] -= step * d1_[h] * x[i];
      P[b1_ + h] -= step * d1_[h];
    }
  }

 private:
  Eigen::Index in_, hid_, out_;  // Eigen::Index: products like h * in_ are offsets into P
  Activation act_;
  Eigen::Index w1_, b1_, w2_, b2_;
  std::vector<double> h_, d1_, d2_;
};

}  // namespace

std::string to_string(StopReason r) {
  switch (r) {
    case StopReason::MaxIterations: return "max_iterations";
    case StopReason::GradientNorm: return "gradient_norm";
    case StopReason::CostChange: return "cost_change";
    case StopReason::DampingLimit: return "damping_limit";
    case StopReason::EarlyStopping: return "early_stopping";
  }
  return "unknown";
}

void check_samples(const Network& net, const Samples& s, const std::string& what) {
  if (s.size() == 0) throw std::invalid_argument(what + ": no samples");
  if (s.inputs.rows() != net.in())
    throw std::invalid_argument(what + ": inputs have " + std::to_string(s.inputs.rows()) + " rows, network takes " +
                                std::to_string(net.in()));
  if (s.targets.rows() != net.out() || s.targets.cols() != s.size())
    throw std::invalid_argument(what + ": targets must be " + std::to_string(net.out()) + " x " +
                                std::to_string(s.size()));
  if (!s.inputs.allFinite() || !s.targets.allFinite())
    throw std::invalid_argument(what + ": inputs or targets contain NaN or Inf");
  if (s.weights.size() != 0) {
    if (s.weights.size() != s.size()) throw std::invalid_argument(what + ": need one weight per sample");
    if (!s.weights.allFinite() || (s.weights.array() < 0).any())
      throw std::invalid_argument(what + ": weights must be finite and non-negative");
    if (!(s.weights.sum() > 0)) throw std::invalid_argument(what + ": weights are all zero");
  }
}

double rms_error(const Network& net, const Samples& s) {
  const Eigen::MatrixXd E = net.forward_batch(s.inputs) - s.targets;
  const Eigen::VectorXd se = E.colwise().squaredNorm().transpose();
  const double sum = s.weights.size() == 0 ? se.sum() : se.dot(s.weights);
  return std::sqrt(sum / (static_cast<double>(net.out()) * total_weight(s)));
}

FitReport fit_gradient_descent(Network& net, const Samples& train, const GradientDescentOptions& opt,
                               const Samples* holdout) {
  check_samples(net, train, "gradient descent training set");
  if (holdout) check_samples(net, *holdout, "gradient descent held-out set");
  if (!(opt.learning_rate > 0) || opt.epochs < 0)
    throw std::invalid_argument("gradient descent: learning rate must be positive and epochs non-negative");

  FitReport r;
  r.initial_train_rms = rms_error(net, train);
  Stopper stopper(net, holdout, opt.early_stopping);
  std::mt19937_64 rng(opt.shuffle_seed);
  std::vector<Eigen::Index> order = identity_order(train.size());
  OnlineStep step(net);
  Eigen::VectorXd p = net.params();
  const double wsum = total_weight(train);

  for (int epoch = 1; epoch <= opt.epochs; ++epoch) {
    if (opt.online) {
      shuffle(order, rng);
      for (const Eigen::Index k : order) {
        const double w = train.weights.size() == 0 ? 1.0 : train.weights(k);
        if (w == 0) continue;
        step(p, train.inputs.col(k).data(), train.targets.col(k).data(), opt.learning_rate * w);
      }
      if (!p.allFinite()) throw std::runtime_error("gradient descent: weights became non-finite (diverged)");
      net.set_params(p);
    } else {
      Eigen::VectorXd grad;
      check_cost(net.cost_gradient(train.inputs, train.targets, grad, train.weights), "gradient descent");
      p -= (opt.learning_rate / wsum) * grad;
      if (!p.allFinite()) throw std::runtime_error("gradient descent: weights became non-finite (diverged)");
      net.set_params(p);
    }
    r.iterations = epoch;
    if (stopper.stops(net, epoch, r)) break;
  }
  stopper.finish(net, train, r);
  return r;
}

FitReport fit_adam(Network& net, const Samples& train, const AdamOptions& opt, const Samples* holdout) {
  check_samples(net, train, "Adam training set");
  if (holdout) check_samples(net, *holdout, "Adam held-out set");
  if (!(opt.learning_rate > 0) || opt.epochs < 0 || opt.batch_size < 0 || !(opt.beta1 >= 0 && opt.beta1 < 1) ||
      !(opt.beta2 >= 0 && opt.beta2 < 1) || !(opt.epsilon > 0))
    throw std::invalid_argument("Adam: invalid options");

  FitReport r;
  r.initial_train_rms = rms_error(net, train);
  Stopper stopper(net, holdout, opt.early_stopping);
  std::mt19937_64 rng(opt.shuffle_seed);
  std::vector<Eigen::Index> order = identity_order(train.size());
  const Eigen::Index N = train.size();
  const Eigen::Index B = (opt.batch_size == 0 || opt.batch_size >= N) ? N : opt.batch_size;
  const bool full = B == N;
  const bool weighted = train.weights.size() != 0;

  Eigen::VectorXd p = net.params();
  Eigen::VectorXd m1 = Eigen::VectorXd::Zero(p.size()), m2 = Eigen::VectorXd::Zero(p.size()), grad;
  double b1t = 1, b2t = 1;
  Samples batch;

  for (int epoch = 1; epoch <= opt.epochs; ++epoch) {
    if (!full) shuffle(order, rng);
    bool converged = false;
    for (Eigen::Index start = 0; start < N; start += B) {
      const Eigen::Index len = std::min(B, N - start);
      double wsum;
      if (full) {
        check_cost(net.cost_gradient(train.inputs, train.targets, grad, train.weights), "Adam");
        wsum = total_weight(train);
      } else {
        batch.inputs.resize(train.inputs.rows(), len);
        batch.targets.resize(train.targets.rows(), len);
        batch.weights.resize(weighted ? len : 0);
        for (Eigen::Index c = 0; c < len; ++c) {
          const Eigen::Index k = order[static_cast<std::size_t>(start + c)];
          batch.inputs.col(c) = train.inputs.col(k);
          batch.targets.col(c) = train.targets.col(k);
          if (weighted) batch.weights(c) = train.weights(k);
        }
        wsum = weighted ? batch.weights.sum() : static_cast<double>(len);
        if (!(wsum > 0)) continue;
        check_cost(net.cost_gradient(batch.inputs, batch.targets, grad, batch.weights), "Adam");
      }
      grad /= wsum;
      if (full && opt.gradient_tolerance > 0 && grad.norm() < opt.gradient_tolerance) {
        converged = true;
        break;
      }
      b1t *= opt.beta1;
      b2t *= opt.beta2;
      m1 = opt.beta1 * m1 + (1 - opt.beta1) * grad;
      m2 = opt.beta2 * m2 + (1 - opt.beta2) * grad.cwiseAbs2();
      const Eigen::ArrayXd mhat = m1.array() / (1 - b1t);
      const Eigen::ArrayXd vhat = m2.array() / (1 - b2t);
      p.array() -= opt.learning_rate * mhat / (vhat.sqrt() + opt.epsilon);
      if (!p.allFinite()) throw std::runtime_error("Adam: weights became non-finite (diverged)");
      net.set_params(p);
    }
    if (converged) {
      r.stop = StopReason::GradientNorm;
      break;
    }
    r.iterations = epoch;
    if (stopper.stops(net, epoch, r)) break;
  }
  stopper.finish(net, train, r);
  return r;
}

FitReport fit_levenberg_marquardt(Network& net, const Samples& train, const LevenbergMarquardtOptions& opt,
                                  const Samples* holdout) {
  check_samples(net, train, "Levenberg-Marquardt training set");
  if (holdout) check_samples(net, *holdout, "Levenberg-Marquardt held-out set");
  if (opt.max_iterations < 0 || !(opt.mu_initial > 0) || !(opt.mu_increase > 1) || !(opt.mu_decrease > 1) ||
      !(opt.mu_max > opt.mu_initial))
    throw std::invalid_argument("Levenberg-Marquardt: invalid options");

  FitReport r;
  r.initial_train_rms = rms_error(net, train);
  Stopper stopper(net, holdout, opt.early_stopping);
  const Eigen::Index P = net.parameter_count();
  const int out = net.out();
  const bool weighted = train.weights.size() != 0;
  // Row k * out + o of the stacked system carries sqrt(w_k).
  Eigen::VectorXd row_scale;
  if (weighted) {
    row_scale.resize(out * train.size());
    for (Eigen::Index k = 0; k < train.size(); ++k)
      row_scale.segment(k * out, out).setConstant(std::sqrt(train.weights(k)));
  }

  auto residual = [&](const Eigen::MatrixXd& Y) {
    Eigen::VectorXd e = Eigen::Map<const Eigen::VectorXd>(Y.data(), Y.size()) -
                        Eigen::Map<const Eigen::VectorXd>(train.targets.data(), train.targets.size());
    if (weighted) e.array() *= row_scale.array();
    return e;
  };
  auto cost_at = [&](const Network& m) { return 0.5 * residual(m.forward_batch(train.inputs)).squaredNorm(); };

  Eigen::MatrixXd A(P, P);
  Eigen::VectorXd g(P);
  double cost = 0;
  auto linearise = [&]() {
    Eigen::MatrixXd Y;
    Eigen::MatrixXd J = net.weight_jacobian_batch(train.inputs, &Y);
    const Eigen::VectorXd e = residual(Y);
    if (weighted) J = row_scale.asDiagonal() * J;
    A.setZero();
    // Only the lower triangle is formed: LDLT reads nothing else.
    A.selfadjointView<Eigen::Lower>().rankUpdate(J.transpose());
    g.noalias() = J.transpose() * e;
    cost = 0.5 * e.squaredNorm();
  };

  linearise();
  check_cost(cost, "Levenberg-Marquardt");
  double mu = opt.mu_initial;
  int accepted = 0;
  Network trial = net;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(P);

  while (true) {
    if (g.norm() < opt.gradient_tolerance) {
      r.stop = StopReason::GradientNorm;
      break;
    }
    if (r.iterations >= opt.max_iterations) {
      r.stop = StopReason::MaxIterations;
      break;
    }
    ++r.iterations;
    if (opt.on_step) opt.on_step(r.iterations, opt.max_iterations);
    Eigen::MatrixXd damped = A;
    damped.diagonal().array() += mu;
    ldlt.compute(damped);
    double trial_cost = std::numeric_limits<double>::infinity();
    if (ldlt.info() == Eigen::Success) {
      const Eigen::VectorXd step = ldlt.solve(-g);
      const Eigen::VectorXd p_trial = net.params() + step;
      if (step.allFinite() && p_trial.allFinite()) {
        trial.set_params(p_trial);
        trial_cost = cost_at(trial);
      }
    }
    if (std::isfinite(trial_cost) && trial_cost < cost) {
      const double relative = (cost - trial_cost) / std::max(cost, std::numeric_limits<double>::min());
      net.set_params(trial.params());
      mu = std::max(mu / opt.mu_decrease, 1e-20);
      linearise();
      ++accepted;
      if (stopper.stops(net, accepted, r)) break;
      if (relative < opt.cost_tolerance) {
        r.stop = StopReason::CostChange;
        break;
      }
    } else {
      mu *= opt.mu_increase;
      if (mu > opt.mu_max) {
        r.stop = StopReason::DampingLimit;
        break;
      }
    }
  }
  stopper.finish(net, train, r);
  return r;
}

}  // namespace adp::trainer
