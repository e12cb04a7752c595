// The firmware's build macros, in one place. Each is decided from the
// compiler and the target; none is meant to be set by hand except
// ADP_NO_SIMD.
//
//   ADP_SIMD        host with 128-bit float SIMD (SSE2, NEON) under GCC or
//                   Clang: layers of a multiple of four units and fast_tanh
//                   run four lanes at a time (f32x4, activation.hpp, mlp.hpp).
//                   Define ADP_NO_SIMD to turn it off. Never on Cortex-M.
//   ADP_SHUFFLE     __builtin_shufflevector exists (Clang, GCC 12+), used by
//                   the four-lane layers.
//   ADP_ARM_FP_ASM  Thumb-2 core with a single-precision FPU (Cortex-M4F,
//                   M7): the branch-free primitives are written as VCMP, VMRS
//                   and IT blocks (branchless.hpp).
//   ADP_SOFT_COMPARE  a core without an FPU (Armv6-M, soft float): the
//                   branch-free primitives compare floats as integers
//                   (detail::soft, branchless.hpp) instead of calling the
//                   soft-float compares, with the same results.
//   ADP_UNROLL      full unrolling of the fixed-size loops (GCC 8+, Clang);
//                   empty elsewhere.
//   ADP_BOOT        code that runs at init, a restart or a parameter
//                   update, never in the tick (blob::load and its checks,
//                   the adaptive estimator's loading): cold, compiled for
//                   size (GCC, Clang). On the blob reader it saves 852-940 B
//                   of core flash on the three parts.
//   ADP_OUT_OF_TICK code called from the tick but kept out of it and
//                   compiled for size (the adaptive estimator's update):
//                   measured on the Cortex-M4, inlined it cost the adaptive
//                   tick 78 instructions of register pressure, and -Os saves
//                   4 more and 20 bytes.
#pragma once

#if defined(__GNUC__) && (defined(__SSE2__) || defined(__ARM_NEON)) && !defined(ADP_NO_SIMD)
#define ADP_SIMD 1
#endif

#if defined(ADP_SIMD) && defined(__has_builtin)
#if __has_builtin(__builtin_shufflevector)
#define ADP_SHUFFLE 1
#endif
#endif

#if defined(__arm__) && defined(__ARM_FP) && (__ARM_FP & 4) && defined(__thumb2__)
#define ADP_ARM_FP_ASM 1
#endif

#if defined(__arm__) && !defined(__ARM_FP)
#define ADP_SOFT_COMPARE 1
#endif

#if defined(__GNUC__)
#define ADP_PRAGMA(x) _Pragma(#x)
#if defined(__clang__)
#define ADP_UNROLL ADP_PRAGMA(unroll)
#else
#define ADP_UNROLL ADP_PRAGMA(GCC unroll 128)
#endif
#else
#define ADP_UNROLL
#endif

#if defined(__GNUC__) && !defined(__clang__)
#define ADP_BOOT __attribute__((cold, optimize("Os")))
#define ADP_OUT_OF_TICK __attribute__((noinline, optimize("Os")))
#elif defined(__GNUC__)
#define ADP_BOOT __attribute__((cold, minsize))
#define ADP_OUT_OF_TICK __attribute__((noinline, minsize))
#else
#define ADP_BOOT
#define ADP_OUT_OF_TICK
#endif
