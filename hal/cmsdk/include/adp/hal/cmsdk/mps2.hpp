// The CMSDK peripheral map the Arm MPS2 FPGA images share (AN385, AN386,
// AN500 document the same addresses and interrupt lines, and QEMU's
// mps2-an385/386/500 map them so: docs/qemu.md, checked by
// target_qemu_facts). A board header names its part and takes these.
#pragma once

#include <cstdint>

#include "adp/hal/cmsdk/apb_timer.hpp"
#include "adp/hal/cmsdk/apb_uart.hpp"
#include "adp/hal/cmsdk/apb_watchdog.hpp"
#include "adp/hal/cmsdk/dual_timer.hpp"

namespace adp::hal::cmsdk::mps2 {

constexpr std::uint32_t kClockHz = 25000000u;  // PCLK = WDOGCLK = the core clock

constexpr std::uintptr_t kTimer0Base = 0x40000000u;
constexpr std::uintptr_t kTimer1Base = 0x40001000u;
constexpr std::uintptr_t kDualTimerBase = 0x40002000u;
constexpr std::uintptr_t kUart0Base = 0x40004000u;
constexpr std::uintptr_t kUartBases[5] = {0x40004000u, 0x40005000u, 0x40006000u, 0x40007000u, 0x40009000u};
constexpr std::uintptr_t kWatchdogBase = 0x40008000u;  // its interrupt is the NMI

constexpr unsigned kUart0RxIrq = 0;
constexpr unsigned kUart0TxIrq = 1;
constexpr unsigned kTimer0Irq = 8;
constexpr unsigned kTimer1Irq = 9;
constexpr unsigned kDualTimerIrq = 10;

}  // namespace adp::hal::cmsdk::mps2
