// `adp collect`: excite the simulated plant and actuator and log the data.
#pragma once

#include "config.hpp"
#include "datalog.hpp"

namespace adp::cli {

// States uniform over the training envelope, commands uniform over the
// command limits, one independent transition per row. Deterministic in the
// config's seed.
DataLog collect(const Config& c, int samples, std::uint64_t seed);

}  // namespace adp::cli
