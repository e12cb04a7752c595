// How closely a fixed-point network (adp::fx, fixed_mlp.hpp) follows the
// float network it was quantised from, over a box of inputs.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>

namespace adp::cli {

// Per output, the largest |q(x) - net(x)| over the corners of the box
// [lo, hi] (when it has at most 2^12 of them) and `samples` uniform points
// inside it (std::mt19937 from `seed`).
template <class Net, class Quantised>
std::array<double, Net::out> fixed_point_errors(const Net& net, const Quantised& q, const float* lo, const float* hi,
                                                int samples, std::uint32_t seed) {
  constexpr int D = Net::in;
  std::array<double, Net::out> worst{};
  float x[D], yf[Net::out], yq[Net::out];
  auto probe = [&] {
    net.forward(x, yf);
    q.forward(x, yq);
    for (int o = 0; o < Net::out; ++o)
      worst[static_cast<std::size_t>(o)] =
          std::max(worst[static_cast<std::size_t>(o)], std::fabs(static_cast<double>(yq[o]) - yf[o]));
  };
  if constexpr (D <= 12) {
    for (unsigned k = 0; k < (1u << D); ++k) {
      for (int i = 0; i < D; ++i) x[i] = ((k >> i) & 1u) != 0 ? hi[i] : lo[i];
      probe();
    }
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> t(0.0, 1.0);
  for (int s = 0; s < samples; ++s) {
    for (int i = 0; i < D; ++i) x[i] = static_cast<float>(lo[i] + t(rng) * (hi[i] - lo[i]));
    probe();
  }
  return worst;
}

// Commands of two backends tick by tick. They are compared where both lie
// on the same side of the dead band: near u = 0 the inverse jumps across
// the band (b_l to b_r), so outputs a hair apart can command the band's
// width apart; a tick where any input lands on opposite sides is counted
// instead.
struct CommandAgreement {
  double max_same_side = 0.0;  // largest |a - b| over the inputs compared
  int ticks = 0;
  int across_band = 0;

  template <class A, class B>
  void add(const A& a, const B& b, int inputs) {
    bool across = false;
    for (int j = 0; j < inputs; ++j) {
      const double va = a(j), vb = b(j);
      if ((va > 0.0) == (vb > 0.0)) max_same_side = std::max(max_same_side, std::fabs(va - vb));
      else across = true;
    }
    ++ticks;
    across_band += across ? 1 : 0;
  }
};

}  // namespace adp::cli
