# Shared part of the arm-none-eabi toolchain files. The part file sets
#   ADP_TARGET          part name (cortex-m4, cortex-m7, ...)
#   ADP_CPU_FLAGS       -mcpu/-mthumb/-mfpu/-mfloat-abi for that part
#   ADP_QEMU_MACHINE    QEMU machine that models the part's reference board
# and includes this file, which turns them into compilers and flags.
#
# Every firmware translation unit is built with -fstack-usage, so the
# compiler leaves a <object>.su file with each function's frame size next to
# the object: the stack budget of an image is checked from those files.

set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

# Cross compilers cannot link a test program without a board's startup code
# and linker script, so compiler checks build a static library instead.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(ADP_TOOLCHAIN_PREFIX arm-none-eabi-)
find_program(CMAKE_C_COMPILER ${ADP_TOOLCHAIN_PREFIX}gcc REQUIRED)
find_program(CMAKE_CXX_COMPILER ${ADP_TOOLCHAIN_PREFIX}g++ REQUIRED)
set(CMAKE_ASM_COMPILER ${CMAKE_C_COMPILER})
find_program(CMAKE_OBJCOPY ${ADP_TOOLCHAIN_PREFIX}objcopy)
find_program(CMAKE_OBJDUMP ${ADP_TOOLCHAIN_PREFIX}objdump)
find_program(CMAKE_NM ${ADP_TOOLCHAIN_PREFIX}nm)
find_program(ADP_SIZE_TOOL ${ADP_TOOLCHAIN_PREFIX}size)

# Armv6-M parts (Cortex-M0, M0+, M1): no FPU, no divide instruction, no
# MPU guard or configurable faults in the startup (hal/cortex-m/src/startup.S).
if(ADP_CPU_FLAGS MATCHES "-mcpu=cortex-m(0|0plus|1)( |$)")
  set(ADP_ARMV6M ON)
else()
  set(ADP_ARMV6M OFF)
endif()

# The QEMU machine is also the default board folder under hal/; another
# board for the same part is chosen with -DADP_BOARD=<folder>.
set(ADP_BOARD "${ADP_QEMU_MACHINE}" CACHE STRING "Board folder under hal/ (memory map, linker script)")

set(ADP_TARGET_COMMON_FLAGS "${ADP_CPU_FLAGS} -ffunction-sections -fdata-sections -fstack-usage")
set(CMAKE_C_FLAGS_INIT "${ADP_TARGET_COMMON_FLAGS}")
# C++ on the target: no exceptions, no RTTI, no unwind tables; function-local
# statics need no guard locks (one thread, no RTOS).
set(CMAKE_CXX_FLAGS_INIT
    "${ADP_TARGET_COMMON_FLAGS} -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-unwind-tables -fno-asynchronous-unwind-tables")
set(CMAKE_ASM_FLAGS_INIT "${ADP_CPU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${ADP_CPU_FLAGS} -Wl,--gc-sections")

# Host programs and packages are never taken from a target sysroot.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
