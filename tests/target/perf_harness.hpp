// Exact instruction counts on the MPS2 boards under QEMU -icount shift=0:
// the measurement harness of the timing images (the method is described at
// the top of timing.cpp). Include it in one translation unit per image (it
// defines the spin loops' symbols).
#pragma once

#include <cstdint>

#include "adp/hal/cortex_m/console.hpp"
#include "adp/hal/cortex_m/registers.hpp"
#include "adp/hal/cortex_m/systick_clock.hpp"

// Spin loops of known instruction counts, in the Armv6-M subset of Thumb
// (no high register as a load or store operand), so that one source serves
// every part.
//
//   void adp_perf_sync(volatile std::uint32_t* cvr, std::uint32_t out[5])
//     spins (ldr, cmp, beq) until CVR steps at some instruction S; the load
//     that sees it is S + a, a in {0, 1, 2}. 34 nops later four loads on
//     consecutive instructions straddle the next step, S + 40: the first of
//     them that sees it gives a exactly. out: the value after the first
//     step, then the four loads.
//   std::uint32_t adp_perf_count(volatile std::uint32_t* cvr, std::uint32_t out[6])
//     spins (ldr, adds, cmp, beq: 4 instructions a turn) until CVR steps at
//     E, seen b in {0..3} instructions late; five loads 32 instructions
//     later (a copy of the value seen, then nops) straddle E + 40 and give
//     b. Returns the turns; out: the five loads, then the value after the
//     step.
//   void adp_perf_known_loop(std::uint32_t turns)
//     subs, bne: exactly 2 instructions a turn
asm(R"(
  .syntax unified
  .thumb
  .section .text.adp_perf_sync,"ax",%progbits
  .global adp_perf_sync
  .type adp_perf_sync, %function
  .thumb_func
adp_perf_sync:
  push {r4, r5, r6, r7}
  ldr r2, [r0]
1:
  ldr r3, [r0]
  cmp r3, r2
  beq 1b
  .rept 34
  nop
  .endr
  ldr r4, [r0]
  ldr r5, [r0]
  ldr r6, [r0]
  ldr r7, [r0]
  stmia r1!, {r3, r4, r5, r6, r7}
  pop {r4, r5, r6, r7}
  bx lr
  .size adp_perf_sync, . - adp_perf_sync

  .section .text.adp_perf_count,"ax",%progbits
  .global adp_perf_count
  .type adp_perf_count, %function
  .thumb_func
adp_perf_count:
  push {r4, r5, r6, r7}
  movs r3, #0
  ldr r2, [r0]
1:
  ldr r4, [r0]
  adds r3, r3, #1
  cmp r4, r2
  beq 1b
  mov ip, r4
  .rept 31
  nop
  .endr
  ldr r2, [r0]
  ldr r4, [r0]
  ldr r5, [r0]
  ldr r6, [r0]
  ldr r7, [r0]
  stmia r1!, {r2, r4, r5, r6, r7}
  mov r2, ip
  str r2, [r1]
  mov r0, r3
  pop {r4, r5, r6, r7}
  bx lr
  .size adp_perf_count, . - adp_perf_count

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

extern "C" void adp_perf_sync(volatile std::uint32_t* cvr, std::uint32_t* out) noexcept;
extern "C" std::uint32_t adp_perf_count(volatile std::uint32_t* cvr, std::uint32_t* out) noexcept;
extern "C" void adp_perf_known_loop(std::uint32_t turns) noexcept;

namespace adp::perf::harness {

using adp::hal::cortex_m::Console;
using adp::hal::cortex_m::SysTickClock;
constexpr std::uint32_t kKnownTurns = 1u << 20;

// The reference for the harness: one instruction (bx lr).
__attribute__((noinline)) inline void empty_call() noexcept { asm volatile("" ::: "memory"); }

using Fn = void (*)() noexcept;
inline Fn volatile g_fn = empty_call;

inline volatile std::uint32_t& cvr() noexcept {
  return adp::hal::cortex_m::reg::word(adp::hal::cortex_m::reg::kSystCvr);
}

struct Window {
  std::uint32_t steps;      // SysTick steps between the two synchronising steps
  std::uint32_t turns;      // counting spin turns
  std::int32_t sync_phase;  // index of the first straddling load that saw the next step
  std::int32_t count_phase;
  bool valid;
};

// Index of the first of `count` loads that differs from `before`, or -1 if
// the loads do not switch exactly once from `before` to another value.
inline std::int32_t first_change(std::uint32_t before, const std::uint32_t* loads, int count) noexcept {
  std::int32_t first = -1;
  for (int i = 0; i < count; ++i) {
    const bool changed = loads[i] != before;
    if (changed && first < 0) first = i;
    if (!changed && first >= 0) return -1;
  }
  return first;
}

// One window around `reps` calls of g_fn and, if known_turns > 0, the known
// loop. Retried if the SysTick period wrapped inside it (its interrupt would
// add instructions), which happens once per 2^24 steps.
__attribute__((noinline)) inline Window window(std::uint32_t reps, std::uint32_t known_turns) noexcept {
  for (;;) {
    std::uint32_t s[5], c[6];
    const std::uint32_t before = SysTickClock::now() >> SysTickClock::kPeriodBits;
    adp_perf_sync(&cvr(), s);
    if (known_turns != 0u) adp_perf_known_loop(known_turns);
    for (std::uint32_t r = 0; r < reps; ++r) g_fn();
    const std::uint32_t turns = adp_perf_count(&cvr(), c);
    const std::uint32_t after = SysTickClock::now() >> SysTickClock::kPeriodBits;
    if (before != after) continue;
    Window w{};
    w.steps = (s[0] - c[5]) & SysTickClock::kReload;
    w.turns = turns;
    w.sync_phase = first_change(s[0], s + 1, 4);
    w.count_phase = first_change(c[5], c, 5);
    w.valid = w.sync_phase >= 0 && w.count_phase >= 0;
    return w;
  }
}

inline std::uint32_t g_k = 40;           // instructions per SysTick step (calibrated)
inline std::int32_t g_empty_window = 0;  // instructions of the empty function's window
inline bool g_invalid = false;           // a window whose phase could not be read

// Instructions from the first synchronising step to the second, less the
// counting spin, up to a constant: exact (see the top of the file).
inline std::int32_t window_instructions(const Window& w) noexcept {
  g_invalid = g_invalid || !w.valid;
  return static_cast<std::int32_t>(g_k * w.steps) - static_cast<std::int32_t>(4u * w.turns) + w.sync_phase -
         w.count_phase;
}

// Instructions of one call of fn (its `bx lr` included).
inline std::uint32_t count(Fn fn) noexcept {
  g_fn = fn;
  return static_cast<std::uint32_t>(1 + window_instructions(window(1, 0)) - g_empty_window);
}

inline bool calibrate(Console& g_out) noexcept {
  // k from the known loop: two windows, with 2^20 turns and with one turn,
  // differ by 2 (2^20 - 1) instructions.
  g_fn = empty_call;
  const Window with = window(0, kKnownTurns);
  const Window without = window(0, 1);
  const std::int32_t instructions = 2 * static_cast<std::int32_t>(kKnownTurns - 1u);
  const std::int32_t dsteps = static_cast<std::int32_t>(with.steps - without.steps);
  const std::int32_t rest = -4 * (static_cast<std::int32_t>(with.turns) - static_cast<std::int32_t>(without.turns)) +
                            (with.sync_phase - without.sync_phase) - (with.count_phase - without.count_phase);
  // instructions = k dsteps + rest
  const std::int32_t k_x1000 =
      static_cast<std::int32_t>((static_cast<std::int64_t>(instructions) - rest) * 1000 / dsteps);
  const bool exact = (instructions - rest) % dsteps == 0;
  g_k = static_cast<std::uint32_t>((instructions - rest) / dsteps);
  g_out.put("calibration known_loop_instructions=")
      .put_int(instructions)
      .put(" systick_steps=")
      .put_int(dsteps)
      .put(" spin_and_phase_instructions=")
      .put_int(rest)
      .put(" instructions_per_step_x1000=")
      .put_int(k_x1000)
      .put(" instructions_per_step=")
      .put_uint(g_k)
      .put(" exact=")
      .put(exact ? "true" : "false")
      .put('\n');
  // The empty function's window from many start phases: it must not move.
  std::int32_t lo = 0x7fffffff, hi = -0x7fffffff;
  for (std::uint32_t i = 0; i < 64; ++i) {
    adp_perf_known_loop(1u + i);  // shifts the start phase by 2 i instructions
    const std::int32_t w = window_instructions(window(1, 0));
    lo = w < lo ? w : lo;
    hi = w > hi ? w : hi;
  }
  g_empty_window = lo;
  g_out.put("calibration empty_window_min=")
      .put_int(lo)
      .put(" empty_window_max=")
      .put_int(hi)
      .put(" phases_read=")
      .put(g_invalid ? "false" : "true")
      .put('\n');
  return exact && g_k == 40u && lo == hi && with.valid && without.valid && !g_invalid;
}

}  // namespace adp::perf::harness
