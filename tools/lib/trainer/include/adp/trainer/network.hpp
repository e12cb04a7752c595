// Runtime-shaped one-hidden-layer network in double precision, the host
// twin of the firmware's fixed-size adp::Mlp (firmware/include/adp/mlp.hpp).
//
//   h = tanh(W1 x + b1),  y = act(W2 h + b2)
//
// All weights live in one flat parameter vector, in the firmware's Dense
// order, so exporting is a copy with a float conversion:
//
//   [ W1 row-major (hidden x in) | b1 (hidden) | W2 row-major (out x hidden) | b2 (out) ]
//
// i.e. W1(h, i) is params[h * in + i] (Dense::w[o * In + i] of the first
// layer), then b1, then W2(o, h) at w2_offset() + o * hidden + h, then b2.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <string>

namespace adp::trainer {

enum class Activation { Tanh, Logistic, Identity };

// "tanh", "logistic", "identity"; parse throws std::invalid_argument.
std::string to_string(Activation a);
Activation parse_activation(const std::string& name);

class Network {
 public:
  // Throws std::invalid_argument unless in, hidden, out > 0. Weights start at 0.
  Network(int in, int hidden, int out, Activation output_activation);

  int in() const noexcept { return in_; }
  int hidden() const noexcept { return hidden_; }
  int out() const noexcept { return out_; }
  Activation output_activation() const noexcept { return act_; }

  // Offsets of the four blocks inside params().
  Eigen::Index parameter_count() const noexcept { return b2_offset() + out_; }
  Eigen::Index w1_offset() const noexcept { return 0; }
  Eigen::Index b1_offset() const noexcept { return static_cast<Eigen::Index>(hidden_) * in_; }
  Eigen::Index w2_offset() const noexcept { return b1_offset() + hidden_; }
  Eigen::Index b2_offset() const noexcept { return w2_offset() + static_cast<Eigen::Index>(out_) * hidden_; }

  const Eigen::VectorXd& params() const noexcept { return params_; }
  // Throws std::invalid_argument on a wrong length or a non-finite entry.
  void set_params(const Eigen::VectorXd& p);

  // Every weight uniform in [-scale, scale] from std::mt19937_64(seed): each
  // draw r gives (r >> 11) * 2^-53 in [0, 1), mapped affinely; so the result
  // depends on the seed only and is the same on every platform.
  void init_uniform(std::uint64_t seed, double scale = 1.0);

  // One sample (x has in() entries) and a batch (in() x N, columns = samples).
  Eigen::VectorXd forward(const Eigen::VectorXd& x) const;
  Eigen::MatrixXd forward_batch(const Eigen::MatrixXd& X) const;

  // Cost 0.5 * sum_k w_k ||y_k - t_k||^2 over the columns of X and T (w
  // empty means all ones), and its gradient with respect to params() by
  // backpropagation. Returns the cost; grad is resized to parameter_count().
  double cost_gradient(const Eigen::MatrixXd& X, const Eigen::MatrixXd& T, Eigen::VectorXd& grad,
                       const Eigen::VectorXd& w = Eigen::VectorXd()) const;

  // Backpropagates an arbitrary output sensitivity: returns
  // sum_k (dy_k / dparams)^T G_k for G (out() x N). cost_gradient is this
  // with G = w .* (Y - T).
  Eigen::VectorXd backprop(const Eigen::MatrixXd& X, const Eigen::MatrixXd& G) const;

  // d y / d params at one sample: out() x parameter_count().
  Eigen::MatrixXd weight_jacobian(const Eigen::VectorXd& x) const;
  // The stacked weight Jacobian of a batch, (out() * N) x parameter_count(),
  // row k * out() + o is d y_o(x_k) / d params; also returns the outputs.
  Eigen::MatrixXd weight_jacobian_batch(const Eigen::MatrixXd& X, Eigen::MatrixXd* Y = nullptr) const;

  // d y / d x at one sample: out() x in().
  Eigen::MatrixXd input_jacobian(const Eigen::VectorXd& x) const;

 private:
  void check_batch(const Eigen::MatrixXd& X) const;

  int in_, hidden_, out_;
  Activation act_;
  Eigen::VectorXd params_;
};

}  // namespace adp::trainer
