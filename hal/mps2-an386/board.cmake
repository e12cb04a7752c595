# Arm MPS2 + AN386: Cortex-M4F, 25 MHz, CMSDK peripherals. QEMU: mps2-an386.
set(ADP_BOARD_CPU cortex-m4)
set(ADP_BOARD_LINKER_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/memory.ld)
set(ADP_BOARD_IRQ_COUNT 32)
set(ADP_BOARD_CLOCK_HZ 25000000)
# Peripheral drivers under hal/ this board uses (board.hpp names their addresses).
set(ADP_BOARD_DRIVERS cmsdk)
