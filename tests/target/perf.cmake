# Performance and footprint of the controller on the target (included by
# tests/target/CMakeLists.txt). Budgets: tests/target/budgets.json.
#
#   target_timing      minimal runtime: instruction counts of the network,
#                      the policy path and the full tick (timing.cpp);
#                      test target_timing (label pil) writes
#                      reports/timing.json and fails over budget
#   target_footprint   minimal runtime: startup + HAL + controller + the blob
#                      in flash, no printf (footprint.cpp); test
#                      target_footprint (label unit) writes
#                      reports/footprint.json and fails over budget
#   target_footprint_fixed   (Armv6-M only) the same with the fixed-point
#                      network backend: reports/footprint_fixed.json, held
#                      to the fixed_* budgets
#   target_footprint_adaptive   the adaptive controller (adaptation.hpp):
#                      reports/footprint_adaptive.json, adaptive_* budgets;
#                      on Armv6-M target_footprint_adaptive_fixed with the
#                      fixed-point networks (footprint_adaptive_fixed.json,
#                      adaptive_fixed_* budgets)
#   target_image_symbol_checks   no heap, exceptions, double or libm in the
#                      linked timing and footprint images (label unit)

set(ADP_PERF_REPORT_DIR ${PROJECT_BINARY_DIR}/reports)
set(ADP_PERF_BUDGETS ${CMAKE_CURRENT_SOURCE_DIR}/budgets.json)
set(ADP_PERF_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/perf_report.py)

adp_add_target_image(target_timing RUNTIME minimal SOURCES timing.cpp timing_adaptive.cpp)
target_link_libraries(target_timing PRIVATE adp_firmware adp_firmware_strict)
# The adaptive controller (adaptive_* figures in timing.json,
# footprint_adaptive*.json) on every target: with the float networks on the
# FPU parts, with the fixed-point ones on Armv6-M.
if(ADP_ARMV6M)
  target_compile_definitions(target_timing PRIVATE ADP_TIMING_ADAPTIVE_FIXED=1)
endif()
# A part without an FPU also measures the fixed-point network backend
# (fixed_* figures in timing.json, footprint_fixed.json); the FPU parts'
# images stay as they are.
if(ADP_ARMV6M)
  target_sources(target_timing PRIVATE timing_fixed.cpp)
  target_compile_definitions(target_timing PRIVATE ADP_TIMING_FIXED=1)
endif()

# qemu command line of an image with semihosting arguments
function(adp_perf_qemu_command out image)
  set(semihosting "enable=on,target=native,arg=${image}")
  foreach(a IN LISTS ARGN)
    string(APPEND semihosting ",arg=${a}")
  endforeach()
  set(${out} ${ADP_QEMU} ${ADP_QEMU_ARGS} -semihosting-config ${semihosting} -kernel $<TARGET_FILE:${image}> PARENT_SCOPE)
endfunction()

adp_perf_qemu_command(timing_run target_timing)
adp_perf_qemu_command(timing_blob target_timing blob)
adp_perf_qemu_command(timing_sizes target_timing sizes)
adp_perf_qemu_command(timing_sizes_fixed target_timing sizes fixed)
adp_perf_qemu_command(timing_sizes_adaptive target_timing sizes adaptive)

# The real-time application's tick interrupt (app_timing.cpp, Armv7-M):
# isr_instructions and irq_to_command_instructions in the same report.
set(app_timing_args)
if(TARGET app_timing)
  set(semihosting "enable=on,target=native,arg=app_timing")
  set(app_run ${ADP_QEMU} ${ADP_QEMU_ARGS} -serial null -semihosting-config ${semihosting} -kernel $<TARGET_FILE:app_timing>)
  list(JOIN app_run "|" app_run_joined)
  set(app_timing_args --app-run "${app_run_joined}")
endif()

if(ADP_QEMU AND ADP_PYTHON3)
  add_test(NAME target_timing
    COMMAND ${ADP_PYTHON3} ${ADP_PERF_SCRIPT} timing
      --target ${ADP_TARGET} --budgets ${ADP_PERF_BUDGETS}
      --out ${ADP_PERF_REPORT_DIR}/timing.json --image $<TARGET_FILE:target_timing>
      ${app_timing_args}
      -- ${timing_run})
  set_tests_properties(target_timing PROPERTIES LABELS pil TIMEOUT 600)
endif()

# The footprint image: its blob from the timing image, run under QEMU at
# build time.
set(footprint_blob ${CMAKE_CURRENT_BINARY_DIR}/footprint_blob.inc)
add_custom_command(OUTPUT ${footprint_blob}
  COMMAND ${ADP_PYTHON3} ${ADP_PERF_SCRIPT} capture --out ${footprint_blob} -- ${timing_blob}
  DEPENDS target_timing ${ADP_PERF_SCRIPT}
  COMMENT "Blob for the footprint image (target_timing blob under QEMU)"
  VERBATIM)
add_custom_target(target_footprint_blob DEPENDS ${footprint_blob})
# adp_footprint_image(<image> <report> <sizes command> <budget prefix> [definitions...])
function(adp_footprint_image image report sizes prefix)
  adp_add_target_image(${image} RUNTIME minimal SOURCES footprint.cpp)
  add_dependencies(${image} target_footprint_blob)
  target_include_directories(${image} PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
  target_link_libraries(${image} PRIVATE adp_firmware adp_firmware_strict)
  if(ARGN)
    target_compile_definitions(${image} PRIVATE ${ARGN})
  endif()
  # The call graph with each function's frame (<object>.ci) for the stack bound.
  target_compile_options(${image} PRIVATE -fcallgraph-info=su)
  if(ADP_QEMU AND ADP_PYTHON3)
    adp_perf_qemu_command(run ${image})
    # One argument each, "|"-separated (a QEMU argument holds commas).
    list(JOIN run "|" run_joined)
    list(JOIN sizes "|" sizes_joined)
    add_test(NAME ${image}
      COMMAND ${ADP_PYTHON3} ${ADP_PERF_SCRIPT} footprint
        --target ${ADP_TARGET} --budgets ${ADP_PERF_BUDGETS} --budget-prefix "${prefix}"
        --out ${ADP_PERF_REPORT_DIR}/${report} --image $<TARGET_FILE:${image}>
        --size-tool ${ADP_SIZE_TOOL} --nm ${CMAKE_NM}
        --object-dir ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/${image}.dir
        --su-dir ${PROJECT_BINARY_DIR}/hal --su-dir ${PROJECT_BINARY_DIR}/firmware
        --root adp_footprint_tick
        --sizes-command "${sizes_joined}"
        --run-command "${run_joined}")
    set_tests_properties(${image} PROPERTIES LABELS unit TIMEOUT 120)
  endif()
endfunction()

adp_footprint_image(target_footprint footprint.json "${timing_sizes}" "")
set(footprint_images $<TARGET_FILE:target_footprint>)
if(ADP_ARMV6M)
  adp_footprint_image(target_footprint_fixed footprint_fixed.json "${timing_sizes_fixed}" fixed_ ADP_FOOTPRINT_FIXED=1)
  # The adaptive build of a part without an FPU: fixed-point networks.
  adp_footprint_image(target_footprint_adaptive_fixed footprint_adaptive_fixed.json "${timing_sizes_adaptive}"
    adaptive_fixed_ ADP_FOOTPRINT_FIXED=1 ADP_FOOTPRINT_ADAPTIVE=1)
  list(APPEND footprint_images $<TARGET_FILE:target_footprint_fixed> $<TARGET_FILE:target_footprint_adaptive_fixed>)
else()
  adp_footprint_image(target_footprint_adaptive footprint_adaptive.json "${timing_sizes_adaptive}" adaptive_
    ADP_FOOTPRINT_ADAPTIVE=1)
  list(APPEND footprint_images $<TARGET_FILE:target_footprint_adaptive>)
endif()

# The application's images (not app_image, whose simulated plant runs in
# double with libm, as the PIL loop's does).
if(TARGET app_footprint)
  list(APPEND footprint_images $<TARGET_FILE:app_footprint> $<TARGET_FILE:app_timing>)
endif()
if(ADP_QEMU AND ADP_PYTHON3)
  add_test(NAME target_image_symbol_checks
    COMMAND ${ADP_PYTHON3} ${ADP_PERF_SCRIPT} symbols --nm ${CMAKE_NM}
      $<TARGET_FILE:target_timing> ${footprint_images})
  # ... and the check does catch each kind in an object that has them.
  add_test(NAME target_image_symbol_checks_catch
    COMMAND ${CMAKE_COMMAND} -DEXPECT_CODE=1
      "-DEXPECT_OUTPUT=FORBIDDEN: .*_Znwj.*FORBIDDEN: .*expf.*FORBIDDEN: .*malloc.*FORBIDDEN: .*tanhf"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/run_expect.cmake --
      ${ADP_PYTHON3} ${ADP_PERF_SCRIPT} symbols --nm ${CMAKE_NM} $<TARGET_FILE:target_checks_probe>)
  set_tests_properties(target_image_symbol_checks target_image_symbol_checks_catch PROPERTIES LABELS unit TIMEOUT 60)
endif()

# Scale study: counts against network size (reports/scale.json; label pil).
adp_add_target_image(target_timing_scale RUNTIME minimal SOURCES timing_scale.cpp)
target_link_libraries(target_timing_scale PRIVATE adp_firmware adp_firmware_strict)
if(ADP_QEMU AND ADP_PYTHON3)
  adp_perf_qemu_command(scale_run target_timing_scale)
  add_test(NAME target_timing_scale
    COMMAND ${ADP_PYTHON3} ${ADP_PERF_SCRIPT} scale --target ${ADP_TARGET}
      --out ${ADP_PERF_REPORT_DIR}/scale.json -- ${scale_run})
  set_tests_properties(target_timing_scale PROPERTIES LABELS pil TIMEOUT 300)
endif()

# The real-time application's footprint (app_footprint.cpp, Armv7-M):
# reports/app_footprint.json against the app_* budgets (label unit).
if(TARGET app_footprint AND ADP_QEMU AND ADP_PYTHON3)
  adp_perf_qemu_command(app_footprint_run app_footprint)
  list(INSERT app_footprint_run 1 -serial null)
  list(JOIN app_footprint_run "|" app_footprint_run_joined)
  add_test(NAME target_app_footprint
    COMMAND ${ADP_PYTHON3} ${ADP_PERF_SCRIPT} app-footprint
      --target ${ADP_TARGET} --budgets ${ADP_PERF_BUDGETS}
      --out ${ADP_PERF_REPORT_DIR}/app_footprint.json --image $<TARGET_FILE:app_footprint>
      --size-tool ${ADP_SIZE_TOOL} --nm ${CMAKE_NM}
      --object-dir ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/app_footprint.dir
      --su-dir ${PROJECT_BINARY_DIR}/hal --su-dir ${PROJECT_BINARY_DIR}/firmware
      --run-command "${app_footprint_run_joined}")
  set_tests_properties(target_app_footprint PROPERTIES LABELS unit TIMEOUT 120)
endif()
