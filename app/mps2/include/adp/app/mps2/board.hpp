// The Application's board (application.hpp) on the MPS2 boards (AN385,
// AN386, AN500), from the CMSDK drivers of hal/cmsdk and the addresses of
// the board header:
//
//   clock        dual timer 1, free-running at 25 MHz (one load, no retry)
//   tick         APB timer 0 (line 8), priority kTickPriority
//   link         UART0 (RX line 0, TX line 1), priority kUartPriority, kBaud
//   watchdog     the CMSDK watchdog; its interrupt is the NMI
//   flash        the emulated NOR flash of hal/emulated_nor.hpp over the
//                board's RETAINED region (4 KiB sectors, two slots); a
//                power cut injected there records the cause and resets the
//                part through AIRCR.SYSRESETREQ
//   reset record boots and the cause of the last reset (retained.hpp)
//
// Io is the part's sensor and actuator: read_state(float*) and
// write_command(const float*), noexcept.
//
// Under QEMU 7.2 with -icount shift=0,sleep=off a core sleeping in WFI
// takes the tick's interrupt one period late when the tick's timer is the
// only one counting (target_qemu_facts, docs/qemu.md); with a second APB
// timer counting at the same period it is taken on time. A QEMU image
// calls set_wake_companion(true) to run APB timer 1 that way (its interrupt
// off); a part has no need of it.
#pragma once

#include <cstddef>
#include <cstdint>

#include "adp/hal/board.hpp"
#include "adp/hal/cortex_m/nvic.hpp"
#include "adp/hal/cortex_m/retained.hpp"
#include "adp/hal/emulated_nor.hpp"

namespace adp::app::mps2 {

namespace board = adp::hal::board;
namespace cmsdk = adp::hal::cmsdk;
namespace nvic = adp::hal::cortex_m::nvic;
namespace retained = adp::hal::cortex_m::retained;

// Interrupt priorities (top bits; lower is more urgent). The NMI (the
// watchdog) is above them all.
constexpr std::uint8_t kTickPriority = 0x40;
constexpr std::uint8_t kUartPriority = 0x80;

constexpr cmsdk::DualTimer kClock{board::kDualTimerBase};
constexpr cmsdk::ApbTimer kTickTimer{board::kTimer0Base};
constexpr cmsdk::ApbTimer kCompanionTimer{board::kTimer1Base};
constexpr cmsdk::ApbUart kUart{board::kUart0Base};
constexpr cmsdk::ApbWatchdog kWatchdog{board::kWatchdogBase};

// The emulated flash's power supply on the target: a cut is a reset.
struct ResetPowerSupply {
  bool powered() const noexcept { return true; }
  void cut() noexcept {
    retained::reset_record().pending_cause = static_cast<std::uint32_t>(retained::ResetCause::PowerCut);
    nvic::system_reset();
  }
};
using Flash = hal::EmulatedNor<ResetPowerSupply>;

inline hal::NorGeometry flash_geometry() noexcept {
  const std::size_t size = retained::param_flash_size();
  return hal::NorGeometry{2, size / 2, retained::param_flash_sector(), 256};
}

template <class Io>
class Board {
 public:
  static constexpr std::uint32_t kClockHz = board::kClockHz;
  static constexpr std::uint32_t kBaud = 115200;
  using Flash = mps2::Flash;

  explicit Board(Io& io) noexcept : io_(io), flash_(retained::param_flash(), flash_geometry(), power_) {}

  // Call once before Application::boot(): the clock, the reset record.
  void init() noexcept {
    kClock.start_free_running();
    record_ = &retained::boot_record();
  }
  void set_wake_companion(bool on) noexcept { companion_ = on; }

  Flash& flash() noexcept { return flash_; }
  Io& io() noexcept { return io_; }
  std::uint32_t now() noexcept { return kClock.now(); }
  void read_state(float* x) noexcept { io_.read_state(x); }
  void write_command(const float* v) noexcept { io_.write_command(v); }

  void start_tick(std::uint32_t period_counts) noexcept {
    nvic::set_priority(board::kTimer0Irq, kTickPriority);
    nvic::clear_pending(board::kTimer0Irq);
    nvic::enable(board::kTimer0Irq);
    kTickTimer.start_periodic(period_counts);
    if (companion_) kCompanionTimer.start_periodic(period_counts, false);
  }
  void set_tick_period(std::uint32_t period_counts) noexcept {
    kTickTimer.set_period(period_counts);
    if (companion_) kCompanionTimer.set_period(period_counts);
  }
  void clear_tick() noexcept { kTickTimer.clear_interrupt(); }

  void start_watchdog(std::uint32_t counts) noexcept { kWatchdog.start(counts); }
  void set_watchdog(std::uint32_t counts) noexcept { kWatchdog.set_timeout(counts); }
  void feed_watchdog() noexcept { kWatchdog.feed(); }

  void start_uart(std::uint32_t baud) noexcept {
    kUart.start(kClockHz, baud);
    nvic::set_priority(board::kUart0RxIrq, kUartPriority);
    nvic::set_priority(board::kUart0TxIrq, kUartPriority);
    nvic::enable(board::kUart0RxIrq);
    nvic::enable(board::kUart0TxIrq);
  }
  void uart_write(std::uint8_t b) noexcept { kUart.write(b); }
  bool uart_ready() noexcept { return !kUart.tx_full(); }
  void mask_uart_tx(bool masked) noexcept {
    if (masked) nvic::disable(board::kUart0TxIrq);
    else nvic::enable(board::kUart0TxIrq);
  }

  void disable_interrupts() noexcept { nvic::disable_interrupts(); }
  void enable_interrupts() noexcept { nvic::enable_interrupts(); }
  void wait_for_interrupt() noexcept { nvic::wait_for_interrupt(); }

  std::uint32_t boots() const noexcept { return record_ != nullptr ? record_->boots : 0u; }
  std::uint32_t reset_cause() const noexcept { return record_ != nullptr ? record_->cause : 0u; }

 private:
  Io& io_;
  ResetPowerSupply power_{};
  Flash flash_;
  retained::ResetRecord* record_ = nullptr;
  bool companion_ = false;
};

// The bodies of the application's interrupt handlers (vectors.hpp wires
// them to the vector table).
template <class App>
void uart_rx_irq(App& app) noexcept {
  kUart.clear_interrupts(cmsdk::ApbUart::kIntRx);
  while (kUart.rx_full()) app.on_uart_rx(kUart.read());
  if (kUart.rx_overrun()) kUart.clear_rx_overrun();
}

template <class App>
void uart_tx_irq(App& app) noexcept {
  kUart.clear_interrupts(cmsdk::ApbUart::kIntTx);
  app.on_uart_tx_ready();
}

// The watchdog's first expiry: the safe command, the cause recorded, then
// wait for the reset its second expiry brings.
template <class App>
[[noreturn]] void watchdog_nmi(App& app) noexcept {
  app.on_watchdog_nmi();
  retained::ResetRecord& r = retained::reset_record();
  r.nmi_count = r.nmi_count + 1u;
  r.pending_cause = static_cast<std::uint32_t>(retained::ResetCause::Watchdog);
  for (;;) nvic::wait_for_interrupt();
}

}  // namespace adp::app::mps2
