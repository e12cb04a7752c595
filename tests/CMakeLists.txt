# Host tests: one Catch2 executable per tests/test_*.cpp file. The file's
# first line names its CTest labels, e.g. `// labels: unit` or
# `// labels: sil slow`; labels used: unit, sil, pil, slow.
find_package(Catch2 2 REQUIRED)

add_library(adp_catch_main OBJECT catch_main.cpp)
target_link_libraries(adp_catch_main PUBLIC Catch2::Catch2)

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
  add_executable(${stem} ${src} $<TARGET_OBJECTS:adp_catch_main>)
  target_link_libraries(${stem} PRIVATE adp_test_deps Catch2::Catch2)
  add_test(NAME ${stem} COMMAND ${stem} --order lex)
  set_tests_properties(${stem} PROPERTIES LABELS "${labels}"
    ENVIRONMENT "ADP_SOURCE_DIR=${PROJECT_SOURCE_DIR};ADP_BUILD_DIR=${PROJECT_BINARY_DIR}")
endforeach()
add_subdirectory(bench)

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
