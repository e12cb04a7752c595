// CMSDK APB timer: a 32-bit down counter clocked by PCLK. It counts from
// RELOAD to 0, raises its interrupt on the step from 1 to 0, holds 0 for one
// count and reloads, so the interrupt period is RELOAD + 1 counts. The
// interrupt is a level that stays until cleared (INTCLEAR, write 1).
#pragma once

#include <cstdint>

#include "adp/hal/cmsdk/mmio.hpp"

namespace adp::hal::cmsdk {

class ApbTimer {
 public:
  static constexpr std::uint32_t kPartNumber = 0x22u;
  static constexpr std::uintptr_t kCtrl = 0x00u, kValue = 0x04u, kReload = 0x08u, kIntClear = 0x0Cu;
  static constexpr std::uint32_t kCtrlEnable = 1u << 0, kCtrlIrqEnable = 1u << 3;

  explicit constexpr ApbTimer(std::uintptr_t base) noexcept : base_(base) {}

  // Periodic interrupt every `period_counts` counts (>= 2), counting from
  // now; without `interrupt`, the count runs and nothing is raised.
  void start_periodic(std::uint32_t period_counts, bool interrupt = true) const noexcept {
    reg(base_, kCtrl) = 0u;
    reg(base_, kIntClear) = 1u;
    reg(base_, kReload) = period_counts - 1u;  // also loads VALUE
    reg(base_, kCtrl) = kCtrlEnable | (interrupt ? kCtrlIrqEnable : 0u);
  }
  // A new period; writing RELOAD also loads the count, so the next
  // interrupt comes one new period from now.
  void set_period(std::uint32_t period_counts) const noexcept { reg(base_, kReload) = period_counts - 1u; }
  void stop() const noexcept { reg(base_, kCtrl) = 0u; }
  void clear_interrupt() const noexcept { reg(base_, kIntClear) = 1u; }
  std::uint32_t value() const noexcept { return reg(base_, kValue); }
  std::uint32_t reload() const noexcept { return reg(base_, kReload); }
  std::uintptr_t base() const noexcept { return base_; }

 private:
  std::uintptr_t base_;
};

}  // namespace adp::hal::cmsdk
