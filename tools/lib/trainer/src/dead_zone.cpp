#include "adp/trainer/dead_zone.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "adp/format.hpp"

namespace adp::trainer {

namespace {

// tanh(20) rounds to 1 in double: a unit with w (z - z_mid) = +-20 at the
// band edges is an exact step on every sample.
constexpr double kStepSaturation = 20;

// "dead-zone channel 0 (v1, u1)".
std::string channel_name(int channel) { return "dead-zone " + channel_columns(channel); }

// Root of the least-squares quadratic through the (v, u) points nearest a
// band edge, taken near the edge sample v_edge; falls back to the line's
// root when the quadratic has no real root close by. Returns NaN when even
// the line has no usable slope.
double extrapolate_to_zero(const std::vector<std::pair<double, double>>& pts, double v_edge) {
  const Eigen::Index K = static_cast<Eigen::Index>(pts.size());
  double span = 0;
  for (const auto& p : pts) span = std::max(span, std::abs(p.first - v_edge));
  if (!(span > 0)) return std::numeric_limits<double>::quiet_NaN();
  auto solve = [&](int degree) {
    Eigen::MatrixXd A(K, degree + 1);
    Eigen::VectorXd y(K);
    for (Eigen::Index k = 0; k < K; ++k) {
      const double d = (pts[static_cast<std::size_t>(k)].first - v_edge) / span;
      double pw = 1;
      for (int c = 0; c <= degree; ++c, pw *= d) A(k, c) = pw;
      y(k) = pts[static_cast<std::size_t>(k)].second;
    }
    return Eigen::VectorXd(A.colPivHouseholderQr().solve(y));
  };
  const Eigen::VectorXd line = solve(1);
  if (!(std::abs(line(1)) > 0)) return std::numeric_limits<double>::quiet_NaN();
  const double d_line = -line(0) / line(1);
  double d = d_line;
  if (K >= 6) {
    // Newton on the quadratic from the line's root.
    const Eigen::VectorXd q = solve(2);
    double t = d_line;
    bool ok = true;
    for (int it = 0; it < 50; ++it) {
      const double f = q(0) + t * (q(1) + t * q(2));
      const double df = q(1) + 2 * t * q(2);
      if (!(std::abs(df) > 0)) {
        ok = false;
        break;
      }
      const double dt = f / df;
      t -= dt;
      if (std::abs(dt) < 1e-15) break;
    }
    if (ok && std::isfinite(t) && std::abs(t - d_line) < 1.0) d = t;
  }
  return v_edge + d * span;
}

// The gain network's starting point, for training samples whose input z
// is the normalised command (band centre z_mid, half-width z_half; 0 for no
// band).
//
// The two side gains need not meet across the band: g_r(b_r) and g_l(b_l)
// are unrelated, and a network of smooth units alone, forced to bridge that
// jump over the band where there is no data, smears it into both sides,
// and the gain and the inverse table go wrong next to the breakpoints (by
// how much: docs/design-choices.md). So, with a band and
// at least two hidden units, hidden unit 0 is a step centred in the band,
// tanh(20) = 1 in double precision at both breakpoints and beyond: on every
// sample it is exactly +-1, its input weight and bias get no gradient and
// stay put, while its output weight (the half jump between the sides) is as
// free as any other. The other units carry the smooth remainder, continuous
// across the band: their centres are spread evenly over the samples' z
// range, each slope the inverse spacing, both jittered by up to 25% from
// `seed`. The output weights and bias then start at the weighted least-
// squares fit this hidden layer allows, so the optimiser refines a good fit
// instead of searching from random output weights.
Network initial_gain_network(const Samples& train, int hidden, double z_mid, double z_half, std::uint64_t seed) {
  Network net(1, hidden, 1, Activation::Identity);
  Eigen::VectorXd p = Eigen::VectorXd::Zero(net.parameter_count());
  const int first = (hidden >= 2 && z_half > 0) ? 1 : 0;
  if (first == 1) {
    const double steep = kStepSaturation / z_half;
    p(net.w1_offset()) = steep;
    p(net.b1_offset()) = -steep * z_mid;
  }
  std::mt19937_64 rng(seed);
  const auto jitter = [&rng] {  // uniform in [-0.25, 0.25), the same on every platform
    return 0.5 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 0.25;
  };
  const double z_min = train.inputs.minCoeff(), z_max = train.inputs.maxCoeff();
  const int smooth = hidden - first;
  const double spacing = smooth > 1 ? (z_max - z_min) / (smooth - 1) : std::max(z_max - z_min, 1e-12);
  for (int h = first; h < hidden; ++h) {
    const double centre = (smooth > 1 ? z_min + (h - first) * spacing : 0.5 * (z_min + z_max)) + spacing * jitter();
    const double slope = (1.0 + jitter()) / spacing;
    p(net.w1_offset() + h) = slope;
    p(net.b1_offset() + h) = -slope * centre;
  }
  const Eigen::Index N = train.size();
  Eigen::MatrixXd A(N, hidden + 1);
  Eigen::VectorXd y(N);
  for (Eigen::Index k = 0; k < N; ++k) {
    const double sw = std::sqrt(train.weights(k));
    for (int h = 0; h < hidden; ++h)
      A(k, h) = sw * std::tanh(p(net.w1_offset() + h) * train.inputs(0, k) + p(net.b1_offset() + h));
    A(k, hidden) = sw;
    y(k) = sw * train.targets(0, k);
  }
  const Eigen::VectorXd out = A.colPivHouseholderQr().solve(y);
  p.segment(net.w2_offset(), hidden) = out.head(hidden);
  p(net.b2_offset()) = out(hidden);
  net.set_params(p);
  return net;
}

}  // namespace

double riemann_utility(const std::function<double(double)>& inverse, double u, double r, int n_star) {
  if (n_star < 1) throw std::invalid_argument("riemann_utility: n_star must be at least 1");
  if (!std::isfinite(u) || !std::isfinite(r)) throw std::invalid_argument("riemann_utility: u and r must be finite");
  if (u == 0) return 0;
  const double du = u / n_star;
  double sum = 0;
  for (int l = 0; l < n_star; ++l) sum += inverse((l + 0.5) * du);
  return 2.0 * r * sum * du;
}

DeadZoneModel::DeadZoneModel(Network gain, double v_offset, double v_scale, double g_offset, double g_scale, double b_l,
                             double b_r, double command_min, double command_max)
    : gain_(std::move(gain)),
      v_offset_(v_offset),
      v_scale_(v_scale),
      g_offset_(g_offset),
      g_scale_(g_scale),
      b_l_(b_l),
      b_r_(b_r),
      v_min_(command_min),
      v_max_(command_max) {
  if (gain_.in() != 1 || gain_.out() != 1 || gain_.output_activation() != Activation::Identity)
    throw std::invalid_argument("dead-zone gain network must be 1-h-1 with an identity output");
  for (double x : {v_offset, v_scale, g_offset, g_scale, b_l, b_r, command_min, command_max})
    if (!std::isfinite(x)) throw std::invalid_argument("dead-zone model: non-finite parameter");
  if (v_scale == 0 || g_scale == 0) throw std::invalid_argument("dead-zone model: zero normalisation scale");
  if (!(command_min < b_l && b_l <= b_r && b_r < command_max))
    throw std::invalid_argument("dead-zone model: need command_min < b_l <= b_r < command_max, got " +
                                number_text(command_min) + ", " + number_text(b_l) + ", " + number_text(b_r) + ", " +
                                number_text(command_max));
  const Eigen::VectorXd& p = gain_.params();
  const int H = gain_.hidden();
  w1_.assign(p.data() + gain_.w1_offset(), p.data() + gain_.w1_offset() + H);
  b1_.assign(p.data() + gain_.b1_offset(), p.data() + gain_.b1_offset() + H);
  w2_.assign(p.data() + gain_.w2_offset(), p.data() + gain_.w2_offset() + H);
  b2_ = p(gain_.b2_offset());
  u_min_ = output(v_min_);
  u_max_ = output(v_max_);
}

double DeadZoneModel::net(double z, double* slope) const {
  double s = b2_, ds = 0;
  for (std::size_t h = 0; h < w1_.size(); ++h) {
    const double t = std::tanh(w1_[h] * z + b1_[h]);
    s += w2_[h] * t;
    ds += w2_[h] * (1 - t * t) * w1_[h];
  }
  if (slope) *slope = ds;
  return s;
}

double DeadZoneModel::gain(double v) const { return g_offset_ + g_scale_ * net((v - v_offset_) * v_scale_, nullptr); }

double DeadZoneModel::output(double v) const {
  if (v >= b_r_) return gain(v) * (v - b_r_);
  if (v <= b_l_) return gain(v) * (v - b_l_);
  return 0;
}

double DeadZoneModel::side_derivative(double v, double b) const {
  double slope;
  const double g = g_offset_ + g_scale_ * net((v - v_offset_) * v_scale_, &slope);
  return g + g_scale_ * v_scale_ * slope * (v - b);
}

double DeadZoneModel::derivative(double v) const {
  if (v >= b_r_) return side_derivative(v, b_r_);
  if (v <= b_l_) return side_derivative(v, b_l_);
  return 0;
}

double DeadZoneModel::inverse(double u) const { return inverse(u, std::numeric_limits<double>::quiet_NaN()); }

double DeadZoneModel::inverse(double u, double guess) const {
  if (std::isnan(u)) throw std::invalid_argument("dead-zone inverse of NaN");
  u = std::clamp(u, u_min_, u_max_);
  if (u == 0) return 0;
  // Bracket [lo, hi] with Phi(lo) <= u <= Phi(hi) on the matching side:
  // Phi(b_r) = Phi(b_l) = 0 exactly, Phi(command_max) = u_max, Phi(command_min) = u_min.
  const bool pos = u > 0;
  double lo = pos ? b_r_ : v_min_, hi = pos ? v_max_ : b_l_;
  const double f_lo = (pos ? 0.0 : u_min_) - u, f_hi = (pos ? u_max_ : 0.0) - u;
  if (f_lo >= 0) return lo;
  if (f_hi <= 0) return hi;
  const double b = pos ? b_r_ : b_l_;
  double v = guess > lo && guess < hi ? guess : lo + (hi - lo) * (-f_lo) / (f_hi - f_lo);
  for (int it = 0; it < 200; ++it) {
    double slope;
    const double g = g_offset_ + g_scale_ * net((v - v_offset_) * v_scale_, &slope);
    const double f = g * (v - b) - u;
    if (f == 0) return v;
    if (f < 0) lo = v;
    else hi = v;
    const double d = g + g_scale_ * v_scale_ * slope * (v - b);
    double next = d > 0 ? v - f / d : lo - 1;
    // Bisect when Newton leaves the bracket.
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const double tol = 1e-13 * (1.0 + std::abs(v));
    if (std::abs(next - v) <= tol || hi - lo <= tol) return next;
    v = next;
  }
  return v;
}

void DeadZoneModel::check_monotone(int grid, int channel) const {
  if (grid < 2) throw std::invalid_argument("dead-zone monotonicity grid needs at least 2 points");
  // Each side's own formula on points measured from its breakpoint: the
  // band edge itself is a grid point exactly, and rounding can never move a
  // point into the band (where derivative() is 0) or past the command limit.
  auto side = [&](double edge, double limit, const char* name) {
    const double lo = std::min(edge, limit), hi = std::max(edge, limit);
    for (int i = 0; i < grid; ++i) {
      const double v = i == grid - 1 ? limit : std::clamp(edge + (limit - edge) * i / (grid - 1), lo, hi);
      const double d = side_derivative(v, edge);
      if (!(d > 0))
        throw std::runtime_error("dead-zone data is not monotone: the identified " + channel_name(channel) +
                                 " has slope " + number_text(d) + " at v = " + number_text(v) + " on its " + name +
                                 " side; keep the command limits inside the monotone range");
    }
  };
  side(b_r_, v_max_, "positive");
  side(b_l_, v_min_, "negative");
}

InverseTableData::Cell InverseTableData::cell(double u) const {
  const int L = points();
  if (L < 2) throw std::logic_error("inverse table is empty");
  u = std::isnan(u) ? u_min : std::clamp(u, u_min, u_max);
  const bool pos = u > 0;
  const double step = pos ? u_max / (L - 1) : -u_min / (L - 1);
  const double a = std::min((pos ? u : -u) / step, static_cast<double>(L - 1));
  const int i = std::min(static_cast<int>(a), L - 2);
  return Cell{u == 0, pos, i, a - i, step};
}

double InverseTableData::command(double u) const {
  const Cell c = cell(u);
  if (c.zero) return 0;
  const Eigen::VectorXd& vt = c.pos ? v_pos : v_neg;
  return vt(c.i) + c.t * (vt(c.i + 1) - vt(c.i));
}

double InverseTableData::utility(double u) const {
  const Cell c = cell(u);
  if (c.zero) return 0;
  const Eigen::VectorXd& vt = c.pos ? v_pos : v_neg;
  const Eigen::VectorXd& wt = c.pos ? w_pos : w_neg;
  const double v0 = vt(c.i), dv = vt(c.i + 1) - vt(c.i);
  const double sign = c.pos ? 1.0 : -1.0;
  return wt(c.i) + sign * 2.0 * r_diag * c.step * (c.t * v0 + 0.5 * c.t * c.t * dv);
}

InverseTableData build_inverse_table(const DeadZoneModel& dz, double r_diag, int points, int n_star) {
  if (points < 2) throw std::invalid_argument("inverse table needs at least 2 nodes per side");
  if (n_star < 1) throw std::invalid_argument("inverse table: n_star must be at least 1");
  if (!(r_diag > 0) || !std::isfinite(r_diag)) throw std::invalid_argument("inverse table: R_jj must be positive");
  const double u_max = dz.output_max(), u_min = dz.output_min();
  if (!(u_max > 0) || !(u_min < 0))
    throw std::runtime_error("dead-zone data is not monotone: identified output range [" + number_text(u_min) + ", " +
                             number_text(u_max) + "] does not contain 0 in its interior");
  InverseTableData t;
  t.u_min = u_min;
  t.u_max = u_max;
  t.r_diag = r_diag;
  t.v_pos.resize(points);
  t.v_neg.resize(points);
  t.w_pos.resize(points);
  t.w_neg.resize(points);
  // The Riemann sum visits its evenly spaced midpoints in order of |s|:
  // Newton starts from the line through the previous two roots, within
  // O(ds^2) of the root, so each inverse costs a few steps, not a search.
  double prev = 0, last = 0;
  const auto inv = [&dz, &prev, &last](double s) {
    const double guess = std::isnan(prev) ? last : 2 * last - prev;
    prev = last;
    return last = dz.inverse(s, guess);
  };
  const auto restart = [&prev, &last](double b) {
    prev = std::numeric_limits<double>::quiet_NaN();
    last = b;
  };
  t.v_pos(0) = dz.b_r();
  t.v_neg(0) = dz.b_l();
  t.w_pos(0) = t.w_neg(0) = 0;
  for (int i = 1; i < points; ++i) {
    const double up = t.node_output(i, true);
    const double un = t.node_output(i, false);
    t.v_pos(i) = dz.inverse(up);
    t.v_neg(i) = dz.inverse(un);
    restart(dz.b_r());
    t.w_pos(i) = riemann_utility(inv, up, r_diag, n_star);
    restart(dz.b_l());
    t.w_neg(i) = riemann_utility(inv, un, r_diag, n_star);
  }
  return t;
}

namespace {

// The band and the samples of each side, from either path.
struct Band {
  double b_l, b_r;
  double l_bracket[2], r_bracket[2];
  std::vector<std::pair<double, double>> pos, neg;  // (v, u) beyond b_r, below b_l
  Eigen::Index band = 0;
};

// Every u < 0 sample left of every u == 0 sample left of every u > 0 one.
bool exactly_consistent(const Eigen::VectorXd& v, const Eigen::VectorXd& u) {
  double neg_hi = -std::numeric_limits<double>::infinity(), zero_lo = std::numeric_limits<double>::infinity();
  double zero_hi = -std::numeric_limits<double>::infinity(), pos_lo = std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < v.size(); ++k) {
    if (u(k) > 0) pos_lo = std::min(pos_lo, v(k));
    else if (u(k) < 0) neg_hi = std::max(neg_hi, v(k));
    else {
      zero_lo = std::min(zero_lo, v(k));
      zero_hi = std::max(zero_hi, v(k));
    }
  }
  return neg_hi < pos_lo && neg_hi < zero_lo && zero_hi < pos_lo;
}

// The step of a quantised output (a sensor of coarse resolution): q when
// every value is a whole multiple of q, the smallest gap between distinct
// values, and there are fewer than a quarter as many distinct values as
// samples; else 0. Held commands repeat values too, but not on a lattice;
// exact zeros inside the band alone do not make one either.
double output_step(const Eigen::VectorXd& u) {
  std::vector<double> d(u.data(), u.data() + u.size());
  std::sort(d.begin(), d.end());
  d.erase(std::unique(d.begin(), d.end()), d.end());
  if (d.size() < 3 || 4 * d.size() >= static_cast<std::size_t>(u.size())) return 0;
  double q = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < d.size(); ++i) q = std::min(q, d[i] - d[i - 1]);
  if (!(q > 0) || !std::isfinite(q)) return 0;
  for (const double x : d)
    if (std::abs(x / q - std::round(x / q)) > 1e-6) return 0;
  return q;
}

// Exact outputs (u exactly 0 inside the band): the breakpoints from a local
// quadratic through the samples nearest each band edge, inside the bracket
// of the nearest samples of the two kinds.
Band exact_band(const Eigen::VectorXd& v, const Eigen::VectorXd& u, const DeadZoneIdentifyOptions& opt,
                const std::string& who) {
  std::vector<std::pair<double, double>> pos, neg, band;
  for (Eigen::Index k = 0; k < v.size(); ++k) {
    if (u(k) > 0) pos.emplace_back(v(k), u(k));
    else if (u(k) < 0) neg.emplace_back(v(k), u(k));
    else band.emplace_back(v(k), u(k));
  }
  const auto too_few = [&](const char* side, std::size_t have) {
    if (have < static_cast<std::size_t>(opt.min_side_samples))
      throw std::invalid_argument(who + ": only " + std::to_string(have) + " samples with u " + side + " 0, need " +
                                  std::to_string(opt.min_side_samples));
  };
  too_few(">", pos.size());
  too_few("<", neg.size());
  std::sort(pos.begin(), pos.end());
  std::sort(neg.begin(), neg.end());
  std::sort(band.begin(), band.end());

  // Band edges: every u < 0 sample must lie left of every u = 0 sample, which
  // must lie left of every u > 0 sample.
  const double neg_hi = neg.back().first, pos_lo = pos.front().first;
  const double band_lo = band.empty() ? pos_lo : band.front().first;
  const double band_hi = band.empty() ? neg_hi : band.back().first;
  if (!(neg_hi < pos_lo) || (!band.empty() && !(neg_hi < band_lo && band_hi < pos_lo)))
    throw std::runtime_error("dead-zone data is not monotone: " + who + " has u < 0 up to v = " + number_text(neg_hi) +
                             ", u = 0 on [" + number_text(band_lo) + ", " + number_text(band_hi) +
                             "], u > 0 from v = " + number_text(pos_lo));
  const double rb_lo = band.empty() ? neg_hi : band_hi, rb_hi = pos_lo;
  const double lb_lo = neg_hi, lb_hi = band.empty() ? pos_lo : band_lo;

  const std::size_t K = static_cast<std::size_t>(opt.edge_samples);
  std::vector<std::pair<double, double>> edge_r(pos.begin(), pos.begin() + static_cast<std::ptrdiff_t>(K));
  std::vector<std::pair<double, double>> edge_l(neg.end() - static_cast<std::ptrdiff_t>(K), neg.end());
  double b_r = extrapolate_to_zero(edge_r, rb_hi);
  double b_l = extrapolate_to_zero(edge_l, lb_lo);
  b_r = std::isfinite(b_r) ? std::clamp(b_r, rb_lo, rb_hi) : 0.5 * (rb_lo + rb_hi);
  b_l = std::isfinite(b_l) ? std::clamp(b_l, lb_lo, lb_hi) : 0.5 * (lb_lo + lb_hi);
  if (b_l > b_r) b_l = b_r = 0.5 * (b_l + b_r);  // no band in the data
  Band out{
      b_l, b_r, {lb_lo, lb_hi}, {rb_lo, rb_hi}, std::move(pos), std::move(neg), static_cast<Eigen::Index>(band.size())};
  return out;
}

}  // namespace

DeadZoneIdentification identify_dead_zone(const Eigen::VectorXd& v, const Eigen::VectorXd& u, double command_min,
                                          double command_max, double r_diag, const DeadZoneIdentifyOptions& opt,
                                          int channel) {
  const std::string who = channel_name(channel);
  if (v.size() != u.size()) throw std::invalid_argument(who + ": command and output sample counts differ");
  if (!v.allFinite() || !u.allFinite()) throw std::invalid_argument(who + ": samples contain NaN or Inf");
  if (!std::isfinite(command_min) || !std::isfinite(command_max) || !(command_min < command_max))
    throw std::invalid_argument(who + ": command limits must be finite with min < max");
  if (opt.edge_samples < 2 || opt.min_side_samples < opt.edge_samples || !std::isfinite(opt.output_noise))
    throw std::invalid_argument(who +
                                ": need edge_samples >= 2, min_side_samples >= edge_samples and a finite "
                                "output_noise");

  // Which path: exact outputs, or noisy ones with a sigma given or estimated.
  // Quantised outputs are not exact: rounding moves the band's edges by up to
  // half a step over the slope, and their noise is at least step / sqrt(12).
  const double step = output_step(u);
  const bool consistent = exactly_consistent(v, u);
  const bool exact = opt.output_noise == 0 || (opt.output_noise < 0 && step == 0 && consistent);
  Band bd;
  double sigma = 0;
  BandEdges edges;
  if (exact) {
    if (!consistent)
      throw std::runtime_error(who +
                               ": the output noise is given as 0 ([identify] output_noise), so the outputs are "
                               "taken as exact, but their signs do not part into u < 0, u = 0 and u > 0 along the "
                               "command: give the sensor's noise sigma, or leave output_noise out to estimate it");
    bd = exact_band(v, u, opt, who);
  } else {
    const SortedSamples s(v, u);
    // A floor far below any real sensor keeps the statistics finite when
    // all but a few samples are exact; it scales with the outputs' 99th
    // percentile, which one glitch (a 1e30) does not move.
    std::vector<double> mag(u.data(), u.data() + u.size());
    for (double& x : mag) x = std::abs(x);
    const auto p99 = mag.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(mag.size() - 1));
    std::nth_element(mag.begin(), p99, mag.end());
    const double floor = 1e-12 * std::max(1.0, *p99);
    sigma = opt.output_noise > 0 ? opt.output_noise : std::max({output_noise_sigma(s), floor, step / std::sqrt(12.0)});
    check_monotone_beyond_noise(s, sigma, opt.edges.monotone_bin, opt.edges.monotone_sigmas, who);
    BandEdgeOptions eo = opt.edges;
    eo.min_side_samples = opt.min_side_samples;
    edges = fit_band_edges(s, sigma, eo, who);
    bd.b_l = edges.left.value;
    bd.b_r = edges.right.value;
    // Rounding to a step q moves an edge by up to q / 2 over its slope,
    // which no noise model covers: the intervals are widened by that much.
    const double widen_l = step > 0 ? 0.5 * step / std::max(edges.left.slope, 1e-3) : 0.0;
    const double widen_r = step > 0 ? 0.5 * step / std::max(edges.right.slope, 1e-3) : 0.0;
    bd.l_bracket[0] = edges.left.lower - widen_l;
    bd.l_bracket[1] = edges.left.upper + widen_l;
    bd.r_bracket[0] = edges.right.lower - widen_r;
    bd.r_bracket[1] = edges.right.upper + widen_r;
    for (Eigen::Index k = 0; k < v.size(); ++k) {
      if (v(k) > bd.b_r) bd.pos.emplace_back(v(k), u(k));
      else if (v(k) < bd.b_l) bd.neg.emplace_back(v(k), u(k));
      else ++bd.band;
    }
  }
  const double b_l = bd.b_l, b_r = bd.b_r;
  const auto& pos = bd.pos;
  const auto& neg = bd.neg;
  if (!(command_min < b_l) || !(b_r < command_max))
    throw std::invalid_argument(who + ": command limits [" + number_text(command_min) + ", " +
                                number_text(command_max) + "] do not enclose the estimated band [" + number_text(b_l) +
                                ", " + number_text(b_r) + "]");

  // Gain samples g = u / (v - b), weighted by (v - b)^2.
  std::vector<double> gv, gg, gw;
  const auto add = [&](const std::vector<std::pair<double, double>>& side, double b) {
    for (const auto& [vk, uk] : side) {
      const double d = vk - b;
      if (std::abs(d) < 1e-12) continue;
      gv.push_back(vk);
      gg.push_back(uk / d);
      gw.push_back(d * d);
    }
  };
  add(pos, b_r);
  add(neg, b_l);
  const Eigen::Index G = static_cast<Eigen::Index>(gv.size());
  const Eigen::Map<const Eigen::VectorXd> V(gv.data(), G), Gn(gg.data(), G), Wt(gw.data(), G);
  const double v_mean = V.mean();
  const double v_std = std::sqrt((V.array() - v_mean).square().mean());
  const double wsum = Wt.sum();
  const double g_mean = Gn.dot(Wt) / wsum;
  const double g_std = std::sqrt(((Gn.array() - g_mean).square() * Wt.array()).sum() / wsum);
  const double v_scale = v_std > 1e-12 ? 1.0 / v_std : 1.0;
  // A (nearly) constant gain, as of a linear dead-zone, must not have its
  // rounding noise blown up to unit variance: the scale has a floor.
  const double g_scale = std::max(g_std, 1e-3 * std::max(1.0, std::abs(g_mean)));

  Samples train;
  train.inputs = ((V.array() - v_mean) * v_scale).matrix().transpose();
  train.targets = ((Gn.array() - g_mean) / g_scale).matrix().transpose();
  train.weights = Wt / (wsum / static_cast<double>(G));  // mean weight 1
  Network net = initial_gain_network(train, opt.hidden, (0.5 * (b_l + b_r) - v_mean) * v_scale,
                                     0.5 * (b_r - b_l) * v_scale, opt.init_seed);
  FitReport fit;
  if (exact) {
    fit = fit_levenberg_marquardt(net, train, opt.lm);
  } else {
    // Noisy outputs: every fifth gain sample (in command order) is held
    // out, and the fit stops where the held-out error stops falling, so
    // the network does not learn the noise.
    Samples fit_set, hold;
    std::vector<Eigen::Index> a, b;
    for (Eigen::Index k = 0; k < G; ++k) (k % 5 == 2 ? b : a).push_back(k);
    const auto pick = [&](const std::vector<Eigen::Index>& idx) {
      Samples out;
      out.inputs.resize(1, static_cast<Eigen::Index>(idx.size()));
      out.targets.resize(1, static_cast<Eigen::Index>(idx.size()));
      out.weights.resize(static_cast<Eigen::Index>(idx.size()));
      for (std::size_t i = 0; i < idx.size(); ++i) {
        out.inputs(0, static_cast<Eigen::Index>(i)) = train.inputs(0, idx[i]);
        out.targets(0, static_cast<Eigen::Index>(i)) = train.targets(0, idx[i]);
        out.weights(static_cast<Eigen::Index>(i)) = train.weights(idx[i]);
      }
      return out;
    };
    fit_set = pick(a);
    hold = pick(b);
    LevenbergMarquardtOptions lm = opt.lm;
    lm.early_stopping.patience = opt.noisy_patience;
    fit = fit_levenberg_marquardt(net, fit_set, lm, &hold);
  }

  DeadZoneModel model(std::move(net), v_mean, v_scale, g_mean, g_scale, b_l, b_r, command_min, command_max);
  model.check_monotone(opt.monotone_grid, channel);
  InverseTableData table = build_inverse_table(model, r_diag, opt.table_points, opt.n_star);

  double se = 0;
  for (Eigen::Index k = 0; k < v.size(); ++k) se += std::pow(model.output(v(k)) - u(k), 2);
  const double output_rms = std::sqrt(se / static_cast<double>(v.size()));
  DeadZoneIdentification out{std::move(model),
                             std::move(table),
                             fit,
                             {bd.l_bracket[0], bd.l_bracket[1]},
                             {bd.r_bracket[0], bd.r_bracket[1]},
                             bd.band,
                             static_cast<Eigen::Index>(pos.size()),
                             static_cast<Eigen::Index>(neg.size()),
                             output_rms};
  out.exact = exact;
  out.noise_sigma = sigma;
  out.noise_estimated = !(opt.output_noise > 0);
  out.output_step = step;
  if (!exact) {
    out.confidence = opt.edges.confidence;
    out.band_mean = edges.band_mean;
    out.band_mean_se = edges.band_mean_se;
    out.b_l_slope = edges.left.slope;
    out.b_r_slope = edges.right.slope;
  }
  return out;
}

}  // namespace adp::trainer
