# Target images and their QEMU tests (cross builds only).
#
#   target_selftest   minimal runtime (no libc I/O, no heap): the firmware's
#                     checks on the target FPU; one CTest per group, `unit`
#   target_faults     minimal runtime: the default handlers report a fault
#                     and exit non-zero; `unit`
#   pil_loop          rdimon runtime: the controller in closed loop with the
#                     simulated plant, blob read from a host file; `pil`
#
# Every image runs as
#   qemu-system-arm -M <machine> -nographic -monitor none
#     -icount shift=0,sleep=off
#     -semihosting-config enable=on,target=native,arg=<image>,arg=<a1>,...
#     -kernel <image>.elf
# -icount makes SysTick count executed instructions (one count per 40 at the
# MPS2's 25 MHz), so every run is deterministic; sleep=off lets WFI skip idle
# time. The semihosting `arg=` values become argv (QEMU joins them with
# spaces, so an argument cannot contain one; a comma is written ",,").

set(ADP_HOST_BUILD_DIR "${PROJECT_SOURCE_DIR}/build/host" CACHE PATH "Host build folder whose tools/adp the PIL test runs")
find_program(ADP_QEMU qemu-system-arm)
find_program(ADP_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT ADP_PYTHON3)
  find_program(ADP_PYTHON3 python3)
endif()

set(ADP_QEMU_ARGS -M ${ADP_QEMU_MACHINE} -nographic -monitor none -icount shift=0,sleep=off)

# adp_qemu_test(<test> <image target> LABELS ... [ARGS ...]
#               [EXIT_CODE n [OUTPUT regex]] [TIMEOUT s])
# Without EXIT_CODE the test passes on exit code 0.
function(adp_qemu_test test image)
  cmake_parse_arguments(PARSE_ARGV 2 T "" "EXIT_CODE;OUTPUT;TIMEOUT" "LABELS;ARGS")
  set(semihosting "enable=on,target=native,arg=${image}")
  foreach(a IN LISTS T_ARGS)
    string(REPLACE "," ",," a "${a}")
    string(APPEND semihosting ",arg=${a}")
  endforeach()
  set(qemu ${ADP_QEMU} ${ADP_QEMU_ARGS} -semihosting-config ${semihosting} -kernel $<TARGET_FILE:${image}>)
  if(NOT ADP_QEMU)
    add_test(NAME ${test} COMMAND ${CMAKE_COMMAND} -E false)
    message(WARNING "qemu-system-arm not found (apt-get install qemu-system-arm): ${test} will fail")
  elseif(DEFINED T_EXIT_CODE)
    set(expect -DEXPECT_CODE=${T_EXIT_CODE})
    if(DEFINED T_OUTPUT)
      list(APPEND expect "-DEXPECT_OUTPUT=${T_OUTPUT}")
    endif()
    add_test(NAME ${test} COMMAND ${CMAKE_COMMAND} ${expect} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_expect.cmake -- ${qemu})
  else()
    add_test(NAME ${test} COMMAND ${qemu})
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 60)
  endif()
  set_tests_properties(${test} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
endfunction()

# Target images are built with the firmware's strict warnings.
adp_add_target_image(target_selftest RUNTIME minimal SOURCES selftest.cpp)
target_link_libraries(target_selftest PRIVATE adp_firmware adp_firmware_strict)

adp_add_target_image(target_faults RUNTIME minimal SOURCES faults.cpp)
target_link_libraries(target_faults PRIVATE adp_firmware_strict)

adp_add_target_image(pil_loop RUNTIME rdimon HEAP_BYTES 0x10000 SOURCES pil_loop.cpp)
target_include_directories(pil_loop PRIVATE ${PROJECT_SOURCE_DIR}/sim/include)
target_link_libraries(pil_loop PRIVATE adp_firmware)
target_compile_options(pil_loop PRIVATE -Wall -Wextra -Werror)
#   pil_loop_adaptive the same with the adaptive controller (DeadZoneAdaptation)
adp_add_target_image(pil_loop_adaptive RUNTIME rdimon HEAP_BYTES 0x10000 SOURCES pil_loop.cpp)
target_include_directories(pil_loop_adaptive PRIVATE ${PROJECT_SOURCE_DIR}/sim/include)
target_link_libraries(pil_loop_adaptive PRIVATE adp_firmware)
target_compile_definitions(pil_loop_adaptive PRIVATE ADP_PIL_ADAPTIVE)
target_compile_options(pil_loop_adaptive PRIVATE -Wall -Wextra -Werror)

foreach(group blob limits fast_tanh clamps fixed clock)
  adp_qemu_test(target_selftest_${group} target_selftest LABELS unit ARGS ${group})
endforeach()

# Exit code 128 + exception number, after a one-line report.
adp_qemu_test(target_fault_hardfault target_faults LABELS unit ARGS hardfault
  EXIT_CODE 131 OUTPUT "fault: HardFault \\(exception 3\\)")
if(ADP_ARMV6M)
  # Armv6-M: a bus error is a HardFault; there is no divide instruction to
  # trap (libgcc's __aeabi_idiv0 returns 0) and no MPU guard (startup.S).
  adp_qemu_test(target_fault_busfault target_faults LABELS unit ARGS busfault
    EXIT_CODE 131 OUTPUT "fault: HardFault \\(exception 3\\)")
else()
  adp_qemu_test(target_fault_divide target_faults LABELS unit ARGS divide
    EXIT_CODE 134 OUTPUT "fault: UsageFault \\(exception 6\\)")
  adp_qemu_test(target_fault_busfault target_faults LABELS unit ARGS busfault
    EXIT_CODE 133 OUTPUT "fault: BusFault \\(exception 5\\).*bfar=0x30000000")
  adp_qemu_test(target_fault_stack_overflow target_faults LABELS unit ARGS overflow
    EXIT_CODE 132 OUTPUT "fault: MemManage \\(exception 4\\): thread stack overflow")
endif()
adp_qemu_test(target_exit_code target_faults LABELS unit ARGS exit7 EXIT_CODE 7)

# The firmware and HAL libraries reference no heap, exceptions, double or
# libm; and the script does catch each kind of reference in a library that
# has them.
add_test(NAME target_symbol_checks COMMAND ${PROJECT_SOURCE_DIR}/tools/target-checks ${PROJECT_BINARY_DIR})
add_library(target_checks_probe STATIC checks_probe.cpp)
# Double arithmetic is a library call (__aeabi_ddiv) on a single-precision
# FPU and an instruction (vdiv.f64) on a double-precision one.
if(ADP_CPU_FLAGS MATCHES "fpv5-d16|fp-armv8")
  set(caught "FORBIDDEN: _Znwj.*FORBIDDEN: expf.*FORBIDDEN: malloc.*FORBIDDEN: tanhf.*"
             "FORBIDDEN: double-precision instruction vdiv.f64")
else()
  set(caught "FORBIDDEN: _Znwj.*FORBIDDEN: __aeabi_ddiv.*FORBIDDEN: expf.*FORBIDDEN: malloc.*"
             "FORBIDDEN: tanhf")
endif()
string(CONCAT caught ${caught})
add_test(NAME target_symbol_checks_catch
  COMMAND ${CMAKE_COMMAND} -DEXPECT_CODE=1
    "-DEXPECT_OUTPUT=${caught}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_expect.cmake --
    ${PROJECT_SOURCE_DIR}/tools/target-checks --lib $<TARGET_FILE:target_checks_probe>)
set_tests_properties(target_symbol_checks target_symbol_checks_catch PROPERTIES LABELS unit)
# A soft-float helper is how float works without an FPU, and a fault with one.
if(NOT ADP_CPU_FLAGS MATCHES "-mfloat-abi=soft")
  add_test(NAME target_symbol_checks_catch_soft_float
    COMMAND ${CMAKE_COMMAND} -DEXPECT_CODE=1 "-DEXPECT_OUTPUT=FORBIDDEN: __aeabi_fmul"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/run_expect.cmake --
      ${PROJECT_SOURCE_DIR}/tools/target-checks --lib $<TARGET_FILE:target_checks_probe>)
  set_tests_properties(target_symbol_checks_catch_soft_float PROPERTIES LABELS unit)
endif()

# PIL against SIL: needs the host CLI (build/host/tools/adp).
if(ADP_PYTHON3)
  add_test(NAME target_pil_vs_sil
    COMMAND ${ADP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/pil_vs_sil.py
      --source-dir ${PROJECT_SOURCE_DIR}
      --host-build-dir ${ADP_HOST_BUILD_DIR}
      --scratch ${CMAKE_CURRENT_BINARY_DIR}/pil_vs_sil
      --qemu ${ADP_QEMU}
      --machine ${ADP_QEMU_MACHINE}
      --image $<TARGET_FILE:pil_loop>)
  set_tests_properties(target_pil_vs_sil PROPERTIES LABELS pil TIMEOUT 600)
  # The adaptive controller on a drifted actuator (both breakpoints +30%).
  add_test(NAME target_pil_vs_sil_adaptive
    COMMAND ${ADP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/pil_vs_sil.py
      --source-dir ${PROJECT_SOURCE_DIR}
      --host-build-dir ${ADP_HOST_BUILD_DIR}
      --scratch ${CMAKE_CURRENT_BINARY_DIR}/pil_vs_sil_adaptive
      --qemu ${ADP_QEMU}
      --machine ${ADP_QEMU_MACHINE}
      --image $<TARGET_FILE:pil_loop_adaptive>
      --adapt --drift b_l=-0.13,b_r=0.13)
  set_tests_properties(target_pil_vs_sil_adaptive PROPERTIES LABELS pil TIMEOUT 600)
endif()

# The real-time application (app/) in closed loop with the plant on the
# target: tests/target/app_scenarios.py runs its scenarios (docs/realtime.md).
# Armv7-M parts (the AN386 and AN500 boards of the issue).
if(NOT ADP_ARMV6M)
  adp_add_target_image(app_image RUNTIME minimal SOURCES app_image.cpp)
  target_include_directories(app_image PRIVATE ${PROJECT_SOURCE_DIR}/sim/include)
  target_link_libraries(app_image PRIVATE adp_app_mps2 adp_firmware_strict m)
  # The tick interrupt's instruction counts (timing.json, perf.cmake).
  adp_add_target_image(app_timing RUNTIME minimal SOURCES app_timing.cpp)
  target_link_libraries(app_timing PRIVATE adp_app_mps2 adp_firmware_strict)
  # The application's footprint (app_footprint.json, perf.cmake).
  adp_add_target_image(app_footprint RUNTIME minimal SOURCES app_footprint.cpp STACK_BYTES 2048)
  target_link_libraries(app_footprint PRIVATE adp_app_mps2 adp_firmware_strict)
  target_compile_options(app_footprint PRIVATE -fcallgraph-info=su)
endif()

# The firmware as another project consumes it (tests/package): installed and
# found with find_package(adp), and through add_subdirectory, each linked
# into an image with a header `adp export` generates and run under QEMU.
# Needs the host CLI too; built for the Cortex-M4 only.
if(ADP_PYTHON3 AND ADP_QEMU AND ADP_TARGET STREQUAL "cortex-m4")
  add_test(NAME target_package
    COMMAND ${ADP_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/package/package_test.py
      --source-dir ${PROJECT_SOURCE_DIR}
      --host-build-dir ${ADP_HOST_BUILD_DIR}
      --build-dir ${PROJECT_BINARY_DIR}
      --toolchain ${CMAKE_TOOLCHAIN_FILE}
      --scratch ${CMAKE_CURRENT_BINARY_DIR}/package
      --cmake ${CMAKE_COMMAND}
      --qemu ${ADP_QEMU}
      --machine ${ADP_QEMU_MACHINE}
      "--launcher=${CMAKE_CXX_COMPILER_LAUNCHER}")
  set_tests_properties(target_package PROPERTIES LABELS pil TIMEOUT 600)
endif()

# Performance and footprint (timing, footprint, image symbol checks).
include(${CMAKE_CURRENT_SOURCE_DIR}/perf.cmake)

# The application's scenarios under QEMU (app_scenarios.py; docs/realtime.md):
# reports/app.json from their figures. The blobs fixture trains A, B and W
# with the host CLI (into the host build, shared by the presets, made again
# when a config or the CLI changes); every scenario needs it. The Cortex-M4 runs all of
# them, the Cortex-M7 the closed loop, the update, the bad input, one
# watchdog case and the bit flip.
if(TARGET app_image AND ADP_QEMU AND ADP_PYTHON3)
  set(app_scenario_command ${ADP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/app_scenarios.py
    --source-dir ${PROJECT_SOURCE_DIR} --host-build-dir ${ADP_HOST_BUILD_DIR}
    --scratch ${CMAKE_CURRENT_BINARY_DIR}/app --blobs ${ADP_HOST_BUILD_DIR}/tests/app_blobs
    --reports ${PROJECT_BINARY_DIR}/reports --qemu ${ADP_QEMU} --machine ${ADP_QEMU_MACHINE}
    --image $<TARGET_FILE:app_image> --target ${ADP_TARGET})
  add_test(NAME target_app_blobs COMMAND ${CMAKE_COMMAND} -E rm -rf ${PROJECT_BINARY_DIR}/reports/app)
  add_test(NAME target_app_blobs_train COMMAND ${app_scenario_command} --scenario blobs)
  set_tests_properties(target_app_blobs PROPERTIES FIXTURES_SETUP app_blobs LABELS "pil;unit")
  set_tests_properties(target_app_blobs_train PROPERTIES FIXTURES_SETUP app_blobs DEPENDS target_app_blobs
    LABELS "pil;unit" TIMEOUT 600)
  if(ADP_TARGET STREQUAL "cortex-m4")
    set(app_pil_scenarios pil budget update link socket)
    set(app_unit_scenarios watchdog_main watchdog_isr watchdog_nvic power_cut bitflip)
  else()
    set(app_pil_scenarios pil update link)
    set(app_unit_scenarios watchdog_nvic bitflip)
  endif()
  set(app_scenario_tests)
  foreach(s IN LISTS app_pil_scenarios app_unit_scenarios)
    add_test(NAME target_app_${s} COMMAND ${app_scenario_command} --scenario ${s})
    if(s IN_LIST app_pil_scenarios)
      set(label pil)
    else()
      set(label unit)
    endif()
    set_tests_properties(target_app_${s} PROPERTIES FIXTURES_REQUIRED app_blobs LABELS ${label} TIMEOUT 300
      DEPENDS target_timing)
    list(APPEND app_scenario_tests target_app_${s})
  endforeach()
  list(JOIN app_pil_scenarios "," expect_pil)
  list(JOIN app_unit_scenarios "," expect_unit)
  add_test(NAME target_app_report COMMAND ${app_scenario_command} --scenario report --expect "${expect_pil},${expect_unit}")
  set_tests_properties(target_app_report PROPERTIES FIXTURES_REQUIRED app_blobs DEPENDS "${app_scenario_tests}"
    LABELS pil TIMEOUT 60)
endif()

# The Armv6-M float fast path against libgcc, bit for bit, and its counts.
if(ADP_TARGET STREQUAL "cortex-m0plus")
  adp_add_target_image(target_soft_float RUNTIME minimal SOURCES soft_float.cpp)
  target_link_libraries(target_soft_float PRIVATE adp_firmware_strict)
  adp_qemu_test(target_soft_float target_soft_float LABELS unit TIMEOUT 120)
endif()

# The QEMU facts the real-time application relies on (docs/qemu.md).
adp_add_target_image(target_qemu_facts RUNTIME minimal SOURCES qemu_facts.cpp)
target_link_libraries(target_qemu_facts PRIVATE adp_board adp_firmware_strict)
if(ADP_QEMU AND ADP_PYTHON3)
  add_test(NAME target_qemu_facts
    COMMAND ${ADP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/qemu_facts.py --qemu ${ADP_QEMU}
      --machine ${ADP_QEMU_MACHINE} --image $<TARGET_FILE:target_qemu_facts>
      --scratch ${CMAKE_CURRENT_BINARY_DIR}/qemu_facts)
  set_tests_properties(target_qemu_facts PROPERTIES LABELS unit TIMEOUT 120)
endif()
