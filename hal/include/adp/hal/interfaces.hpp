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
// and, for boot, a parameter store:
//
//   ParamStore       adp::hal::ParamView B::params();  the blob's bytes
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
    : std::bool_constant<std::is_same_v<decltype(std::declval<B&>().now()), std::uint32_t> &&
                         noexcept(std::declval<B&>().now())> {};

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

// Record is the controller's telemetry record (adp::Telemetry<n, m>).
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
    has_clock<B>::value && has_sensor<B>::value && has_actuator<B>::value && has_telemetry_sink<B, Record>::value;

}  // namespace adp::hal
