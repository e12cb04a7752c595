# Host tests: one Catch2 executable per tests/test_*.cpp file. The file's
# first line names its CTest labels, e.g. `// labels: unit` or
# `// labels: sil slow`; labels used: unit, sil, pil, slow.
#
# `// labels: per-case` registers every TEST_CASE of the file as a CTest of
# its own, named "<file>: <case name>", labelled by the case's tags ([unit],
# [sil], [slow]). A tag [setup:X] makes the case the CTest fixture X, which
# every case tagged [needs:X] requires (ctest runs it first, also under -R or
# -L). Case names avoid the characters a Catch2 test spec treats specially
# (, [ ] * ~ \ "). Fixture names are global: a case of one file may need
# the fixture another file sets up.
find_package(Catch2 2 REQUIRED)

add_library(adp_catch_main OBJECT catch_main.cpp)
target_link_libraries(adp_catch_main PUBLIC Catch2::Catch2)

set(ADP_TEST_ENV "ADP_SOURCE_DIR=${PROJECT_SOURCE_DIR};ADP_BUILD_DIR=${PROJECT_BINARY_DIR}")

file(GLOB ADP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src IN LISTS ADP_TEST_SOURCES)
  get_filename_component(stem ${src} NAME_WE)
  file(STRINGS ${src} first_line LIMIT_COUNT 1)
  string(REGEX MATCH "labels:(.*)" _ "${first_line}")
  string(STRIP "${CMAKE_MATCH_1}" labels)
  string(REPLACE " " ";" labels "${labels}")
  if(NOT labels)
    message(FATAL_ERROR "${src}: first line must be `// labels: ...`")
  endif()
  # The sanitizer build runs without the slow label (tools/check), so it
  # does not build the files that only carry slow tests.
  if(ADP_SANITIZE AND "slow" IN_LIST labels)
    continue()
  endif()
  add_executable(${stem} ${src} $<TARGET_OBJECTS:adp_catch_main>)
  target_link_libraries(${stem} PRIVATE adp_test_deps Catch2::Catch2)
  if(NOT labels STREQUAL "per-case")
    add_test(NAME ${stem} COMMAND ${stem} --order lex)
    set_tests_properties(${stem} PROPERTIES LABELS "${labels}" ENVIRONMENT "${ADP_TEST_ENV}")
    continue()
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${src})
  file(STRINGS ${src} cases REGEX "^TEST_CASE\\(")
  if(NOT cases)
    message(FATAL_ERROR "${src}: per-case, but no TEST_CASE(\"name\", \"[tags]\") at the start of a line")
  endif()
  foreach(line IN LISTS cases)
    if(NOT line MATCHES "^TEST_CASE\\(\"([^\"]+)\", *\"([^\"]+)\"\\)")
      message(FATAL_ERROR "${src}: `${line}`: a per-case test needs TEST_CASE(\"name\", \"[tags]\") on one line")
    endif()
    set(case "${CMAKE_MATCH_1}")
    set(tags "${CMAKE_MATCH_2}")
    if(case MATCHES "[],[*~\\\\]")
      message(FATAL_ERROR "${src}: test case '${case}' has a character a Catch2 test spec reads specially")
    endif()
    string(REGEX MATCHALL "\\[[^]]+\\]" tag_list "${tags}")
    set(case_labels "")
    set(setup "")
    set(needs "")
    foreach(tag IN LISTS tag_list)
      string(REGEX REPLACE "^\\[(.*)\\]$" "\\1" tag "${tag}")
      if(tag MATCHES "^(unit|sil|pil|slow)$")
        list(APPEND case_labels ${tag})
      elseif(tag MATCHES "^setup:(.+)$")
        set(setup "${CMAKE_MATCH_1}")
      elseif(tag MATCHES "^needs:(.+)$")
        list(APPEND needs "${CMAKE_MATCH_1}")
      endif()
    endforeach()
    if(NOT case_labels)
      message(FATAL_ERROR "${src}: test case '${case}' has no label tag ([unit], [sil], [slow], [pil])")
    endif()
    set(name "${stem}: ${case}")
    add_test(NAME "${name}" COMMAND ${stem} "${case}" --warn NoTests)
    set_tests_properties("${name}" PROPERTIES LABELS "${case_labels}" ENVIRONMENT "${ADP_TEST_ENV}")
    if(setup)
      set_tests_properties("${name}" PROPERTIES FIXTURES_SETUP "${setup}")
    endif()
    if(needs)
      set_tests_properties("${name}" PROPERTIES FIXTURES_REQUIRED "${needs}")
    endif()
  endforeach()
endforeach()
# Benchmarks measure the Release build (tools/check runs build/host's).
if(NOT ADP_SANITIZE)
  add_subdirectory(bench)
endif()

# The shipped tanh coefficients are the ones tools/python/fit_tanh.py fits
# (the fit and the comparison, about 2 s; its float32 verification is run by
# hand: --quick on grids, or every float32 without it).
find_program(ADP_HOST_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT ADP_HOST_PYTHON3)
  find_program(ADP_HOST_PYTHON3 python3 REQUIRED)
endif()
add_test(NAME fit_tanh_shipped
  COMMAND ${ADP_HOST_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/python/fit_tanh.py --fit-only
    --check ${PROJECT_SOURCE_DIR}/firmware/include/adp/activation.hpp)
set_tests_properties(fit_tanh_shipped PROPERTIES LABELS unit)
# The Armv6-M fast divide's reciprocal steps (hal/cortex-m/src/armv6m_float.S)
# in exact integers over every divisor significand: each word holds its value
# and the estimate is the quotient or one below it.
add_test(NAME fdiv_reciprocal_bounds COMMAND ${ADP_HOST_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/python/fdiv_reciprocal.py)
set_tests_properties(fdiv_reciprocal_bounds PROPERTIES LABELS unit)
