// Plants and actuators of the simulated world (double precision).
//
// Nothing in identification or training may include this header: the
// equations here only produce data (collect) and ground truth (verify, SIL).
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "adp/sim/models.hpp"

namespace adp::sim {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

// Discrete-time affine plant x_{k+1} = f(x_k) + g(x_k) u_k, n states, m inputs.
class Plant {
 public:
  virtual ~Plant() = default;
  virtual int n() const = 0;
  virtual int m() const = 0;
  virtual std::string name() const = 0;
  virtual Vec f(const Vec& x) const = 0;
  virtual Mat g(const Vec& x) const = 0;  // n x m
  // d f / d x and, for each input j, d g_{:,j} / d x; used by verify's adjoint.
  virtual Mat df_dx(const Vec& x) const = 0;               // n x n
  virtual std::vector<Mat> dg_dx(const Vec& x) const = 0;  // m matrices, n x n
  Vec step(const Vec& x, const Vec& u) const { return f(x) + g(x) * u; }
  // d x_{k+1} / d x_k at (x, u).
  Mat jacobian_x(const Vec& x, const Vec& u) const;
  // The model coefficients theta this plant runs with (models.hpp names
  // their order); empty for a plant without a coefficient vector.
  virtual std::vector<double> parameters() const { return {}; }
};

// One actuator channel's true dead-zone, u = Phi(v), from the parametric
// family of models::DeadZoneParams (see there for the formula). The paper's
// linear one is s = 1, a = c = 0, b = +-0.1; its nonlinear one is
// s_r = 1, a_r = -0.3, b_r = 0.2, s_l = 0.8, c_l = -0.2, b_l = -0.2.
struct DeadZone : models::DeadZoneParams<double> {
  double output(double v) const;      // Phi(v)
  double derivative(double v) const;  // dPhi/dv (0 inside the band)
  // Phi^{-1}(u) on [Phi(v_min), Phi(v_max)] by safeguarded Newton; u = 0 gives 0.
  // The result satisfies |Phi(v) - u| < 1e-13 (or is the closest double to
  // the root where that is finer than the spacing of doubles). Requires
  // v_min <= b_l <= b_r <= v_max (std::invalid_argument otherwise); u outside
  // [Phi(v_min), Phi(v_max)] or NaN throws std::domain_error. The root is
  // unique where monotone_on(v_min, v_max) holds.
  double inverse(double u, double v_min, double v_max) const;
  // True W(u) = 2 r int_0^u Phi^{-1}(s) ds, by Gauss-Legendre quadrature.
  // Computed as 2 r (u V - int_{b_r}^{V} Phi) with V = Phi^{-1}(u) for u > 0
  // (mirrored for u < 0), which is insensitive to the error in V to first
  // order. Same preconditions and exceptions as inverse().
  double utility(double u, double r, double v_min, double v_max) const;
  // dW/du = 2 r Phi^{-1}(u); at u = 0 it is 0 (the one-sided limits are
  // 2 r b_r and 2 r b_l).
  double utility_derivative(double u, double r, double v_min, double v_max) const;
  // True iff Phi is strictly increasing outside the band on [v_min, v_max],
  // with dPhi/dv > 0 throughout (proved cell by cell with a bound on the
  // second derivative, not merely sampled).
  bool monotone_on(double v_min, double v_max) const;
  // The band strictly inside [v_min, v_max] and Phi monotone there: an
  // actuator the command limits can drive on both sides.
  bool fits(double v_min, double v_max) const { return v_min < b_l && b_r < v_max && monotone_on(v_min, v_max); }

  static DeadZone paper_linear();
  static DeadZone paper_nonlinear();
};

// Known names: "example1", "pendulum", "cubic3", "twoinput" (plant_names()).
// An unknown name throws std::invalid_argument listing the known ones.
std::unique_ptr<Plant> make_plant(const std::string& name);
// The same plant with every model coefficient scaled by (1 + drift), for
// plant-drift experiments; drift = 0 is the nominal plant.
std::unique_ptr<Plant> make_plant(const std::string& name, double drift);
// The same plant with explicit model coefficients (order as in models.hpp);
// a vector of the wrong length or with a non-finite entry throws
// std::invalid_argument.
std::unique_ptr<Plant> make_plant_with_parameters(const std::string& name, const std::vector<double>& theta);
std::vector<double> nominal_parameters(const std::string& name);
std::vector<std::string> plant_names();

}  // namespace adp::sim
