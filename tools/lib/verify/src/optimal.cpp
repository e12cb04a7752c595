// V*(x0) by differential dynamic programming on the true plant; see
// optimal.hpp for the problem and the method.
#include "adp/verify/optimal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "adp/format.hpp"
#include "detail.hpp"

namespace adp::verify {

using detail::Sum;

namespace {

constexpr double kHorizonThreshold = 1e-12;
constexpr double kArmijo = 1e-4;   // accepted steps gain this share of the predicted gain
constexpr int kMaxHalvings = 40;   // line-search step halvings
constexpr double kMuFirst = 1e-8;  // first Levenberg-Marquardt factor
constexpr double kMuMax = 1e12;
constexpr int kStallIterations = 5;  // settled cost and no KKT progress for this long: stop
constexpr int kSmall = 4;            // states / inputs up to this use stack-only matrices
constexpr double kInf = std::numeric_limits<double>::infinity();

// One side of a channel's model of W: value + slope (u - ref) +
// curvature (u - ref)^2 / 2 for u in [lo, hi].
struct Piece {
  double lo, hi, value, slope, curvature, ref;
  double at(double u) const { return value + slope * (u - ref) + 0.5 * curvature * (u - ref) * (u - ref); }
  double slope_at(double u) const { return slope + curvature * (u - ref); }
};

// W's one-sided slopes and curvatures at 0.
struct Kink {
  double slope_left, curvature_left, slope_right, curvature_right;
};

// One start of the optimiser, with per-stage matrices of at most Max rows
// and columns on the stack (Max = Eigen::Dynamic: heap, any size).
template <int Max>
class Solver {
  using M = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, Max, Max>;
  using V = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, Max, 1>;

 public:
  Solver(const sim::Plant& plant, const Problem& problem, const Vec& x0)
      : plant_(plant), p_(problem), x0_(x0), n_(plant.n()), m_(plant.m()), N_(horizon(problem.gamma)) {
    discount_.resize(static_cast<std::size_t>(N_));
    double d = 1.0;
    for (int k = 0; k < N_; ++k, d *= p_.gamma) discount_[static_cast<std::size_t>(k)] = d;
    Qs_ = p_.Q + p_.Q.transpose();
    const auto Ns = static_cast<std::size_t>(N_);
    A_.assign(Ns, M::Zero(n_, n_));
    B_.assign(Ns, M::Zero(n_, m_));
    dG_.assign(Ns * static_cast<std::size_t>(m_), M::Zero(n_, n_));
    Hxx_dyn_.assign(Ns, M::Zero(n_, n_));
    Hux_dyn_.assign(Ns, M::Zero(m_, n_));
    K_.assign(Ns, M::Zero(m_, n_));
    kff_.assign(Ns, V::Zero(m_));
    lambda_.resize(n_, N_ + 1);
    costate_.resize(m_, N_);
    g_up_.resize(m_, N_);
    g_down_.resize(m_, N_);
    w_value_.resize(m_, N_);
    w_slope_.resize(m_, N_);
    w_curv_.resize(m_, N_);
    face_lo_.resize(m_, N_);
    face_hi_.resize(m_, N_);
    xarg_.resize(n_);
    uarg_.resize(m_);
    for (int j = 0; j < m_; ++j) {
      const ChannelUtility& w = p_.utility[static_cast<std::size_t>(j)];
      const UtilityPoint right = w(0.0, 1), left = w(0.0, -1);
      kink_.push_back({left.slope, left.curvature, right.slope, right.curvature});
      // 0 is a breakpoint only where W has a kink and the box straddles it.
      kinked_.push_back(right.slope > left.slope && p_.u_min(j) < 0.0 && p_.u_max(j) > 0.0);
      side_.push_back(p_.u_max(j) <= 0.0 ? -1 : 1);
    }
  }

  int N() const { return N_; }

  // One start: DDP from U0 until the KKT residual or the cost settles.
  // Returns false (and leaves `out` alone) if U0's trajectory diverges.
  bool solve(const Mat& U0, const OptimalOptions& opt, OptimalResult& out) {
    U_ = U0;
    for (int k = 0; k < N_; ++k)
      for (int j = 0; j < m_; ++j) U_(j, k) = std::clamp(U_(j, k), p_.u_min(j), p_.u_max(j));
    J_ = rollout(U_, X_);
    if (!std::isfinite(J_)) return false;
    const double rounding = 16.0 * std::numeric_limits<double>::epsilon();
    double mu = 0.0;
    double last_change = kInf, best_kkt = kInf, expected_full = 0.0;
    double pg_raw = 0.0, pg_scaled = 0.0;
    int stalled = 0, it = 0;
    bool converged = false;
    Mat U_new, X_new;
    for (;; ++it) {
      differentiate(U_);
      kkt(U_, pg_raw, pg_scaled);
      if (pg_scaled <= opt.kkt_tolerance) {
        converged = true;
        break;
      }
      // The cost has settled and the residual has stopped shrinking for
      // several iterations: the rounding floor of this problem.
      if (last_change < opt.relative_tolerance && pg_scaled > 0.5 * best_kkt) {
        if (++stalled >= kStallIterations) {
          converged = true;
          break;
        }
      } else {
        stalled = 0;
      }
      best_kkt = std::min(best_kkt, pg_scaled);
      if (it >= opt.max_iterations) break;
      dynamics_curvature(U_);
      bool accepted = false;
      while (!accepted) {
        // The exact second-order model first; where it is not convex, the
        // Gauss-Newton one; Levenberg-Marquardt damping only if that fails too.
        bool gauss_newton = false;
        double dV1 = 0.0, dV2 = 0.0;
        while (!backward(mu, gauss_newton, dV1, dV2)) {
          if (!gauss_newton) {
            gauss_newton = true;
            continue;
          }
          mu = mu == 0.0 ? kMuFirst : 10.0 * mu;
          if (mu > kMuMax) throw std::runtime_error("verify: the DDP model cannot be made convex");
        }
        expected_full = dV1 + dV2;
        double alpha = 1.0;
        for (int h = 0; h < kMaxHalvings && !accepted; ++h, alpha *= 0.5) {
          const double J_new = forward(alpha, U_new, X_new);
          const double expected = alpha * dV1 + alpha * alpha * dV2;  // predicted change
          // Armijo on the model's prediction; or, when the predicted gain is
          // below the rounding of J, the full step unless the cost visibly rises.
          accepted = (J_new < J_ && J_new - J_ <= kArmijo * std::min(expected, 0.0)) ||
                     (h == 0 && -expected <= rounding * std::abs(J_) && J_new <= J_ + rounding * std::abs(J_));
          if (accepted) {
            last_change = std::abs(J_ - J_new) / std::max(std::abs(J_new), 1e-300);
            J_ = J_new;
            U_.swap(U_new);
            X_.swap(X_new);
          }
        }
        if (accepted) {
          mu = mu <= 1e3 * kMuFirst ? 0.0 : 0.1 * mu;
        } else {
          if (-expected_full <= rounding * std::abs(J_)) break;  // nothing left to gain
          mu = mu == 0.0 ? 1e-6 : 10.0 * mu;                     // a shorter, more conservative step
          if (mu > kMuMax) break;
        }
      }
      if (!accepted) {
        converged = last_change < opt.relative_tolerance || -expected_full <= rounding * std::abs(J_);
        break;
      }
    }
    out.cost = J_;
    out.controls = U_;
    out.first_control = U_.col(0);
    out.states = X_;
    out.iterations = it;
    out.projected_gradient_norm = pg_raw;
    out.kkt_residual = pg_scaled;
    out.converged = converged;
    return true;
  }

  // Cost, states and exact one-sided gradients at U.
  Evaluation evaluate(const Mat& U) {
    Evaluation e;
    e.cost = rollout(U, X_);
    if (!std::isfinite(e.cost)) throw std::runtime_error("verify: the trajectory diverges");
    differentiate(U);
    e.states = X_;
    e.gradient_up = g_up_;
    e.gradient_down = g_down_;
    e.costate_term = costate_;
    for (int k = 0; k < N_; ++k) e.costate_term.col(k) /= discount(k);
    return e;
  }

 private:
  double discount(int k) const { return discount_[static_cast<std::size_t>(k)]; }
  M& dG(int k, int j) { return dG_[static_cast<std::size_t>(k) * m_ + j]; }

  // x_{k+1} = f(x) + g(x) u into column k + 1 of X.
  bool step(Mat& X, int k, const Mat& U) {
    xarg_ = X.col(k);
    uarg_ = U.col(k);
    X.col(k + 1) = plant_.f(xarg_) + plant_.g(xarg_) * uarg_;
    return X.col(k + 1).allFinite();
  }

  // The states of the open-loop sequence U and its cost (+inf if diverging).
  double rollout(const Mat& U, Mat& X) {
    X.resize(n_, N_ + 1);
    X.col(0) = x0_;
    for (int k = 0; k < N_; ++k)
      if (!step(X, k, U)) return kInf;
    const double J = trajectory_cost(p_, X, U);
    return std::isfinite(J) ? J : kInf;  // NOLINT(bugprone-narrowing-conversions): false positive on infinity
  }

  // Linearisation along X_, W along U, and the costate recursion
  // lambda_k = dJ/dx_k with the exact one-sided gradients dJ/du_k.
  void differentiate(const Mat& U) {
    for (int k = 0; k < N_; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      xarg_ = X_.col(k);
      B_[ks] = plant_.g(xarg_);
      A_[ks] = plant_.df_dx(xarg_);
      const std::vector<Mat> dg = plant_.dg_dx(xarg_);
      for (int j = 0; j < m_; ++j) {
        dG(k, j) = dg[static_cast<std::size_t>(j)];
        A_[ks] += dG(k, j) * U(j, k);
      }
    }
    lambda_.col(N_).setZero();
    V lam(n_), c(m_);
    for (int k = N_ - 1; k >= 0; --k) {
      const auto ks = static_cast<std::size_t>(k);
      const double d = discount(k);
      lam = lambda_.col(k + 1);
      c.noalias() = B_[ks].transpose() * lam;
      costate_.col(k) = c;
      for (int j = 0; j < m_; ++j) {
        const auto js = static_cast<std::size_t>(j);
        const UtilityPoint w = p_.utility[js](U(j, k), side_[js]);
        const double down = U(j, k) == 0.0 ? kink_[js].slope_left : w.slope;
        w_value_(j, k) = w.value;
        w_slope_(j, k) = w.slope;
        w_curv_(j, k) = w.curvature;
        g_up_(j, k) = c(j) + d * (U(j, k) == 0.0 ? kink_[js].slope_right : w.slope);
        g_down_(j, k) = c(j) + d * down;
      }
      xarg_ = X_.col(k);
      lambda_.col(k) = d * (Qs_ * xarg_) + A_[ks].transpose() * lam;
    }
  }

  // The minimum-norm element of the projected subdifferential at U: its max
  // over (k, j), raw and divided by gamma^k.
  void kkt(const Mat& U, double& pg_raw, double& pg_scaled) const {
    pg_raw = pg_scaled = 0.0;
    for (int k = 0; k < N_; ++k)
      for (int j = 0; j < m_; ++j) {
        const double u = U(j, k), up = g_up_(j, k), down = g_down_(j, k);
        double pg = 0.0;
        if (up < 0.0 && u < p_.u_max(j)) pg = -up;          // increasing u pays
        else if (down > 0.0 && u > p_.u_min(j)) pg = down;  // decreasing u pays
        pg_raw = std::max(pg_raw, pg);
        pg_scaled = std::max(pg_scaled, pg / discount(k));
      }
  }

  // lambda_{k+1}' d2 x_{k+1} / dx2 (forward differences of the Jacobian) and
  // lambda_{k+1}' d2 x_{k+1} / du dx (analytic, from dg/dx) along the trajectory.
  void dynamics_curvature(const Mat& U) {
    const double root_eps = std::sqrt(std::numeric_limits<double>::epsilon());
    V lam(n_), base(n_);
    for (int k = 0; k < N_; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      lam = lambda_.col(k + 1);
      base.noalias() = A_[ks].transpose() * lam;
      uarg_ = U.col(k);
      M& H = Hxx_dyn_[ks];
      for (int l = 0; l < n_; ++l) {
        xarg_ = X_.col(k);
        const double h = root_eps * std::max(1.0, std::abs(xarg_(l)));
        xarg_(l) += h;
        const double dx = xarg_(l) - X_(l, k);
        H.col(l) = (plant_.jacobian_x(xarg_, uarg_).transpose() * lam - base) / dx;
      }
      H = (0.5 * (H + H.transpose())).eval();
      for (int j = 0; j < m_; ++j) Hux_dyn_[ks].row(j) = lam.transpose() * dG(k, j);
    }
  }

  // The pieces of channel j's model of W at stage k around the nominal u.
  int pieces(int j, int k, Piece out[2]) const {
    const auto js = static_cast<std::size_t>(j);
    const double lo = p_.u_min(j), hi = p_.u_max(j), ub = U_(j, k);
    const Piece taylor{lo, hi, w_value_(j, k), w_slope_(j, k), w_curv_(j, k), ub};
    if (!kinked_[js]) {
      out[0] = taylor;
      return 1;
    }
    const Kink& c = kink_[js];
    if (ub > 0.0) {
      out[0] = {0.0, hi, taylor.value, taylor.slope, taylor.curvature, ub};
      out[1] = {lo, 0.0, taylor.at(0.0), c.slope_left, c.curvature_left, 0.0};
    } else if (ub < 0.0) {
      out[0] = {lo, 0.0, taylor.value, taylor.slope, taylor.curvature, ub};
      out[1] = {0.0, hi, taylor.at(0.0), c.slope_right, c.curvature_right, 0.0};
    } else {
      out[0] = {0.0, hi, 0.0, c.slope_right, c.curvature_right, 0.0};
      out[1] = {lo, 0.0, 0.0, c.slope_left, c.curvature_left, 0.0};
    }
    return 2;
  }

  // DDP backward pass. Each stage solves its control problem exactly on the
  // piecewise model (box and kink included, by coordinate minimisation);
  // channels that end on a bound or on the kink get no feedback. Returns
  // false if a stage's model is not convex.
  bool backward(double mu, bool gauss_newton, double& dV1, double& dV2) {
    M Vxx = M::Zero(n_, n_), Qxx(n_, n_), Qux(m_, n_), Quu(m_, m_), H(m_, m_), VA(n_, n_), VB(n_, m_);
    V Vx = V::Zero(n_), Qx(n_), Qu(m_), q(m_), u(m_), x(n_);
    std::vector<Piece> pieces_all(static_cast<std::size_t>(2 * m_), Piece{});
    std::vector<int> count(static_cast<std::size_t>(m_)), chosen(static_cast<std::size_t>(m_));
    std::vector<int> F;
    F.reserve(static_cast<std::size_t>(m_));
    dV1 = dV2 = 0.0;
    for (int k = N_ - 1; k >= 0; --k) {
      const auto ks = static_cast<std::size_t>(k);
      const double d = discount(k);
      const M& A = A_[ks];
      const M& B = B_[ks];
      x = X_.col(k);
      VA.noalias() = Vxx * A;
      VB.noalias() = Vxx * B;
      Qx.noalias() = d * (Qs_ * x);
      Qx.noalias() += A.transpose() * Vx;
      Qu.noalias() = B.transpose() * Vx;
      Qxx.noalias() = d * Qs_;
      Qxx.noalias() += A.transpose() * VA;
      Qux.noalias() = B.transpose() * VA;
      Quu.noalias() = B.transpose() * VB;
      if (!gauss_newton) {
        Qxx += Hxx_dyn_[ks];
        Qux += Hux_dyn_[ks];
      }
      for (int j = 0; j < m_; ++j) {
        const auto js = static_cast<std::size_t>(j);
        count[js] = pieces(j, k, &pieces_all[2 * js]);
        double c_min = pieces_all[2 * js].curvature;
        if (count[js] == 2) c_min = std::min(c_min, pieces_all[2 * js + 1].curvature);
        Quu(j, j) += mu * d * std::max(w_curv_(j, k), 1e-12);
        H.row(j) = Quu.row(j);
        H(j, j) += d * c_min;
      }
      // Convex on every combination of pieces.
      if (m_ == 1 ? !(H(0, 0) > 0.0) : Eigen::LLT<M>(H).info() != Eigen::Success) return false;

      // The stage problem by exact coordinate minimisation (one sweep for one input).
      u = U_.col(k);
      for (int sweep = 0; sweep < (m_ == 1 ? 1 : 200); ++sweep) {
        double moved = 0.0;
        for (int j = 0; j < m_; ++j) {
          const auto js = static_cast<std::size_t>(j);
          const double ub = U_(j, k), a = Quu(j, j);
          double b = Qu(j);
          for (int i = 0; i < m_; ++i)
            if (i != j) b += Quu(j, i) * (u(i) - U_(i, k));
          double best = kInf, best_u = u(j);
          int best_p = 0;
          for (int c = 0; c < count[js]; ++c) {
            const Piece& pc = pieces_all[2 * js + static_cast<std::size_t>(c)];
            double v = (a * ub - b - d * pc.slope + d * pc.curvature * pc.ref) / (a + d * pc.curvature);
            v = std::clamp(v, pc.lo, pc.hi);
            const double val = 0.5 * a * (v - ub) * (v - ub) + b * (v - ub) + d * pc.at(v);
            if (val < best) best = val, best_u = v, best_p = c;
          }
          moved = std::max(moved, std::abs(best_u - u(j)));
          u(j) = best_u;
          chosen[js] = best_p;
        }
        if (moved <= 1e-15 * (1.0 + u.template lpNorm<Eigen::Infinity>())) break;
      }

      // The quadratic piece the solution lies on, and who keeps feedback.
      F.clear();
      for (int j = 0; j < m_; ++j) {
        const auto js = static_cast<std::size_t>(j);
        const Piece& pc = pieces_all[2 * js + static_cast<std::size_t>(chosen[js])];
        H.row(j) = Quu.row(j);
        H(j, j) += d * pc.curvature;
        q(j) = Qu(j) + d * pc.slope_at(U_(j, k));
        const bool on_bound = u(j) == p_.u_min(j) || u(j) == p_.u_max(j) || (kinked_[js] && u(j) == 0.0);
        if (!on_bound) F.push_back(j);
        // The forward pass keeps the feedback on this piece (W's model is
        // wrong across the kink), unless the stage switched sides.
        const bool switched = U_(j, k) < pc.lo || U_(j, k) > pc.hi;
        face_lo_(j, k) = switched ? p_.u_min(j) : pc.lo;
        face_hi_(j, k) = switched ? p_.u_max(j) : pc.hi;
      }
      V& kf = kff_[ks];
      M& K = K_[ks];
      kf = u - U_.col(k);
      K.setZero();
      if (!F.empty()) {
        const int f = static_cast<int>(F.size());
        M HF(f, f), QuxF(f, n_);
        for (int a = 0; a < f; ++a) {
          const int ja = F[static_cast<std::size_t>(a)];
          QuxF.row(a) = Qux.row(ja);
          for (int b = 0; b < f; ++b) HF(a, b) = H(ja, F[static_cast<std::size_t>(b)]);
        }
        Eigen::LLT<M> llt(HF);
        if (llt.info() != Eigen::Success) return false;
        const M KF = -llt.solve(QuxF);
        for (int a = 0; a < f; ++a) K.row(F[static_cast<std::size_t>(a)]) = KF.row(a);
      }
      if (!kf.allFinite() || !K.allFinite()) return false;
      const V Hk = H * kf;
      dV1 += kf.dot(q);
      dV2 += 0.5 * kf.dot(Hk);
      Vx = Qx;
      Vx.noalias() += K.transpose() * (Hk + q);
      Vx.noalias() += Qux.transpose() * kf;
      const M KtQux = K.transpose() * Qux;
      Vxx = Qxx;
      Vxx.noalias() += K.transpose() * (H * K);
      Vxx += KtQux + KtQux.transpose();
      Vxx = (0.5 * (Vxx + Vxx.transpose())).eval();
    }
    return true;
  }

  // DDP forward pass: u = u_bar + alpha k + K (x - x_bar), on the stage's piece.
  double forward(double alpha, Mat& U, Mat& X) {
    U.resize(m_, N_);
    X.resize(n_, N_ + 1);
    X.col(0) = x0_;
    V u(m_), dx(n_);
    for (int k = 0; k < N_; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      dx = X.col(k) - X_.col(k);
      u = U_.col(k) + alpha * kff_[ks];
      u.noalias() += K_[ks] * dx;
      for (int j = 0; j < m_; ++j) u(j) = std::clamp(u(j), face_lo_(j, k), face_hi_(j, k));
      U.col(k) = u;
      if (!step(X, k, U)) return kInf;
    }
    const double J = trajectory_cost(p_, X, U);
    return std::isfinite(J) ? J : kInf;  // NOLINT(bugprone-narrowing-conversions): false positive on infinity
  }

  const sim::Plant& plant_;
  const Problem& p_;
  const Vec x0_;
  const int n_, m_, N_;
  std::vector<double> discount_;
  std::vector<Kink> kink_;
  std::vector<bool> kinked_;
  std::vector<int> side_;  // which one-sided W to use at u = 0 off the kink
  M Qs_;
  Mat U_, X_;
  double J_ = 0.0;
  std::vector<M> A_, B_, dG_, Hxx_dyn_, Hux_dyn_, K_;
  std::vector<V> kff_;
  Mat lambda_, costate_, g_up_, g_down_, w_value_, w_slope_, w_curv_, face_lo_, face_hi_;
  Vec xarg_, uarg_;  // plant-call arguments, sized once
};

// Discounted LQR gain of (A, B, Q, R): P = Q + g A'PA - g^2 A'PB (R + g B'PB)^-1 B'PA,
// K = g (R + g B'PB)^-1 B'PA. Returns false if the iteration does not settle.
bool discounted_lqr(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, double gamma, Mat& K) {
  Mat P = Q;
  for (int i = 0; i < 100000; ++i) {
    const Mat BtPA = B.transpose() * P * A;
    const Mat G = R + gamma * B.transpose() * P * B;
    const Mat Kn = gamma * G.ldlt().solve(BtPA);
    Mat Pn = Q + gamma * A.transpose() * P * A - gamma * BtPA.transpose() * Kn;
    Pn = (0.5 * (Pn + Pn.transpose())).eval();
    if (!Pn.allFinite()) return false;
    const double change = (Pn - P).lpNorm<Eigen::Infinity>();
    P.swap(Pn);
    K = Kn;
    if (change <= 1e-13 * std::max(1.0, P.lpNorm<Eigen::Infinity>())) return K.allFinite();
  }
  return false;
}

bool small(const sim::Plant& plant) { return plant.n() <= kSmall && plant.m() <= kSmall; }

template <int Max>
OptimalResult optimise(const sim::Plant& plant, const Problem& problem, const Vec& x0, const OptimalOptions& options) {
  const int n = plant.n(), m = plant.m();
  const int N = horizon(problem.gamma);

  // Starts: zero control, then shootings of clipped discounted-LQR feedbacks
  // of the linearisation at the origin.
  std::vector<Mat> starts{Mat::Zero(m, N)};
  const Vec origin = Vec::Zero(n);
  const Mat A0 = plant.df_dx(origin);
  const Mat B0 = plant.g(origin);
  const Mat Qsym = 0.5 * (problem.Q + problem.Q.transpose());
  Vec r_nominal(m);
  for (int j = 0; j < m; ++j)
    r_nominal(j) = std::max(0.5 * problem.utility[static_cast<std::size_t>(j)](0.0, 1).curvature, 1e-9);
  for (double scale : options.lqr_start_r_scales) {
    Mat K;
    if (!discounted_lqr(A0, B0, Qsym, Mat((scale * r_nominal).asDiagonal()), problem.gamma, K)) continue;
    Mat U(m, N);
    Vec x = x0;
    bool finite = true;
    for (int k = 0; k < N && finite; ++k) {
      Vec u = -K * x;
      for (int j = 0; j < m; ++j) u(j) = std::clamp(u(j), problem.u_min(j), problem.u_max(j));
      U.col(k) = u;
      x = plant.step(x, u);
      finite = x.allFinite();
    }
    if (finite) starts.push_back(U);
  }

  OptimalResult best;
  bool have = false;
  int total = 0;
  std::vector<double> costs;
  Solver<Max> solver(plant, problem, x0);
  for (std::size_t i = 0; i < starts.size(); ++i) {
    OptimalResult r;
    if (!solver.solve(starts[i], options, r)) {
      costs.push_back(kInf);  // this start's trajectory diverges
      continue;
    }
    total += r.iterations;
    costs.push_back(r.cost);
    if (!have || r.cost < best.cost) {
      best = std::move(r);
      best.start = static_cast<int>(i);
      have = true;
    }
  }
  if (!have) throw std::runtime_error("verify: every start's trajectory diverges");
  best.total_iterations = total;
  best.start_costs = costs;
  return best;
}

}  // namespace

namespace detail {

void check_problem(const sim::Plant& plant, const Problem& p, const Vec& x0) {
  const int n = plant.n(), m = plant.m();
  if (n < 1 || m < 1) throw std::invalid_argument("verify: the plant needs states and inputs");
  if (p.Q.rows() != n || p.Q.cols() != n)
    throw std::invalid_argument("verify: Q must be " + std::to_string(n) + " x " + std::to_string(n));
  if (!p.Q.allFinite()) throw std::invalid_argument("verify: Q is not finite");
  if (static_cast<int>(p.utility.size()) != m)
    throw std::invalid_argument("verify: need one utility per input (" + std::to_string(m) + ")");
  for (const ChannelUtility& w : p.utility)
    if (!w) throw std::invalid_argument("verify: empty utility");
  if (p.u_min.size() != m || p.u_max.size() != m)
    throw std::invalid_argument("verify: u_min and u_max must have " + std::to_string(m) + " entries");
  for (int j = 0; j < m; ++j)
    if (!(p.u_min(j) <= p.u_max(j)))
      throw std::invalid_argument("verify: u_min must not exceed u_max on channel " + std::to_string(j));
  if (x0.size() != n) throw std::invalid_argument("verify: x0 must have " + std::to_string(n) + " entries");
  if (!x0.allFinite()) throw std::invalid_argument("verify: x0 is not finite");
  horizon(p.gamma);
}

}  // namespace detail

int horizon(double gamma) {
  if (!(gamma > 0.0 && gamma < 1.0))
    throw std::invalid_argument("verify: gamma must lie in (0, 1) for a finite horizon, got " + number_text(gamma));
  int N = 0;
  for (double p = 1.0; p >= kHorizonThreshold; p *= gamma) ++N;
  return N;
}

Evaluation evaluate(const sim::Plant& plant, const Problem& problem, const Vec& x0, const Mat& controls) {
  detail::check_problem(plant, problem, x0);
  const int N = horizon(problem.gamma);
  if (controls.rows() != plant.m() || controls.cols() != N)
    throw std::invalid_argument("verify: controls must be m x N = " + std::to_string(plant.m()) + " x " +
                                std::to_string(N));
  if (small(plant)) return Solver<kSmall>(plant, problem, x0).evaluate(controls);
  return Solver<Eigen::Dynamic>(plant, problem, x0).evaluate(controls);
}

OptimalResult optimal_cost(const sim::Plant& plant, const Problem& problem, const Vec& x0,
                           const OptimalOptions& options) {
  detail::check_problem(plant, problem, x0);
  if (options.max_iterations < 1) throw std::invalid_argument("verify: max_iterations must be >= 1");
  for (double scale : options.lqr_start_r_scales)
    if (!(scale > 0.0) || !std::isfinite(scale))
      throw std::invalid_argument("verify: LQR start scales must be positive");
  if (!(options.kkt_tolerance >= 0.0) || !(options.relative_tolerance >= 0.0))
    throw std::invalid_argument("verify: tolerances must be non-negative");
  if (small(plant)) return optimise<kSmall>(plant, problem, x0, options);
  return optimise<Eigen::Dynamic>(plant, problem, x0, options);
}

double trajectory_cost(const Problem& problem, const Mat& states, const Mat& controls) {
  const int N = horizon(problem.gamma);
  const Eigen::Index n = problem.Q.rows();
  const auto m = static_cast<Eigen::Index>(problem.utility.size());
  if (states.rows() != n || controls.rows() != m)
    throw std::invalid_argument("verify: trajectory has the wrong number of states or inputs");
  if (states.cols() < N || controls.cols() < N)
    throw std::invalid_argument("verify: a trajectory needs at least N = " + std::to_string(N) +
                                " stages for gamma = " + number_text(problem.gamma));
  if (!states.leftCols(N).allFinite() || !controls.leftCols(N).allFinite()) return kInf;
  Sum J;
  double d = 1.0;
  for (int k = 0; k < N; ++k, d *= problem.gamma) {
    J.add(d * states.col(k).dot(problem.Q * states.col(k)));
    for (Eigen::Index j = 0; j < m; ++j)
      J.add(d * problem.utility[static_cast<std::size_t>(j)](controls(j, k), 1).value);
  }
  const double v = J.value();
  return std::isnan(v) ? kInf : v;  // NOLINT(bugprone-narrowing-conversions): false positive on infinity
}

}  // namespace adp::verify
