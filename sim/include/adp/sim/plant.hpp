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
  virtual Mat df_dx(const Vec& x) const = 0;                  // n x n
  virtual std::vector<Mat> dg_dx(const Vec& x) const = 0;     // m matrices, n x n
  Vec step(const Vec& x, const Vec& u) const { return f(x) + g(x) * u; }
  // d x_{k+1} / d x_k at (x, u).
  Mat jacobian_x(const Vec& x, const Vec& u) const;
};

// One actuator channel's true dead-zone, u = Phi(v), from the parametric
// family of models::DeadZoneParams (see there for the formula). The paper's
// linear one is s = 1, a = c = 0, b = +-0.1; its nonlinear one is
// s_r = 1, a_r = -0.3, b_r = 0.2, s_l = 0.8, c_l = -0.2, b_l = -0.2.
struct DeadZone : models::DeadZoneParams<double> {
  double output(double v) const;      // Phi(v)
  double derivative(double v) const;  // dPhi/dv (0 inside the band)
  // Phi^{-1}(u) on [Phi(v_min), Phi(v_max)] by safeguarded Newton; u = 0 gives 0.
  double inverse(double u, double v_min, double v_max) const;
  // True W(u) = 2 r int_0^u Phi^{-1}(s) ds, by Gauss-Legendre quadrature.
  double utility(double u, double r, double v_min, double v_max) const;
  // True iff Phi is strictly increasing outside the band on [v_min, v_max].
  bool monotone_on(double v_min, double v_max) const;

  static DeadZone paper_linear();
  static DeadZone paper_nonlinear();
};

std::unique_ptr<Plant> make_plant(const std::string& name);
std::vector<std::string> plant_names();

}  // namespace adp::sim
