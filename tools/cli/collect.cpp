#include "collect.hpp"

#include <random>

#include "random.hpp"

namespace adp::cli {

DataLog collect(const Config& c, int samples, std::uint64_t seed) {
  const auto plant = sim::make_plant(c.plant);
  DataLog log;
  log.n = c.n;
  log.m = c.m;
  log.X.resize(c.n, samples);
  log.V.resize(c.m, samples);
  log.U.resize(c.m, samples);
  log.Xnext.resize(c.n, samples);
  Uniform rng(seed);
  for (int k = 0; k < samples; ++k) {
    for (int i = 0; i < c.n; ++i) log.X(i, k) = rng(c.train_min(i), c.train_max(i));
    for (int j = 0; j < c.m; ++j) {
      log.V(j, k) = rng(c.command_min(j), c.command_max(j));
      log.U(j, k) = c.dead_zone[static_cast<std::size_t>(j)].output(log.V(j, k));
    }
    log.Xnext.col(k) = plant->step(log.X.col(k), log.U.col(k));
  }
  return log;
}

}  // namespace adp::cli
