/* Single-precision multiply, add, subtract, divide and compare for Armv6-M
 * (Cortex-M0/M0+, no FPU): a fast path in front of libgcc's __aeabi_fmul,
 * __aeabi_fadd, __aeabi_fsub and __aeabi_fdiv, which stay what computes
 * every case the fast path does not, and the five __aeabi_fcmp* whole.
 *
 * The Armv6-M images link with --wrap=__aeabi_<op> for each of them
 * (hal/cortex-m/CMakeLists.txt): every call the compiler emits reaches
 * __wrap___aeabi_<op> here, and __real___aeabi_<op> is libgcc's. The fast
 * path takes operands that are normal numbers or zeros whose exact result
 * is in the normal range (or zero), and rounds to nearest, ties to even, as
 * IEEE 754 and libgcc do (a rounding that carries past the largest normal
 * gives the infinity, as there). Anything else goes to libgcc: an infinity,
 * a NaN, a subnormal operand, a result whose exponent is out of range
 * before rounding; with the operands as they came, or for an add of finite
 * numbers the larger first, which changes nothing (finite addition
 * commutes exactly). So every result is libgcc's bit for bit, which
 * tests/target/soft_float.cpp checks over random and edge-case operands,
 * and only the instruction count changes (docs/performance.md).
 *
 * Multiply: the 24-bit significands' product from four 16 x 16 -> 32-bit
 * multiplies (Armv6-M has MULS, 32 x 32 -> low 32 bits only), normalised
 * by at most one bit. Add: the operands ordered by magnitude, significands
 * at bits 31..8, the smaller shifted right (a sticky bit for what leaves the
 * word), a difference normalised left by halves (many bits only when the
 * exponents differ by at most one, where no bit was shifted out). Divide:
 * 25 quotient bits from a reciprocal (a 128-entry table, one Newton step,
 * then two digits of 13 and 12 bits by multiplies), corrected by the exact
 * remainder, which is also the sticky bit. In all
 * three the exponent is added in before rounding, so a rounding carry goes
 * into it. Compare: ordered operands as integers (the magnitude bits,
 * negated for a negative number), a NaN false.
 *
 * Armv6-M only: on every other part this file assembles to nothing.
 */
#if defined(__ARM_ARCH_6M__) && !defined(__ARM_FP)
    .syntax unified
    .thumb

@ The entry of a multiply or divide: push, then ea in r2 and eb in r3, to
@ a_tiny when a is a zero or subnormal, to b_tiny when b is, to slow when
@ either is an infinity or a NaN.
.macro ADP_EXPONENTS a_tiny, b_tiny, slow
    push {r3, r4, r5, r6, r7, lr}
    lsls r2, r0, #1
    lsrs r2, r2, #24            @ ea
    beq \a_tiny
    cmp r2, #255
    beq \slow
    lsls r3, r1, #1
    lsrs r3, r3, #24            @ eb
    beq \b_tiny
    cmp r3, #255
    beq \slow
.endm

    .section .text.adp_fmul,"ax",%progbits
    .global __wrap___aeabi_fmul
    .type __wrap___aeabi_fmul, %function
    .thumb_func
__wrap___aeabi_fmul:
    ADP_EXPONENTS .Lmul_a_tiny, .Lmul_b_tiny, .Lmul_slow
    adds r2, r2, r3             @ ea + eb
    lsls r4, r0, #9
    lsrs r4, r4, #25
    adds r4, #128               @ ah: the significand's top 8 bits, the implicit one included
    uxth r5, r0                 @ al: its low 16
    lsls r6, r1, #9
    lsrs r6, r6, #25
    adds r6, #128               @ bh
    uxth r7, r1                 @ bl
    movs r3, r4
    muls r3, r7, r3             @ ah bl
    muls r7, r5, r7             @ al bl: the low word
    muls r5, r6, r5             @ al bh
    muls r4, r6, r4             @ ah bh
    adds r3, r3, r5             @ the middle terms, under 2^25
    lsls r5, r3, #16
    lsrs r3, r3, #16
    adds r6, r7, r5             @ lo
    adcs r4, r3                 @ hi: the product P = hi 2^32 + lo, 2^46 <= P < 2^48
    subs r2, #127               @ E - 1, E the biased exponent when bit 47 of P is set
    lsls r3, r4, #17            @ C = bit 47 of P
    bcs 1f
    adds r6, r6, r6
    adcs r4, r4                 @ P <<= 1
    subs r2, #1
1:
    cmp r2, #253
    bhi .Lmul_slow              @ E outside [1, 254]: overflow or underflow
    lsls r2, r2, #23
    lsls r4, r4, #8
    lsrs r3, r6, #24
    orrs r4, r3                 @ m = P >> 24, 24 bits
    adds r4, r4, r2             @ (E - 1) << 23 plus m, whose bit 23 adds the 1
    eors r0, r1
    lsrs r0, r0, #31
    lsls r0, r0, #31
    orrs r0, r4                 @ the sign
    lsls r6, r6, #8             @ the 24 bits below m, left-aligned: N = the half bit
    bpl 2f
    adds r0, #1                 @ up (a carry goes into the exponent, to infinity at the top)
    lsls r6, r6, #1
    bne 2f
    movs r3, #1
    bics r0, r3                 @ exactly the half: to even
2:
    pop {r3, r4, r5, r6, r7, pc}
.Lmul_a_tiny:                   @ a is a zero or subnormal
    lsls r2, r0, #1
    bne .Lmul_slow
    lsls r3, r1, #1
    lsrs r3, r3, #24
    cmp r3, #255
    beq .Lmul_slow              @ 0 times an infinity or a NaN
.Lmul_zero:
    eors r0, r1
    lsrs r0, r0, #31
    lsls r0, r0, #31            @ a signed zero
    pop {r3, r4, r5, r6, r7, pc}
.Lmul_b_tiny:                   @ a is normal, b a zero or subnormal
    lsls r3, r1, #1
    beq .Lmul_zero
.Lmul_slow:
    bl __real___aeabi_fmul
    pop {r3, r4, r5, r6, r7, pc}
    .size __wrap___aeabi_fmul, . - __wrap___aeabi_fmul

@ r3 >>= r7 (8 <= d <= 25), bit 0 set if a bit was shifted out; uses r1.
.macro ADP_ALIGN_STICKY
    mov ip, r3
    lsrs r3, r7
    movs r1, r3
    lsls r1, r7
    cmp r1, ip                  @ shifted back: equal when no bit was lost
    beq 8f
    movs r1, #1
    orrs r3, r1
8:
.endm

@ An add's operands by magnitude: r4 the larger, r5 the smaller (as they
@ came), r2 and r3 their magnitudes << 1, r6 the larger's exponent E, and the
@ flags of comparing E with 255 (an infinity or a NaN).
.macro ADP_SORT
    lsls r2, r0, #1             @ |a| << 1
    lsls r3, r1, #1             @ |b| << 1
    movs r4, r0
    movs r5, r1
    cmp r2, r3
    bhs 1f
    movs r4, r1
    movs r5, r0
    movs r6, r2
    movs r2, r3
    movs r3, r6
1:
    lsrs r6, r2, #24
    cmp r6, #255
.endm

    .section .text.adp_fadd,"ax",%progbits
    .global __wrap___aeabi_fsub
    .type __wrap___aeabi_fsub, %function
    .thumb_func
__wrap___aeabi_fsub:
    @ a - b is a + (-b), but for a NaN, whose sign libgcc's fsub keeps as it
    @ is: an infinity or a NaN goes to libgcc's fsub with b as it came.
    push {r3, r4, r5, r6, r7, lr}
    movs r2, #1
    lsls r2, r2, #31
    eors r1, r2                 @ -b
    ADP_SORT
    bne .Ladd_sorted
    movs r2, #1
    lsls r2, r2, #31
    eors r1, r2
    bl __real___aeabi_fsub
    pop {r3, r4, r5, r6, r7, pc}
    .size __wrap___aeabi_fsub, . - __wrap___aeabi_fsub

    .global __wrap___aeabi_fadd
    .type __wrap___aeabi_fadd, %function
    .thumb_func
__wrap___aeabi_fadd:
    push {r3, r4, r5, r6, r7, lr}
    ADP_SORT
    beq .Ladd_real              @ an infinity or a NaN, the operands untouched
.Ladd_sorted:                   @ from fsub too: r4, r5 the larger and the smaller, both finite
    lsrs r7, r3, #24
    beq .Ladd_small_tiny        @ the smaller is a zero or subnormal
    subs r7, r6, r7             @ d >= 0
    cmp r7, #25
    bhi .Ladd_big               @ the smaller is below a quarter of the last place
    movs r0, #1
    lsls r0, r0, #31
    lsls r2, r4, #8
    orrs r2, r0                 @ the larger's significand at bits 31..8
    lsls r3, r5, #8
    orrs r3, r0                 @ the smaller's
    eors r5, r4                 @ bit 31: the signs differ
    bmi .Ladd_differ
    cmp r7, #7
    bhi 2f
    lsrs r3, r7                 @ shifted by at most 7: no bit lost
    adds r2, r2, r3
    bcc .Ladd_round
    lsrs r2, r2, #1             @ carry: bit 0 was 0
    orrs r2, r0
    b .Ladd_carried
2:
    ADP_ALIGN_STICKY
    adds r2, r2, r3
    bcc .Ladd_round
    lsrs r2, r2, #1
    bcc 3f
    movs r1, #1
    orrs r2, r1                 @ the bit shifted out, kept as sticky
3:
    orrs r2, r0
.Ladd_carried:
    adds r6, #1
    cmp r6, #255
    beq .Ladd_slow_xored        @ overflow
    b .Ladd_round
.Ladd_differ:
    cmp r7, #8
    bhi 4f
    lsrs r3, r7                 @ no bit lost: the difference is exact
    subs r2, r2, r3
    beq .Ladd_zero              @ x + (-x) = +0
    bmi .Ladd_round
    lsls r1, r2, #1
    bmi 5f
    @ more than one leading zero: d <= 1, cancellation; normalise by halves
    lsrs r1, r2, #16
    bne 6f
    lsls r2, r2, #16
    subs r6, #16
6:
    lsrs r1, r2, #24
    bne 6f
    lsls r2, r2, #8
    subs r6, #8
6:
    lsrs r1, r2, #28
    bne 6f
    lsls r2, r2, #4
    subs r6, #4
6:
    lsrs r1, r2, #30
    bne 6f
    lsls r2, r2, #2
    subs r6, #2
6:
    lsrs r1, r2, #31
    bne .Ladd_normalised
    lsls r1, r2, #1
5:
    movs r2, r1                 @ one bit left
.Ladd_lowered:
    subs r6, #1
.Ladd_normalised:
    cmp r6, #0
    ble .Ladd_slow_xored        @ below the normal range
    b .Ladd_round
4:
    ADP_ALIGN_STICKY
    subs r2, r2, r3             @ d >= 9: at most one leading zero
    bmi .Ladd_round
    lsls r2, r2, #1
    b .Ladd_lowered
.Ladd_round:                    @ r2: significand at bits 31..8, r6: E in [1, 254], r0 = 1 << 31
    subs r1, r6, #1
    lsls r1, r1, #23
    lsls r7, r2, #24            @ the 8 bits below the last place, left-aligned
    lsrs r2, r2, #8
    adds r2, r2, r1             @ (E - 1) << 23 plus the significand, whose bit 23 adds the 1
    ands r0, r4
    orrs r2, r0                 @ the larger's sign
    cmp r7, #0
    bpl 7f
    adds r2, #1                 @ above or at the half: up (a carry goes into the exponent, to infinity at the top)
    lsls r7, r7, #1
    bne 7f
    movs r1, #1
    bics r2, r1                 @ exactly the half: to even
7:
    movs r0, r2
    pop {r3, r4, r5, r6, r7, pc}
.Ladd_small_tiny:               @ the smaller is a zero or subnormal
    cmp r3, #0
    bne .Ladd_slow
    cmp r6, #0
    beq .Ladd_slow              @ two zeros: the sign of the sum is libgcc's to give
.Ladd_big:
    movs r0, r4
    pop {r3, r4, r5, r6, r7, pc}
.Ladd_zero:
    movs r0, #0
    pop {r3, r4, r5, r6, r7, pc}
.Ladd_slow_xored:
    eors r5, r4
.Ladd_slow:                     @ the addition of finite numbers commutes exactly
    movs r0, r4
    movs r1, r5
.Ladd_real:
    bl __real___aeabi_fadd
    pop {r3, r4, r5, r6, r7, pc}
    .size __wrap___aeabi_fadd, . - __wrap___aeabi_fadd

    .section .text.adp_fdiv,"ax",%progbits
    .global __wrap___aeabi_fdiv
    .type __wrap___aeabi_fdiv, %function
    .thumb_func
__wrap___aeabi_fdiv:
    ADP_EXPONENTS .Ldiv_a_tiny, .Ldiv_slow, .Ldiv_slow    @ a zero or subnormal divisor: libgcc's
    b .Ldiv_normal
.Ldiv_a_tiny:                   @ a is a zero or subnormal
    lsls r2, r0, #1
    bne .Ldiv_slow
    lsls r3, r1, #1
    lsrs r3, r3, #24
    beq .Ldiv_slow              @ 0 / 0 or 0 / subnormal
    cmp r3, #255
    beq .Ldiv_slow              @ 0 / infinity or NaN
    eors r0, r1
    lsrs r0, r0, #31
    lsls r0, r0, #31            @ a signed zero
    pop {r3, r4, r5, r6, r7, pc}
.Ldiv_slow:
    bl __real___aeabi_fdiv
    pop {r3, r4, r5, r6, r7, pc}
.Ldiv_normal:
    subs r2, r2, r3
    adds r2, #127               @ E for a quotient in [1, 2)
    movs r5, #1
    lsls r5, r5, #23
    lsls r4, r0, #9
    lsrs r4, r4, #9
    orrs r4, r5                 @ ma
    lsls r6, r1, #9
    lsrs r6, r6, #9
    orrs r6, r5                 @ mb
    cmp r4, r6
    bhs 1f
    lsls r4, r4, #1             @ ma < mb: the quotient's first bit is one place lower
    subs r2, #1
1:
    subs r2, r2, #1
    cmp r2, #253
    bhi .Ldiv_slow              @ E outside [1, 254]: overflow or underflow
    eors r0, r1
    lsrs r0, r0, #31
    lsls r0, r0, #31            @ the sign; r0 and r1 are not needed past here
    @ Q = floor(A 2^24 / B), A = ma in [B, 2B), B = mb in [2^23, 2^24): 25
    @ quotient bits (24 and the round bit) from a reciprocal. Every product
    @ is a MULS (the low 32 bits); each bound below holds for every B and
    @ every A (tools/python/fdiv_reciprocal.py checks them over all 2^23
    @ divisors); the truncations all go down.
    @ y0 ~ 2^38 / B to 8 bits from the table, by B's top 8 bits.
    lsrs r5, r6, #16
    lsls r5, r5, #1
    ldr r7, =.Ldiv_table - 256
    ldrh r5, [r7, r5]           @ y0 < 2^15
    @ One Newton step: e = 2^38 - B y0, |e| <= 2^30, is the low word of
    @ -B y0; y1 = 2^9 y0 + y0 (e >> 14) >> 15 ~ 2^47 / B, below it by at
    @ most 2^-15 of it (|y0 (e >> 14)| < 2^31).
    movs r7, r5
    muls r7, r6, r7
    negs r7, r7
    asrs r7, r7, #14
    muls r7, r5, r7
    asrs r7, r7, #15
    lsls r5, r5, #9
    adds r5, r5, r7             @ y1 < 2^24
    lsrs r5, r5, #8             @ y1 >> 8 < 2^16
    @ The top 13 bits: q1 = (A >> 9) (y1 >> 8) >> 18 (a product < 2^32),
    @ at most Q >> 12; its remainder r1 = 2^12 A - q1 B in [0, 2^25).
    lsrs r7, r4, #9
    muls r7, r5, r7
    lsrs r7, r7, #18            @ q1
    movs r1, r7
    muls r1, r6, r1
    lsls r3, r4, #12
    subs r3, r3, r1             @ r1 (2^12 A wraps; r1 is exact)
    @ The low 12: q2 = (r1 >> 8) (y1 >> 9) >> 18 (a product < 2^32); q =
    @ 2^12 q1 + q2 is Q or Q - 1.
    lsrs r3, r3, #8
    lsrs r5, r5, #1
    muls r3, r5, r3
    lsrs r3, r3, #18            @ q2
    lsls r5, r7, #12
    adds r5, r5, r3             @ q
    movs r1, r5
    muls r1, r6, r1
    lsls r4, r4, #24
    subs r4, r4, r1             @ the remainder 2^24 A - q B, in [0, 2B)
    cmp r4, r6
    blo 2f
    subs r4, r4, r6
    adds r5, #1                 @ q was Q - 1
2:
    @ r5: 24 quotient bits and the round bit; r4 != 0: bits beyond (sticky)
    lsls r2, r2, #23            @ (E - 1) << 23
    lsrs r7, r5, #1             @ m, 24 bits
    adds r7, r7, r2             @ plus the exponent, whose bit 23 of m adds the 1
    orrs r0, r7                 @ the sign
    lsrs r5, r5, #1             @ C: the round bit
    bcc 3f
    adds r0, #1                 @ at or above the half: up
    cmp r4, #0
    bne 3f
    movs r3, #1
    bics r0, r3                 @ exactly the half: to even
3:
    pop {r3, r4, r5, r6, r7, pc}
    .ltorg
    .p2align 1
.Ldiv_table:                    @ floor(2^22 / (i + 128.5)), i = B's bits 22..16
    .set .Ldiv_i, 0
    .rept 128
    .hword 0x800000 / (257 + 2 * .Ldiv_i)
    .set .Ldiv_i, .Ldiv_i + 1
    .endr
    .size __wrap___aeabi_fdiv, . - __wrap___aeabi_fdiv

@ The comparisons, whole (no case is left to libgcc): 1 if the relation
@ holds, else 0, and 0 when either operand is a NaN. Ordered operands
@ compare as integers: a float's magnitude bits, negated for a negative
@ one, order as the floats do, with -0 and +0 both 0.
.macro ADP_FCMP name, cond
    .section .text.adp_\name,"ax",%progbits
    .global __wrap___aeabi_\name
    .type __wrap___aeabi_\name, %function
    .thumb_func
__wrap___aeabi_\name:
    asrs r2, r0, #31
    lsls r3, r0, #1
    lsrs r3, r3, #1
    eors r3, r2
    subs r3, r3, r2             @ a's order
    asrs r2, r1, #31
    mov ip, r1
    lsls r1, r1, #1
    lsrs r1, r1, #1
    eors r1, r2
    subs r1, r1, r2             @ b's
    cmp r3, r1
    b\cond 8f
    movs r0, #0                 @ false, NaN or not
    bx lr
8:                              @ true unless an operand is a NaN
    movs r2, #1
    lsls r2, r2, #24
    lsls r3, r0, #1
    adds r3, r3, r2             @ HI: a is a NaN (|a| << 1 above 0xff000000)
    bhi 9f
    mov r3, ip
    lsls r3, r3, #1
    adds r3, r3, r2
    bhi 9f
    movs r0, #1
    bx lr
9:
    movs r0, #0
    bx lr
    .size __wrap___aeabi_\name, . - __wrap___aeabi_\name
.endm
    ADP_FCMP fcmplt, lt
    ADP_FCMP fcmple, le
    ADP_FCMP fcmpgt, gt
    ADP_FCMP fcmpge, ge

    .section .text.adp_fcmpeq,"ax",%progbits
    .global __wrap___aeabi_fcmpeq
    .type __wrap___aeabi_fcmpeq, %function
    .thumb_func
__wrap___aeabi_fcmpeq:
    cmp r0, r1
    bne 1f
    lsls r2, r0, #1             @ the same bits: equal unless a NaN
    movs r3, #1
    lsls r3, r3, #24
    adds r2, r2, r3
    bhi 9f
    movs r0, #1
    bx lr
1:
    orrs r0, r1
    lsls r0, r0, #1             @ -0 and +0
    beq 8f
9:
    movs r0, #0
    bx lr
8:
    movs r0, #1
    bx lr
    .size __wrap___aeabi_fcmpeq, . - __wrap___aeabi_fcmpeq
#endif
