/* Cortex-M (Armv7-M and Armv6-M) reset and exception entry, shared by
 * every board.
 *
 * The vector table sits in .isr_vector, which the linker script places at
 * the start of the boot memory (address 0 on the MPS2 boards). Entry 0 is the
 * initial main stack pointer: the handler stack, used by exception handlers
 * only. Reset_Handler then
 *   1. points VTOR at the table,
 *   2. grants full access to CP10/CP11 (the FPU) before any float code runs,
 *   3. copies .data from its load address and zeroes .bss,
 *   4. makes integer division by zero trap, and arms the MPU guard below
 *      the thread stack (see adp_mpu_guard below),
 *   5. switches thread mode to the process stack (PSP), so a thread-stack
 *      overflow traps into a handler that still has a valid stack,
 *   6. calls adp_runtime_init (entry_minimal.cpp or entry_rdimon.cpp: C++
 *      constructors, the command line as argc/argv), then main, then
 *      adp_runtime_exit with main's result, which ends the program through
 *      semihosting and does not return.
 *
 * Every exception without its own handler reports itself and exits with a
 * non-zero code (fault.cpp) instead of spinning. External interrupt n is
 * the weak symbol adp_irq_handler_<n>: an image handles it by defining a
 * function of that name (extern "C").
 *
 * Armv6-M (Cortex-M0/M0+) is built from the same source with only the
 * Armv6-M Thumb instructions, and without what that architecture lacks:
 * step 2 (no FPU; it is left out wherever __ARM_FP is undefined), the
 * divide-by-zero trap (no divide instruction: libgcc's __aeabi_idiv0
 * returns 0) and the MPU guard (the Cortex-M0+ MPU is optional and its
 * regions are 256 bytes at least), and there are no MemManage, BusFault or
 * UsageFault exceptions: every fault is a HardFault. Step 1 stays (VTOR is
 * an implementation option of the Cortex-M0+ that parts include). The
 * Armv7-M code is unchanged.
 */
    .syntax unified
    .thumb

#ifndef ADP_IRQ_COUNT
#error "ADP_IRQ_COUNT (external interrupts of the board) must be defined"
#endif
#if defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_7EM__)
#define ADP_ARMV7M 1
#elif defined(__ARM_ARCH_6M__)
#define ADP_ARMV7M 0
#else
#error "startup.S supports Armv7-M and Armv6-M"
#endif

    .section .isr_vector, "a", %progbits
    .align 2
    .global adp_vector_table
    .type adp_vector_table, %object
adp_vector_table:
    .word __adp_handler_stack_top
    .word Reset_Handler
    .word NMI_Handler
    .word HardFault_Handler
    .word MemManage_Handler
    .word BusFault_Handler
    .word UsageFault_Handler
    .word 0, 0, 0, 0
    .word SVC_Handler
    .word DebugMon_Handler
    .word 0
    .word PendSV_Handler
    .word SysTick_Handler
    /* External interrupt n: adp_irq_handler_<n>, weak aliases of
     * Default_Handler that an image replaces by defining the symbol (the
     * board header names which line is which peripheral). */
    .altmacro
    .macro adp_irq_vector n
    .word adp_irq_handler_\n
    .weak adp_irq_handler_\n
    .thumb_set adp_irq_handler_\n, Default_Handler
    .endm
    .set adp_irq_index, 0
    .rept ADP_IRQ_COUNT
    adp_irq_vector %adp_irq_index
    .set adp_irq_index, adp_irq_index + 1
    .endr
    .noaltmacro
    .size adp_vector_table, . - adp_vector_table

    .text
    .align 2
    .global Reset_Handler
    .type Reset_Handler, %function
    .thumb_func
Reset_Handler:
    /* VTOR */
    ldr   r0, =0xE000ED08
    ldr   r1, =adp_vector_table
    str   r1, [r0]
#if defined(__ARM_FP)
    /* CPACR: CP10 and CP11 full access (bits 20-23). */
    ldr   r0, =0xE000ED88
    ldr   r1, [r0]
    orr   r1, r1, #(0xF << 20)
    str   r1, [r0]
    dsb
    isb
#endif
    /* .data: copy from flash. */
    ldr   r0, =__adp_data_load
    ldr   r1, =__adp_data_start
    ldr   r2, =__adp_data_end
1:  cmp   r1, r2
    bhs   2f
#if ADP_ARMV7M
    ldr   r3, [r0], #4
    str   r3, [r1], #4
#else
    ldm   r0!, {r3}
    stm   r1!, {r3}
#endif
    b     1b
2:  /* .bss: zero. */
    ldr   r1, =__adp_bss_start
    ldr   r2, =__adp_bss_end
    movs  r3, #0
3:  cmp   r1, r2
    bhs   4f
#if ADP_ARMV7M
    str   r3, [r1], #4
#else
    stm   r1!, {r3}
#endif
    b     3b
4:
#if ADP_ARMV7M
    /* CCR: trap integer division by zero (UsageFault) instead of giving 0. */
    ldr   r0, =0xE000ED14
    ldr   r1, [r0]
    orr   r1, r1, #(1 << 4)
    str   r1, [r0]
    bl    adp_mpu_guard
#endif
    /* Thread mode on the process stack. */
    ldr   r0, =__adp_stack_top
    msr   psp, r0
    movs  r0, #2
    msr   control, r0
    isb
    bl    adp_runtime_init       /* r0 = argc */
    ldr   r1, =adp_runtime_argv
    ldr   r1, [r1]               /* r1 = argv */
    bl    main
    bl    adp_runtime_exit       /* r0 = exit code; does not return */
    b     Default_Handler
    .size Reset_Handler, . - Reset_Handler

#if ADP_ARMV7M
/* MPU region 0: no access to the guard block just below the thread stack,
 * so an overflow raises MemManage. The background map stays enabled for
 * privileged code (PRIVDEFENA), so nothing else changes. The guard's base
 * and size come from the linker script (32-byte region, 32-byte aligned). */
    .align 2
    .type adp_mpu_guard, %function
    .thumb_func
adp_mpu_guard:
    ldr   r0, =0xE000ED90        /* MPU_TYPE */
    ldr   r1, [r0]
    ubfx  r1, r1, #8, #8         /* DREGION */
    cbz   r1, 5f                 /* no MPU: nothing to arm */
    ldr   r0, =0xE000ED98        /* MPU_RNR */
    movs  r1, #0
    str   r1, [r0]
    ldr   r1, =__adp_stack_guard
    str   r1, [r0, #4]           /* MPU_RBAR */
    /* MPU_RASR: XN (bit 28), AP = 000 (no access), SIZE = 4 (2^5 = 32 B), ENABLE. */
    ldr   r1, =((1 << 28) | (4 << 1) | 1)
    str   r1, [r0, #8]
    /* SHCSR: enable MemManage, BusFault and UsageFault handlers. */
    ldr   r0, =0xE000ED24
    ldr   r1, [r0]
    orr   r1, r1, #(7 << 16)
    str   r1, [r0]
    /* MPU_CTRL: ENABLE | PRIVDEFENA. */
    ldr   r0, =0xE000ED94
    movs  r1, #5
    str   r1, [r0]
    dsb
    isb
5:  bx    lr
    .size adp_mpu_guard, . - adp_mpu_guard
#endif

/* Unhandled exceptions: pass the stacked frame (from the stack that was in
 * use, EXC_RETURN bit 2) and IPSR to the C++ reporter, which never returns. */
    .align 2
    .global Default_Handler
    .type Default_Handler, %function
    .thumb_func
Default_Handler:
#if ADP_ARMV7M
    tst   lr, #4
    ite   eq
    mrseq r0, msp
    mrsne r0, psp
    mrs   r1, ipsr
    mov   r2, lr
    b     adp_fault_report
#else
    mov   r2, lr
    movs  r0, #4
    tst   r0, r2
    bne   6f
    mrs   r0, msp
    b     7f
6:  mrs   r0, psp
7:  mrs   r1, ipsr
    ldr   r3, =adp_fault_report  /* B reaches 2 KiB only */
    bx    r3
#endif
    .size Default_Handler, . - Default_Handler

    .macro default_alias name
    .weak \name
    .thumb_set \name, Default_Handler
    .endm

    default_alias NMI_Handler
    default_alias HardFault_Handler
    default_alias MemManage_Handler
    default_alias BusFault_Handler
    default_alias UsageFault_Handler
    default_alias SVC_Handler
    default_alias DebugMon_Handler
    default_alias PendSV_Handler
    default_alias SysTick_Handler
