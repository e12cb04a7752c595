// The excitation signal of [collect] (signal, hold_min, hold_max,
// amplitude): the commands `collect` plays on the simulated plant and
// `adp excite` writes for a real one. Every channel has its own stream; the
// commands stay within the command limits.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

#include "config.hpp"
#include "random.hpp"

namespace adp::cli {

class Excitation {
 public:
  Excitation(const Config& c, std::uint64_t seed);
  // The command of the next tick (m entries).
  Eigen::VectorXd next();

 private:
  struct Channel {
    double lo, hi;  // the signal's range
    Uniform rng;
    // hold: the level and the ticks left; levels are stratified in blocks
    // of kStrata holds (each block visits every kStrata-th of the range once,
    // in random order), so even a short log spans the range evenly.
    double level = 0;
    int left = 0;
    std::vector<int> strata;
    std::size_t stratum = 0;
    // prbs: a 15-bit maximum-length shift register.
    std::uint32_t lfsr = 1;
    // multisine
    std::vector<double> freq, phase;
    double scale = 1;
    long tick = 0;
    explicit Channel(std::uint64_t seed) : rng(seed) {}
  };
  const CollectSettings& s_;
  std::vector<Channel> ch_;
};

// The first `ticks` commands, m x ticks.
Eigen::MatrixXd excitation(const Config& c, int ticks, std::uint64_t seed);

}  // namespace adp::cli
