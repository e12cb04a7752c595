// labels: unit
// The trainer's least-squares optimisers on small regressions: each lowers
// the cost, Levenberg-Marquardt reaches a tight fit, sample weights and
// early stopping do what they say, and every fit is bit-identical on rerun.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <stdexcept>

#include "adp/trainer/network.hpp"
#include "adp/trainer/optimise.hpp"

using namespace adp::trainer;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr double kPi = 3.14159265358979323846;

// y = sin(x) on an even grid of [-pi, pi].
Samples sine(int count) {
  Samples s;
  s.inputs.resize(1, count);
  s.targets.resize(1, count);
  for (int k = 0; k < count; ++k) {
    const double x = -kPi + 2 * kPi * k / (count - 1);
    s.inputs(0, k) = x;
    s.targets(0, k) = std::sin(x);
  }
  return s;
}

Network fresh(int hidden, Activation out = Activation::Identity, std::uint64_t seed = 3) {
  Network net(1, hidden, 1, out);
  net.init_uniform(seed);
  return net;
}

// Uniform noise in [-a, a] from a fixed seed.
VectorXd noise(Eigen::Index n, double a, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  VectorXd e(n);
  for (Eigen::Index k = 0; k < n; ++k) e(k) = a * (2.0 * static_cast<double>(rng() >> 11) * 0x1.0p-53 - 1.0);
  return e;
}

}  // namespace

TEST_CASE("gradient descent (the paper's rule, lr 0.05) lowers the cost", "[optimisers]") {
  const Samples data = sine(60);
  SECTION("online, per sample") {
    Network net = fresh(8);
    GradientDescentOptions opt;  // learning rate 0.05, online
    opt.epochs = 300;
    const FitReport r = fit_gradient_descent(net, data, opt);
    CHECK(r.iterations == 300);
    CHECK(r.stop == StopReason::MaxIterations);
    CHECK(r.train_rms == Approx(rms_error(net, data)).epsilon(1e-14));
    CHECK(r.train_rms < 0.2 * r.initial_train_rms);
    CHECK(r.train_rms < 0.08);
  }
  SECTION("full batch") {
    Network net = fresh(8);
    GradientDescentOptions opt;
    opt.online = false;
    opt.learning_rate = 0.2;
    opt.epochs = 2000;
    const FitReport r = fit_gradient_descent(net, data, opt);
    CHECK(r.train_rms < 0.5 * r.initial_train_rms);
  }
}

TEST_CASE("Adam lowers the cost, full batch and mini-batch", "[optimisers]") {
  const Samples data = sine(80);
  for (const int batch : {0, 16}) {
    INFO("batch size " << batch);
    Network net = fresh(8);
    AdamOptions opt;
    opt.batch_size = batch;
    opt.epochs = batch == 0 ? 1500 : 300;
    const FitReport r = fit_adam(net, data, opt);
    CHECK(r.train_rms < 0.1 * r.initial_train_rms);
    CHECK(r.train_rms < 0.05);
  }
}

TEST_CASE("Levenberg-Marquardt reaches a tight fit", "[optimisers]") {
  const Samples data = sine(100);
  Network net = fresh(8);
  LevenbergMarquardtOptions opt;
  opt.max_iterations = 300;
  const FitReport r = fit_levenberg_marquardt(net, data, opt);
  INFO("iterations " << r.iterations << ", stop " << to_string(r.stop) << ", rms " << r.train_rms);
  CHECK(r.train_rms < 1e-4);
  CHECK(r.train_rms < 1e-3 * r.initial_train_rms);
  CHECK(r.holdout_rms == -1.0);
  // Off-grid points: the fit generalises, it does not just interpolate.
  for (const double x : {-2.9, -1.234, 0.05, 1.777, 3.0})
    CHECK(net.forward(VectorXd::Constant(1, x))(0) == Approx(std::sin(x)).margin(1e-3));
}

TEST_CASE("Levenberg-Marquardt fits a logistic-output network", "[optimisers]") {
  // A critic-like target in (0, 1).
  Samples data = sine(80);
  data.targets = (0.5 + 0.3 * data.targets.array().cos()).matrix();
  Network net = fresh(8, Activation::Logistic, 21);
  const FitReport r = fit_levenberg_marquardt(net, data, LevenbergMarquardtOptions{});
  INFO("iterations " << r.iterations << ", stop " << to_string(r.stop));
  CHECK(r.train_rms < 1e-3);
  CHECK(r.train_rms < 0.01 * r.initial_train_rms);
}

TEST_CASE("zero-weight samples do not pull the fit", "[optimisers]") {
  Samples data = sine(120);
  data.weights = VectorXd::Ones(120);
  for (int k = 0; k < 120; k += 3) {
    data.targets(0, k) += 5.0;  // corrupted, and ignored
    data.weights(k) = 0.0;
  }
  Network net = fresh(8);
  const FitReport r = fit_levenberg_marquardt(net, data, LevenbergMarquardtOptions{});
  CHECK(r.train_rms < 1e-4);  // weighted RMS: only the clean samples count
  for (int k = 0; k < 120; k += 3)
    CHECK(net.forward(data.inputs.col(k))(0) == Approx(std::sin(data.inputs(0, k))).margin(1e-3));

  // Weights scale each sample's pull: a doubled weight equals a duplicated sample.
  Samples dup = sine(30), twice = sine(30);
  dup.inputs.conservativeResize(1, 31);
  dup.targets.conservativeResize(1, 31);
  dup.inputs(0, 30) = dup.inputs(0, 7);
  dup.targets(0, 30) = dup.targets(0, 7);
  twice.weights = VectorXd::Ones(30);
  twice.weights(7) = 2.0;
  Network a = fresh(4), b = fresh(4);
  VectorXd ga, gb;
  const double ca = a.cost_gradient(dup.inputs, dup.targets, ga);
  const double cb = b.cost_gradient(twice.inputs, twice.targets, gb, twice.weights);
  CHECK(ca == Approx(cb).epsilon(1e-14));
  CHECK((ga - gb).norm() < 1e-13);
}

TEST_CASE("early stopping returns the best held-out weights", "[optimisers]") {
  // Few noisy samples and a big network: training past the best held-out
  // point overfits.
  Samples train = sine(25), hold = sine(200);
  train.targets.row(0) += noise(25, 0.3, 5).transpose();
  hold.targets.row(0) += noise(200, 0.3, 6).transpose();

  Network stopped = fresh(30, Activation::Identity, 9), overfit = stopped;
  LevenbergMarquardtOptions opt;
  opt.max_iterations = 300;
  opt.early_stopping.patience = 5;
  const FitReport r = fit_levenberg_marquardt(stopped, train, opt, &hold);
  CHECK(r.stop == StopReason::EarlyStopping);
  CHECK(r.holdout_rms == Approx(rms_error(stopped, hold)).epsilon(1e-14));

  opt.early_stopping.patience = 0;  // off: the held-out RMS is only reported
  const FitReport o = fit_levenberg_marquardt(overfit, train, opt, &hold);
  CHECK(o.stop != StopReason::EarlyStopping);
  CHECK(o.holdout_rms == Approx(rms_error(overfit, hold)).epsilon(1e-14));
  INFO("early-stopped held-out rms " << r.holdout_rms << ", overfitted " << o.holdout_rms);
  CHECK(r.holdout_rms < o.holdout_rms);
  CHECK(o.train_rms < r.train_rms);

  // The same mechanism for the first-order optimisers.
  Network gd = fresh(30, Activation::Identity, 9);
  GradientDescentOptions g;
  g.epochs = 3000;
  g.early_stopping.patience = 20;
  const FitReport rg = fit_gradient_descent(gd, train, g, &hold);
  CHECK(rg.holdout_rms == Approx(rms_error(gd, hold)).epsilon(1e-14));
  CHECK(rg.holdout_rms < rg.initial_train_rms);
}

TEST_CASE("every optimiser is bit-identical on rerun", "[optimisers]") {
  const Samples data = sine(50);
  Network a = fresh(6), b = fresh(6);
  GradientDescentOptions g;
  g.epochs = 20;
  fit_gradient_descent(a, data, g);
  fit_gradient_descent(b, data, g);
  CHECK(a.params() == b.params());

  a = fresh(6), b = fresh(6);
  AdamOptions ad;
  ad.epochs = 30;
  ad.batch_size = 8;
  fit_adam(a, data, ad);
  fit_adam(b, data, ad);
  CHECK(a.params() == b.params());
  Network c = fresh(6);
  ad.shuffle_seed = 2;
  fit_adam(c, data, ad);
  CHECK(c.params() != a.params());

  a = fresh(6), b = fresh(6);
  LevenbergMarquardtOptions lm;
  lm.max_iterations = 40;
  const FitReport ra = fit_levenberg_marquardt(a, data, lm);
  const FitReport rb = fit_levenberg_marquardt(b, data, lm);
  CHECK(a.params() == b.params());
  CHECK(ra.iterations == rb.iterations);
  CHECK(ra.train_rms == rb.train_rms);
}

TEST_CASE("optimisers refuse bad samples and options", "[optimisers]") {
  Network net = fresh(4);
  Samples s = sine(10);
  Samples bad = s;
  bad.targets(0, 3) = std::nan("");
  CHECK_THROWS_AS(fit_levenberg_marquardt(net, bad, {}), std::invalid_argument);
  bad = s;
  bad.targets.resize(2, 10);
  bad.targets.setZero();
  CHECK_THROWS_AS(fit_adam(net, bad, {}), std::invalid_argument);
  bad = s;
  bad.weights = -VectorXd::Ones(10);
  CHECK_THROWS_AS(fit_gradient_descent(net, bad, {}), std::invalid_argument);
  bad.weights = VectorXd::Zero(10);
  CHECK_THROWS_AS(fit_gradient_descent(net, bad, {}), std::invalid_argument);
  GradientDescentOptions g;
  g.learning_rate = 0;
  CHECK_THROWS_AS(fit_gradient_descent(net, s, g), std::invalid_argument);
  LevenbergMarquardtOptions lm;
  lm.mu_increase = 1;
  CHECK_THROWS_AS(fit_levenberg_marquardt(net, s, lm), std::invalid_argument);
  // A learning rate far too large diverges, and says so.
  GradientDescentOptions huge;
  huge.online = false;
  huge.learning_rate = 1e200;
  huge.epochs = 50;
  CHECK_THROWS_AS(fit_gradient_descent(net, s, huge), std::runtime_error);
}
