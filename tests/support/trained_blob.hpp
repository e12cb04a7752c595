// The blob the whole pipeline makes from config c's own collected log
// (collect, identify, train, export), for tests that run a trained
// controller in closed loop.
//
//   const std::vector<std::uint8_t> blob = adp::test::trained_blob(config);
#pragma once

#include <cstdint>
#include <vector>

#include "collect.hpp"
#include "config.hpp"
#include "pipeline.hpp"

namespace adp::test {

inline std::vector<std::uint8_t> trained_blob(const cli::Config& c) {
  const auto log = cli::collect(c, c.collect.samples, c.seed);
  const auto id = cli::identify_stage(c, log);
  const auto trained = cli::train_stage(c, id, log);
  return cli::export_blob(c, id, trained);
}

}  // namespace adp::test
