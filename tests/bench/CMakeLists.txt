# Host benchmark of the control tick (not a test: it prints figures and
# writes reports/bench.json). Run: build/host/tests/bench/adp_bench_tick
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "Google Benchmark not found (apt-get install libbenchmark-dev): no adp_bench_tick")
  return()
endif()
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/reports)
string(TOUPPER "${CMAKE_BUILD_TYPE}" ADP_BENCH_CONFIG)
add_executable(adp_bench_tick bench_tick.cpp)
target_include_directories(adp_bench_tick PRIVATE ${PROJECT_SOURCE_DIR}/tests/target)
target_link_libraries(adp_bench_tick PRIVATE adp_firmware benchmark::benchmark)
target_compile_definitions(adp_bench_tick PRIVATE
  "ADP_BENCH_REPORT=\"${PROJECT_BINARY_DIR}/reports/bench.json\""
  "ADP_BENCH_FLAGS=\"${CMAKE_BUILD_TYPE}: ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${ADP_BENCH_CONFIG}}\"")
