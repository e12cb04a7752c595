# Cortex-M backends: startup and vector table, fault reports, the SysTick
# clock, semihosting I/O, and the two C runtimes (minimal, rdimon). The board
# (memory map, linker script, interrupt count) comes from hal/${ADP_BOARD}/.
#
#   adp_hal_cortexm      static library: clock, semihosting, console, fault
#                        report, runtime support. No libc calls, no heap.
#   adp_board            the board header and its peripheral drivers
#                        (ADP_BOARD_DRIVERS of board.cmake, e.g. hal/cmsdk)
#   adp_image_minimal    what an image links to run without libc I/O
#   adp_image_rdimon     what an image links to use newlib stdio and host files
#   adp_add_target_image(<name> RUNTIME minimal|rdimon SOURCES ...
#                        [HEAP_BYTES n] [STACK_BYTES n])
#                        an <name>.elf executable with a map file and a
#                        post-build size line.

set(ADP_BOARD_DIR ${PROJECT_SOURCE_DIR}/hal/${ADP_BOARD})
if(NOT EXISTS ${ADP_BOARD_DIR}/board.cmake)
  message(FATAL_ERROR "ADP_BOARD=${ADP_BOARD}: no hal/${ADP_BOARD}/board.cmake")
endif()
include(${ADP_BOARD_DIR}/board.cmake)
# A board runs the images of its own core and of the parts listed in
# ADP_BOARD_TARGETS (a core that executes a subset architecture's code).
if(NOT DEFINED ADP_BOARD_TARGETS)
  set(ADP_BOARD_TARGETS ${ADP_BOARD_CPU})
endif()
if(NOT ADP_TARGET IN_LIST ADP_BOARD_TARGETS)
  message(FATAL_ERROR "board ${ADP_BOARD} has a ${ADP_BOARD_CPU} (runs ${ADP_BOARD_TARGETS}), the toolchain builds for ${ADP_TARGET}")
endif()
# The part's flags arrive through CMAKE_<LANG>_FLAGS_INIT; a -DCMAKE_CXX_FLAGS
# on the command line replaces them and would silently build for the wrong
# core or float ABI.
foreach(lang C CXX ASM)
  separate_arguments(cpu_flags UNIX_COMMAND "${ADP_CPU_FLAGS}")
  foreach(flag IN LISTS cpu_flags)
    string(FIND " ${CMAKE_${lang}_FLAGS} " " ${flag} " at)
    if(at EQUAL -1)
      message(FATAL_ERROR "CMAKE_${lang}_FLAGS lacks ${flag} of the ${ADP_TARGET} toolchain: "
        "extra flags must keep the toolchain's (\"${ADP_CPU_FLAGS} ...\")")
    endif()
  endforeach()
endforeach()
message(STATUS "Target ${ADP_TARGET} on board ${ADP_BOARD} (QEMU machine ${ADP_QEMU_MACHINE})")

add_library(adp_hal_cortexm STATIC
  src/console.cpp
  src/fault.cpp
  src/runtime.cpp
  src/semihosting.cpp
  src/systick_clock.cpp
)
target_include_directories(adp_hal_cortexm PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(adp_hal_cortexm PUBLIC adp_hal_interface PRIVATE $<BUILD_INTERFACE:adp_firmware_strict>)
target_compile_features(adp_hal_cortexm PUBLIC cxx_std_17)

# The board: its header (adp/hal/board.hpp: peripheral addresses and
# interrupt lines) and the peripheral driver folders it names under hal/.
add_library(adp_board INTERFACE)
target_include_directories(adp_board INTERFACE ${ADP_BOARD_DIR}/include)
target_link_libraries(adp_board INTERFACE adp_hal_cortexm)
foreach(driver IN LISTS ADP_BOARD_DRIVERS)
  if(NOT EXISTS ${PROJECT_SOURCE_DIR}/hal/${driver}/CMakeLists.txt)
    message(FATAL_ERROR "board ${ADP_BOARD} names driver folder hal/${driver}, which does not exist")
  endif()
  add_subdirectory(${PROJECT_SOURCE_DIR}/hal/${driver} ${PROJECT_BINARY_DIR}/hal/${driver})
  target_link_libraries(adp_board INTERFACE adp_hal_${driver})
endforeach()

# startup.S, and on Armv6-M the float fast path in front of libgcc's
# (armv6m_float.S, empty elsewhere), which every image links with --wrap.
add_library(adp_cortexm_startup OBJECT src/startup.S src/armv6m_float.S)
target_compile_definitions(adp_cortexm_startup PRIVATE ADP_IRQ_COUNT=${ADP_BOARD_IRQ_COUNT})

add_library(adp_cortexm_entry_minimal OBJECT src/entry_minimal.cpp)
add_library(adp_cortexm_entry_rdimon OBJECT src/entry_rdimon.cpp)
foreach(entry adp_cortexm_entry_minimal adp_cortexm_entry_rdimon)
  target_link_libraries(${entry} PRIVATE adp_hal_cortexm $<BUILD_INTERFACE:adp_firmware_strict>)
endforeach()

# The linker scripts: from the source tree in this build, from
# share/adp/ld (the sections) and share/adp/board (the board's memory map)
# of an installed package.
get_filename_component(adp_board_script_name ${ADP_BOARD_LINKER_SCRIPT} NAME)
set(ADP_CORTEXM_LINK_OPTIONS
  -nostartfiles
  $<BUILD_INTERFACE:-L${CMAKE_CURRENT_SOURCE_DIR}/ld>
  $<BUILD_INTERFACE:-T${ADP_BOARD_LINKER_SCRIPT}>
  $<INSTALL_INTERFACE:-L$<INSTALL_PREFIX>/share/adp/ld>
  $<INSTALL_INTERFACE:-T$<INSTALL_PREFIX>/share/adp/board/${adp_board_script_name}>
)
if(ADP_TARGET STREQUAL "cortex-m0plus")
  foreach(op fmul fadd fsub fdiv fcmpeq fcmplt fcmple fcmpgt fcmpge)
    list(APPEND ADP_CORTEXM_LINK_OPTIONS -Wl,--wrap=__aeabi_${op})
  endforeach()
endif()
set(ADP_CORTEXM_LINK_DEPENDS ${ADP_BOARD_LINKER_SCRIPT} ${CMAKE_CURRENT_SOURCE_DIR}/ld/adp_cortex_m_sections.ld)

add_library(adp_image_minimal INTERFACE)
# The objects by their build-tree names; an installed package's config names
# its imported objects instead (cmake/adpConfig.cmake.in).
target_sources(adp_image_minimal INTERFACE
  $<BUILD_INTERFACE:$<TARGET_OBJECTS:adp_cortexm_startup>>
  $<BUILD_INTERFACE:$<TARGET_OBJECTS:adp_cortexm_entry_minimal>>)
target_link_libraries(adp_image_minimal INTERFACE adp_hal_cortexm)
# newlib-nano for memcpy/memset and libgcc; no syscalls library, so a stray
# malloc or printf fails to link.
target_link_options(adp_image_minimal INTERFACE ${ADP_CORTEXM_LINK_OPTIONS} --specs=nano.specs)

add_library(adp_image_rdimon INTERFACE)
target_sources(adp_image_rdimon INTERFACE
  $<BUILD_INTERFACE:$<TARGET_OBJECTS:adp_cortexm_startup>>
  $<BUILD_INTERFACE:$<TARGET_OBJECTS:adp_cortexm_entry_rdimon>>)
target_link_libraries(adp_image_rdimon INTERFACE adp_hal_cortexm)
target_link_options(adp_image_rdimon INTERFACE ${ADP_CORTEXM_LINK_OPTIONS} --specs=rdimon.specs)

function(adp_add_target_image name)
  cmake_parse_arguments(PARSE_ARGV 1 IMG "" "RUNTIME;HEAP_BYTES;STACK_BYTES" "SOURCES")
  if(NOT IMG_RUNTIME MATCHES "^(minimal|rdimon)$")
    message(FATAL_ERROR "adp_add_target_image(${name}): RUNTIME must be minimal or rdimon")
  endif()
  if(IMG_RUNTIME STREQUAL "minimal" AND IMG_HEAP_BYTES)
    message(FATAL_ERROR "adp_add_target_image(${name}): a minimal image has no heap")
  endif()
  add_executable(${name} ${IMG_SOURCES})
  set_target_properties(${name} PROPERTIES SUFFIX ".elf" LINK_DEPENDS "${ADP_CORTEXM_LINK_DEPENDS}")
  target_link_libraries(${name} PRIVATE adp_image_${IMG_RUNTIME})
  target_link_options(${name} PRIVATE "-Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map" -Wl,--print-memory-usage)
  if(IMG_HEAP_BYTES)
    target_link_options(${name} PRIVATE "-Wl,--defsym=__adp_heap_size=${IMG_HEAP_BYTES}")
  endif()
  if(IMG_STACK_BYTES)
    target_link_options(${name} PRIVATE "-Wl,--defsym=__adp_stack_size=${IMG_STACK_BYTES}")
  endif()
  if(ADP_SIZE_TOOL)
    add_custom_command(TARGET ${name} POST_BUILD COMMAND ${ADP_SIZE_TOOL} $<TARGET_FILE:${name}> VERBATIM)
  endif()
endfunction()

# Names a consumer links, the same through find_package(adp) and
# add_subdirectory: adp::hal_cortexm, adp::image_minimal, adp::image_rdimon.
foreach(t hal_cortexm image_minimal image_rdimon cortexm_startup cortexm_entry_minimal cortexm_entry_rdimon)
  set_target_properties(adp_${t} PROPERTIES EXPORT_NAME ${t})
  add_library(adp::${t} ALIAS adp_${t})
endforeach()

# cmake --install (cmake/package.cmake): the backend's headers, library,
# startup and runtime objects, the sections script and this board's memory map.
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS adp_hal_cortexm adp_cortexm_startup adp_cortexm_entry_minimal adp_cortexm_entry_rdimon
    adp_image_minimal adp_image_rdimon
  EXPORT adpTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  OBJECTS DESTINATION ${CMAKE_INSTALL_LIBDIR}/adp/objects)
install(FILES ld/adp_cortex_m_sections.ld DESTINATION ${CMAKE_INSTALL_DATADIR}/adp/ld)
install(FILES ${ADP_BOARD_LINKER_SCRIPT} DESTINATION ${CMAKE_INSTALL_DATADIR}/adp/board)
