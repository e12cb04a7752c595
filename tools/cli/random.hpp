// A deterministic uniform generator: std::mt19937_64 with an explicit
// conversion to double, so a seed gives the same numbers on every platform
// (std::uniform_real_distribution is implementation-defined).
#pragma once

#include <cstdint>
#include <random>

namespace adp::cli {

class Uniform {
 public:
  explicit Uniform(std::uint64_t seed) : gen_(seed) {}
  double operator()() { return static_cast<double>(gen_() >> 11) * (1.0 / 9007199254740992.0); }
  double operator()(double lo, double hi) { return lo + (hi - lo) * (*this)(); }

 private:
  std::mt19937_64 gen_;
};

}  // namespace adp::cli
