// Branch-free primitives of the tick: the bit pattern of a float and back,
// a float select (and two that compare floats themselves), a gate to zero,
// the two clamps (how each treats a NaN) and the finiteness test.
// The controller, the inverse table and the fixed-point networks use them so
// that the same instructions run whatever the operands.
//
// On an Arm FPU core (ADP_ARM_FP_ASM, config.hpp) GCC compiles plain float
// ternaries into branches (VSEL, their branch-free form, is ARMv8 only), so
// there they are written out as VCMP, VMRS and a VMOV in an IT block. The
// blocks that compare clobber "vfpcc", the FPSCR flags: without it GCC keeps
// its own VCMP result there across the block and reads the block's flags
// instead (seen as a finite state reported non-finite on the Cortex-M4
// self-test). On a core without an FPU (ADP_SOFT_COMPARE) a float compare
// is a library call, so the primitives compare the bit patterns as integers
// (detail::soft below, the same results; tests/test_activation.cpp holds
// them to the float compares). Elsewhere the ternaries are the definition.
#pragma once

#include <cstdint>
#include <cstring>

#include "adp/config.hpp"

#ifdef __SSE2__
#include <xmmintrin.h>
#endif

namespace adp {

namespace detail {

// The bit pattern of f: one VMOV (GCC 12 compiles memcpy of a float argument
// to a store and a load through the stack).
inline std::uint32_t float_bits(float f) noexcept {
  std::uint32_t u;
#ifdef ADP_ARM_FP_ASM
  asm("vmov %0, %1" : "=r"(u) : "t"(f));
#else
  std::memcpy(&u, &f, sizeof u);
#endif
  return u;
}

// The float whose bit pattern is u.
inline float float_from_bits(std::uint32_t u) noexcept {
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

// Float compares on the bit patterns, for a core without an FPU: an
// ordered float's magnitude bits, negated for a negative number, order as
// the floats do (-0 and +0 both 0), and a NaN (magnitude above the
// infinity's) compares false. Defined everywhere, so the host tests them.
namespace soft {
inline std::int32_t order(std::uint32_t bits) noexcept {
  const auto magnitude = static_cast<std::int32_t>(bits & 0x7fffffffu);
  const std::int32_t negative = -static_cast<std::int32_t>(bits >> 31);  // 0 or -1
  return (magnitude ^ negative) - negative;
}
inline bool is_nan(std::uint32_t bits) noexcept { return (bits & 0x7fffffffu) > 0x7f800000u; }
// a > b
inline bool greater(float a, float b) noexcept {
  const std::uint32_t x = float_bits(a), y = float_bits(b);
  const bool nan_x = is_nan(x), nan_y = is_nan(y), above = order(x) > order(y);
  return !(nan_x | nan_y) & above;
}
// a >= b
inline bool greater_equal(float a, float b) noexcept {
  const std::uint32_t x = float_bits(a), y = float_bits(b);
  const bool nan_x = is_nan(x), nan_y = is_nan(y), at_least = order(x) >= order(y);
  return !(nan_x | nan_y) & at_least;
}
// Neither NaN nor infinite: the exponent is not all ones.
inline bool is_finite(float a) noexcept { return (float_bits(a) & 0x7f800000u) != 0x7f800000u; }
// c ? x : +0, by a mask of x's bits.
inline float gate(bool c, float x) noexcept {
  return float_from_bits(float_bits(x) & (0u - static_cast<std::uint32_t>(c)));
}
}  // namespace soft

// c ? a : b
inline float select(bool c, float a, float b) noexcept {
#ifdef ADP_ARM_FP_ASM
  asm("cmp %1, #0\n\t"
      "it ne\n\t"
      "vmovne.f32 %0, %2"
      : "+t"(b)
      : "r"(c), "t"(a)
      : "cc");
  return b;
#else
  return c ? a : b;
#endif
}

// c ? x : a zero, for a finite x: one multiply by 0 or 1 where there is a
// float unit (the zero's sign is x's then); without one, soft::gate, a mask
// of x's bits (+0), where the multiply would be a library call.
inline float gate(bool c, float x) noexcept {
#ifdef ADP_SOFT_COMPARE
  return soft::gate(c, x);
#else
  return static_cast<float>(c) * x;
#endif
}

// a > b ? a : b (a NaN on either side gives b), in one compare where
// select(a > b, a, b) takes two: the adaptive tick's maxima.
inline float larger(float a, float b) noexcept {
#ifdef ADP_ARM_FP_ASM
  asm("vcmp.f32 %1, %0\n\t"
      "vmrs APSR_nzcv, fpscr\n\t"
      "it gt\n\t"
      "vmovgt.f32 %0, %1"
      : "+t"(b)
      : "t"(a)
      : "cc", "vfpcc");
  return b;
#elif defined(ADP_SOFT_COMPARE)
  return soft::greater(a, b) ? a : b;
#else
  return a > b ? a : b;
#endif
}

// x <= y ? a : b (a NaN gives b), in one compare.
inline float select_le(float x, float y, float a, float b) noexcept {
#ifdef ADP_ARM_FP_ASM
  asm("vcmp.f32 %1, %2\n\t"
      "vmrs APSR_nzcv, fpscr\n\t"
      "it ls\n\t"
      "vmovls.f32 %0, %3"
      : "+t"(b)
      : "t"(x), "t"(y), "t"(a)
      : "cc", "vfpcc");
  return b;
#elif defined(ADP_SOFT_COMPARE)
  return soft::greater_equal(y, x) ? a : b;
#else
  return x <= y ? a : b;
#endif
}

// min(max(x, lo), hi); a NaN compares false both times and goes through.
// (MI is "less than" only; LT would also take an unordered compare.)
inline float clamp_nan_through(float x, float lo, float hi) noexcept {
#ifdef ADP_ARM_FP_ASM
  asm("vcmp.f32 %0, %2\n\t"
      "vmrs APSR_nzcv, fpscr\n\t"
      "it gt\n\t"
      "vmovgt.f32 %0, %2\n\t"
      "vcmp.f32 %0, %1\n\t"
      "vmrs APSR_nzcv, fpscr\n\t"
      "it mi\n\t"
      "vmovmi.f32 %0, %1"
      : "+t"(x)
      : "t"(lo), "t"(hi)
      : "cc", "vfpcc");
  return x;
#elif defined(ADP_SOFT_COMPARE)
  x = soft::greater(x, hi) ? hi : x;
  return soft::greater(lo, x) ? lo : x;
#else
  x = x > hi ? hi : x;
  return x < lo ? lo : x;
#endif
}

// x > lo ? (x < hi ? x : hi) : lo; a NaN becomes lo. (LE is "less than,
// equal or unordered".) At a bound the bound itself is returned, so this
// differs from x >= lo ? (x <= hi ? x : hi) : lo only in the sign of a zero
// that equals a bound; it is the form SSE computes in two instructions
// (MAXSS(a, b) is a > b ? a : b, MINSS(a, b) a < b ? a : b).
inline float clamp_nan_low(float x, float lo, float hi) noexcept {
#ifdef ADP_ARM_FP_ASM
  asm("vcmp.f32 %0, %1\n\t"
      "vmrs APSR_nzcv, fpscr\n\t"
      "it le\n\t"
      "vmovle.f32 %0, %1\n\t"
      "vcmp.f32 %0, %2\n\t"
      "vmrs APSR_nzcv, fpscr\n\t"
      "it ge\n\t"
      "vmovge.f32 %0, %2"
      : "+t"(x)
      : "t"(lo), "t"(hi)
      : "cc", "vfpcc");
  return x;
#elif defined(__SSE2__)
  return _mm_cvtss_f32(_mm_min_ss(_mm_max_ss(_mm_set_ss(x), _mm_set_ss(lo)), _mm_set_ss(hi)));
#elif defined(ADP_SOFT_COMPARE)
  x = soft::greater(x, lo) ? x : lo;
  return soft::greater(hi, x) ? x : hi;
#else
  x = x > lo ? x : lo;
  return x < hi ? x : hi;
#endif
}

// Finite (neither NaN nor infinite): x - x is 0 exactly for finite x and NaN
// otherwise. No libm, no branch. (Without an FPU, from the exponent bits.)
inline bool is_finite(float x) noexcept {
#ifdef ADP_SOFT_COMPARE
  return soft::is_finite(x);
#else
  return (x - x) == 0.0f;
#endif
}

}  // namespace detail

}  // namespace adp
