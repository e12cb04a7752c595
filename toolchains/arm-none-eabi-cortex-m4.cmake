# Cortex-M4F: single-precision FPU (FPv4-SP), hard-float ABI.
# Reference board: Arm MPS2 with the AN386 image, modelled by QEMU.
set(ADP_TARGET cortex-m4)
set(ADP_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
set(ADP_QEMU_MACHINE mps2-an386)
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-common.cmake)
