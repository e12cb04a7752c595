# Cortex-M0+: Armv6-M, no FPU: float arithmetic in software (libgcc's
# __aeabi_f* routines, behind the fast path of hal/cortex-m/src/armv6m_float.S
# that the images link with --wrap), soft-float ABI. Reference board: QEMU models no
# Cortex-M0+ board whose SysTick steps on a whole number of instructions (the
# micro:bit's Cortex-M0 SysTick runs at 16 MHz, 62.5 instructions a step
# under -icount shift=0), so the image runs on the Arm MPS2 with the AN385
# image (Cortex-M3, 25 MHz, 40 instructions a step), which executes the
# Armv6-M subset; see hal/mps2-an385/board.cmake.
set(ADP_TARGET cortex-m0plus)
set(ADP_CPU_FLAGS "-mcpu=cortex-m0plus -mthumb -mfloat-abi=soft")
set(ADP_QEMU_MACHINE mps2-an385)
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-common.cmake)
