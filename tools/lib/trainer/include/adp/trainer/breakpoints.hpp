// The band edges of a dead-zone from noisy (v, u) samples: the command v is
// known exactly (it is what was sent), the output u is read by a sensor with
// noise, so inside the band u scatters about 0 and no sample is exactly 0.
//
// Each edge is the change point of a hinge regression over the whole side
// and half the band. Near the right edge
//
//   u = 0                  for mid <= v < b_r
//   u = (v - b_r) g(v)     for v >= b_r          (+ noise)
//
// with the gain g a degree-4 polynomial (a Legendre series over the
// window), which is how every dead-zone smooth on its side can be written.
// The breakpoint minimises the residual sum of squares profiled over g,
// RSS(b), among the candidates whose fitted side rises (Phi' > 0 across
// it) with an edge slope of at least min_edge_slope of the side's secant.
// The confidence interval is the profile-likelihood one,
//
//   { b : RSS(b) - RSS(b_hat) <= z^2 sigma^2 },  z the two-sided normal quantile,
//
// with sigma the output noise: given, or estimated from the samples
// themselves (output_noise_sigma). The left edge is the mirror image.
//
// Why these choices (measured over 200 seeds of 4000 uniform commands, the
// paper's two dead-zones, output noise 0.01 and 0.05): a local quadratic
// over a quarter of the side is biased by the side's curvature (coverage
// 88%); choosing the gain's degree from the data (BIC, AIC, a focused
// criterion, Lepski's rule) narrows the interval for a linear dead-zone
// but under-covers (60-90%) where the selection drops a term the noise
// hides; degree 4 covers in 94.5-96.5% of the seeds in every case.
//
// Before any fit the samples must be monotone beyond their noise: bin means
// of consecutive commands that fall by more than five standard errors mean
// the log is not a dead-zone's (a sign error, an actuator past its monotone
// range, v and u swapped) and are refused with the place where they fall.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace adp::trainer {

// Samples sorted by command (stable: ties keep their order in the log).
struct SortedSamples {
  std::vector<double> v, u;
  SortedSamples(const Eigen::VectorXd& v, const Eigen::VectorXd& u);
  Eigen::Index size() const noexcept { return static_cast<Eigen::Index>(v.size()); }
};

// The output noise sigma from the samples alone: the pseudo-residuals of
// Gasser, Sroka and Jennen-Steinmetz (1986), e_k = a u_{k-1} + b u_{k+1} -
// u_k with the weights of linear interpolation between the neighbouring
// commands, scaled to unit variance, which cancel Phi up to its curvature
// between neighbours; sigma is 1.4826 times their median absolute value, so
// a few outliers or kinks do not inflate it. 0 for fewer than 3 samples.
double output_noise_sigma(const SortedSamples& s);

// The z of the normal distribution with P(|Z| <= z) = confidence, by
// bisection on erfc (for a two-sided interval; chi2_1 quantile = z^2).
double two_sided_normal_quantile(double confidence);

struct BreakpointFit {
  double value = 0;             // b_hat
  double lower = 0, upper = 0;  // the confidence interval
  bool lower_bounded = true;    // false: RSS stayed below the limit to the end of the search
  bool upper_bounded = true;
  double slope = 0;  // a: d Phi / d v just outside the band
  double window_lo = 0, window_hi = 0;
  Eigen::Index window_samples = 0;
  Eigen::Index side_samples = 0;  // samples of the window beyond b_hat
};

struct BandEdgeOptions {
  double confidence = 0.95;
  // The side's gain polynomial (Legendre series over the window), 0..6.
  int gain_degree = 4;
  // The slope at the edge is at least this share of the side's mean
  // secant slope: without it, at high noise, a gain that bends to 0 at the
  // edge (a tangential onset) can mimic part of the band.
  double min_edge_slope = 0.3;
  int min_side_samples = 50;
  // Bins of the monotonicity check: this many consecutive samples
  // (at least), and the number of standard errors a fall must exceed.
  int monotone_bin = 20;
  double monotone_sigmas = 5;
};

struct BandEdges {
  BreakpointFit left, right;
  double sigma = 0;  // the output noise used
  // Mean of u over the middle 80% of the band and its standard error: a
  // sensor offset shows here (and shifts each breakpoint by -offset/slope).
  double band_mean = 0, band_mean_se = 0;
  Eigen::Index band_samples = 0;
  Eigen::Index positive_samples = 0, negative_samples = 0;  // v beyond b_r, below b_l
};

// Refuses (std::runtime_error "dead-zone data is not monotone: ...") output
// that falls as the command rises, beyond `sigmas` standard errors of bins
// of `bin` samples, naming the two bins' command ranges and means.
void check_monotone_beyond_noise(const SortedSamples& s, double sigma, int bin, double sigmas, const std::string& who);

// Both edges from the sorted samples with output noise sigma (> 0).
// Throws std::invalid_argument "... only K samples with u > 0 ..." (or
// "u < 0") when a side has fewer than min_side_samples samples, and
// std::runtime_error "dead-zone data is not monotone: ..." when the data
// has no rising side where the band ends.
BandEdges fit_band_edges(const SortedSamples& s, double sigma, const BandEdgeOptions& opt, const std::string& who);

}  // namespace adp::trainer
