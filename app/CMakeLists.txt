# The controller as a real-time application (docs/realtime.md): the tick in
# a timer interrupt, telemetry and parameter updates over a serial link,
# A/B parameter slots that survive a power cut, a watchdog.
#
#   adp_app        header-only and portable (include/adp/app): the ring,
#                  framing and link protocol, the slot store, the update
#                  receiver and the Application (ISR body and main loop)
#                  over a Board shape; the host tools and tests build it too
#   adp_app_mps2   (cross builds) the MPS2 board of the Application: CMSDK
#                  timer, dual-timer clock, UART0 and watchdog, the emulated
#                  parameter flash in the RETAINED region, and the vector
#                  wiring (mps2/include/adp/app/mps2)
add_library(adp_app INTERFACE)
target_include_directories(adp_app INTERFACE include)
target_link_libraries(adp_app INTERFACE adp_firmware adp_hal_interface)
target_compile_features(adp_app INTERFACE cxx_std_17)

if(NOT ADP_TARGET STREQUAL "host" AND TARGET adp_board)
  add_library(adp_app_mps2 INTERFACE)
  target_include_directories(adp_app_mps2 INTERFACE mps2/include)
  target_link_libraries(adp_app_mps2 INTERFACE adp_app adp_board)
endif()
