// Identification from an input/output log: per input channel the dead-zone
// (breakpoints, gain network, inverse table with W nodes) and the plant's
// model network, from data alone.
//
// Log layout: column k is one transition, x_k (X, n x N) under command v_k
// (V, m x N) whose actuator output was u_k (U, m x N), giving x_{k+1}
// (Xnext, n x N).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "adp/trainer/dead_zone.hpp"
#include "adp/trainer/network.hpp"
#include "adp/trainer/optimise.hpp"

namespace adp::trainer {

// The model network with its normalisation, in the blob's convention
// (ModelInOffset/Scale, ModelOutOffset/Scale):
//   z = ([x; u] - in_offset) .* in_scale,  x_next = x + out_offset + out_scale .* net(z)
class ModelNet {
 public:
  // net: (n+m)-h-n. Throws std::invalid_argument on inconsistent sizes,
  // non-finite entries or zero scales.
  ModelNet(Network net, int m, Eigen::VectorXd in_offset, Eigen::VectorXd in_scale, Eigen::VectorXd out_offset,
           Eigen::VectorXd out_scale);

  int n() const noexcept { return n_; }
  int m() const noexcept { return m_; }
  const Network& network() const noexcept { return net_; }
  const Eigen::VectorXd& in_offset() const noexcept { return in_offset_; }
  const Eigen::VectorXd& in_scale() const noexcept { return in_scale_; }
  const Eigen::VectorXd& out_offset() const noexcept { return out_offset_; }
  const Eigen::VectorXd& out_scale() const noexcept { return out_scale_; }

  Eigen::VectorXd predict(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const;        // x_next
  Eigen::MatrixXd predict_batch(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U) const;  // n x N
  Eigen::MatrixXd jacobian_u(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const;     // d x_next / d u, n x m
  Eigen::MatrixXd jacobian_x(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const;     // d x_next / d x, n x n

 private:
  Eigen::MatrixXd jacobian(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const;  // n x (n+m)

  Network net_;
  int n_, m_;
  Eigen::VectorXd in_offset_, in_scale_, out_offset_, out_scale_;
};

struct ModelIdentifyOptions {
  int hidden = 12;
  double holdout_fraction = 0.2;  // share of the samples held out
  std::uint64_t split_seed = 7;
  std::uint64_t init_seed = 13;
  // Where the transitions come from: run[k] is the run of transition k (the
  // transitions of a run in time order; empty: each its own run), and
  // chained[k] says transition k + 1 starts from the very reading
  // transition k ended on (empty: none does). When every run is a single
  // transition the held-out samples are a shuffled subset; otherwise each
  // run is cut into contiguous blocks of at most holdout_block transitions
  // (0: max(20, N / 50)) and whole blocks are held out, never interleaved
  // rows of one trajectory.
  std::vector<Eigen::Index> run;
  std::vector<char> chained;
  Eigen::Index holdout_block = 0;
  // Transitions the first fit leaves far off (a glitch of the sensor inside
  // the envelope: one reading of 3 among increments of 0.07) are left out
  // and the model fitted again: a residual beyond outlier_sigmas robust
  // standard deviations (1.4826 times the median absolute deviation) of its
  // state, and beyond half the state's RMS increment, in any state. At most
  // outlier_share of the transitions; more than that is the model's own
  // error, and nothing is left out. outlier_sigmas 0: no second fit.
  double outlier_sigmas = 10.0;
  double outlier_share = 0.01;
  LevenbergMarquardtOptions lm{};
};

struct ModelIdentification {
  ModelNet net;
  FitReport fit;  // in normalised units
  Eigen::Index train_samples, holdout_samples;
  // Over the held-out samples, per state and over all states:
  Eigen::VectorXd holdout_rms;    // RMS of x_next_hat - x_next
  Eigen::VectorXd increment_rms;  // RMS of x_next - x
  double holdout_rms_total, increment_rms_total;
  // How the held-out set was drawn: "rows" (a shuffled subset of single-
  // transition runs) or "blocks" (whole contiguous blocks of runs).
  std::string holdout_split = "rows";
  Eigen::Index holdout_blocks = 0;
  // The noise floor from the log itself: with sensor noise e of sigma_i on
  // every reading, a model's residual r_k = x_{k+1} - F(x_k, u_k) is
  // e_{k+1} - J e_k (+ the model's own error), so consecutive residuals of
  // chained transitions have covariance -J_ii sigma_i^2: sigma_i^2 =
  // -sum r_k,i r_{k+1},i / sum J_ii (J = dF/dx at x_{k+1}, the model's),
  // clamped at 0. The floor is the held-out RMS a perfect model would have
  // under that noise, sqrt(sigma_i^2 + sum_j mean(J_ij^2) sigma_j^2). NaN
  // (not estimable) when the log has fewer than noise_min_pairs chained
  // transitions.
  Eigen::VectorXd sensor_noise, noise_floor;
  double noise_floor_total = std::numeric_limits<double>::quiet_NaN();
  Eigen::Index noise_pairs = 0;
  // The transitions left out (indices into the log's transitions, rising),
  // and their count; the figures above are those of the fit without them.
  std::vector<Eigen::Index> outliers;
};

constexpr Eigen::Index kNoiseMinPairs = 50;

// Throws std::invalid_argument on bad data (see identify) or options.
ModelIdentification identify_model(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U, const Eigen::MatrixXd& Xnext,
                                   const ModelIdentifyOptions& opt = {});

struct IdentifyOptions {
  // Command limits per channel (m entries each); empty: the data's range.
  // A limit may lie at most 2% of the data's range outside it.
  Eigen::VectorXd command_min, command_max;
  Eigen::VectorXd r_diag;  // R_jj per channel, for the W nodes; required, > 0
  int min_samples = 100;
  DeadZoneIdentifyOptions dead_zone{};
  ModelIdentifyOptions model{};
};

struct Identification {
  std::vector<DeadZoneIdentification> dead_zone;  // one per input channel
  ModelIdentification model;
  // The model learnt from the identified dead-zone's output for the logged
  // command, Phi_hat(v), instead of the logged u: so when any channel's
  // output is noisy (its noise would otherwise enter the model's input).
  bool model_input_identified = false;
};

// Checks the log (consistent dimensions, at least min_samples columns, no
// NaN or Inf: std::invalid_argument naming the matrix), then identifies every
// dead-zone channel from (V, U) and the model from (X, U, Xnext), or from
// (X, Phi_hat(V), Xnext) when an output is noisy (model_input_identified).
Identification identify(const Eigen::MatrixXd& X, const Eigen::MatrixXd& V, const Eigen::MatrixXd& U,
                        const Eigen::MatrixXd& Xnext, const IdentifyOptions& opt);

}  // namespace adp::trainer
