# Cortex-M7: FPv5 with double-precision registers (fpv5-d16), hard-float ABI.
# The firmware uses float only; the double unit serves the simulated plant of
# the PIL image. Reference board: Arm MPS2 with the AN500 image, modelled by QEMU.
set(ADP_TARGET cortex-m7)
set(ADP_CPU_FLAGS "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
set(ADP_QEMU_MACHINE mps2-an500)
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-common.cmake)
