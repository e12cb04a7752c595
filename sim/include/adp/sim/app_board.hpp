// A host board for the real-time application (app/include/adp/app/
// application.hpp): the Application's Board shape over simulated peripherals,
// so the interrupt body, the main loop and the link run on the host, in
// lockstep, driven by a test or a host tool.
//
//   clock       a counter the driver advances (counts of kClockHz)
//   IO          a state the driver sets, the last command written
//   tick        the period asked for (the driver calls on_tick())
//   UART        every byte written kept in `wire`; each write leaves a
//               transmit-empty interrupt pending (the driver delivers it
//               with deliver_tx()), as a UART that drains at once does
//   watchdog    the timeout and the feeds counted
//   flash       the host NOR model (nor_flash.hpp), the MPS2 layout
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "adp/sim/nor_flash.hpp"

namespace adp::sim {

template <int N, int M>
class AppSimBoard {
 public:
  static constexpr std::uint32_t kClockHz = 25000000u;
  static constexpr std::uint32_t kBaud = 115200u;
  using Flash = NorFlashModel::Device;

  explicit AppSimBoard(NorFlashModel& flash) noexcept : flash_(flash) {}

  // The Board shape.
  Flash& flash() noexcept { return flash_.device(); }
  std::uint32_t now() noexcept {
    const std::uint32_t t = clock;
    clock += counts_per_reading;
    return t;
  }
  void read_state(float* x) noexcept {
    for (int i = 0; i < N; ++i) x[i] = state[i];
  }
  void write_command(const float* v) noexcept {
    for (int j = 0; j < M; ++j) command[j] = v[j];
    ++commands;
  }
  void start_tick(std::uint32_t period_counts) noexcept {
    period = period_counts;
    tick_running = true;
  }
  void set_tick_period(std::uint32_t period_counts) noexcept { period = period_counts; }
  void clear_tick() noexcept { ++ticks_acknowledged; }
  void start_watchdog(std::uint32_t counts) noexcept { watchdog_timeout = counts; }
  void set_watchdog(std::uint32_t counts) noexcept { watchdog_timeout = counts; }
  void feed_watchdog() noexcept { ++feeds; }
  void start_uart(std::uint32_t baud) noexcept { uart_baud = baud; }
  void uart_write(std::uint8_t b) noexcept {
    wire.push_back(b);
    tx_pending = true;
  }
  bool uart_ready() noexcept { return true; }
  void mask_uart_tx(bool masked) noexcept { tx_masked = masked; }
  void disable_interrupts() noexcept {}
  void enable_interrupts() noexcept {}
  void wait_for_interrupt() noexcept { ++sleeps; }
  std::uint32_t boots() const noexcept { return boot_count; }
  std::uint32_t reset_cause() const noexcept { return 0u; }

  // The driver: the UART's pending transmit-empty interrupts, delivered.
  template <class App>
  void deliver_tx(App& app) {
    while (tx_pending && !tx_masked) {
      tx_pending = false;
      app.on_uart_tx_ready();
    }
  }

  std::uint32_t clock = 0;
  std::uint32_t counts_per_reading = 0;  // how far each now() advances the clock
  float state[N] = {};
  float command[M] = {};
  std::uint64_t commands = 0, ticks_acknowledged = 0, feeds = 0, sleeps = 0;
  std::uint32_t period = 0, watchdog_timeout = 0, uart_baud = 0, boot_count = 1;
  bool tick_running = false, tx_pending = false, tx_masked = false;
  std::vector<std::uint8_t> wire;

 private:
  NorFlashModel& flash_;
};

}  // namespace adp::sim
