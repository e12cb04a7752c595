// What the solver (optimal.cpp) and the cost and grid evaluations share
// inside the library.
#pragma once

#include <cmath>

#include "adp/sim/plant.hpp"
#include "adp/verify/optimal.hpp"

namespace adp::verify::detail {

// Neumaier's compensated sum: the cost's rounding stays near one ulp, so the
// line search can judge steps whose gain is a few ulps of J.
class Sum {
 public:
  void add(double v) {
    const double t = s_ + v;
    c_ += std::abs(s_) >= std::abs(v) ? (s_ - t) + v : (v - t) + s_;
    s_ = t;
  }
  double value() const { return s_ + c_; }

 private:
  double s_ = 0.0, c_ = 0.0;
};

// Throws std::invalid_argument naming the first inconsistency of the plant,
// the problem and x0 (sizes, finiteness, the box, gamma's horizon).
void check_problem(const sim::Plant& plant, const Problem& p, const Vec& x0);

}  // namespace adp::verify::detail
