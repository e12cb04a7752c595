#include "adp/trainer/identify.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "adp/format.hpp"

namespace adp::trainer {

namespace {

std::string shape(const Eigen::MatrixXd& M) { return std::to_string(M.rows()) + " x " + std::to_string(M.cols()); }

void require_finite(const Eigen::MatrixXd& M, const char* name) {
  if (M.allFinite()) return;
  for (Eigen::Index k = 0; k < M.cols(); ++k)
    for (Eigen::Index i = 0; i < M.rows(); ++i)
      if (!std::isfinite(M(i, k)))
        throw std::invalid_argument(std::string("identification data: ") + name + " has a NaN or Inf at row " +
                                    std::to_string(i) + ", sample " + std::to_string(k));
}

void check_log(const Eigen::MatrixXd& X, const Eigen::MatrixXd* V, const Eigen::MatrixXd& U,
               const Eigen::MatrixXd& Xnext, Eigen::Index min_samples) {
  const Eigen::Index N = X.cols();
  if (X.rows() < 1) throw std::invalid_argument("identification data: the state X has no rows");
  if (U.rows() < 1) throw std::invalid_argument("identification data: the output U has no rows");
  if (Xnext.rows() != X.rows() || Xnext.cols() != N)
    throw std::invalid_argument("identification data: Xnext is " + shape(Xnext) + ", X is " + shape(X));
  if (U.cols() != N) throw std::invalid_argument("identification data: U is " + shape(U) + ", X is " + shape(X));
  if (V && (V->rows() != U.rows() || V->cols() != N))
    throw std::invalid_argument("identification data: V is " + shape(*V) + ", U is " + shape(U));
  if (N < min_samples)
    throw std::invalid_argument("identification data: " + std::to_string(N) + " samples, need at least " +
                                std::to_string(min_samples));
  require_finite(X, "X");
  if (V) require_finite(*V, "V");
  require_finite(U, "U");
  require_finite(Xnext, "Xnext");
}

Eigen::VectorXd row_rms(const Eigen::MatrixXd& M) {
  return (M.array().square().rowwise().sum() / static_cast<double>(M.cols())).sqrt().matrix();
}

}  // namespace

ModelNet::ModelNet(Network net, int m, Eigen::VectorXd in_offset, Eigen::VectorXd in_scale, Eigen::VectorXd out_offset,
                   Eigen::VectorXd out_scale)
    : net_(std::move(net)),
      n_(net_.out()),
      m_(m),
      in_offset_(std::move(in_offset)),
      in_scale_(std::move(in_scale)),
      out_offset_(std::move(out_offset)),
      out_scale_(std::move(out_scale)) {
  if (m < 1 || net_.in() != n_ + m)
    throw std::invalid_argument("model network must be (n+m)-h-n; got " + std::to_string(net_.in()) + "-" +
                                std::to_string(net_.hidden()) + "-" + std::to_string(net_.out()) +
                                " with m = " + std::to_string(m));
  if (in_offset_.size() != n_ + m_ || in_scale_.size() != n_ + m_ || out_offset_.size() != n_ ||
      out_scale_.size() != n_)
    throw std::invalid_argument("model normalisation vectors have the wrong sizes");
  if (!in_offset_.allFinite() || !in_scale_.allFinite() || !out_offset_.allFinite() || !out_scale_.allFinite() ||
      (in_scale_.array() == 0).any() || (out_scale_.array() == 0).any())
    throw std::invalid_argument("model normalisation must be finite with non-zero scales");
}

Eigen::MatrixXd ModelNet::predict_batch(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U) const {
  if (X.rows() != n_ || U.rows() != m_ || U.cols() != X.cols())
    throw std::invalid_argument("model input must be " + std::to_string(n_) + " x N states and " + std::to_string(m_) +
                                " x N outputs; got " + shape(X) + " and " + shape(U));
  Eigen::MatrixXd Z(n_ + m_, X.cols());
  Z << X, U;
  Z = ((Z.colwise() - in_offset_).array().colwise() * in_scale_.array()).matrix();
  const Eigen::MatrixXd D = net_.forward_batch(Z);
  return X + ((D.array().colwise() * out_scale_.array()).colwise() + out_offset_.array()).matrix();
}

Eigen::VectorXd ModelNet::predict(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const {
  return predict_batch(Eigen::MatrixXd(x), Eigen::MatrixXd(u)).col(0);
}

Eigen::MatrixXd ModelNet::jacobian(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const {
  if (x.size() != n_ || u.size() != m_) throw std::invalid_argument("model Jacobian: wrong x or u size");
  Eigen::VectorXd z(n_ + m_);
  z << x, u;
  z = ((z - in_offset_).array() * in_scale_.array()).matrix();
  Eigen::MatrixXd J = out_scale_.asDiagonal() * net_.input_jacobian(z) * in_scale_.asDiagonal();
  J.leftCols(n_) += Eigen::MatrixXd::Identity(n_, n_);
  return J;
}

Eigen::MatrixXd ModelNet::jacobian_u(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const {
  return jacobian(x, u).rightCols(m_);
}

Eigen::MatrixXd ModelNet::jacobian_x(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const {
  return jacobian(x, u).leftCols(n_);
}

namespace {

double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// The transitions whose residual R = x_next - F(x, u) lies beyond `sigmas`
// robust standard deviations of its state and beyond half the state's RMS
// increment (ModelIdentifyOptions::outlier_sigmas).
std::vector<Eigen::Index> far_off(const Eigen::MatrixXd& R, const Eigen::MatrixXd& X, const Eigen::MatrixXd& Xnext,
                                  double sigmas) {
  const Eigen::VectorXd inc = row_rms(Xnext - X);
  std::vector<char> far(static_cast<std::size_t>(X.cols()), 0);
  for (Eigen::Index i = 0; i < R.rows(); ++i) {
    std::vector<double> r(static_cast<std::size_t>(R.cols()));
    for (Eigen::Index k = 0; k < R.cols(); ++k) r[static_cast<std::size_t>(k)] = R(i, k);
    const double mid = median(r);
    for (double& x : r) x = std::abs(x - mid);
    const double limit = std::max(sigmas * 1.4826 * median(r), 0.5 * inc(i));
    for (Eigen::Index k = 0; k < R.cols(); ++k)
      if (std::abs(R(i, k) - mid) > limit) far[static_cast<std::size_t>(k)] = 1;
  }
  std::vector<Eigen::Index> out;
  for (Eigen::Index k = 0; k < X.cols(); ++k)
    if (far[static_cast<std::size_t>(k)]) out.push_back(k);
  return out;
}

// The model fitted again without the transitions `drop` (rising), which
// the result lists; a run keeps its blocks, a chain is cut where a
// transition is left out.
ModelIdentification without(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U, const Eigen::MatrixXd& Xnext,
                            const ModelIdentifyOptions& opt, const std::vector<Eigen::Index>& drop) {
  const Eigen::Index N = X.cols(), kept = N - static_cast<Eigen::Index>(drop.size());
  std::vector<char> out_of(static_cast<std::size_t>(N), 0);
  for (const Eigen::Index k : drop) out_of[static_cast<std::size_t>(k)] = 1;
  Eigen::MatrixXd Xs(X.rows(), kept), Us(U.rows(), kept), Ns(X.rows(), kept);
  ModelIdentifyOptions o = opt;
  o.outlier_sigmas = 0;
  o.run.clear();
  o.chained.clear();
  Eigen::Index c = 0;
  for (Eigen::Index k = 0; k < N; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    if (out_of[ks]) continue;
    Xs.col(c) = X.col(k);
    Us.col(c) = U.col(k);
    Ns.col(c) = Xnext.col(k);
    if (!opt.run.empty()) o.run.push_back(opt.run[ks]);
    if (!opt.chained.empty()) o.chained.push_back(static_cast<char>(opt.chained[ks] && k + 1 < N && !out_of[ks + 1]));
    ++c;
  }
  ModelIdentification m = identify_model(Xs, Us, Ns, o);
  m.outliers = drop;
  return m;
}

}  // namespace

ModelIdentification identify_model(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U, const Eigen::MatrixXd& Xnext,
                                   const ModelIdentifyOptions& opt) {
  check_log(X, nullptr, U, Xnext, 2);
  if (!(opt.holdout_fraction > 0 && opt.holdout_fraction < 1))
    throw std::invalid_argument("model identification: holdout_fraction must be in (0, 1)");
  const Eigen::Index N = X.cols();
  const int n = static_cast<int>(X.rows()), m = static_cast<int>(U.rows());
  const Eigen::Index n_hold =
      std::clamp<Eigen::Index>(static_cast<Eigen::Index>(std::llround(opt.holdout_fraction * static_cast<double>(N))),
                               1, N - 1);
  const Eigen::Index n_train = N - n_hold;

  if (!opt.run.empty() && static_cast<Eigen::Index>(opt.run.size()) != N)
    throw std::invalid_argument("model identification: run has " + std::to_string(opt.run.size()) + " entries for " +
                                std::to_string(N) + " transitions");
  if (!opt.chained.empty() && static_cast<Eigen::Index>(opt.chained.size()) != N)
    throw std::invalid_argument("model identification: chained has " + std::to_string(opt.chained.size()) +
                                " entries for " + std::to_string(N) + " transitions");
  std::mt19937_64 rng(opt.split_seed);
  std::vector<Eigen::Index> order(static_cast<std::size_t>(N));
  for (Eigen::Index k = 0; k < N; ++k) order[static_cast<std::size_t>(k)] = k;
  bool single = true;
  for (std::size_t k = 1; k < opt.run.size() && single; ++k) single = opt.run[k] != opt.run[k - 1];
  std::string split = "rows";
  Eigen::Index blocks_held = 0;
  Eigen::Index n_hold_used = n_hold;
  if (single) {
    // Shuffled split; the same seed gives the same split.
    for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[static_cast<std::size_t>(rng() % i)]);
  } else {
    // Runs cut into contiguous blocks; whole blocks, shuffled, are held
    // out until the held-out share is reached.
    const Eigen::Index B = opt.holdout_block > 0 ? opt.holdout_block : std::max<Eigen::Index>(20, N / 50);
    std::vector<std::pair<Eigen::Index, Eigen::Index>> blocks;  // [begin, end)
    for (Eigen::Index k = 0; k < N;) {
      Eigen::Index e = k + 1;
      while (e < N && e - k < B && opt.run[static_cast<std::size_t>(e)] == opt.run[static_cast<std::size_t>(k)]) ++e;
      blocks.emplace_back(k, e);
      k = e;
    }
    for (std::size_t i = blocks.size(); i > 1; --i)
      std::swap(blocks[i - 1], blocks[static_cast<std::size_t>(rng() % i)]);
    std::vector<char> held(static_cast<std::size_t>(N), 0);
    Eigen::Index taken = 0;
    for (const auto& [b, e] : blocks) {
      if (taken >= n_hold) break;
      if (e - b >= N - taken) continue;  // keep something to train on
      for (Eigen::Index k = b; k < e; ++k) held[static_cast<std::size_t>(k)] = 1;
      taken += e - b;
      ++blocks_held;
    }
    if (taken == 0 || taken >= N)
      throw std::invalid_argument(
          "model identification: the log's runs cannot be split into training and held-out "
          "blocks (" +
          std::to_string(blocks.size()) + " blocks)");
    std::size_t a = 0;
    for (Eigen::Index k = 0; k < N; ++k)
      if (held[static_cast<std::size_t>(k)]) order[a++] = k;
    for (Eigen::Index k = 0; k < N; ++k)
      if (!held[static_cast<std::size_t>(k)]) order[a++] = k;
    n_hold_used = taken;
    split = "blocks";
  }
  const Eigen::Index n_hold_final = n_hold_used, n_train_final = N - n_hold_used;
  Eigen::MatrixXd Z(n + m, N), D(n, N);
  Z << X, U;
  D = Xnext - X;
  auto take = [&](const Eigen::MatrixXd& M, Eigen::Index from, Eigen::Index count) {
    Eigen::MatrixXd out(M.rows(), count);
    for (Eigen::Index c = 0; c < count; ++c) out.col(c) = M.col(order[static_cast<std::size_t>(from + c)]);
    return out;
  };
  const Eigen::MatrixXd Z_hold = take(Z, 0, n_hold_final), D_hold = take(D, 0, n_hold_final);
  const Eigen::MatrixXd Z_train = take(Z, n_hold_final, n_train_final), D_train = take(D, n_hold_final, n_train_final);

  // Normalisation from the training part only.
  const Eigen::VectorXd in_offset = Z_train.rowwise().mean();
  Eigen::VectorXd in_scale = row_rms(Z_train.colwise() - in_offset);
  for (Eigen::Index i = 0; i < in_scale.size(); ++i) in_scale(i) = in_scale(i) > 1e-12 ? 1.0 / in_scale(i) : 1.0;
  const Eigen::VectorXd out_offset = D_train.rowwise().mean();
  Eigen::VectorXd out_scale = row_rms(D_train.colwise() - out_offset);
  for (Eigen::Index i = 0; i < out_scale.size(); ++i) out_scale(i) = out_scale(i) > 1e-12 ? out_scale(i) : 1.0;

  auto normalise = [&](const Eigen::MatrixXd& Zs, const Eigen::MatrixXd& Ds) {
    Samples s;
    s.inputs = ((Zs.colwise() - in_offset).array().colwise() * in_scale.array()).matrix();
    s.targets = ((Ds.colwise() - out_offset).array().colwise() / out_scale.array()).matrix();
    return s;
  };
  const Samples train = normalise(Z_train, D_train), hold = normalise(Z_hold, D_hold);

  Network net(n + m, opt.hidden, n, Activation::Identity);
  net.init_uniform(opt.init_seed);
  const FitReport fit = fit_levenberg_marquardt(net, train, opt.lm, &hold);

  ModelNet model(std::move(net), m, in_offset, in_scale, out_offset, out_scale);
  const Eigen::MatrixXd X_hold = Z_hold.topRows(n), U_hold = Z_hold.bottomRows(m);
  const Eigen::MatrixXd E = model.predict_batch(X_hold, U_hold) - (X_hold + D_hold);
  const Eigen::VectorXd err = row_rms(E), inc = row_rms(D_hold);
  const double err_total = std::sqrt(err.squaredNorm() / n), inc_total = std::sqrt(inc.squaredNorm() / n);
  const Eigen::VectorXd unknown = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
  ModelIdentification out{std::move(model),
                          fit,
                          n_train_final,
                          n_hold_final,
                          err,
                          inc,
                          err_total,
                          inc_total,
                          split,
                          blocks_held,
                          unknown,
                          unknown,
                          std::numeric_limits<double>::quiet_NaN(),
                          0,
                          {}};
  (void)n_train;

  // Every transition's residual: for the outliers and the noise floor.
  const Eigen::MatrixXd R = Xnext - out.net.predict_batch(X, U);
  // A first fit pulled by an outlier is off elsewhere too: what the fit
  // without the candidates still leaves far off is what is left out.
  const auto few = [&](const std::vector<Eigen::Index>& far) {
    return !far.empty() && static_cast<double>(far.size()) <= opt.outlier_share * static_cast<double>(N);
  };
  if (opt.outlier_sigmas > 0) {
    const std::vector<Eigen::Index> far = far_off(R, X, Xnext, opt.outlier_sigmas);
    if (few(far)) {
      ModelIdentification refit = without(X, U, Xnext, opt, far);
      const std::vector<Eigen::Index> still =
          far_off(Xnext - refit.net.predict_batch(X, U), X, Xnext, opt.outlier_sigmas);
      if (still == far) return refit;
      if (few(still)) return without(X, U, Xnext, opt, still);
    }
  }

  // The noise floor from the chained transitions' residuals.
  std::vector<Eigen::Index> pairs;
  for (std::size_t k = 0; k + 1 < opt.chained.size(); ++k)
    if (opt.chained[k]) pairs.push_back(static_cast<Eigen::Index>(k));
  out.noise_pairs = static_cast<Eigen::Index>(pairs.size());
  if (out.noise_pairs >= kNoiseMinPairs) {
    Eigen::VectorXd cross = Eigen::VectorXd::Zero(n), jdiag = Eigen::VectorXd::Zero(n);
    Eigen::MatrixXd j2 = Eigen::MatrixXd::Zero(n, n);
    for (const Eigen::Index k : pairs) {
      const Eigen::MatrixXd J = out.net.jacobian_x(X.col(k + 1), U.col(k + 1));
      cross += R.col(k).cwiseProduct(R.col(k + 1));
      jdiag += J.diagonal();
      j2 += J.cwiseAbs2();
    }
    j2 /= static_cast<double>(pairs.size());
    Eigen::VectorXd var(n);
    for (int i = 0; i < n; ++i) var(i) = jdiag(i) > 0 ? std::max(0.0, -cross(i) / jdiag(i)) : 0.0;
    out.sensor_noise = var.cwiseSqrt();
    out.noise_floor = (var + j2 * var).cwiseSqrt();
    out.noise_floor_total = std::sqrt(out.noise_floor.squaredNorm() / n);
  }
  return out;
}

Identification identify(const Eigen::MatrixXd& X, const Eigen::MatrixXd& V, const Eigen::MatrixXd& U,
                        const Eigen::MatrixXd& Xnext, const IdentifyOptions& opt) {
  check_log(X, &V, U, Xnext, std::max(opt.min_samples, 2));
  const Eigen::Index m = U.rows();
  if (opt.r_diag.size() != m)
    throw std::invalid_argument("identification: r_diag needs " + std::to_string(m) + " entries (R_jj per input)");
  if (!opt.r_diag.allFinite() || (opt.r_diag.array() <= 0).any())
    throw std::invalid_argument("identification: every R_jj must be positive");
  for (const Eigen::VectorXd* lim : {&opt.command_min, &opt.command_max})
    if (lim->size() != 0 && lim->size() != m)
      throw std::invalid_argument("identification: command limits need " + std::to_string(m) + " entries");

  std::vector<DeadZoneIdentification> dead_zone;
  for (Eigen::Index j = 0; j < m; ++j) {
    const Eigen::VectorXd v = V.row(j).transpose(), u = U.row(j).transpose();
    const double lo = v.minCoeff(), hi = v.maxCoeff(), slack = 0.02 * (hi - lo);
    const double vmin = opt.command_min.size() ? opt.command_min(j) : lo;
    const double vmax = opt.command_max.size() ? opt.command_max(j) : hi;
    if (vmin < lo - slack || vmax > hi + slack) {
      // Outputs that span the command limits where the commands do not: the
      // columns were most likely swapped.
      const double ulo = u.minCoeff(), uhi = u.maxCoeff(), uslack = 0.02 * (uhi - ulo);
      if (opt.command_min.size() && opt.command_max.size() && vmin >= ulo - uslack && vmax <= uhi + uslack)
        throw std::invalid_argument("identification: " + channel_columns(static_cast<int>(j)) +
                                    ": its commands span only [" + number_text(lo) + ", " + number_text(hi) +
                                    "] of the command limits [" + number_text(vmin) + ", " + number_text(vmax) +
                                    "] while its outputs u span [" + number_text(ulo) + ", " + number_text(uhi) +
                                    "]: are the v and u columns swapped?");
      throw std::invalid_argument("identification: command limits [" + number_text(vmin) + ", " + number_text(vmax) +
                                  "] of " + channel_columns(static_cast<int>(j)) +
                                  " reach beyond the logged commands [" + number_text(lo) + ", " + number_text(hi) +
                                  "] by more than 2% of their range (the inverse table would be extrapolated "
                                  "there): log commands out to the limits, or set the limits to what was logged");
    }
    dead_zone.push_back(identify_dead_zone(v, u, vmin, vmax, opt.r_diag(j), opt.dead_zone, static_cast<int>(j)));
  }
  bool noisy = false;
  for (const auto& d : dead_zone) noisy = noisy || !d.exact;
  if (!noisy) return Identification{std::move(dead_zone), identify_model(X, U, Xnext, opt.model), false};
  Eigen::MatrixXd U_hat(U.rows(), U.cols());
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index k = 0; k < U.cols(); ++k)
      U_hat(j, k) = dead_zone[static_cast<std::size_t>(j)].model.output(V(j, k));
  return Identification{std::move(dead_zone), identify_model(X, U_hat, Xnext, opt.model), true};
}

}  // namespace adp::trainer
