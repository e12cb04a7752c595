// The Armv6-M float fast path (hal/cortex-m/src/armv6m_float.S) against
// libgcc, on the Cortex-M0+ build: __wrap___aeabi_fmul, _fadd, _fsub, _fdiv
// and the comparisons _fcmpeq, _fcmplt, _fcmple, _fcmpgt, _fcmpge
// must give libgcc's __real___aeabi_* result bit for bit on
//   - every pair of a list of edge values (zeros, the smallest and largest
//     normals and subnormals, infinities, NaNs, 1 and its neighbours, values
//     whose sums and products round on a tie),
//   - random bit patterns (every class),
//   - random normal operands of near exponents (cancellation, carries) and
//     of products and quotients near the overflow and underflow thresholds,
//   - divisors at the edges of the divide's reciprocal table bins, and
//     exact quotients.
// Every fast-path call goes through adp_call_checked, which fills r4-r11
// with known values and checks them and sp after the call (AAPCS: the
// callee keeps them); a function that clobbers r5 shows the check catches
// one. It then prints the instructions of one call of each, fast path and
// libgcc's, on typical operands (exact counts under QEMU -icount, the
// harness of the timing images). Any difference or clobber exits 1.
#include <cstdint>

#include "adp/hal/cortex_m/console.hpp"
#include "adp/hal/cortex_m/semihosting.hpp"
#include "perf_harness.hpp"

// Soft-float ABI: a float travels in a core register, as its bits.
extern "C" {
std::uint32_t __wrap___aeabi_fmul(std::uint32_t, std::uint32_t);
std::uint32_t __real___aeabi_fmul(std::uint32_t, std::uint32_t);
std::uint32_t __wrap___aeabi_fadd(std::uint32_t, std::uint32_t);
std::uint32_t __real___aeabi_fadd(std::uint32_t, std::uint32_t);
std::uint32_t __wrap___aeabi_fsub(std::uint32_t, std::uint32_t);
std::uint32_t __real___aeabi_fsub(std::uint32_t, std::uint32_t);
std::uint32_t __wrap___aeabi_fdiv(std::uint32_t, std::uint32_t);
std::uint32_t __real___aeabi_fdiv(std::uint32_t, std::uint32_t);
#define ADP_SOFT_FLOAT_PAIR(op)                                    \
  std::uint32_t __wrap___aeabi_##op(std::uint32_t, std::uint32_t); \
  std::uint32_t __real___aeabi_##op(std::uint32_t, std::uint32_t);
ADP_SOFT_FLOAT_PAIR(fcmpeq)
ADP_SOFT_FLOAT_PAIR(fcmplt)
ADP_SOFT_FLOAT_PAIR(fcmple)
ADP_SOFT_FLOAT_PAIR(fcmpgt)
ADP_SOFT_FLOAT_PAIR(fcmpge)
#undef ADP_SOFT_FLOAT_PAIR
}

// adp_call_checked(a, b, fn): fn(a, b) with r4-r11 holding known values;
// ORs into adp_clobbered the bits that differ in any of them, or in sp,
// after the call. adp_clobbers_r5: a function that breaks the rule.
extern "C" {
std::uint32_t adp_call_checked(std::uint32_t, std::uint32_t, std::uint32_t (*)(std::uint32_t, std::uint32_t));
std::uint32_t adp_clobbers_r5(std::uint32_t, std::uint32_t);
volatile std::uint32_t adp_clobbered = 0, adp_saved_sp = 0;
}
asm(R"(
  .syntax unified
  .thumb
@ r4 |= reg ^ value (r2 and r5 scratch)
.macro ADP_KEPT reg, value
  mov r5, \reg
  ldr r2, =\value
  eors r5, r2
  orrs r4, r5
.endm
  .section .text.adp_call_checked,"ax",%progbits
  .global adp_call_checked
  .type adp_call_checked, %function
  .thumb_func
adp_call_checked:
  push {r4, r5, r6, r7, lr}
  mov r4, r8
  mov r5, r9
  mov r6, r10
  mov r7, r11
  push {r4, r5, r6, r7}
  ldr r4, =0x44444444
  ldr r5, =0x55555555
  ldr r6, =0x66666666
  ldr r7, =0x88888888
  mov r8, r7
  ldr r7, =0x99999999
  mov r9, r7
  ldr r7, =0xaaaaaaaa
  mov r10, r7
  ldr r7, =0xbbbbbbbb
  mov r11, r7
  ldr r7, =adp_saved_sp
  mov r3, sp
  str r3, [r7]
  ldr r7, =0x77777777
  blx r2
  ldr r2, =0x44444444
  eors r4, r2
  ADP_KEPT r5, 0x55555555
  ADP_KEPT r6, 0x66666666
  ADP_KEPT r7, 0x77777777
  ADP_KEPT r8, 0x88888888
  ADP_KEPT r9, 0x99999999
  ADP_KEPT r10, 0xaaaaaaaa
  ADP_KEPT r11, 0xbbbbbbbb
  ldr r2, =adp_saved_sp
  ldr r2, [r2]
  mov r5, sp
  eors r5, r2
  orrs r4, r5
  ldr r2, =adp_clobbered
  ldr r3, [r2]
  orrs r3, r4
  str r3, [r2]
  pop {r4, r5, r6, r7}
  mov r8, r4
  mov r9, r5
  mov r10, r6
  mov r11, r7
  pop {r4, r5, r6, r7, pc}
  .ltorg
  .size adp_call_checked, . - adp_call_checked

  .section .text.adp_clobbers_r5,"ax",%progbits
  .global adp_clobbers_r5
  .type adp_clobbers_r5, %function
  .thumb_func
adp_clobbers_r5:
  movs r5, #1
  bx lr
  .size adp_clobbers_r5, . - adp_clobbers_r5
)");

namespace {

using adp::hal::cortex_m::Console;
namespace harness = adp::perf::harness;

Console g_out;

using Op = std::uint32_t (*)(std::uint32_t, std::uint32_t);
struct Pair {
  const char* name;
  Op fast, real;
};
const Pair kOps[] = {
    {"fmul", __wrap___aeabi_fmul, __real___aeabi_fmul},       {"fadd", __wrap___aeabi_fadd, __real___aeabi_fadd},
    {"fsub", __wrap___aeabi_fsub, __real___aeabi_fsub},       {"fdiv", __wrap___aeabi_fdiv, __real___aeabi_fdiv},
    {"fcmpeq", __wrap___aeabi_fcmpeq, __real___aeabi_fcmpeq}, {"fcmplt", __wrap___aeabi_fcmplt, __real___aeabi_fcmplt},
    {"fcmple", __wrap___aeabi_fcmple, __real___aeabi_fcmple}, {"fcmpgt", __wrap___aeabi_fcmpgt, __real___aeabi_fcmpgt},
    {"fcmpge", __wrap___aeabi_fcmpge, __real___aeabi_fcmpge}};
constexpr int kOpCount = sizeof kOps / sizeof kOps[0];

std::uint32_t g_state = 0x12345678u;
std::uint32_t next() {
  g_state ^= g_state << 13;
  g_state ^= g_state >> 17;
  g_state ^= g_state << 5;
  return g_state;
}

// A normal number of biased exponent e (1..254), random sign and fraction.
std::uint32_t normal(std::uint32_t e) { return (next() & 0x807fffffu) | (e << 23); }

struct Tally {
  std::uint32_t checked = 0, differ = 0;
};
Tally g_tally[kOpCount];

void check(int op, std::uint32_t a, std::uint32_t b) {
  const std::uint32_t f = adp_call_checked(a, b, kOps[op].fast), r = kOps[op].real(a, b);
  ++g_tally[op].checked;
  if (f == r) return;
  if (++g_tally[op].differ <= 5)
    g_out.put("soft_float: DIFFER ")
        .put(kOps[op].name)
        .put(" a=")
        .put_hex(a)
        .put(" b=")
        .put_hex(b)
        .put(" fast=")
        .put_hex(f)
        .put(" libgcc=")
        .put_hex(r)
        .put('\n');
}

void check_all(std::uint32_t a, std::uint32_t b) {
  for (int op = 0; op < kOpCount; ++op) check(op, a, b);
}

constexpr std::uint32_t kEdges[] = {
    0x00000000u, 0x80000000u,               // zeros
    0x00000001u, 0x007fffffu, 0x00400000u,  // subnormals
    0x00800000u, 0x00800001u, 0x00ffffffu,  // the smallest normals
    0x7f7fffffu, 0x7f7ffffeu, 0x7f000000u,  // the largest
    0x7f800000u, 0xff800000u,               // infinities
    0x7fc00000u, 0xffc00001u, 0x7f800001u,
    0x7fa00000u,  // quiet and signalling NaNs
    0x3f800000u, 0x3f800001u, 0x3f7fffffu,
    0xbf800000u,  // 1 and its neighbours
    0x3fc00000u, 0x40000000u, 0x4b000000u,
    0x4b000001u,  // 1.5, 2, 2^23, 2^23 + 1
    0x33800000u, 0x33800001u, 0x337fffffu,
    0x34000000u,  // half an ulp of 1, and near
    0x1f800000u, 0x20000000u, 0x5f800000u,
    0x60000000u,  // products at the thresholds
    0x3f000000u, 0x3e800000u, 0x00800000u | 0x80000000u,
};

void edges() {
  for (std::uint32_t a : kEdges)
    for (std::uint32_t b : kEdges) check_all(a, b);
}

void random_bits(std::uint32_t count) {
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint32_t a = next(), b = next();
    check_all(a, b);
  }
}

void near_exponents(std::uint32_t count) {
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint32_t e = 1u + next() % 254u, d = next() % 28u;
    const std::uint32_t a = normal(e), b = normal(e > d ? e - d : 1u);
    check_all(a, b);
    // a and a value one or two ulps away, of either sign: cancellation.
    const std::uint32_t c = (a + (next() & 3u)) ^ (next() & 0x80000000u);
    if (((c >> 23) & 0xffu) != 0xffu) check_all(a, c);
  }
}

void products_at_thresholds(std::uint32_t count) {
  for (std::uint32_t i = 0; i < count; ++i) {
    // Exponent sums near 127 + 254 (overflow) and 127 + 1 (underflow).
    const std::uint32_t high = 1u + next() % 254u, low = 1u + next() % 254u;
    const std::uint32_t to_over = 381u - high + (next() % 5u) - 2u, to_under = 128u - low + (next() % 5u) - 2u;
    if (to_over >= 1u && to_over <= 254u) check(0, normal(high), normal(to_over));
    if (to_under >= 1u && to_under <= 254u) check(0, normal(low), normal(to_under));
    // Quotients: exponent differences near 127 (overflow) and -126 (underflow).
    const std::uint32_t over_div = high - 127u + (next() % 5u) - 2u, under_div = low + 126u + (next() % 5u) - 2u;
    if (over_div >= 1u && over_div <= 254u) check(3, normal(high), normal(over_div));
    if (under_div >= 1u && under_div <= 254u) check(3, normal(low), normal(under_div));
  }
}

// The divide's reciprocal (a table by the divisor's top 8 significand
// bits, then a Newton step and two multiply digits, corrected by the
// remainder): 7 divisors at both ends of every table bin and next to them,
// against 8 dividends each, at the ends of the significand range and random;
// and exact quotients (a remainder of 0, where the correction step decides
// alone), u v / v for odd u, v whose product has at most 24 bits.
std::uint32_t with_significand(std::uint32_t significand, std::uint32_t e) {
  return (next() & 0x80000000u) | (e << 23) | (significand & 0x007fffffu);
}

void quotients(std::uint32_t count) {
  for (std::uint32_t bin = 0; bin < 128u; ++bin) {
    const std::uint32_t lo = (128u + bin) << 16, hi = lo + 0xffffu;
    const std::uint32_t divisors[] = {lo, lo + 1u, lo + 2u, hi, hi - 1u, hi - 2u, lo + (next() & 0xffffu)};
    for (std::uint32_t d : divisors) {
      const std::uint32_t dividends[] = {d,           d - 1u,      d + 1u,      0x00800000u,
                                         0x00800001u, 0x00ffffffu, 0x00fffffeu, 0x00800000u | (next() & 0x7fffffu)};
      // Exponents near the bias, so that every quotient is normal: the fast
      // path's own cases, not libgcc's against itself.
      for (std::uint32_t a : dividends)
        check(3, with_significand(a, 64u + next() % 128u), with_significand(d, 64u + next() % 128u));
    }
  }
  for (std::uint32_t i = 0; i < count; ++i) {
    std::uint32_t u = next() & 0xfffu, v = next() & 0xfffu;
    u |= 1u;
    v |= 1u;
    if (u * v >= (1u << 24)) continue;
    std::uint32_t a = u * v, b = v;
    while (a < (1u << 23)) a <<= 1;
    while (b < (1u << 23)) b <<= 1;
    check(3, with_significand(a, 64u + next() % 128u), with_significand(b, 64u + next() % 128u));
  }
}

// One call's instructions on fixed operands, through g_fn.
std::uint32_t g_a, g_b;
Op g_op;
__attribute__((noinline)) void call_op() noexcept { asm volatile("" ::"r"(g_op(g_a, g_b)) : "memory"); }

void counts() {
  struct Operands {
    const char* name;
    std::uint32_t a, b;
  };
  const Operands kTypical[] = {{"normal", 0x3fc90fdbu, 0x402df854u},    // pi/2, e
                               {"opposite", 0x3fc90fdbu, 0xbf317218u},  // pi/2, -ln 2
                               {"cancel", 0x3f800001u, 0xbf800000u},    // 1 + ulp, -1
                               {"zero", 0x00000000u, 0x402df854u}};
  for (const Pair& p : kOps)
    for (const Operands& o : kTypical) {
      g_a = o.a;
      g_b = o.b;
      g_op = p.fast;
      const std::uint32_t fast = harness::count(call_op);
      g_op = p.real;
      const std::uint32_t real = harness::count(call_op);
      g_out.put("soft_float: ")
          .put(p.name)
          .put(' ')
          .put(o.name)
          .put(" fast=")
          .put_uint(fast)
          .put(" libgcc=")
          .put_uint(real)
          .put(" (instructions of one call and its harness)\n");
    }
}

}  // namespace

int main() {
  adp::hal::cortex_m::SysTickClock::start();
  adp_call_checked(1u, 2u, adp_clobbers_r5);
  const bool catches = adp_clobbered != 0u;
  adp_clobbered = 0u;
  edges();
  random_bits(300000);
  near_exponents(300000);
  products_at_thresholds(300000);
  quotients(200000);
  bool ok = true;
  for (int op = 0; op < kOpCount; ++op) {
    g_out.put("soft_float: ")
        .put(kOps[op].name)
        .put(" checked=")
        .put_uint(g_tally[op].checked)
        .put(" differ=")
        .put_uint(g_tally[op].differ)
        .put('\n');
    ok = ok && g_tally[op].differ == 0 && g_tally[op].checked > 0;
  }
  g_out.put("soft_float: registers and sp kept=")
      .put(adp_clobbered == 0u ? "yes" : "NO")
      .put(" (a clobber of r5 ")
      .put(catches ? "caught" : "NOT caught")
      .put(")\n");
  ok = ok && adp_clobbered == 0u && catches;
  if (!harness::calibrate(g_out)) {
    g_out.put("soft_float: the harness did not calibrate\n");
    return 1;
  }
  counts();
  g_out.put(ok ? "soft_float: all equal\n" : "soft_float: FAIL\n");
  return ok ? 0 : 1;
}
