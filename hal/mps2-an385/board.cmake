# Arm MPS2 + AN385: Cortex-M3, 25 MHz, CMSDK peripherals. QEMU: mps2-an385.
# It runs the cortex-m0plus images: the Cortex-M3 executes the Armv6-M
# subset of Thumb, and instruction counts under -icount do not depend on
# the core. The Armv6-M startup leaves the M3's extras (MPU, configurable
# faults) off, so faults behave as on a Cortex-M0+ (all HardFault).
set(ADP_BOARD_CPU cortex-m3)
set(ADP_BOARD_TARGETS cortex-m3 cortex-m0plus)
set(ADP_BOARD_LINKER_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/memory.ld)
set(ADP_BOARD_IRQ_COUNT 32)
set(ADP_BOARD_CLOCK_HZ 25000000)
# Peripheral drivers under hal/ this board uses (board.hpp names their addresses).
set(ADP_BOARD_DRIVERS cmsdk)
