# Drivers for the Arm CMSDK APB peripherals (Cortex-M System Design Kit,
# ARM DDI0479): the APB timer, the dual timer, the UART and the watchdog.
# Every MPS2 board (AN385, AN386, AN500) has them at the same addresses; a
# board names this folder in its board.cmake (ADP_BOARD_DRIVERS) and gives
# the addresses and interrupt lines in its board.hpp. Header-only register
# access, no state, no heap.
add_library(adp_hal_cmsdk INTERFACE)
target_include_directories(adp_hal_cmsdk INTERFACE include)
target_compile_features(adp_hal_cmsdk INTERFACE cxx_std_17)
