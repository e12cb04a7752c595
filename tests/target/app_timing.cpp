// Instruction counts of the real-time application's tick interrupt on the
// target under QEMU -icount shift=0 (the method of timing.cpp and
// perf_harness.hpp), for reports/timing.json:
//
//   isr_instructions             the whole handler of the control timer's
//                                interrupt (adp_irq_handler_8: the deadline
//                                checks, Controller::tick(), the telemetry
//                                ring), from its first instruction to its
//                                return; the exception entry and return are
//                                not instructions and are not counted
//   irq_to_command_instructions  from the handler's first instruction to the
//                                command written: the instructions before a
//                                clock-reading call placed right after the
//                                command store (a second application whose
//                                sensor-and-actuator writes the command and
//                                then makes that call)
//
// Each is measured once per state over the states of timing.cpp's classes
// (nominal, out of the envelope, NaN, Inf), with the telemetry ring filling
// up and then full (publish and drop take the same instructions). The
// interrupt is raised by a write to NVIC_ISPR inside the window; the same
// window around an interrupt whose handler is one `bx lr` (for the whole
// ISR) or `push; bl stamp` (for the command) cancels the harness, the
// pending write and the exception entry.
//
// The application boots from its parameter flash, provisioned here with
// the timing parameters (perf_params.hpp); the control timer and the
// watchdog are stopped after boot so that only the window's interrupt runs.
#include <cstdint>
#include <cstring>
#include <initializer_list>

#include "adp/app/application.hpp"
#include "adp/app/mps2/board.hpp"
#include "adp/hal/cortex_m/console.hpp"
#include "adp/hal/cortex_m/nvic.hpp"
#include "adp/hal/cortex_m/registers.hpp"
#include "adp/hal/cortex_m/systick_clock.hpp"
#include "perf_harness.hpp"
#include "perf_params.hpp"

extern "C" {
volatile std::uint32_t g_stamp_turns = 0;
std::uint32_t g_stamp_loads[6];
void adp_perf_stamp() noexcept;
}

// The stamp: the harness's counting spin, called right after a command
// store; its results go to g_stamp_*. The baseline handlers, in assembly so
// their instructions are known: line 10 is one `bx lr`, line 11 calls the
// stamp at once.
asm(R"(
  .syntax unified
  .thumb
  .section .text.adp_perf_stamp,"ax",%progbits
  .global adp_perf_stamp
  .type adp_perf_stamp, %function
  .thumb_func
adp_perf_stamp:
  push {r4, lr}
  ldr r0, =0xE000E018
  ldr r1, =g_stamp_loads
  bl adp_perf_count
  ldr r1, =g_stamp_turns
  str r0, [r1]
  pop {r4, pc}
  .size adp_perf_stamp, . - adp_perf_stamp

  .section .text.adp_irq_handler_10,"ax",%progbits
  .global adp_irq_handler_10
  .type adp_irq_handler_10, %function
  .thumb_func
adp_irq_handler_10:
  bx lr
  .size adp_irq_handler_10, . - adp_irq_handler_10

  .section .text.adp_irq_handler_11,"ax",%progbits
  .global adp_irq_handler_11
  .type adp_irq_handler_11, %function
  .thumb_func
adp_irq_handler_11:
  push {r4, lr}
  bl adp_perf_stamp
  pop {r4, pc}
  .size adp_irq_handler_11, . - adp_irq_handler_11
)");

namespace {

using adp::hal::cortex_m::Console;
using adp::hal::cortex_m::SysTickClock;
namespace nvic = adp::hal::cortex_m::nvic;
namespace harness = adp::perf::harness;
using Shape = adp::PaperShape;
constexpr int n = Shape::n, m = Shape::m;
constexpr std::uint32_t kStates = 256;
constexpr std::uint32_t kSeed = 20240607u;
constexpr unsigned kTickLine = 8, kStampedTickLine = 9, kEmptyLine = 10, kStampBaseLine = 11;

float g_x[n];
volatile float g_command[m];

struct TimingIo {
  void read_state(float* x) noexcept {
    for (int i = 0; i < n; ++i) x[i] = g_x[i];
  }
  void write_command(const float* v) noexcept {
    for (int j = 0; j < m; ++j) g_command[j] = v[j];
  }
};
struct StampedIo {
  void read_state(float* x) noexcept {
    for (int i = 0; i < n; ++i) x[i] = g_x[i];
  }
  void write_command(const float* v) noexcept {
    for (int j = 0; j < m; ++j) g_command[j] = v[j];
    adp_perf_stamp();
  }
};

// Two applications on one flash (the board's RETAINED region): the plain
// one on line 8, the stamped one on line 9.
TimingIo g_io;
StampedIo g_stamped_io;
using PlainBoard = adp::app::mps2::Board<TimingIo>;
using StampedBoard = adp::app::mps2::Board<StampedIo>;
PlainBoard g_board{g_io};
StampedBoard g_stamped_board{g_stamped_io};
adp::app::Application<Shape, PlainBoard> g_app{g_board};
adp::app::Application<Shape, StampedBoard> g_stamped_app{g_stamped_board};

Console g_out;
constexpr std::size_t kBlobBytes = adp::blob::total_bytes(Shape::dims());
std::uint8_t g_blob[kBlobBytes];

unsigned g_line = kTickLine;
__attribute__((noinline)) void pend() noexcept { nvic::set_pending(g_line); }

std::uint32_t isr_count(unsigned line) noexcept {
  g_line = line;
  return harness::count(pend);
}

// A window from the synchronising step to the stamp inside the interrupt
// (harness::window, with the count taken by the stamp).
std::int32_t stamped_window(unsigned line) noexcept {
  for (;;) {
    std::uint32_t s[5];
    g_line = line;
    const std::uint32_t before = SysTickClock::now() >> SysTickClock::kPeriodBits;
    adp_perf_sync(&harness::cvr(), s);
    pend();
    const std::uint32_t after = SysTickClock::now() >> SysTickClock::kPeriodBits;
    if (before != after) continue;
    harness::Window w{};
    w.steps = (s[0] - g_stamp_loads[5]) & SysTickClock::kReload;
    w.turns = g_stamp_turns;
    w.sync_phase = harness::first_change(s[0], s + 1, 4);
    w.count_phase = harness::first_change(g_stamp_loads[5], g_stamp_loads, 5);
    w.valid = w.sync_phase >= 0 && w.count_phase >= 0;
    return harness::window_instructions(w);
  }
}

struct Range {
  std::uint32_t min = 0xFFFFFFFFu, max = 0;
  void add(std::uint32_t v) noexcept {
    min = v < min ? v : min;
    max = v > max ? v : max;
  }
};

void make_state(adp::perf::Lcg& rng, std::uint32_t i, float* x) noexcept {
  for (int k = 0; k < n; ++k) x[k] = 3.9f * rng.symmetric();
  const int which = static_cast<int>(rng.next() >> 31);
  switch (i % 4u) {
    case 1: x[which] = (x[which] < 0.0f ? -1.0f : 1.0f) * (4.5f + 100.0f * (rng.symmetric() + 1.0f)); break;
    case 2: x[which] = __builtin_nanf(""); break;
    case 3: x[which] = (rng.next() & 1u) ? __builtin_inff() : -__builtin_inff(); break;
    default: break;
  }
}

bool provision() noexcept {
  adp::perf::serialise<Shape>(adp::perf::make_params<Shape>(kSeed), adp::perf::make_adaptation<Shape::m>(), g_blob);
  auto& store = g_app.store();
  if (!store.erase(0)) return false;
  for (std::size_t at = 0; at < kBlobBytes; at += 128) {
    const std::size_t take = kBlobBytes - at < 128 ? kBlobBytes - at : 128;
    if (!store.write(0, at, g_blob + at, take)) return false;
  }
  return store.commit(0, 1, static_cast<std::uint32_t>(kBlobBytes));
}

}  // namespace

extern "C" void adp_irq_handler_8() noexcept { g_app.on_tick(); }
extern "C" void adp_irq_handler_9() noexcept { g_stamped_app.on_tick(); }
extern "C" void adp_irq_handler_0() noexcept { adp::app::mps2::uart_rx_irq(g_app); }
extern "C" void adp_irq_handler_1() noexcept { adp::app::mps2::uart_tx_irq(g_app); }

int main() {
  g_board.init();
  g_stamped_board.init();
  SysTickClock::start();
  if (!provision()) {
    g_out.put("app_timing: provisioning the flash failed\n");
    return 1;
  }
  g_app.boot();
  g_stamped_app.boot();
  // Only the window's interrupts from here on.
  adp::app::mps2::kTickTimer.stop();
  adp::app::mps2::kWatchdog.stop();
  nvic::disable(adp::hal::board::kUart0RxIrq);
  nvic::disable(adp::hal::board::kUart0TxIrq);
  for (unsigned line : {kTickLine, kStampedTickLine, kEmptyLine, kStampBaseLine}) {
    nvic::set_priority(line, adp::app::mps2::kTickPriority);
    nvic::enable(line);
  }
  if (!g_app.controller().armed() || !g_stamped_app.controller().armed()) {
    g_out.put("app_timing: the applications did not arm from the flash\n");
    return 1;
  }
  if (!harness::calibrate(g_out)) {
    g_out.put("app_timing: calibration failed\n");
    return 1;
  }
  adp::perf::Lcg rng{kSeed};
  Range isr, irq_to_command;
  for (std::uint32_t i = 0; i < kStates; ++i) {
    make_state(rng, i, g_x);
    isr.add(isr_count(kTickLine) - isr_count(kEmptyLine) + 1u);
    const std::int32_t to_stamp = stamped_window(kStampedTickLine) - stamped_window(kStampBaseLine);
    // The baseline runs push and bl before the stamp, the tick its
    // handler up to the command store and then the bl.
    irq_to_command.add(static_cast<std::uint32_t>(to_stamp + 1));
  }
  const adp::app::link::Status s = g_app.status();
  g_out.put("app_isr states=")
      .put_uint(kStates)
      .put(" seed=")
      .put_uint(kSeed)
      .put(" ticks=")
      .put_uint(s.ticks)
      .put(" frames_dropped=")
      .put_uint(s.frames_dropped)
      .put('\n');
  g_out.put("isr min=").put_uint(isr.min).put(" max=").put_uint(isr.max).put('\n');
  g_out.put("irq_to_command min=").put_uint(irq_to_command.min).put(" max=").put_uint(irq_to_command.max).put('\n');
  if (harness::g_invalid) {
    g_out.put("app_timing: a window's phase could not be read\n");
    return 1;
  }
  g_out.put("DONE\n");
  g_out.flush();
  return 0;
}
