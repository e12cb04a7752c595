// CMSDK APB watchdog: a 32-bit down counter clocked by WDOGCLK. With INTEN
// it raises its interrupt when the count reaches 0 and reloads; if the
// interrupt is still raised when the count reaches 0 again and RESEN is
// set, it resets the part. A feed (INTCLR) clears the interrupt and
// reloads the count. On the MPS2 boards the interrupt is wired to the NMI.
// Writes are refused while locked (WDOGLOCK holds anything but the key).
#pragma once

#include <cstdint>

#include "adp/hal/cmsdk/mmio.hpp"

namespace adp::hal::cmsdk {

class ApbWatchdog {
 public:
  static constexpr std::uint32_t kPartNumber = 0x24u;
  static constexpr std::uintptr_t kLoad = 0x00u, kValue = 0x04u, kControl = 0x08u, kIntClear = 0x0Cu, kRis = 0x10u,
                                  kLock = 0xC00u;
  static constexpr std::uint32_t kIntEnable = 1u << 0, kResetEnable = 1u << 1;
  static constexpr std::uint32_t kUnlockKey = 0x1ACCE551u;

  explicit constexpr ApbWatchdog(std::uintptr_t base) noexcept : base_(base) {}

  // Interrupt after `timeout_counts`, reset one timeout later unless fed;
  // locked afterwards.
  void start(std::uint32_t timeout_counts) const noexcept {
    reg(base_, kLock) = kUnlockKey;
    reg(base_, kLoad) = timeout_counts;
    reg(base_, kIntClear) = 1u;
    reg(base_, kControl) = kIntEnable | kResetEnable;
    reg(base_, kLock) = 0u;
  }
  // A new timeout, reloading the count.
  void set_timeout(std::uint32_t timeout_counts) const noexcept {
    reg(base_, kLock) = kUnlockKey;
    reg(base_, kLoad) = timeout_counts;
    reg(base_, kLock) = 0u;
  }
  // Interrupt and reset off (the count itself runs on in some models).
  void stop() const noexcept {
    reg(base_, kLock) = kUnlockKey;
    reg(base_, kControl) = 0u;
    reg(base_, kIntClear) = 1u;
    reg(base_, kLock) = 0u;
  }
  void feed() const noexcept {
    reg(base_, kLock) = kUnlockKey;
    reg(base_, kIntClear) = 1u;
    reg(base_, kLock) = 0u;
  }
  bool interrupt_raised() const noexcept { return (reg(base_, kRis) & 1u) != 0u; }
  std::uint32_t value() const noexcept { return reg(base_, kValue); }

 private:
  std::uintptr_t base_;
};

}  // namespace adp::hal::cmsdk
