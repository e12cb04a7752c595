#include "adp/trainer/network.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

namespace adp::trainer {

namespace {

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstRowMap = Eigen::Map<const RowMat>;
using RowMap = Eigen::Map<RowMat>;

// Output activation applied elementwise to pre-activations Z.
Eigen::ArrayXXd activate(Activation a, const Eigen::ArrayXXd& Z) {
  switch (a) {
    case Activation::Tanh: return Z.tanh();
    // logistic(z) = (1 + tanh(z / 2)) / 2, the firmware's form; it cannot overflow.
    case Activation::Logistic: return 0.5 + 0.5 * (0.5 * Z).tanh();
    case Activation::Identity: return Z;
  }
  throw std::logic_error("unknown activation");
}

// d act / d z expressed through the activation's output Y.
Eigen::ArrayXXd activation_slope(Activation a, const Eigen::ArrayXXd& Y) {
  switch (a) {
    case Activation::Tanh: return 1.0 - Y.square();
    case Activation::Logistic: return Y * (1.0 - Y);
    case Activation::Identity: return Eigen::ArrayXXd::Ones(Y.rows(), Y.cols());
  }
  throw std::logic_error("unknown activation");
}

}  // namespace

std::string to_string(Activation a) {
  switch (a) {
    case Activation::Tanh: return "tanh";
    case Activation::Logistic: return "logistic";
    case Activation::Identity: return "identity";
  }
  return "unknown";
}

Activation parse_activation(const std::string& name) {
  if (name == "tanh") return Activation::Tanh;
  if (name == "logistic") return Activation::Logistic;
  if (name == "identity") return Activation::Identity;
  throw std::invalid_argument("unknown activation '" + name + "' (expected tanh, logistic or identity)");
}

Network::Network(int in, int hidden, int out, Activation output_activation)
    : in_(in), hidden_(hidden), out_(out), act_(output_activation) {
  if (in <= 0 || hidden <= 0 || out <= 0)
    throw std::invalid_argument("network sizes must be positive, got " + std::to_string(in) + "-" +
                                std::to_string(hidden) + "-" + std::to_string(out));
  params_ = Eigen::VectorXd::Zero(parameter_count());
}

void Network::set_params(const Eigen::VectorXd& p) {
  if (p.size() != parameter_count())
    throw std::invalid_argument("parameter vector has " + std::to_string(p.size()) + " entries, network needs " +
                                std::to_string(parameter_count()));
  if (!p.allFinite()) throw std::invalid_argument("parameter vector has a non-finite entry");
  params_ = p;
}

void Network::init_uniform(std::uint64_t seed, double scale) {
  std::mt19937_64 rng(seed);
  constexpr double kTwoPowMinus53 = 1.0 / 9007199254740992.0;
  for (Eigen::Index i = 0; i < params_.size(); ++i) {
    const double unit = static_cast<double>(rng() >> 11) * kTwoPowMinus53;  // [0, 1)
    params_(i) = scale * (2.0 * unit - 1.0);
  }
}

void Network::check_batch(const Eigen::MatrixXd& X) const {
  if (X.rows() != in_)
    throw std::invalid_argument("network input has " + std::to_string(X.rows()) + " rows, expected " +
                                std::to_string(in_));
}

Eigen::VectorXd Network::forward(const Eigen::VectorXd& x) const { return forward_batch(Eigen::MatrixXd(x)); }

Eigen::MatrixXd Network::forward_batch(const Eigen::MatrixXd& X) const {
  check_batch(X);
  const ConstRowMap W1(params_.data() + w1_offset(), hidden_, in_);
  const ConstRowMap W2(params_.data() + w2_offset(), out_, hidden_);
  const auto b1 = params_.segment(b1_offset(), hidden_);
  const auto b2 = params_.segment(b2_offset(), out_);
  const Eigen::MatrixXd H = ((W1 * X).colwise() + b1).array().tanh().matrix();
  const Eigen::ArrayXXd Z = ((W2 * H).colwise() + b2).array();
  return activate(act_, Z).matrix();
}

Eigen::VectorXd Network::backprop(const Eigen::MatrixXd& X, const Eigen::MatrixXd& G) const {
  check_batch(X);
  if (G.rows() != out_ || G.cols() != X.cols())
    throw std::invalid_argument("output sensitivity must be " + std::to_string(out_) + " x " +
                                std::to_string(X.cols()));
  const ConstRowMap W1(params_.data() + w1_offset(), hidden_, in_);
  const ConstRowMap W2(params_.data() + w2_offset(), out_, hidden_);
  const auto b1 = params_.segment(b1_offset(), hidden_);
  const auto b2 = params_.segment(b2_offset(), out_);
  const Eigen::MatrixXd H = ((W1 * X).colwise() + b1).array().tanh().matrix();
  const Eigen::ArrayXXd Y = activate(act_, ((W2 * H).colwise() + b2).array());
  const Eigen::MatrixXd delta2 = (G.array() * activation_slope(act_, Y)).matrix();  // out x N
  const Eigen::MatrixXd delta1 = ((W2.transpose() * delta2).array() * (1.0 - H.array().square())).matrix();

  Eigen::VectorXd grad(parameter_count());
  RowMap(grad.data() + w1_offset(), hidden_, in_) = delta1 * X.transpose();
  grad.segment(b1_offset(), hidden_) = delta1.rowwise().sum();
  RowMap(grad.data() + w2_offset(), out_, hidden_) = delta2 * H.transpose();
  grad.segment(b2_offset(), out_) = delta2.rowwise().sum();
  return grad;
}

double Network::cost_gradient(const Eigen::MatrixXd& X, const Eigen::MatrixXd& T, Eigen::VectorXd& grad,
                              const Eigen::VectorXd& w) const {
  check_batch(X);
  if (T.rows() != out_ || T.cols() != X.cols())
    throw std::invalid_argument("targets must be " + std::to_string(out_) + " x " + std::to_string(X.cols()));
  if (w.size() != 0 && w.size() != X.cols())
    throw std::invalid_argument("sample weights must have one entry per sample");
  Eigen::MatrixXd E = forward_batch(X) - T;
  double cost;
  if (w.size() == 0) {
    cost = 0.5 * E.squaredNorm();
  } else {
    cost = 0.5 * (E.colwise().squaredNorm().transpose().array() * w.array()).sum();
    E = E * w.asDiagonal();
  }
  grad = backprop(X, E);
  return cost;
}

Eigen::MatrixXd Network::weight_jacobian(const Eigen::VectorXd& x) const {
  return weight_jacobian_batch(Eigen::MatrixXd(x));
}

Eigen::MatrixXd Network::weight_jacobian_batch(const Eigen::MatrixXd& X, Eigen::MatrixXd* Y_out) const {
  check_batch(X);
  const Eigen::Index N = X.cols();
  const ConstRowMap W1(params_.data() + w1_offset(), hidden_, in_);
  const ConstRowMap W2(params_.data() + w2_offset(), out_, hidden_);
  const auto b1 = params_.segment(b1_offset(), hidden_);
  const auto b2 = params_.segment(b2_offset(), out_);
  const Eigen::ArrayXXd H = ((W1 * X).colwise() + b1).array().tanh();  // hidden x N
  const Eigen::ArrayXXd Y = activate(act_, ((W2 * H.matrix()).colwise() + b2).array());
  const Eigen::ArrayXXd S2 = activation_slope(act_, Y);  // out x N
  const Eigen::ArrayXXd S1 = 1.0 - H.square();           // hidden x N
  if (Y_out) *Y_out = Y.matrix();

  // Row k * out + o; fill each output's rows with strided column blocks.
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(out_ * N, parameter_count());
  for (int o = 0; o < out_; ++o) {
    for (int h = 0; h < hidden_; ++h) {
      // d y_o / d z1_h = s2_o * W2(o, h) * s1_h
      const Eigen::ArrayXd dz1 = S2.row(o).transpose() * W2(o, h) * S1.row(h).transpose();
      for (int i = 0; i < in_; ++i) {
        const Eigen::Index c = w1_offset() + static_cast<Eigen::Index>(h) * in_ + i;
        for (Eigen::Index k = 0; k < N; ++k) J(k * out_ + o, c) = dz1(k) * X(i, k);
      }
      const Eigen::Index cb = b1_offset() + h;
      for (Eigen::Index k = 0; k < N; ++k) J(k * out_ + o, cb) = dz1(k);
      const Eigen::Index cw = w2_offset() + static_cast<Eigen::Index>(o) * hidden_ + h;
      for (Eigen::Index k = 0; k < N; ++k) J(k * out_ + o, cw) = S2(o, k) * H(h, k);
    }
    const Eigen::Index cb2 = b2_offset() + o;
    for (Eigen::Index k = 0; k < N; ++k) J(k * out_ + o, cb2) = S2(o, k);
  }
  return J;
}

Eigen::MatrixXd Network::input_jacobian(const Eigen::VectorXd& x) const {
  if (x.size() != in_)
    throw std::invalid_argument("network input has " + std::to_string(x.size()) + " entries, expected " +
                                std::to_string(in_));
  const ConstRowMap W1(params_.data() + w1_offset(), hidden_, in_);
  const ConstRowMap W2(params_.data() + w2_offset(), out_, hidden_);
  const auto b1 = params_.segment(b1_offset(), hidden_);
  const auto b2 = params_.segment(b2_offset(), out_);
  const Eigen::ArrayXd h = (W1 * x + b1).array().tanh();
  const Eigen::ArrayXXd y = activate(act_, (W2 * h.matrix() + b2).array());
  const Eigen::ArrayXd s2 = activation_slope(act_, y).col(0);
  const Eigen::ArrayXd s1 = 1.0 - h.square();
  return s2.matrix().asDiagonal() * W2 * s1.matrix().asDiagonal() * W1;
}

}  // namespace adp::trainer
