// What the real-time application relies on in the MPS2 machines of QEMU,
// checked on the QEMU that runs the tests (docs/qemu.md lists each fact and
// this image's line for it). Minimal runtime; run by qemu_facts.py with
// UART0 connected to a file. The image boots three times:
//
//   boot 1  peripheral IDs at the board's addresses; the dual timer counts
//           one step per 40 instructions under -icount shift=0 (25 MHz);
//           APB timers 0 and 1 interrupt on lines 8 and 9 every RELOAD + 1
//           counts, taken on time by a core that waits in WFI while the
//           other timer runs at the same period (the application's
//           configuration; alone, see `quirk` below); WFI with interrupts
//           masked returns for one already pending; UART0 transmits; then
//           a marker goes into the retained region and into a loaded
//           segment, and the watchdog is started and never fed while the
//           core spins: its first expiry must run the NMI, its second reset
//           the machine
//   boot 2  the retained marker survived the reset, the loaded segment was
//           copied again (the marker there is gone), the NMI ran once, one
//           timeout after the start; then the watchdog again, never fed,
//           with the core in WFI and no timer running
//   boot 3  that reset came without an NMI (quirk); AIRCR.SYSRESETREQ
//   boot 4  the retained memory survived the software reset too; exit 0
//
// Every check prints `fact <name> ok|FAIL ...`; any FAIL exits 1. What this
// QEMU does that a part would not is printed as `quirk <name> seen|not-seen`
// and does not fail the test: the application works either way, and the
// line tells when a newer QEMU behaves differently.
#include <cstdint>

#include "adp/hal/board.hpp"
#include "adp/hal/cortex_m/console.hpp"
#include "adp/hal/cortex_m/nvic.hpp"
#include "adp/hal/cortex_m/retained.hpp"
#include "adp/hal/cortex_m/semihosting.hpp"

extern "C" void adp_perf_known_loop(std::uint32_t turns) noexcept;
asm(R"(
  .syntax unified
  .thumb
  .section .text.adp_perf_known_loop,"ax",%progbits
  .global adp_perf_known_loop
  .type adp_perf_known_loop, %function
  .thumb_func
adp_perf_known_loop:
1:
  subs r0, r0, #1
  bne 1b
  bx lr
  .size adp_perf_known_loop, . - adp_perf_known_loop
)");

namespace {

namespace board = adp::hal::board;
namespace cmsdk = adp::hal::cmsdk;
namespace nvic = adp::hal::cortex_m::nvic;
namespace retained = adp::hal::cortex_m::retained;
using adp::hal::cortex_m::Console;

constexpr cmsdk::DualTimer kClock{board::kDualTimerBase};
constexpr cmsdk::ApbTimer kTimer0{board::kTimer0Base};
constexpr cmsdk::ApbTimer kTimer1{board::kTimer1Base};
constexpr cmsdk::ApbUart kUart0{board::kUart0Base};
constexpr cmsdk::ApbWatchdog kWatchdog{board::kWatchdogBase};

// A word in a loaded segment (.data, whose load image QEMU copies again on
// a reset; the startup then copies it to RAM).
volatile std::uint32_t g_loaded_word = 0x11111111u;

// The user words of the reset record.
enum Word : unsigned {
  kPhase,
  kMarker,
  kWatchdogStart,
  kNmiTime,
  kFailures,
};
constexpr std::uint32_t kMarkerValue = 0xC0FFEE01u;
constexpr std::uint32_t kWatchdogCounts = 25000u;  // 1 ms

constexpr int kTimerInterrupts = 6;
constexpr std::uint32_t kTimer0Period = 2000u;  // counts, RELOAD = 1999
volatile std::uint32_t g_timer0_times[kTimerInterrupts];
volatile std::uint32_t g_timer0_count = 0;
volatile std::uint32_t g_timer1_count = 0;
volatile std::uint32_t g_timer1_ipsr = 0;
volatile std::uint32_t g_timer0_ipsr = 0;

std::uint32_t ipsr() noexcept {
  std::uint32_t v;
  asm volatile("mrs %0, ipsr" : "=r"(v));
  return v;
}

int g_failures = 0;

void fact(Console& out, const char* name, bool ok, const char* what, std::uint32_t value) {
  out.put("fact ").put(name).put(ok ? " ok " : " FAIL ").put(what).put('=').put_uint(value).put('\n');
  if (!ok) ++g_failures;
}

void quirk(Console& out, const char* name, bool seen, const char* what, std::uint32_t value) {
  out.put("quirk ").put(name).put(seen ? " seen " : " not-seen ").put(what).put('=').put_uint(value).put('\n');
}

// Timer 0 interrupts: the smallest and largest interval between entries.
void timer0_intervals(bool companion, bool sleep, std::uint32_t& lo, std::uint32_t& hi) {
  g_timer0_count = 0u;
  kTimer0.start_periodic(kTimer0Period);
  if (companion) kTimer1.start_periodic(kTimer0Period);
  while (g_timer0_count < kTimerInterrupts) {
    if (sleep) nvic::wait_for_interrupt();
  }
  kTimer1.stop();
  lo = 0xFFFFFFFFu;
  hi = 0u;
  for (int i = 1; i < kTimerInterrupts; ++i) {
    const std::uint32_t d = g_timer0_times[i] - g_timer0_times[i - 1];
    lo = d < lo ? d : lo;
    hi = d > hi ? d : hi;
  }
}

}  // namespace

extern "C" void adp_irq_handler_8() noexcept {
  kTimer0.clear_interrupt();
  const std::uint32_t i = g_timer0_count;
  if (i < kTimerInterrupts) g_timer0_times[i] = kClock.now();
  g_timer0_count = i + 1u;
  g_timer0_ipsr = ipsr();
}

extern "C" void adp_irq_handler_9() noexcept {
  kTimer1.clear_interrupt();
  kTimer1.stop();
  g_timer1_ipsr = ipsr();
  g_timer1_count = g_timer1_count + 1u;
}

extern "C" void NMI_Handler() noexcept {
  retained::ResetRecord& r = retained::reset_record();
  if (r.nmi_count == 0u) r.user[kNmiTime] = kClock.now();
  r.nmi_count = r.nmi_count + 1u;
  r.pending_cause = static_cast<std::uint32_t>(retained::ResetCause::Watchdog);
}

int main() {
  Console out;
  retained::ResetRecord& r = retained::boot_record();
  kClock.start_free_running();
  const std::uint32_t phase = r.user[kPhase];
  out.put("qemu_facts: ").put(board::kName).put(" boot ").put_uint(r.boots).put(" phase ").put_uint(phase).put('\n');

  if (phase == 0u) {
    fact(out, "power_on_record", r.boots == 1u && r.cause == 0u, "boots", r.boots);
    // The parameter flash's memory at power-on: zero, not erased (0xFF).
    std::uint32_t nonzero = 0;
    for (std::size_t i = 0; i < retained::param_flash_size(); ++i) nonzero += retained::param_flash()[i] != 0u;
    fact(out, "retained_zero_at_power_on", nonzero == 0u, "nonzero_bytes", nonzero);
    // This QEMU's watchdog counts from reset, its interrupt off.
    const std::uint32_t w0 = kWatchdog.value();
    adp_perf_known_loop(1000u);
    const std::uint32_t w1 = kWatchdog.value();
    quirk(out, "watchdog_counts_from_reset_with_inten_off", w1 < w0, "counts", w0 - w1);
    // Peripheral IDs: the part number of each CMSDK block at its address.
    fact(out, "timer0_at_0x40000000", cmsdk::part_number(board::kTimer0Base) == cmsdk::ApbTimer::kPartNumber, "pid0",
         cmsdk::part_number(board::kTimer0Base));
    fact(out, "timer1_at_0x40001000", cmsdk::part_number(board::kTimer1Base) == cmsdk::ApbTimer::kPartNumber, "pid0",
         cmsdk::part_number(board::kTimer1Base));
    fact(out, "dual_timer_at_0x40002000", cmsdk::part_number(board::kDualTimerBase) == cmsdk::DualTimer::kPartNumber,
         "pid0", cmsdk::part_number(board::kDualTimerBase));
    for (int u = 0; u < 5; ++u) {
      char name[] = "uartN_present";
      name[4] = static_cast<char>('0' + u);
      fact(out, name, cmsdk::part_number(board::kUartBases[u]) == cmsdk::ApbUart::kPartNumber, "pid0",
           cmsdk::part_number(board::kUartBases[u]));
    }
    fact(out, "watchdog_at_0x40008000", cmsdk::part_number(board::kWatchdogBase) == cmsdk::ApbWatchdog::kPartNumber,
         "pid0", cmsdk::part_number(board::kWatchdogBase));

    // The dual timer's rate: 2^21 instructions of a known loop.
    const std::uint32_t t0 = kClock.now();
    adp_perf_known_loop(1u << 20);
    const std::uint32_t dt = kClock.now() - t0;
    // 2^21 + a few instructions at 40 per count: 52428.8 counts.
    fact(out, "dual_timer_40_instructions_per_count", dt >= 52428u && dt <= 52430u, "counts_per_2^21_instructions", dt);

    // Timer 0 on line 8: intervals of RELOAD + 1 counts between interrupts,
    // with the core spinning, and waiting in WFI with timer 1 running at
    // the same period (its interrupt disabled in the NVIC).
    nvic::set_priority(board::kTimer0Irq, 0x40);
    nvic::set_priority(board::kTimer1Irq, 0x40);
    nvic::enable(board::kTimer0Irq);
    std::uint32_t lo = 0, hi = 0;
    timer0_intervals(false, false, lo, hi);
    fact(out, "timer0_irq_line_8", g_timer0_ipsr == 16u + board::kTimer0Irq, "ipsr", g_timer0_ipsr);
    fact(out, "timer0_period_reload_plus_1_min", lo == kTimer0Period, "counts", lo);
    fact(out, "timer0_period_reload_plus_1_max", hi == kTimer0Period, "counts", hi);
    timer0_intervals(true, true, lo, hi);
    fact(out, "wfi_wakes_on_time_with_a_second_timer_min", lo == kTimer0Period, "counts", lo);
    fact(out, "wfi_wakes_on_time_with_a_second_timer_max", hi == kTimer0Period, "counts", hi);
    // Alone, the sleeping core has taken each interrupt one period late.
    timer0_intervals(false, true, lo, hi);
    quirk(out, "wfi_with_one_timer_wakes_a_period_late", lo == 2u * kTimer0Period && hi == 2u * kTimer0Period, "counts",
          hi);
    kTimer0.stop();
    nvic::disable(board::kTimer0Irq);
    nvic::enable(board::kTimer1Irq);
    kTimer1.start_periodic(1000u);
    while (g_timer1_count == 0u) {
    }
    fact(out, "timer1_irq_line_9", g_timer1_ipsr == 16u + board::kTimer1Irq, "ipsr", g_timer1_ipsr);
    nvic::disable(board::kTimer1Irq);

    // The main loop's sleep: with interrupts masked (PRIMASK), WFI returns
    // at once for an interrupt already pending, which runs once unmasked.
    g_timer1_count = 0u;
    kTimer0.start_periodic(100000u, false);  // a timer counting, as in the application
    nvic::enable(board::kTimer1Irq);
    nvic::disable_interrupts();
    nvic::set_pending(board::kTimer1Irq);
    nvic::wait_for_interrupt();
    const std::uint32_t before_unmask = g_timer1_count;
    nvic::enable_interrupts();
    fact(out, "wfi_returns_for_a_masked_pending_interrupt", before_unmask == 0u && g_timer1_count == 1u, "runs",
         g_timer1_count);
    nvic::disable(board::kTimer1Irq);
    kTimer0.stop();

    // UART0: the runner compares what reaches its chardev.
    kUart0.start(board::kClockHz, 115200u);
    for (const char* p = "ADP UART0 OK\n"; *p != '\0'; ++p) {
      while (kUart0.tx_full()) {
      }
      kUart0.write(static_cast<std::uint8_t>(*p));
    }

    // Markers, then the watchdog, never fed.
    r.user[kMarker] = kMarkerValue;
    g_loaded_word = 0x22222222u;
    r.user[kPhase] = 1u;
    r.user[kFailures] = static_cast<std::uint32_t>(g_failures);
    out.put("qemu_facts: watchdog started, not fed\n").flush();
    r.user[kWatchdogStart] = kClock.now();
    kWatchdog.start(kWatchdogCounts);
    for (;;) {
    }
  }

  g_failures = static_cast<int>(r.user[kFailures]);
  if (phase == 1u) {
    fact(out, "watchdog_reset_after_second_expiry", r.boots == 2u && r.cause == 1u, "cause", r.cause);
    fact(out, "watchdog_interrupt_is_nmi", r.nmi_count == 1u, "nmi_count", r.nmi_count);
    // WDOGLOAD = L: the first expiry L counts after the start (L + 1 as the
    // count holds 0 for one step), up to the reading's own count.
    const std::uint32_t to_nmi = r.user[kNmiTime] - r.user[kWatchdogStart];
    fact(out, "watchdog_nmi_after_load_counts", to_nmi >= kWatchdogCounts && to_nmi <= kWatchdogCounts + 2u, "counts",
         to_nmi);
    fact(out, "retained_survives_watchdog_reset", r.user[kMarker] == kMarkerValue, "marker", r.user[kMarker]);
    fact(out, "loaded_segment_copied_again_on_reset", g_loaded_word == 0x11111111u, "word", g_loaded_word);
    r.user[kPhase] = 2u;
    r.user[kFailures] = static_cast<std::uint32_t>(g_failures);
    out.put("qemu_facts: watchdog started, not fed, core in WFI, no timer running\n").flush();
    kWatchdog.start(kWatchdogCounts);
    for (;;) nvic::wait_for_interrupt();
  }

  if (phase == 2u) {
    fact(out, "watchdog_resets_a_core_in_wfi", r.boots == 3u, "boots", r.boots);
    quirk(out, "nmi_does_not_wake_wfi_without_a_timer", r.nmi_count == 1u && r.cause == 4u, "nmi_count", r.nmi_count);
    r.user[kMarker] = kMarkerValue + 1u;
    r.user[kPhase] = 3u;
    r.user[kFailures] = static_cast<std::uint32_t>(g_failures);
    r.pending_cause = static_cast<std::uint32_t>(retained::ResetCause::Software);
    out.put("qemu_facts: AIRCR.SYSRESETREQ\n").flush();
    nvic::system_reset();
  }

  fact(out, "sysresetreq_resets", r.boots == 4u && r.cause == 2u, "cause", r.cause);
  fact(out, "retained_survives_sysresetreq", r.user[kMarker] == kMarkerValue + 1u, "marker", r.user[kMarker]);
  fact(out, "watchdog_stopped_by_reset", !kWatchdog.interrupt_raised(), "ris", kWatchdog.interrupt_raised());
  out.put("qemu_facts: ").put_uint(static_cast<std::uint32_t>(g_failures)).put(" failed\n").flush();
  return g_failures == 0 ? 0 : 1;
}
