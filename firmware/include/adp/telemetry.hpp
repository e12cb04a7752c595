// One telemetry record per control tick.
#pragma once

#include <cstdint>

namespace adp {

template <int N, int M>
struct Telemetry {
  std::uint32_t tick;           // tick index since init
  float x[N];                   // state as read from the sensor
  float v[M];                   // command written to the actuator
  float u_pred[M];              // actuator output the command is meant to produce
  float utility;                // x'Qx + W(u_pred) of this tick
  float running_cost;           // sum_k gamma^k utility_k since init
  float residual[N];            // measured state minus the model's prediction
  float residual_filtered[N];   // that residual filtered over the bias window
  std::uint32_t tick_duration;  // clock counts spent in the previous tick
  std::uint32_t raised;         // fault_bit() mask of the monitors that fired this tick
  std::uint32_t fault;          // active (latched) fault code (0: none)
  std::uint32_t fault_since;    // tick at which the active fault was raised
  std::uint8_t armed;           // parameters valid and controller running
};

// What an adaptive controller (Controller<..., DeadZoneAdaptation>,
// adaptation.hpp) adds to each record, per input j; side 0 is the left
// (negative) side of the dead band, side 1 the right.
template <int M>
struct AdaptationRecord {
  float gain[M][2];        // estimated gain k of each side (1: the blob's dead-zone)
  float shift[M][2];       // how far each breakpoint has moved, d (command units; the adapted one is b + d)
  float output_error[M];   // actuator output minus the output aimed for, previous command (inferred or measured)
  std::uint32_t adapting;  // bit j set: input j's estimates were updated this tick
};

// The record of an adaptive controller: the same fields first, so a sink
// that takes Telemetry<N, M> takes it too.
template <int N, int M>
struct AdaptiveTelemetry : Telemetry<N, M> {
  AdaptationRecord<M> adaptation;
};

}  // namespace adp
