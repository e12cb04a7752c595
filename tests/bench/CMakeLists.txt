# Host benchmarks (not tests: they print figures and write reports/*.json).
#   adp_bench_tick      ns per control tick (Google Benchmark; reports/bench.json)
#                       Run: build/host/tests/bench/adp_bench_tick
#   adp_bench_trainer   CPU s per HDP iteration and per model-identification
#                       LM step against width and state dimension (plain
#                       timing; reports/trainer_scale.json, about a minute)
#                       Run: build/host/tests/bench/adp_bench_trainer
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/reports)
string(TOUPPER "${CMAKE_BUILD_TYPE}" ADP_BENCH_CONFIG)
set(ADP_BENCH_FLAGS "${CMAKE_BUILD_TYPE}: ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${ADP_BENCH_CONFIG}}")

find_package(nlohmann_json 3 REQUIRED)
add_executable(adp_bench_trainer bench_trainer.cpp)
target_link_libraries(adp_bench_trainer PRIVATE adp_hdp adp_trainer adp_files nlohmann_json::nlohmann_json)
target_compile_options(adp_bench_trainer PRIVATE -Wall -Wextra -Werror)
target_compile_definitions(adp_bench_trainer PRIVATE
  "ADP_BENCH_TRAINER_REPORT=\"${PROJECT_BINARY_DIR}/reports/trainer_scale.json\""
  "ADP_BENCH_FLAGS=\"${ADP_BENCH_FLAGS}\"")

find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "Google Benchmark not found (apt-get install libbenchmark-dev): no adp_bench_tick")
  return()
endif()
add_executable(adp_bench_tick bench_tick.cpp)
target_include_directories(adp_bench_tick PRIVATE ${PROJECT_SOURCE_DIR}/tests/target)
target_link_libraries(adp_bench_tick PRIVATE adp_firmware adp_files benchmark::benchmark)
target_compile_definitions(adp_bench_tick PRIVATE
  "ADP_BENCH_REPORT=\"${PROJECT_BINARY_DIR}/reports/bench.json\""
  "ADP_BENCH_FLAGS=\"${ADP_BENCH_FLAGS}\"")
