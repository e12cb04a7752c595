// A 32-bit memory-mapped register at base + offset.
#pragma once

#include <cstdint>

namespace adp::hal::cmsdk {

inline volatile std::uint32_t& reg(std::uintptr_t base, std::uintptr_t offset) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(base + offset);
}

// Peripheral ID register 0 (offset 0xFE0): the part number's low byte, which
// tells the CMSDK peripherals apart (timer 0x22, dual timer 0x23, UART 0x21,
// watchdog 0x24).
constexpr std::uintptr_t kPid0 = 0xFE0u;
inline std::uint32_t part_number(std::uintptr_t base) noexcept { return reg(base, kPid0) & 0xFFu; }

}  // namespace adp::hal::cmsdk
