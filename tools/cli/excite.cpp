#include "excite.hpp"

#include <algorithm>
#include <cmath>

namespace adp::cli {

namespace {

constexpr int kStrata = 64;
constexpr int kSines = 8;
constexpr double kPi = 3.141592653589793;

}  // namespace

Excitation::Excitation(const Config& c, std::uint64_t seed) : s_(c.collect) {
  for (int j = 0; j < c.m; ++j) {
    Channel h(seed + 7919u * static_cast<std::uint64_t>(j));
    const double mid = 0.5 * (c.command_min(j) + c.command_max(j)), half = 0.5 * (c.command_max(j) - c.command_min(j));
    h.lo = mid - s_.amplitude * half;
    h.hi = mid + s_.amplitude * half;
    h.lfsr = 1u + static_cast<std::uint32_t>(h.rng() * 32766.0);  // any non-zero start
    if (s_.signal == "multisine") {
      // Periods log-spaced from 2 hold_max down to 2 hold_min ticks, Schroeder
      // phases (a low crest factor), and a random phase shift per channel.
      const double pmax = 2.0 * s_.hold_max, pmin = 2.0 * s_.hold_min;
      const double shift = 2 * kPi * h.rng();
      for (int i = 0; i < kSines; ++i) {
        const double p = kSines == 1 ? pmax : pmax * std::pow(pmin / pmax, static_cast<double>(i) / (kSines - 1));
        h.freq.push_back(2 * kPi / p);
        h.phase.push_back(-kPi * i * (i + 1) / kSines + shift);
      }
      // Scaled so its largest value over 8 of its longest periods fills the range.
      double peak = 0;
      for (long k = 0; k < static_cast<long>(8 * pmax) + 1; ++k) {
        double sum = 0;
        for (int i = 0; i < kSines; ++i)
          sum += std::cos(h.freq[static_cast<std::size_t>(i)] * static_cast<double>(k) +
                          h.phase[static_cast<std::size_t>(i)]);
        peak = std::max(peak, std::abs(sum));
      }
      h.scale = peak > 0 ? 1.0 / peak : 1.0;
    }
    ch_.push_back(std::move(h));
  }
}

Eigen::VectorXd Excitation::next() {
  Eigen::VectorXd v(static_cast<Eigen::Index>(ch_.size()));
  for (std::size_t j = 0; j < ch_.size(); ++j) {
    Channel& h = ch_[j];
    double x = 0;
    if (s_.signal == "hold") {
      if (h.left == 0) {
        if (h.stratum == h.strata.size()) {
          h.strata.resize(kStrata);
          for (int i = 0; i < kStrata; ++i) h.strata[static_cast<std::size_t>(i)] = i;
          for (std::size_t i = h.strata.size(); i > 1; --i)
            std::swap(h.strata[i - 1], h.strata[static_cast<std::size_t>(h.rng() * static_cast<double>(i))]);
          h.stratum = 0;
        }
        const double u = (h.strata[h.stratum++] + h.rng()) / kStrata;
        h.level = h.lo + (h.hi - h.lo) * u;
        h.left = s_.hold_min + static_cast<int>(h.rng() * (s_.hold_max - s_.hold_min + 1));
        h.left = std::min(h.left, s_.hold_max);
      }
      --h.left;
      x = h.level;
    } else if (s_.signal == "prbs") {
      if (h.left == 0) {
        // x^15 + x^14 + 1
        const std::uint32_t bit = ((h.lfsr >> 14) ^ (h.lfsr >> 13)) & 1u;
        h.lfsr = ((h.lfsr << 1) | bit) & 0x7FFFu;
        h.level = (h.lfsr & 1u) ? h.hi : h.lo;
        h.left = s_.hold_min;
      }
      --h.left;
      x = h.level;
    } else {
      double sum = 0;
      for (std::size_t i = 0; i < h.freq.size(); ++i)
        sum += std::cos(h.freq[i] * static_cast<double>(h.tick) + h.phase[i]);
      x = 0.5 * (h.lo + h.hi) + 0.5 * (h.hi - h.lo) * h.scale * sum;
    }
    ++h.tick;
    v(static_cast<Eigen::Index>(j)) = std::clamp(x, h.lo, h.hi);
  }
  return v;
}

Eigen::MatrixXd excitation(const Config& c, int ticks, std::uint64_t seed) {
  Excitation e(c, seed);
  Eigen::MatrixXd out(c.m, ticks);
  for (int k = 0; k < ticks; ++k) out.col(k) = e.next();
  return out;
}

}  // namespace adp::cli
