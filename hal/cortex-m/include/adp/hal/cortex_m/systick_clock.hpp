// The HAL clock on SysTick: counts of the processor clock as a wrapping
// 32-bit up count.
//
// SysTick free-runs with the largest reload (0xFFFFFF, a 2^24-count period)
// and interrupts once per period; the interrupt counts periods. now() joins
// the period count (high bits) and the elapsed part of the current period
// (low 24 bits) read from the down counter CVR. A wrap that happened but whose interrupt has
// not run yet (masked, or pending at the moment of the read) is seen in
// ICSR.PENDSTSET and counted, so readings never step back as long as the
// interrupt is not masked for a whole period (2^24 counts: 0.67 s at 25 MHz).
//
// Under QEMU the count only advances deterministically with -icount: with
// -icount shift=0 an instruction takes 1 ns, so one count of the 25 MHz MPS2
// clock is 40 instructions.
#pragma once

#include <cstdint>

namespace adp::hal::cortex_m {

class SysTickClock {
 public:
  static constexpr std::uint32_t kReload = 0x00FFFFFFu;
  static constexpr std::uint32_t kPeriodBits = 24;

  // Starts (or restarts from 0) the counter and its wrap interrupt.
  static void start() noexcept;
  // True once start() has run.
  static bool running() noexcept;
  // Clock counts since start(), modulo 2^32 (the HAL Clock shape).
  static std::uint32_t now() noexcept;
};

}  // namespace adp::hal::cortex_m

// SysTick exception: counts periods. Linked in with the clock; replaces the
// default handler of the vector table.
extern "C" void SysTick_Handler() noexcept;
