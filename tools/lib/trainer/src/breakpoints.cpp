#include "adp/trainer/breakpoints.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace adp::trainer {

namespace {

std::string num(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

// Grid points of the change-point search over the candidate range; between
// neighbouring grid points golden-section search refines the minimum.
constexpr int kGrid = 601;
// The rough edges: running means of this share of the samples, and the
// number of standard errors that makes a mean clearly non-zero.
constexpr double kRoughShare = 1.0 / 40.0;
constexpr double kRoughSigmas = 4.0;

// Running-window means of u over K consecutive sorted samples: the last
// window (from the left) that is not clearly positive. Returns -1 when
// every window is clearly positive, size - K when none is.
Eigen::Index last_not_positive(const std::vector<double>& u, Eigen::Index K, double limit) {
  const Eigen::Index N = static_cast<Eigen::Index>(u.size());
  double sum = 0;
  for (Eigen::Index i = N - K; i < N; ++i) sum += u[static_cast<std::size_t>(i)];
  for (Eigen::Index i = N - K; i >= 0; --i) {
    if (i < N - K) sum += u[static_cast<std::size_t>(i)] - u[static_cast<std::size_t>(i + K)];
    if (sum / static_cast<double>(K) <= limit) return i;
  }
  return -1;
}

// The profile RSS of the right-edge hinge over a window of sorted samples:
// for a candidate edge b the samples at or beyond it form the side,
// fitted by (v - b) g(v) with the gain g(v) = sum_{j<=D} c_j L_j(s(v)), L_j
// the Legendre polynomials of the window mapped onto s in [-1, 1]; the
// samples before b are 0. With A_j = (v - c0) L_j and B_j = L_j the side's
// columns are A - beta B (beta = b - c0), so prefix sums of A'A, A'B, B'B,
// A'u and B'u make each candidate O(log N + D^3), and the Legendre basis
// keeps the normal equations well conditioned.
class HingeProfile {
 public:
  static constexpr int kMaxBasis = 7;  // gain degree up to 6

  HingeProfile(const std::vector<double>& v, const std::vector<double>& u, std::size_t from, std::size_t to, double c0,
               int degree)
      : c0_(c0),
        K_(degree + 1),
        v_(v.begin() + static_cast<std::ptrdiff_t>(from), v.begin() + static_cast<std::ptrdiff_t>(to)) {
    if (degree < 0 || K_ > kMaxBasis) throw std::invalid_argument("hinge gain degree must be in [0, 6]");
    const std::size_t n = v_.size();
    lo_ = v_.front();
    hi_ = v_.back();
    // Suffix sums, one row per starting sample: A'A, A'B, B'B (K x K each),
    // A'u, B'u (K each), u'u; row n is all zeros.
    const std::size_t K = static_cast<std::size_t>(K_);
    stride_ = 3 * K * K + 2 * K + 1;
    sums_.assign((n + 1) * stride_, 0.0);
    double L[kMaxBasis], A[kMaxBasis];
    for (std::size_t i = n; i-- > 0;) {
      const double x = scaled(v_[i]), w = v_[i] - c0, y = u[from + i];
      legendre(x, L, nullptr);
      for (int j = 0; j < K_; ++j) A[j] = w * L[j];
      const double* next = &sums_[(i + 1) * stride_];
      double* row = &sums_[i * stride_];
      std::size_t o = 0;
      for (int a = 0; a < K_; ++a)
        for (int b = 0; b < K_; ++b, ++o) {
          row[o] = next[o] + A[a] * A[b];
          row[o + K * K] = next[o + K * K] + A[a] * L[b];
          row[o + 2 * K * K] = next[o + 2 * K * K] + L[a] * L[b];
        }
      o = 3 * K * K;
      for (int a = 0; a < K_; ++a) {
        row[o + static_cast<std::size_t>(a)] = next[o + static_cast<std::size_t>(a)] + A[a] * y;
        row[o + K + static_cast<std::size_t>(a)] = next[o + K + static_cast<std::size_t>(a)] + L[a] * y;
      }
      row[stride_ - 1] = next[stride_ - 1] + y * y;
    }
    total_u2_ = sums_[stride_ - 1];
  }

  struct Point {
    double rss = std::numeric_limits<double>::infinity();
    double slope = 0;      // d Phi / dv at b: g(b)
    std::size_t side = 0;  // samples at or beyond the edge
  };

  // b in command units.
  Point at(double b) const {
    const double beta = b - c0_;
    const std::size_t n = v_.size();
    const std::size_t s = static_cast<std::size_t>(std::lower_bound(v_.begin(), v_.end(), b) - v_.begin());
    Point p;
    p.side = n - s;
    if (p.side < static_cast<std::size_t>(K_) + 2) return p;
    const double* row = &sums_[s * stride_];
    const std::size_t KK = static_cast<std::size_t>(K_) * static_cast<std::size_t>(K_);
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxBasis, kMaxBasis> M(K_, K_);
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxBasis, 1> r(K_);
    for (int a = 0; a < K_; ++a) {
      r(a) = row[3 * KK + static_cast<std::size_t>(a)] - beta * row[3 * KK + static_cast<std::size_t>(K_ + a)];
      for (int c = 0; c < K_; ++c)
        M(a, c) =
            row[static_cast<std::size_t>(a * K_ + c)] -
            beta * (row[KK + static_cast<std::size_t>(a * K_ + c)] + row[KK + static_cast<std::size_t>(c * K_ + a)]) +
            beta * beta * row[2 * KK + static_cast<std::size_t>(a * K_ + c)];
    }
    Eigen::LDLT<decltype(M)> ldlt(M);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-12 * ldlt.vectorD().maxCoeff())) return p;
    const auto coef = ldlt.solve(r).eval();
    if (!coef.allFinite()) return p;
    // The samples before b are fitted by 0: their u'u stays in the RSS.
    p.rss = std::max(0.0, total_u2_ - coef.dot(r));
    // The fitted side must rise: Phi' = g + (v - b) g' > 0 at the edge and
    // at kChecks points across the rest of the side; otherwise the
    // candidate is no dead-zone edge (its RSS stays infinite).
    constexpr int kChecks = 16;
    for (int c = 0; c <= kChecks; ++c) {
      const double vc = b + (hi_ - b) * c / kChecks;
      double L[kMaxBasis], dL[kMaxBasis];
      legendre(scaled(vc), L, dL);
      double g = 0, dg = 0;
      for (int j = 0; j < K_; ++j) {
        g += coef(j) * L[j];
        dg += coef(j) * dL[j];
      }
      if (hi_ > lo_) dg /= 0.5 * (hi_ - lo_);
      if (c == 0) p.slope = g;
      if (!(g + (vc - b) * dg > 0) || (c == 0 && !(g >= min_slope_))) {
        p.rss = std::numeric_limits<double>::infinity();
        break;
      }
    }
    return p;
  }

  double command(std::size_t i) const { return v_[i]; }
  std::size_t size() const { return v_.size(); }
  void set_min_slope(double s) { min_slope_ = s; }

 private:
  // The window mapped onto [-1, 1].
  double scaled(double v) const { return hi_ > lo_ ? (2 * v - (hi_ + lo_)) / (hi_ - lo_) : 0.0; }
  // Legendre values (and derivatives in s, when dL is given) up to K_ - 1,
  // by the recurrences (j P_j = (2j - 1) x P_{j-1} - (j - 1) P_{j-2},
  // P'_j = P'_{j-2} + (2j - 1) P_{j-1}, which holds at x = +-1 too).
  void legendre(double x, double* L, double* dL) const {
    L[0] = 1;
    if (dL) dL[0] = 0;
    if (K_ > 1) {
      L[1] = x;
      if (dL) dL[1] = 1;
    }
    for (int j = 2; j < K_; ++j) {
      L[j] = ((2 * j - 1) * x * L[j - 1] - (j - 1) * L[j - 2]) / j;
      if (dL) dL[j] = dL[j - 2] + (2 * j - 1) * L[j - 1];
    }
  }

  double min_slope_ = 0;
  double c0_;
  int K_;
  std::vector<double> v_;
  double lo_ = 0, hi_ = 0;
  std::size_t stride_ = 0;
  std::vector<double> sums_;
  double total_u2_ = 0;
};

// The right edge from sorted samples: the window runs from the band's
// centre `mid` to the largest command; the change point is searched on
// [mid, rough + W / 2], W the distance from the rough edge to the end.
BreakpointFit fit_right_edge(const std::vector<double>& v, const std::vector<double>& u, double mid, double rough,
                             double sigma, const BandEdgeOptions& opt, double z2, const std::string& who,
                             const char* side_name) {
  const int degree = opt.gain_degree;
  const double hi = v.back(), W = hi - rough;
  const std::size_t from = static_cast<std::size_t>(std::lower_bound(v.begin(), v.end(), mid) - v.begin());
  const std::size_t to = static_cast<std::size_t>(std::upper_bound(v.begin(), v.end(), hi) - v.begin());
  if (to <= from + 6)
    throw std::invalid_argument(who + ": too few samples around the band's " + side_name + " edge (" +
                                std::to_string(to - from) + " in [" + num(mid) + ", " + num(hi) + "])");
  HingeProfile prof(v, u, from, to, rough, degree);
  // The edge's slope is at least min_edge_slope times the side's mean
  // secant slope (the output at the window's end over its distance from
  // the rough edge, from the last tenth of the window's samples).
  {
    const std::size_t tail = std::max<std::size_t>(1, (to - from) / 10);
    double su = 0, sv = 0;
    for (std::size_t i = to - tail; i < to; ++i) {
      su += u[i];
      sv += v[i];
    }
    const double secant = (su / static_cast<double>(tail)) / std::max(1e-12, sv / static_cast<double>(tail) - rough);
    prof.set_min_slope(opt.min_edge_slope * std::max(0.0, secant));
  }
  // Candidates leave at least 10 samples (or a third of the window) beyond.
  const std::size_t keep = std::min<std::size_t>(static_cast<std::size_t>(10 + 2 * degree), (to - from) / 3);
  const double c_lo = mid, c_hi = std::min(rough + 0.5 * W, prof.command(prof.size() - keep));
  if (!(c_hi > c_lo))
    throw std::invalid_argument(who + ": no room to place the band's " + side_name + " edge between " + num(c_lo) +
                                " and " + num(c_hi));
  std::vector<double> grid(kGrid), rss(kGrid);
  std::size_t best = 0;
  for (int g = 0; g < kGrid; ++g) {
    grid[static_cast<std::size_t>(g)] = c_lo + (c_hi - c_lo) * g / (kGrid - 1);
    const HingeProfile::Point q = prof.at(grid[static_cast<std::size_t>(g)]);
    rss[static_cast<std::size_t>(g)] = q.rss;
    if (rss[static_cast<std::size_t>(g)] < rss[best]) best = static_cast<std::size_t>(g);
  }
  if (!std::isfinite(rss[best]))
    throw std::invalid_argument(who + ": the samples beyond the band's " + side_name + " edge cannot be fitted");
  // Golden-section refinement between the grid neighbours of the best point.
  double a = grid[best == 0 ? 0 : best - 1], b = grid[std::min<std::size_t>(best + 1, kGrid - 1)];
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - phi * (b - a), x2 = a + phi * (b - a);
  double f1 = prof.at(x1).rss, f2 = prof.at(x2).rss;
  for (int it = 0; it < 100 && b - a > 1e-10 * (1.0 + std::abs(a)); ++it) {
    if (f1 <= f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - phi * (b - a);
      f1 = prof.at(x1).rss;
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + phi * (b - a);
      f2 = prof.at(x2).rss;
    }
  }
  double b_hat = f1 <= f2 ? x1 : x2;
  HingeProfile::Point p = prof.at(b_hat);
  if (rss[best] < p.rss) {
    b_hat = grid[best];
    p = prof.at(b_hat);
  }
  if (!(p.slope > 0))
    throw std::runtime_error("dead-zone data is not monotone: " + who + " has no rising output beyond the band's " +
                             side_name + " edge (fitted slope " + num(p.slope) + " at v = " + num(b_hat) + ")");
  // The profile-likelihood interval: where RSS stays within z^2 sigma^2.
  const double limit = p.rss + z2 * sigma * sigma;
  const auto crossing = [&](double inside, double outside) {
    for (int it = 0; it < 50; ++it) {
      const double m = 0.5 * (inside + outside);
      (prof.at(m).rss <= limit ? inside : outside) = m;
    }
    return 0.5 * (inside + outside);
  };
  BreakpointFit f;
  f.value = b_hat;
  f.slope = p.slope;
  f.window_lo = mid;
  f.window_hi = hi;
  f.window_samples = static_cast<Eigen::Index>(to - from);
  f.side_samples = static_cast<Eigen::Index>(p.side);
  f.lower = grid.front();
  f.lower_bounded = false;
  for (std::size_t g = best + 1; g-- > 0;)
    if (grid[g] < b_hat && rss[g] > limit) {
      f.lower = crossing(b_hat, grid[g]);
      f.lower_bounded = true;
      break;
    }
  f.upper = grid.back();
  f.upper_bounded = false;
  for (std::size_t g = best; g < grid.size(); ++g)
    if (grid[g] > b_hat && rss[g] > limit) {
      f.upper = crossing(b_hat, grid[g]);
      f.upper_bounded = true;
      break;
    }
  return f;
}

}  // namespace

SortedSamples::SortedSamples(const Eigen::VectorXd& vin, const Eigen::VectorXd& uin) {
  if (vin.size() != uin.size()) throw std::invalid_argument("command and output sample counts differ");
  std::vector<Eigen::Index> order(static_cast<std::size_t>(vin.size()));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return vin(a) < vin(b); });
  v.reserve(order.size());
  u.reserve(order.size());
  for (Eigen::Index k : order) {
    v.push_back(vin(k));
    u.push_back(uin(k));
  }
}

double output_noise_sigma(const SortedSamples& s) {
  const std::size_t N = s.v.size();
  if (N < 3) return 0;
  std::vector<double> e;
  e.reserve(N - 2);
  for (std::size_t k = 1; k + 1 < N; ++k) {
    const double d1 = s.v[k] - s.v[k - 1], d2 = s.v[k + 1] - s.v[k], d = d1 + d2;
    const double a = d > 0 ? d2 / d : 0.5, b = d > 0 ? d1 / d : 0.5;
    const double c = 1.0 / std::sqrt(a * a + b * b + 1.0);
    e.push_back(std::abs(c * (a * s.u[k - 1] + b * s.u[k + 1] - s.u[k])));
  }
  const auto mid = e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2);
  std::nth_element(e.begin(), mid, e.end());
  return 1.482602218505602 * *mid;
}

double two_sided_normal_quantile(double confidence) {
  if (!(confidence > 0 && confidence < 1)) throw std::invalid_argument("confidence must be in (0, 1)");
  // P(|Z| > z) = erfc(z / sqrt 2) falls from 1 at z = 0.
  double lo = 0, hi = 40;
  for (int it = 0; it < 200; ++it) {
    const double m = 0.5 * (lo + hi);
    (std::erfc(m / std::sqrt(2.0)) > 1.0 - confidence ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}

namespace {
void check_monotone_at(const SortedSamples& s, double sigma, std::size_t B, double sigmas, const std::string& who);
}  // namespace

void check_monotone_beyond_noise(const SortedSamples& s, double sigma, int bin, double sigmas, const std::string& who) {
  // Three scales: single samples catch one gross outlier where the noise is
  // small, wide bins a slow fall that the noise hides sample by sample.
  for (const int b : {1, 4, bin})
    if (b <= bin) check_monotone_at(s, sigma, static_cast<std::size_t>(std::max(1, b)), sigmas, who);
}

namespace {

void check_monotone_at(const SortedSamples& s, double sigma, std::size_t B, double sigmas, const std::string& who) {
  const std::size_t N = s.v.size();
  if (N < 2 * B) return;
  struct Bin {
    double mean, se, v_lo, v_hi;
    std::size_t count;
  };
  std::vector<Bin> bins;
  for (std::size_t i = 0; i < N;) {
    std::size_t j = std::min(N, i + B);
    if (N - j < B) j = N;  // the last bin takes the remainder
    double sum = 0;
    for (std::size_t k = i; k < j; ++k) sum += s.u[k];
    const double n = static_cast<double>(j - i);
    bins.push_back(Bin{sum / n, sigma / std::sqrt(n), s.v[i], s.v[j - 1], j - i});
    i = j;
  }
  // A fall from an earlier bin i to a later bin j by more than
  // sigmas (se_i + se_j): the largest mean_i - sigmas se_i so far against
  // mean_j + sigmas se_j.
  std::size_t top = 0;
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < bins.size(); ++j) {
    if (j > 0 && best > bins[j].mean + sigmas * bins[j].se) {
      const Bin &a = bins[top], &b = bins[j];
      // Overall, by ranks (the samples are in command order), so that one
      // gross glitch does not decide it: does the output fall as the command
      // rises?
      std::vector<std::size_t> by_u(N);
      std::iota(by_u.begin(), by_u.end(), std::size_t{0});
      std::stable_sort(by_u.begin(), by_u.end(), [&](std::size_t p, std::size_t q) { return s.u[p] < s.u[q]; });
      double svu = 0;
      const double mid = 0.5 * static_cast<double>(N - 1);
      for (std::size_t r = 0; r < N; ++r) svu += (static_cast<double>(by_u[r]) - mid) * (static_cast<double>(r) - mid);
      const std::string hint = svu < 0 ? " (the output falls as the command rises overall: is its sign reversed?)" : "";
      throw std::runtime_error("dead-zone data is not monotone: " + who + " has mean output " + num(a.mean) +
                               " for v in [" + num(a.v_lo) + ", " + num(a.v_hi) + "] (" + std::to_string(a.count) +
                               " samples) but " + num(b.mean) + " for v in [" + num(b.v_lo) + ", " + num(b.v_hi) +
                               "] (" + std::to_string(b.count) + "), a fall of more than " + num(sigmas) +
                               " standard errors of the output noise (sigma " + num(sigma) + ")" + hint);
    }
    const double score = bins[j].mean - sigmas * bins[j].se;
    if (score > best) {
      best = score;
      top = j;
    }
  }
}

}  // namespace

BandEdges fit_band_edges(const SortedSamples& s, double sigma, const BandEdgeOptions& opt, const std::string& who) {
  const Eigen::Index N = s.size();
  if (!(sigma > 0) || !std::isfinite(sigma)) throw std::invalid_argument(who + ": output noise sigma must be positive");
  if (N < 2 * static_cast<Eigen::Index>(opt.min_side_samples))
    throw std::invalid_argument(who + ": " + std::to_string(N) + " samples, need at least " +
                                std::to_string(2 * opt.min_side_samples));
  const double z = two_sided_normal_quantile(opt.confidence);
  // Rough edges: the last running mean (from the left) that is not clearly
  // positive ends near b_r; mirrored, the first that is not clearly
  // negative starts near b_l.
  const Eigen::Index K = std::clamp<Eigen::Index>(static_cast<Eigen::Index>(kRoughShare * static_cast<double>(N)), 8,
                                                  std::max<Eigen::Index>(8, N / 4));
  const double limit = kRoughSigmas * sigma / std::sqrt(static_cast<double>(K));
  const Eigen::Index ir = last_not_positive(s.u, K, limit);
  std::vector<double> nv(s.v.rbegin(), s.v.rend()), nu(s.u.rbegin(), s.u.rend());
  for (double& x : nv) x = -x;
  for (double& x : nu) x = -x;
  const Eigen::Index il = last_not_positive(nu, K, limit);
  const auto none = [&](const char* sign, const char* where) {
    throw std::invalid_argument(who + ": only 0 samples with u " + sign + " 0 beyond the output noise (sigma " +
                                num(sigma) + ") " + where + ", need " + std::to_string(opt.min_side_samples));
  };
  if (ir >= N - K) none(">", "right of the band");
  if (il >= N - K) none("<", "left of the band");
  const double rough_r = ir < 0 ? s.v.front() : s.v[static_cast<std::size_t>(ir + K - 1)];
  const double rough_l = il < 0 ? s.v.back() : -nv[static_cast<std::size_t>(il + K - 1)];
  const double mid = 0.5 * (rough_l + rough_r);
  const auto too_few = [&](const char* sign, const std::string& where, Eigen::Index have) {
    if (have < opt.min_side_samples)
      throw std::invalid_argument(who + ": only " + std::to_string(have) + " samples with u " + sign + " 0 (" + where +
                                  "), need " + std::to_string(opt.min_side_samples));
  };
  // Enough samples beyond the rough edges to fit the sides at all.
  {
    Eigen::Index beyond_r = 0, beyond_l = 0;
    for (const double v : s.v) {
      beyond_r += v > rough_r;
      beyond_l += v < rough_l;
    }
    too_few(">", "v > " + num(rough_r) + ", the rough right edge", beyond_r);
    too_few("<", "v < " + num(rough_l) + ", the rough left edge", beyond_l);
  }

  BandEdges e;
  e.sigma = sigma;
  e.right = fit_right_edge(s.v, s.u, mid, std::max(rough_r, mid), sigma, opt, z * z, who, "right");
  BreakpointFit l = fit_right_edge(nv, nu, -mid, std::max(-rough_l, -mid), sigma, opt, z * z, who, "left");
  // Mirror back.
  e.left = l;
  e.left.value = -l.value;
  e.left.lower = -l.upper;
  e.left.upper = -l.lower;
  e.left.lower_bounded = l.upper_bounded;
  e.left.upper_bounded = l.lower_bounded;
  e.left.window_lo = -l.window_hi;
  e.left.window_hi = -l.window_lo;
  if (e.left.value > e.right.value) {  // no band the noise can resolve
    const double b = 0.5 * (e.left.value + e.right.value);
    e.left.value = e.right.value = b;
  }
  const double b_l = e.left.value, b_r = e.right.value, inset = 0.1 * (b_r - b_l);
  double sum = 0;
  for (Eigen::Index k = 0; k < N; ++k) {
    const double v = s.v[static_cast<std::size_t>(k)];
    if (v > b_r) ++e.positive_samples;
    else if (v < b_l) ++e.negative_samples;
    else ++e.band_samples;
    if (v >= b_l + inset && v <= b_r - inset && b_r > b_l) {
      sum += s.u[static_cast<std::size_t>(k)];
      e.band_mean_se += 1;
    }
  }
  if (e.band_mean_se > 0) {
    e.band_mean = sum / e.band_mean_se;
    e.band_mean_se = sigma / std::sqrt(e.band_mean_se);
  }
  too_few(">", "v > b_r = " + num(b_r), e.positive_samples);
  too_few("<", "v < b_l = " + num(b_l), e.negative_samples);
  return e;
}

}  // namespace adp::trainer
