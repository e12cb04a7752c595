#include "adp/hal/cortex_m/systick_clock.hpp"

#include "adp/hal/cortex_m/registers.hpp"

namespace adp::hal::cortex_m {

namespace {
volatile std::uint32_t g_periods = 0;
}  // namespace

void SysTickClock::start() noexcept {
  using namespace reg;
  word(kSystCsr) = 0u;
  g_periods = 0u;
  word(kSystRvr) = kReload;
  word(kSystCvr) = 0u;  // any write clears the counter; it reloads on the next count
  asm volatile("dsb" ::: "memory");
  word(kSystCsr) = kSystCsrClkSource | kSystCsrTickInt | kSystCsrEnable;
  asm volatile("isb" ::: "memory");
}

bool SysTickClock::running() noexcept { return (reg::word(reg::kSystCsr) & reg::kSystCsrEnable) != 0u; }

std::uint32_t SysTickClock::now() noexcept {
  using namespace reg;
  for (;;) {
    const std::uint32_t periods = g_periods;
    std::uint32_t current = word(kSystCvr);
    std::uint32_t high = periods;
    if ((word(kScbIcsr) & kScbIcsrPendStSet) != 0u) {
      // Wrapped, not yet counted: the value read after seeing the pending
      // bit belongs to the new period.
      current = word(kSystCvr);
      high = periods + 1u;
    }
    // If the interrupt ran meanwhile, the readings may straddle it: retry.
    // The period ends as the counter steps from 1 to 0 (that step pends the
    // interrupt), so CVR = 0 is count 0 of the next period, 0xFFFFFF count 1.
    if (g_periods == periods) return (high << kPeriodBits) + ((kReload + 1u - current) & kReload);
  }
}

}  // namespace adp::hal::cortex_m

extern "C" void SysTick_Handler() noexcept { adp::hal::cortex_m::g_periods = adp::hal::cortex_m::g_periods + 1u; }
