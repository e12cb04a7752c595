// ADP_MPS2_APPLICATION_VECTORS(object): defines the interrupt handlers of an
// Application `object` on the MPS2 boards (board.hpp): the tick on APB
// timer 0, UART0's receive and transmit, and the NMI (the watchdog). Use it
// once, at namespace scope, in the image's main file.
#pragma once

#include "adp/app/mps2/board.hpp"

static_assert(adp::hal::board::kTimer0Irq == 8 && adp::hal::board::kUart0RxIrq == 0 &&
                  adp::hal::board::kUart0TxIrq == 1,
              "ADP_MPS2_APPLICATION_VECTORS names the MPS2 interrupt lines 8, 0 and 1");

#define ADP_MPS2_APPLICATION_VECTORS(object)                                              \
  extern "C" void adp_irq_handler_8() noexcept { (object).on_tick(); }                    \
  extern "C" void adp_irq_handler_0() noexcept { ::adp::app::mps2::uart_rx_irq(object); } \
  extern "C" void adp_irq_handler_1() noexcept { ::adp::app::mps2::uart_tx_irq(object); } \
  extern "C" void NMI_Handler() noexcept { ::adp::app::mps2::watchdog_nmi(object); }
