// Least-squares fits of an Network to (inputs, targets): minimise
//
//   C(p) = 0.5 * sum_k w_k ||net_p(x_k) - t_k||^2
//
// by plain gradient-descent backpropagation (the paper's learning rule),
// Adam, or Levenberg-Marquardt (the default for these small networks).
// Every fit is deterministic: sample orders come from explicit seeds.
//
// RMS figures in a report are sqrt(sum_k w_k ||e_k||^2 / (out * sum_k w_k)),
// the root mean square of one output element.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <string>

#include "adp/trainer/network.hpp"

namespace adp::trainer {

// Columns are samples: inputs is net.in() x N, targets net.out() x N;
// weights is empty (all ones) or has N non-negative entries.
struct Samples {
  Eigen::MatrixXd inputs;
  Eigen::MatrixXd targets;
  Eigen::VectorXd weights;

  Eigen::Index size() const noexcept { return inputs.cols(); }
};

// Throws std::invalid_argument on mismatched shapes, non-finite entries,
// negative or all-zero weights, or no samples.
void check_samples(const Network& net, const Samples& s, const std::string& what);

// RMS of one output element over the samples (see above).
double rms_error(const Network& net, const Samples& s);

enum class StopReason {
  MaxIterations,  // the epoch / iteration budget ran out
  GradientNorm,   // ||grad C|| fell below the tolerance
  CostChange,     // relative cost change fell below the tolerance
  DampingLimit,   // LM: no step decreased the cost even at mu_max
  EarlyStopping,  // held-out RMS stopped improving for `patience` checks
};
std::string to_string(StopReason r);

struct FitReport {
  int iterations = 0;            // epochs (GD, Adam) or accepted+rejected LM iterations
  double initial_train_rms = 0;  // before the first update
  double train_rms = 0;          // of the returned weights
  double holdout_rms = -1;       // of the returned weights; -1 without a held-out set
  StopReason stop = StopReason::MaxIterations;
};

// Early stopping on a held-out set, shared by every optimiser: the held-out
// RMS is measured every `check_every` epochs/iterations; when it has not
// improved by a relative `min_improvement` for `patience` checks, the fit
// stops and the weights with the best held-out RMS are returned. patience
// <= 0 turns early stopping off (the held-out RMS is still reported).
struct EarlyStopping {
  int patience = 10;
  int check_every = 1;
  double min_improvement = 1e-4;
};

// Gradient descent as in the paper: each epoch visits the samples once in an
// order shuffled from shuffle_seed and steps p -= learning_rate * w_k *
// grad 0.5||e_k||^2 after each one (online). With online = false, one
// full-batch step per epoch on the mean gradient (grad C / sum w).
struct GradientDescentOptions {
  double learning_rate = 0.05;
  int epochs = 100;
  bool online = true;
  std::uint64_t shuffle_seed = 1;
  EarlyStopping early_stopping;
};

// Adam on mini-batches of batch_size samples (0 = full batch) of the mean
// cost, the batches drawn from a per-epoch shuffle seeded by shuffle_seed.
struct AdamOptions {
  double learning_rate = 1e-2;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
  int epochs = 500;
  int batch_size = 0;
  std::uint64_t shuffle_seed = 1;
  double gradient_tolerance = 0;  // stop when ||grad C|| / sum w falls below it (full batch only)
  EarlyStopping early_stopping;
};

// Levenberg-Marquardt: solve (J'J + mu I) dp = -J'e by LDLT; a step that
// lowers the cost is taken and mu /= mu_decrease, otherwise mu *= mu_increase
// and the step is retried, until mu > mu_max. Stops on ||J'e|| <
// gradient_tolerance, on a relative cost decrease below cost_tolerance for
// an accepted step, on mu > mu_max, or after max_iterations solves.
struct LevenbergMarquardtOptions {
  int max_iterations = 200;
  // Called after each step with its number and max_iterations (progress
  // reports; it does not change the fit).
  std::function<void(int step, int max_steps)> on_step;
  double mu_initial = 1e-3;
  double mu_increase = 10;
  double mu_decrease = 10;
  double mu_max = 1e10;
  double gradient_tolerance = 1e-10;
  double cost_tolerance = 1e-12;
  EarlyStopping early_stopping;
};

// Each updates net's parameters in place and returns the report. holdout
// may be null (no early stopping). Throws std::invalid_argument on bad
// samples or options, std::runtime_error if the cost becomes non-finite.
FitReport fit_gradient_descent(Network& net, const Samples& train, const GradientDescentOptions& opt,
                               const Samples* holdout = nullptr);
FitReport fit_adam(Network& net, const Samples& train, const AdamOptions& opt, const Samples* holdout = nullptr);
FitReport fit_levenberg_marquardt(Network& net, const Samples& train, const LevenbergMarquardtOptions& opt,
                                  const Samples* holdout = nullptr);

}  // namespace adp::trainer
