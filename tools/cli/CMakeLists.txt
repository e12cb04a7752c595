# The adp CLI: one verb per stage of the data flow.
file(GLOB ADP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM ADP_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(adp_cli STATIC ${ADP_CLI_SOURCES})
target_include_directories(adp_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(adp_cli PUBLIC adp_sim adp_app adp_blobio adp_files adp_format Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt
  PkgConfig::TOMLPP CLI11::CLI11)
foreach(lib adp_trainer adp_verify adp_hdp)
  if(TARGET ${lib})
    target_link_libraries(adp_cli PUBLIC ${lib})
  endif()
endforeach()
target_compile_options(adp_cli PRIVATE -Wall -Wextra -Werror)
target_compile_definitions(adp_cli PRIVATE ADP_BUILD_SCRIPT_DIR="${PROJECT_BINARY_DIR}/tools/python")

add_executable(adp main.cpp)
target_link_libraries(adp PRIVATE adp_cli CLI11::CLI11)
target_compile_options(adp PRIVATE -Wall -Wextra -Werror)
# The contract: the CLI lives at build/<preset>/tools/adp.
set_target_properties(adp PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)

target_link_libraries(adp_test_deps INTERFACE adp_cli)
