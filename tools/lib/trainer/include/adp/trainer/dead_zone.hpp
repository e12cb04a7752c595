// The identified dead-zone of one input channel, its inverse table and the
// nonquadratic utility W(u) = 2 R_jj int_0^u Phi^-1(s) ds of the paper.
//
// Structure of the identified dead-zone. Any dead-zone that is continuous
// and differentiable on each side of its band can be written as
//
//   Phi(v) = g_r(v) (v - b_r)   for v >= b_r
//          = 0                  for b_l < v < b_r
//          = g_l(v) (v - b_l)   for v <= b_l
//
// with smooth side gains g_r, g_l (Hadamard's lemma). Identification
// estimates b_l and b_r from the samples that bracket each band edge, then
// fits one 1-12-1 network (tanh hidden, identity output) to the gain g(v) =
// u / (v - b) of the samples outside the band, each weighted by (v - b)^2
// so the fit minimises the squared error in u itself. The network never
// has to reproduce the corners at the breakpoints: Phi_hat is exactly zero
// in the band and exactly continuous at b_l and b_r. g_r(b_r) and g_l(b_l)
// need not agree, so one hidden unit starts as a step inside the band,
// saturated on every sample, whose output weight carries the jump between
// the sides; the other units fit the smooth remainder (see
// identify_dead_zone). Inside the band (no data) the network is unused.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <vector>

#include "adp/trainer/breakpoints.hpp"
#include "adp/trainer/network.hpp"
#include "adp/trainer/optimise.hpp"

namespace adp::trainer {

// W(u) = 2 r int_0^u inverse(s) ds by the Riemann sum of the paper's eq (16)
// with n_star equal sub-intervals of [0, u] (of [u, 0] for u < 0, the sum
// then signed by du = u / n_star), inverse evaluated at each sub-interval's
// midpoint, so it is never called at s = 0. For inverse twice
// differentiable on the interval the error is at most
// 2 |r| |u| (u / n_star)^2 / 24 * max |inverse''|.
// Throws std::invalid_argument if n_star < 1 or u or r is not finite.
double riemann_utility(const std::function<double(double)>& inverse, double u, double r, int n_star = 1000);

class DeadZoneModel {
 public:
  // gain: a 1-h-1 network; its input is (v - v_offset) * v_scale and
  // g(v) = g_offset + g_scale * gain(...). Throws std::invalid_argument
  // unless command_min < b_l <= b_r < command_max and the scales are finite
  // and non-zero.
  DeadZoneModel(Network gain, double v_offset, double v_scale, double g_offset, double g_scale, double b_l, double b_r,
                double command_min, double command_max);

  double b_l() const noexcept { return b_l_; }
  double b_r() const noexcept { return b_r_; }
  double command_min() const noexcept { return v_min_; }
  double command_max() const noexcept { return v_max_; }
  // u_min = Phi_hat(command_min) < 0, u_max = Phi_hat(command_max) > 0.
  double output_min() const noexcept { return u_min_; }
  double output_max() const noexcept { return u_max_; }

  const Network& gain_network() const noexcept { return gain_; }
  double v_offset() const noexcept { return v_offset_; }
  double v_scale() const noexcept { return v_scale_; }
  double g_offset() const noexcept { return g_offset_; }
  double g_scale() const noexcept { return g_scale_; }

  double gain(double v) const;        // g_hat(v)
  double output(double v) const;      // Phi_hat(v)
  double derivative(double v) const;  // d Phi_hat / d v (0 inside the band)

  // Phi_hat^{-1}(u): u is clamped to [output_min, output_max]; u = 0 gives
  // the command 0 (inside the band, as the firmware table does); otherwise
  // the root on the matching side, found by bisection safeguarding Newton
  // steps, to a bracket of 1e-13 (relative). Throws on a NaN.
  double inverse(double u) const;
  // The same root, Newton started at `guess` when it lies strictly inside
  // the side's bracket (a guess near the root saves most of the steps); any
  // other guess, NaN included, is ignored.
  double inverse(double u, double guess) const;

  // Throws std::runtime_error "dead-zone data is not monotone ..." unless
  // d Phi_hat / d v > 0 at `grid` evenly spaced points of each side
  // ([b_r, command_max] and [command_min, b_l], both ends included exactly),
  // each side's slope taken from its own formula, so the one-sided slope at
  // the breakpoint is checked and never the band's 0.
  void check_monotone(int grid, int channel) const;

 private:
  double net(double z, double* slope) const;
  // d/dv of g_hat(v) (v - b), whichever side v lies on.
  double side_derivative(double v, double b) const;

  Network gain_;
  std::vector<double> w1_, b1_, w2_;
  double b2_;
  double v_offset_, v_scale_, g_offset_, g_scale_;
  double b_l_, b_r_, v_min_, v_max_;
  double u_min_ = 0, u_max_ = 0;
};

// The host form of one channel's firmware InverseTable<L>: node i of the
// positive side is u = i * u_max / (L-1) (node 0: the command b_r), of the
// negative side u = -i * (-u_min) / (L-1) (node 0: b_l); w_* hold W at the
// same nodes, from riemann_utility.
struct InverseTableData {
  double u_min = 0, u_max = 0, r_diag = 0;
  Eigen::VectorXd v_pos, v_neg, w_pos, w_neg;

  int points() const noexcept { return static_cast<int>(v_pos.size()); }
  // The output u at node i of the positive side (positive) or the negative side.
  double node_output(int i, bool positive) const noexcept {
    return positive ? i * (u_max / (points() - 1)) : -i * (-u_min / (points() - 1));
  }
  // The firmware's lookup in double: clamp, pick the side's cell, linear
  // interpolation of v; W by the exact in-cell integral of that line.
  double command(double u) const;
  double utility(double u) const;

 private:
  // Where u falls: its side, cell i and fraction t in the cell, the side's
  // node spacing; zero when u (clamped) is 0.
  struct Cell {
    bool zero, pos;
    int i;
    double t, step;
  };
  Cell cell(double u) const;
};

// Throws std::invalid_argument if points < 2, n_star < 1 or r_diag <= 0.
InverseTableData build_inverse_table(const DeadZoneModel& dz, double r_diag, int points = 65, int n_star = 1000);

struct DeadZoneIdentifyOptions {
  int hidden = 12;
  // The output noise sigma: < 0 estimated from the samples (the default);
  // 0 states that u is exact (exactly 0 inside the band); > 0 a known sigma.
  // An estimate takes the exact path when the samples are exactly
  // consistent with a dead-zone (every u < 0 left of every u = 0 left of
  // every u > 0), the noisy path (fit_band_edges) otherwise.
  double output_noise = -1;
  int edge_samples = 24;      // exact path: samples nearest each band edge for the breakpoint fit
  int min_side_samples = 50;  // fewer samples beyond a band edge is an error
  int table_points = 65;
  int n_star = 1000;
  int monotone_grid = 2001;
  // Jitter of the smooth hidden units' starting centres and slopes.
  std::uint64_t init_seed = 11;
  // Noisy path: confidence of the breakpoint intervals, windows, the
  // monotonicity check (min_side_samples above is used for both paths).
  BandEdgeOptions edges{};
  // Noisy path: the gain network's early stopping on held-out samples.
  int noisy_patience = 5;
  LevenbergMarquardtOptions lm{};
};

struct DeadZoneIdentification {
  DeadZoneModel model;
  InverseTableData table;
  FitReport fit;
  // Each breakpoint lies in [lo, hi]. Exact path: lo and hi are the nearest
  // samples of the two kinds on either side of the band edge, so the true
  // breakpoint is inside for certain. Noisy path: the profile-likelihood
  // interval at `confidence`.
  double b_l_bracket[2], b_r_bracket[2];
  Eigen::Index band_samples, positive_samples, negative_samples;
  double output_rms;                       // RMS of Phi_hat(v) - u over every sample
  bool exact = true;                       // which path identified the band
  double noise_sigma = 0;                  // the output noise used (0 on the exact path)
  double output_step = 0;                  // the step of a quantised output (0: not quantised)
  bool noise_estimated = true;             // estimated from the samples, or given
  double confidence = 0;                   // of the noisy path's intervals (0: exact brackets)
  double band_mean = 0, band_mean_se = 0;  // noisy path: mean output inside the band
  double b_l_slope = 0, b_r_slope = 0;     // noisy path: the hinge fits' slopes at the edges
};

// One channel from its command samples v and output samples u. The gain
// network starts with the band step unit (when there is a band and
// hidden >= 2), the other units' centres spread evenly over the commands,
// and its output layer at the weighted least-squares fit of that hidden
// layer; Levenberg-Marquardt (opt.lm) then refines every weight. Throws
// std::invalid_argument on bad data or limits, std::runtime_error if the data
// or the fitted network is not monotone.
DeadZoneIdentification identify_dead_zone(const Eigen::VectorXd& v, const Eigen::VectorXd& u, double command_min,
                                          double command_max, double r_diag, const DeadZoneIdentifyOptions& opt = {},
                                          int channel = 0);

}  // namespace adp::trainer
