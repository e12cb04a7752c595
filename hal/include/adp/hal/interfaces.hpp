// The HAL boundary. The firmware is written against these shapes only;
// backends (hal/cortex-m/..., sim/ for the host) provide them. Dispatch is
// static: the Controller takes the backend as a template parameter, so no
// virtual call sits on the tick path.
//
// A backend `B` for n states and m inputs provides, all noexcept:
//
//   Clock            std::uint32_t B::now();
//                    monotonic counts, wrapping modulo 2^32; differences
//                    of two readings are tick durations.
//   State sensor     void B::read_state(float* x);          writes n floats
//   Actuator         void B::write_command(const float* v); reads m floats
//   Telemetry sink   void B::record(const adp::Telemetry<n, m>& t);
//
// optionally (an adaptive controller uses it where present, adaptation.hpp):
//
//   Actuator output  void B::read_actuator_output(float* u);  writes m floats:
//                    the output the last command produced, as measured
//
// For boot, the simulator's backend gives the blob's bytes as a view
// (`adp::hal::ParamView B::params()`). A part keeps its parameters in a
// slot store: `slots` slots of `slot_bytes` each, in NOR flash (an erased
// byte reads 0xFF, programming only clears bits), all noexcept:
//
//   Slot store       std::size_t S::slot_count();
//                    std::size_t S::slot_bytes();     a whole number of sectors
//                    std::size_t S::sector_bytes();
//                    std::size_t S::page_bytes();     largest program()
//                    ParamView S::read(std::size_t slot);   the slot's bytes, memory-mapped
//                    bool S::erase(std::size_t slot, std::size_t sector);
//                        one sector of the slot to 0xFF
//                    bool S::program(std::size_t slot, std::size_t offset,
//                                    const std::uint8_t* data, std::size_t n);
//                        clears the bits of `data` that are 0 at
//                        slot + offset; offset and n multiples of 4, n at
//                        most page_bytes(); false if the bytes read back
//                        differ (a bit already 0 that `data` wants 1)
//
// A power cut in the middle of erase() or program() leaves a torn result
// (some words done, one word partly, the rest untouched), which the slot
// logic of app/ must survive. hal/include/adp/hal/emulated_nor.hpp is that
// store over RAM, for the host model and for the MPS2 boards.
//
// is_control_backend below turns a missing or throwing member into one
// readable error (the controller static_asserts it).
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

namespace adp::hal {

struct ParamView {
  const std::uint8_t* data;
  std::size_t size;
};

// Each check is true when B has the member with the signature above and it
// is declared noexcept.
template <class B, class = void>
struct has_clock : std::false_type {};
template <class B>
struct has_clock<B, std::void_t<decltype(std::declval<B&>().now())>>
    : std::bool_constant<std::is_same_v<decltype(std::declval<B&>().now()), std::uint32_t>&& noexcept(
          std::declval<B&>().now())> {};

template <class B, class = void>
struct has_sensor : std::false_type {};
template <class B>
struct has_sensor<B, std::void_t<decltype(std::declval<B&>().read_state(std::declval<float*>()))>>
    : std::bool_constant<noexcept(std::declval<B&>().read_state(std::declval<float*>()))> {};

template <class B, class = void>
struct has_actuator : std::false_type {};
template <class B>
struct has_actuator<B, std::void_t<decltype(std::declval<B&>().write_command(std::declval<const float*>()))>>
    : std::bool_constant<noexcept(std::declval<B&>().write_command(std::declval<const float*>()))> {};

// The optional actuator output sensor: true when B has it, noexcept.
template <class B, class = void>
struct has_actuator_output : std::false_type {};
template <class B>
struct has_actuator_output<B, std::void_t<decltype(std::declval<B&>().read_actuator_output(std::declval<float*>()))>>
    : std::bool_constant<noexcept(std::declval<B&>().read_actuator_output(std::declval<float*>()))> {};

// Record is the controller's telemetry record (adp::Telemetry<n, m>, or
// adp::AdaptiveTelemetry<n, m>, which a sink for the former also takes).
template <class B, class Record, class = void>
struct has_telemetry_sink : std::false_type {};
template <class B, class Record>
struct has_telemetry_sink<B, Record, std::void_t<decltype(std::declval<B&>().record(std::declval<const Record&>()))>>
    : std::bool_constant<noexcept(std::declval<B&>().record(std::declval<const Record&>()))> {};

// What the controller calls on its backend every tick: the clock, the state
// sensor, the actuator and the telemetry sink for Record. The parameter
// store is the boot code's (it hands the blob to Controller::init) and is
// not checked here.
template <class B, class Record>
constexpr bool is_control_backend =
    has_clock<B>::value&& has_sensor<B>::value&& has_actuator<B>::value&& has_telemetry_sink<B, Record>::value;

// The slot store above: every member, with its result type, noexcept.
template <class B, class = void>
struct is_slot_store : std::false_type {};
template <class B>
struct is_slot_store<
    B, std::void_t<decltype(std::declval<B&>().slot_count()), decltype(std::declval<B&>().slot_bytes()),
                   decltype(std::declval<B&>().sector_bytes()), decltype(std::declval<B&>().page_bytes()),
                   decltype(std::declval<B&>().read(std::size_t{})),
                   decltype(std::declval<B&>().erase(std::size_t{}, std::size_t{})),
                   decltype(std::declval<B&>().program(
                       std::size_t{}, std::size_t{}, std::declval<const std::uint8_t*>(),
                       std::size_t{}))>> : std::
                                               bool_constant<std::is_same_v<decltype(std::declval<B&>().read(
                                                                                std::size_t{})),
                                                                            ParamView> &&
                                                             std::is_same_v<decltype(std::declval<B&>().erase(
                                                                                std::size_t{}, std::size_t{})),
                                                                            bool> &&
                                                             std::
                                                                 is_same_v<decltype(std::declval<B&>().program(std::size_t{}, std::size_t{}, std::declval<const std::uint8_t*>(), std::size_t{})), bool>&& noexcept(std::
                                                                                                                                                                                                                        declval<
                                                                                                                                                                                                                            B&>()
                                                                                                                                                                                                                            .slot_count())&& noexcept(std::declval<B&>()
                                                                                                                                                                                                                                                          .slot_bytes())&& noexcept(std::declval<B&>()
                                                                                                                                                                                                                                                                                        .sector_bytes())&& noexcept(std::declval<B&>()
                                                                                                                                                                                                                                                                                                                        .page_bytes())&& noexcept(std::
                                                                                                                                                                                                                                                                                                                                                      declval<
                                                                                                                                                                                                                                                                                                                                                          B&>()
                                                                                                                                                                                                                                                                                                                                                          .read(
                                                                                                                                                                                                                                                                                                                                                              std::
                                                                                                                                                                                                                                                                                                                                                                  size_t{}))&& noexcept(std::
                                                                                                                                                                                                                                                                                                                                                                                            declval<
                                                                                                                                                                                                                                                                                                                                                                                                B&>()
                                                                                                                                                                                                                                                                                                                                                                                                .erase(std::
                                                                                                                                                                                                                                                                                                                                                                                                           size_t{},
                                                                                                                                                                                                                                                                                                                                                                                                       std::
                                                                                                                                                                                                                                                                                                                                                                                                           size_t{}))&& noexcept(std::
                                                                                                                                                                                                                                                                                                                                                                                                                                     declval<
                                                                                                                                                                                                                                                                                                                                                                                                                                         B&>()
                                                                                                                                                                                                                                                                                                                                                                                                                                         .program(std::
                                                                                                                                                                                                                                                                                                                                                                                                                                                      size_t{},
                                                                                                                                                                                                                                                                                                                                                                                                                                                  std::
                                                                                                                                                                                                                                                                                                                                                                                                                                                      size_t{},
                                                                                                                                                                                                                                                                                                                                                                                                                                                  std::
                                                                                                                                                                                                                                                                                                                                                                                                                                                      declval<const std::
                                                                                                                                                                                                                                                                                                                                                                                                                                                                  uint8_t*>(),
                                                                                                                                                                                                                                                                                                                                                                                                                                                  std::
                                                                                                                                                                                                                                                                                                                                                                                                                                                      size_t{}))> {
};

}  // namespace adp::hal
