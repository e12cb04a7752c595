// The blob the whole pipeline makes from config c's own collected log
// (collect, identify, train, export), for tests that run a trained
// controller in closed loop.
//
//   const std::vector<std::uint8_t> blob = adp::test::trained_blob(config);
#pragma once

#include <cstdint>
#include <vector>

#include "config.hpp"
#include "robustness.hpp"

namespace adp::test {

inline std::vector<std::uint8_t> trained_blob(const cli::Config& c) { return cli::retrain(c, c.seed).blob; }

}  // namespace adp::test
