// Armv7-M system control space registers used by the Cortex-M backends
// (ARMv7-M Architecture Reference Manual, B3.2 and B3.3). Common to every
// Cortex-M3/M4/M7 part; SysTick, ICSR, VTOR and SHCSR also on the Armv6-M
// Cortex-M0+ (see kFaultStatus). Board-specific peripherals live in the
// board folder.
#pragma once

#include <cstdint>

namespace adp::hal::cortex_m::reg {

inline volatile std::uint32_t& word(std::uintptr_t address) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

// SysTick: 24-bit down counter clocked by the processor clock.
constexpr std::uintptr_t kSystCsr = 0xE000E010u;  // control and status
constexpr std::uintptr_t kSystRvr = 0xE000E014u;  // reload value
constexpr std::uintptr_t kSystCvr = 0xE000E018u;  // current value (write clears)
constexpr std::uint32_t kSystCsrEnable = 1u << 0;
constexpr std::uint32_t kSystCsrTickInt = 1u << 1;
constexpr std::uint32_t kSystCsrClkSource = 1u << 2;  // 1: processor clock
constexpr std::uint32_t kSystCsrCountFlag = 1u << 16;
constexpr std::uint32_t kSystMaxReload = 0x00FFFFFFu;

// System control block.
constexpr std::uintptr_t kScbIcsr = 0xE000ED04u;  // interrupt control and state
constexpr std::uint32_t kScbIcsrPendStSet = 1u << 26;
constexpr std::uintptr_t kScbVtor = 0xE000ED08u;
constexpr std::uintptr_t kScbShcsr = 0xE000ED24u;  // system handler control and state
constexpr std::uintptr_t kScbCfsr = 0xE000ED28u;   // configurable fault status
constexpr std::uintptr_t kScbHfsr = 0xE000ED2Cu;   // HardFault status
constexpr std::uintptr_t kScbMmfar = 0xE000ED34u;  // MemManage fault address
constexpr std::uintptr_t kScbBfar = 0xE000ED38u;   // BusFault address
constexpr std::uintptr_t kScbCpacr = 0xE000ED88u;  // coprocessor access control

// The fault status registers above (CFSR, HFSR, MMFAR, BFAR) are Armv7-M
// only; on Armv6-M (Cortex-M0/M0+) their addresses are reserved and every
// fault is a HardFault with no status to read.
#if defined(__ARM_ARCH_6M__)
constexpr bool kFaultStatus = false;
#else
constexpr bool kFaultStatus = true;
#endif

}  // namespace adp::hal::cortex_m::reg
