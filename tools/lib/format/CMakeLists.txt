# Numbers in messages, one way for every host library and the CLI.
add_library(adp_format INTERFACE)
target_include_directories(adp_format INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(adp_test_deps INTERFACE adp_format)
