// CMSDK APB UART: 8N1, one byte of transmit and one of receive buffer (no
// FIFO), BAUDDIV = PCLK / baud (>= 16). The TX interrupt is raised when the
// transmit buffer empties, the RX interrupt when a byte arrives; both stay
// raised until cleared (INTCLEAR, write 1).
#pragma once

#include <cstdint>

#include "adp/hal/cmsdk/mmio.hpp"

namespace adp::hal::cmsdk {

class ApbUart {
 public:
  static constexpr std::uint32_t kPartNumber = 0x21u;
  static constexpr std::uintptr_t kData = 0x00u, kState = 0x04u, kCtrl = 0x08u, kIntStatus = 0x0Cu, kBaudDiv = 0x10u;
  static constexpr std::uint32_t kStateTxFull = 1u << 0, kStateRxFull = 1u << 1, kStateTxOverrun = 1u << 2,
                                 kStateRxOverrun = 1u << 3;
  static constexpr std::uint32_t kCtrlTxEnable = 1u << 0, kCtrlRxEnable = 1u << 1, kCtrlTxInt = 1u << 2,
                                 kCtrlRxInt = 1u << 3;
  static constexpr std::uint32_t kIntTx = 1u << 0, kIntRx = 1u << 1;

  explicit constexpr ApbUart(std::uintptr_t base) noexcept : base_(base) {}

  // Transmit and receive enabled with their interrupts.
  void start(std::uint32_t pclk_hz, std::uint32_t baud) const noexcept {
    reg(base_, kCtrl) = 0u;
    reg(base_, kBaudDiv) = pclk_hz / baud;
    reg(base_, kIntStatus) = kIntTx | kIntRx;
    reg(base_, kState) = kStateTxOverrun | kStateRxOverrun;
    reg(base_, kCtrl) = kCtrlTxEnable | kCtrlRxEnable | kCtrlRxInt | kCtrlTxInt;
  }
  bool tx_full() const noexcept { return (reg(base_, kState) & kStateTxFull) != 0u; }
  bool rx_full() const noexcept { return (reg(base_, kState) & kStateRxFull) != 0u; }
  bool rx_overrun() const noexcept { return (reg(base_, kState) & kStateRxOverrun) != 0u; }
  void clear_rx_overrun() const noexcept { reg(base_, kState) = kStateRxOverrun; }
  void write(std::uint8_t byte) const noexcept { reg(base_, kData) = byte; }
  std::uint8_t read() const noexcept { return static_cast<std::uint8_t>(reg(base_, kData)); }
  std::uint32_t interrupts() const noexcept { return reg(base_, kIntStatus); }
  void clear_interrupts(std::uint32_t mask) const noexcept { reg(base_, kIntStatus) = mask; }

 private:
  std::uintptr_t base_;
};

}  // namespace adp::hal::cmsdk
