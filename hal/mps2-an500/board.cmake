# Arm MPS2 + AN500: Cortex-M7, 25 MHz, CMSDK peripherals. QEMU: mps2-an500.
set(ADP_BOARD_CPU cortex-m7)
set(ADP_BOARD_LINKER_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/memory.ld)
set(ADP_BOARD_IRQ_COUNT 32)
set(ADP_BOARD_CLOCK_HZ 25000000)
# Peripheral drivers under hal/ this board uses (board.hpp names their addresses).
set(ADP_BOARD_DRIVERS cmsdk)
