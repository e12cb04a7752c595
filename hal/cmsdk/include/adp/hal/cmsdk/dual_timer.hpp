// CMSDK APB dual timer (two SP804-style counters). Timer 1 free-running in
// 32-bit mode is the clock of the real-time application: it counts down
// from 0xFFFFFFFF at PCLK and wraps, so 0 - VALUE is a wrapping up count
// read in one load (no interrupt, no retry loop, the same instructions every
// time).
#pragma once

#include <cstdint>

#include "adp/hal/cmsdk/mmio.hpp"

namespace adp::hal::cmsdk {

class DualTimer {
 public:
  static constexpr std::uint32_t kPartNumber = 0x23u;
  static constexpr std::uintptr_t kLoad = 0x00u, kValue = 0x04u, kControl = 0x08u, kIntClear = 0x0Cu;
  static constexpr std::uint32_t kOneShot = 1u << 0, kSize32 = 1u << 1, kIntEnable = 1u << 5, kPeriodic = 1u << 6,
                                 kEnable = 1u << 7;

  explicit constexpr DualTimer(std::uintptr_t base) noexcept : base_(base) {}

  // Timer 1 free-running, 32 bits, no prescale, no interrupt.
  void start_free_running() const noexcept {
    reg(base_, kControl) = 0u;
    reg(base_, kLoad) = 0xFFFFFFFFu;
    reg(base_, kControl) = kSize32 | kEnable;
  }
  // Counts since start, wrapping modulo 2^32.
  std::uint32_t now() const noexcept { return 0u - reg(base_, kValue); }

 private:
  std::uintptr_t base_;
};

}  // namespace adp::hal::cmsdk
