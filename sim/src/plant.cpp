#include "adp/sim/plant.hpp"

namespace adp::sim {

Mat Plant::jacobian_x(const Vec& x, const Vec& u) const {
  Mat J = df_dx(x);
  const std::vector<Mat> dg = dg_dx(x);
  for (int j = 0; j < m(); ++j) J += dg[static_cast<std::size_t>(j)] * u(j);
  return J;
}

}  // namespace adp::sim
