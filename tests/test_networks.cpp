// labels: unit
// The trainer's double-precision networks: parameter layout (against the
// firmware's float network), seeded initialisation, and finite-difference
// checks of the weight gradient, the weight Jacobian and the input Jacobian
// for every output activation.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>

#include "adp/activation.hpp"
#include "adp/mlp.hpp"
#include "adp/trainer/dead_zone.hpp"
#include "adp/trainer/identify.hpp"
#include "adp/trainer/network.hpp"

using adp::trainer::Activation;
using adp::trainer::Network;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr Activation kAll[] = {Activation::Tanh, Activation::Logistic, Activation::Identity};

// Deterministic inputs in [-1.5, 1.5].
MatrixXd inputs(int rows, int cols, int salt) {
  MatrixXd X(rows, cols);
  for (int k = 0; k < cols; ++k)
    for (int i = 0; i < rows; ++i) X(i, k) = 1.5 * std::sin(0.7 * k + 1.3 * i + 0.37 * salt);
  return X;
}

// Central differences of f: R^p -> R^q at p0, q x p.
MatrixXd numeric_jacobian(const std::function<VectorXd(const VectorXd&)>& f, const VectorXd& p0, double h = 1e-5) {
  const VectorXd f0 = f(p0);
  MatrixXd J(f0.size(), p0.size());
  for (Eigen::Index i = 0; i < p0.size(); ++i) {
    VectorXd a = p0, b = p0;
    a(i) += h;
    b(i) -= h;
    J.col(i) = (f(a) - f(b)) / (2 * h);
  }
  return J;
}

double relative_error(const MatrixXd& analytic, const MatrixXd& numeric) {
  return (analytic - numeric).norm() / std::max(analytic.norm(), 1e-300);
}

Network network(int in, int hidden, int out, Activation a, std::uint64_t seed) {
  Network net(in, hidden, out, a);
  net.init_uniform(seed);
  return net;
}

}  // namespace

TEST_CASE("parameter layout is the firmware's Dense order", "[networks]") {
  Network net(3, 4, 2, Activation::Identity);
  REQUIRE(net.parameter_count() == 4 * 3 + 4 + 2 * 4 + 2);
  CHECK(net.w1_offset() == 0);
  CHECK(net.b1_offset() == 12);
  CHECK(net.w2_offset() == 16);
  CHECK(net.b2_offset() == 24);

  net.init_uniform(5);
  const VectorXd& p = net.params();
  const VectorXd x = (VectorXd(3) << 0.3, -0.8, 1.1).finished();
  // By hand from the documented layout.
  VectorXd y(2);
  for (int o = 0; o < 2; ++o) {
    double s = p(24 + o);
    for (int h = 0; h < 4; ++h) {
      double z = p(12 + h);
      for (int i = 0; i < 3; ++i) z += p(h * 3 + i) * x(i);
      s += p(16 + o * 4 + h) * std::tanh(z);
    }
    y(o) = s;
  }
  CHECK((net.forward(x) - y).norm() < 1e-15);

  // The same flat vector, copied in order into the firmware's float network.
  adp::Mlp<3, 4, 2, adp::act::Tanh, adp::act::Identity> fw{};
  Eigen::Index k = 0;
  for (float& w : fw.layer.w) w = static_cast<float>(p(k++));
  for (float& b : fw.layer.b) b = static_cast<float>(p(k++));
  for (float& w : fw.rest.layer.w) w = static_cast<float>(p(k++));
  for (float& b : fw.rest.layer.b) b = static_cast<float>(p(k++));
  REQUIRE(k == net.parameter_count());
  const float xf[3] = {0.3f, -0.8f, 1.1f};
  float yf[2];
  fw.forward(xf, yf);
  CHECK(std::abs(yf[0] - y(0)) < 1e-4);
  CHECK(std::abs(yf[1] - y(1)) < 1e-4);
}

TEST_CASE("logistic output is the firmware's 0.5 + 0.5 tanh(z / 2)", "[networks]") {
  Network net(1, 1, 1, Activation::Logistic);
  net.set_params((VectorXd(4) << 0.0, 0.0, 0.0, 0.7).finished());  // y = logistic(0.7)
  CHECK(net.forward(VectorXd::Zero(1))(0) == Approx(1.0 / (1.0 + std::exp(-0.7))).epsilon(1e-14));
}

TEST_CASE("seeded initialisation is uniform in [-1, 1] and repeatable", "[networks]") {
  Network a(2, 200, 3, Activation::Tanh), b(2, 200, 3, Activation::Tanh), c(2, 200, 3, Activation::Tanh);
  a.init_uniform(42);
  b.init_uniform(42);
  c.init_uniform(43);
  CHECK(a.params() == b.params());  // bit-identical
  CHECK(a.params() != c.params());
  CHECK(a.params().maxCoeff() <= 1.0);
  CHECK(a.params().minCoeff() >= -1.0);
  // 1203 draws: mean within 4 sigma of 0 (sigma = 1 / sqrt(3 * 1203)), spread fills the range.
  CHECK(std::abs(a.params().mean()) < 4.0 / std::sqrt(3.0 * 1203));
  CHECK(a.params().maxCoeff() > 0.99);
  CHECK(a.params().minCoeff() < -0.99);
  a.init_uniform(42, 0.25);
  CHECK(a.params().cwiseAbs().maxCoeff() <= 0.25);
  CHECK((a.params() - 0.25 * b.params()).norm() < 1e-15);
}

TEST_CASE("weight gradient matches finite differences", "[networks]") {
  for (const Activation act : kAll) {
    INFO("output activation " << adp::trainer::to_string(act));
    const Network net = network(3, 5, 2, act, 101);
    const MatrixXd X = inputs(3, 9, 1);
    const MatrixXd T = 0.4 * inputs(2, 9, 2).array().sin().matrix();
    VectorXd w(9);
    for (int k = 0; k < 9; ++k) w(k) = 0.5 + 0.1 * k;
    for (const bool weighted : {false, true}) {
      INFO("weighted " << weighted);
      const VectorXd sw = weighted ? w : VectorXd();
      VectorXd grad;
      const double cost = net.cost_gradient(X, T, grad, sw);
      auto cost_of = [&](const VectorXd& p) {
        Network m = net;
        m.set_params(p);
        VectorXd g;
        return VectorXd::Constant(1, m.cost_gradient(X, T, g, sw));
      };
      CHECK(cost == Approx(cost_of(net.params())(0)).epsilon(1e-15));
      const MatrixXd fd = numeric_jacobian(cost_of, net.params());
      CHECK(relative_error(grad.transpose(), fd) < 1e-6);
    }
  }
}

TEST_CASE("weight Jacobian matches finite differences and the batch form", "[networks]") {
  for (const Activation act : kAll) {
    INFO("output activation " << adp::trainer::to_string(act));
    const Network net = network(2, 6, 3, act, 7);
    const MatrixXd X = inputs(2, 4, 3);
    MatrixXd Y;
    const MatrixXd Jb = net.weight_jacobian_batch(X, &Y);
    REQUIRE(Jb.rows() == 3 * 4);
    REQUIRE(Jb.cols() == net.parameter_count());
    CHECK((Y - net.forward_batch(X)).norm() < 1e-15);
    for (int k = 0; k < 4; ++k) {
      const VectorXd x = X.col(k);
      const MatrixXd J = net.weight_jacobian(x);
      auto out_of = [&](const VectorXd& p) {
        Network m = net;
        m.set_params(p);
        return m.forward(x);
      };
      CHECK(relative_error(J, numeric_jacobian(out_of, net.params())) < 1e-6);
      CHECK((Jb.middleRows(3 * k, 3) - J).norm() < 1e-14);
    }
    // backprop(X, G) is the transposed Jacobian applied to G.
    const MatrixXd G = inputs(3, 4, 4);
    const VectorXd viaJ = Jb.transpose() * Eigen::Map<const VectorXd>(G.data(), G.size());
    CHECK((net.backprop(X, G) - viaJ).norm() < 1e-12 * viaJ.norm());
  }
}

TEST_CASE("input Jacobian matches finite differences", "[networks]") {
  for (const Activation act : kAll) {
    INFO("output activation " << adp::trainer::to_string(act));
    const Network net = network(3, 8, 2, act, 99);
    const MatrixXd X = inputs(3, 5, 5);
    for (int k = 0; k < 5; ++k) {
      const VectorXd x = X.col(k);
      auto f = [&](const VectorXd& xi) { return net.forward(xi); };
      CHECK(relative_error(net.input_jacobian(x), numeric_jacobian(f, x)) < 1e-6);
    }
  }
}

TEST_CASE("model network Jacobians include the identity path and the normalisation", "[networks]") {
  Network net = network(3, 12, 2, Activation::Identity, 3);
  const adp::trainer::ModelNet model(net, 1, (VectorXd(3) << 0.1, -0.2, 0.05).finished(),
                                     (VectorXd(3) << 0.8, 1.7, 0.6).finished(), (VectorXd(2) << 0.01, -0.02).finished(),
                                     (VectorXd(2) << 0.05, 0.2).finished());
  const VectorXd x = (VectorXd(2) << 0.7, -1.2).finished();
  const VectorXd u = (VectorXd(1) << 0.4).finished();
  const auto fx = [&](const VectorXd& xi) { return model.predict(xi, u); };
  const auto fu = [&](const VectorXd& ui) { return model.predict(x, ui); };
  CHECK(relative_error(model.jacobian_x(x, u), numeric_jacobian(fx, x)) < 1e-6);
  CHECK(relative_error(model.jacobian_u(x, u), numeric_jacobian(fu, u)) < 1e-6);
  // predict is x + offset + scale * net(z).
  VectorXd z(3);
  z << x, u;
  z = ((z - model.in_offset()).array() * model.in_scale().array()).matrix();
  const VectorXd expect = x + model.out_offset() + (model.out_scale().array() * net.forward(z).array()).matrix();
  CHECK((model.predict(x, u) - expect).norm() < 1e-15);
}

TEST_CASE("dead-zone model derivative matches finite differences on both sides", "[networks]") {
  Network gain = network(1, 12, 1, Activation::Identity, 17);
  gain.set_params(0.2 * gain.params());
  const adp::trainer::DeadZoneModel dz(gain, 0.1, 0.6, 0.9, 0.1, -0.2, 0.2, -2.3, 2.5);
  for (const double v : {-2.0, -1.0, -0.25, 0.3, 1.1, 2.4}) {
    INFO("v = " << v);
    const double h = 1e-6;
    const double fd = (dz.output(v + h) - dz.output(v - h)) / (2 * h);
    CHECK(dz.derivative(v) == Approx(fd).epsilon(1e-7));
  }
  CHECK(dz.output(0.0) == 0.0);
  CHECK(dz.derivative(0.1) == 0.0);
  CHECK(dz.output(0.2) == 0.0);
  CHECK(dz.output(-0.2) == 0.0);
  CHECK(dz.output_max() == dz.output(2.5));
  // inverse undoes output on both sides and clamps outside the range.
  for (const double v : {-2.2, -0.7, -0.21, 0.2001, 0.9, 2.45})
    CHECK(dz.inverse(dz.output(v)) == Approx(v).margin(1e-11));
  CHECK(dz.inverse(10.0) == Approx(2.5).margin(1e-11));
  CHECK(dz.inverse(0.0) == 0.0);
  CHECK_THROWS_AS(dz.inverse(std::nan("")), std::invalid_argument);
}

TEST_CASE("networks refuse wrong shapes and non-finite weights", "[networks]") {
  CHECK_THROWS_AS(Network(0, 3, 1, Activation::Tanh), std::invalid_argument);
  Network net(2, 3, 1, Activation::Tanh);
  CHECK_THROWS_AS(net.forward(VectorXd::Zero(3)), std::invalid_argument);
  CHECK_THROWS_AS(net.forward_batch(MatrixXd::Zero(1, 4)), std::invalid_argument);
  CHECK_THROWS_AS(net.set_params(VectorXd::Zero(5)), std::invalid_argument);
  VectorXd bad = VectorXd::Zero(net.parameter_count());
  bad(2) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(net.set_params(bad), std::invalid_argument);
  VectorXd g;
  CHECK_THROWS_AS(net.cost_gradient(MatrixXd::Zero(2, 4), MatrixXd::Zero(1, 3), g), std::invalid_argument);
  CHECK_THROWS_AS(net.cost_gradient(MatrixXd::Zero(2, 4), MatrixXd::Zero(1, 4), g, VectorXd::Ones(3)),
                  std::invalid_argument);
  CHECK(adp::trainer::parse_activation("logistic") == Activation::Logistic);
  CHECK_THROWS_AS(adp::trainer::parse_activation("relu"), std::invalid_argument);
}
