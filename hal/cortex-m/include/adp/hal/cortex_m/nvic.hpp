// Interrupt control common to every Cortex-M (Armv6-M and Armv7-M): the
// NVIC's enable, pending and priority registers, the system handler
// priorities, PendSV, a system reset request, and masking. Word accesses
// only (Armv6-M allows no byte access to the priority registers).
#pragma once

#include <cstdint>

#include "adp/hal/cortex_m/registers.hpp"

namespace adp::hal::cortex_m::nvic {

constexpr std::uintptr_t kIser = 0xE000E100u;  // set-enable
constexpr std::uintptr_t kIcer = 0xE000E180u;  // clear-enable
constexpr std::uintptr_t kIspr = 0xE000E200u;  // set-pending
constexpr std::uintptr_t kIcpr = 0xE000E280u;  // clear-pending
constexpr std::uintptr_t kIpr = 0xE000E400u;   // priorities, one byte per line
constexpr std::uintptr_t kAircr = 0xE000ED0Cu;
constexpr std::uint32_t kAircrVectKey = 0x05FAu << 16;
constexpr std::uint32_t kAircrSysResetReq = 1u << 2;
constexpr std::uintptr_t kShpr3 = 0xE000ED20u;  // PendSV (bits 23:16), SysTick (31:24)
constexpr std::uint32_t kIcsrPendSvSet = 1u << 28;

inline void barrier() noexcept { asm volatile("dsb\n\tisb" ::: "memory"); }

inline void enable(unsigned irq) noexcept {
  reg::word(kIser + 4u * (irq / 32u)) = 1u << (irq % 32u);
  barrier();
}
inline void disable(unsigned irq) noexcept {
  reg::word(kIcer + 4u * (irq / 32u)) = 1u << (irq % 32u);
  barrier();
}
inline bool enabled(unsigned irq) noexcept { return (reg::word(kIser + 4u * (irq / 32u)) >> (irq % 32u)) & 1u; }
inline void set_pending(unsigned irq) noexcept {
  reg::word(kIspr + 4u * (irq / 32u)) = 1u << (irq % 32u);
  barrier();
}
inline void clear_pending(unsigned irq) noexcept { reg::word(kIcpr + 4u * (irq / 32u)) = 1u << (irq % 32u); }

// Priority 0 is the most urgent; only the top bits a part implements count,
// so priorities are given in the top bits (0x00, 0x40, 0x80, 0xC0 work on
// every part, which implements at least two).
inline void set_priority(unsigned irq, std::uint8_t priority) noexcept {
  volatile std::uint32_t& w = reg::word(kIpr + 4u * (irq / 4u));
  const unsigned shift = 8u * (irq % 4u);
  w = (w & ~(0xFFu << shift)) | (static_cast<std::uint32_t>(priority) << shift);
}
inline void set_pendsv_priority(std::uint8_t priority) noexcept {
  volatile std::uint32_t& w = reg::word(kShpr3);
  w = (w & ~(0xFFu << 16)) | (static_cast<std::uint32_t>(priority) << 16);
}
inline void set_systick_priority(std::uint8_t priority) noexcept {
  volatile std::uint32_t& w = reg::word(kShpr3);
  w = (w & ~(0xFFu << 24)) | (static_cast<std::uint32_t>(priority) << 24);
}
inline void pend_pendsv() noexcept {
  reg::word(reg::kScbIcsr) = kIcsrPendSvSet;
  barrier();
}

inline void disable_interrupts() noexcept { asm volatile("cpsid i" ::: "memory"); }
inline void enable_interrupts() noexcept { asm volatile("cpsie i" ::: "memory"); }
// Sleeps until an interrupt is pending (it may be masked).
inline void wait_for_interrupt() noexcept { asm volatile("dsb\n\twfi" ::: "memory"); }

// Resets the part through AIRCR.SYSRESETREQ; does not return.
[[noreturn]] inline void system_reset() noexcept {
  barrier();
  reg::word(kAircr) = kAircrVectKey | kAircrSysResetReq;
  barrier();
  for (;;) asm volatile("wfi");
}

}  // namespace adp::hal::cortex_m::nvic
