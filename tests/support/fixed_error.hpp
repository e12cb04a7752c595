// The fixed-point backend against the float networks: the largest
// |fixed - float| over an input box.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "adp/fixed_mlp.hpp"
#include "reference_params.hpp"

namespace adp::test {

// Max over outputs of |q(x) - net(x)| for `samples` uniform random inputs x
// in the box [lo, hi] (seeded) and for the box's corners.
template <class Net>
double fixed_point_error(const Net& net, const fx::QuantisedT<Net>& q, const float* lo, const float* hi, int samples,
                         std::uint64_t seed) {
  SplitMix64 rng(seed);
  double worst = 0.0;
  float x[Net::in], yf[Net::out], yq[Net::out];
  for (int s = 0; s < samples + (1 << Net::in); ++s) {
    for (int i = 0; i < Net::in; ++i) {
      if (s < samples) {
        const double t = 0.5 * (rng.symmetric() + 1.0);
        x[i] = static_cast<float>(lo[i] + t * (hi[i] - lo[i]));
      } else {
        x[i] = (((s - samples) >> i) & 1) != 0 ? hi[i] : lo[i];
      }
    }
    net.forward(x, yf);
    q.forward(x, yq);
    for (int o = 0; o < Net::out; ++o) worst = std::max(worst, std::fabs(static_cast<double>(yq[o]) - yf[o]));
  }
  return worst;
}

}  // namespace adp::test
