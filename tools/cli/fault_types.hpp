// The fault types of `adp faults`, one row each: the schedule's name, what
// `magnitude` means, which monitors count as detecting it and the latency
// it must be detected within. The schedule reader, the injectors and the
// scoring all read this one table.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "adp/fault.hpp"

namespace adp::cli::faults {

enum class Kind {
  SensorNaN,
  SensorInf,
  SensorBias,
  SensorNoise,
  SensorStuck,
  SensorDropout,
  ActuatorStuck,
  ActuatorGain,
  ActuatorDeadZone,
  ActuatorDrift,
  PlantDrift,
  ClockOverrun,
  BlobCorrupt,
  BlobTruncate,
};

struct TypeInfo {
  const char* name;
  Kind kind;
  const char* magnitude;
  std::uint32_t match;  // fault_bit() mask of the fault classes that count as detecting it
  int target_latency;   // ticks; -1: the blob's stuck window
};

constexpr std::uint32_t bit(FaultCode c) { return fault_bit(c); }
// A reading that disagrees with the plant: any sensor-side monitor, or the
// model residual (the reading is inconsistent with the last one and the
// command).
constexpr std::uint32_t kSensorClass = bit(FaultCode::OutOfEnvelope) | bit(FaultCode::SensorSpike) |
                                       bit(FaultCode::StuckSensor) | bit(FaultCode::ModelResidual);
// An actuator or plant that no longer does what the model says: the model
// residual, or (adaptive controllers) a dead-zone estimate at the edge of
// its range.
constexpr std::uint32_t kModelClass = bit(FaultCode::ModelResidual) | bit(FaultCode::AdaptationLimit);

inline constexpr TypeInfo kTypes[] = {
    {"sensor_nan", Kind::SensorNaN, "unused: the reading is NaN", bit(FaultCode::NonFiniteState), 0},
    {"sensor_inf", Kind::SensorInf, "sign of the infinity read", bit(FaultCode::NonFiniteState), 0},
    {"sensor_bias", Kind::SensorBias, "offset added to the reading", kSensorClass, 1},
    {"sensor_noise", Kind::SensorNoise, "standard deviation of extra Gaussian noise", kSensorClass, 1},
    // Frozen at the true value, the reading is right until the plant moves:
    // the stuck window is the intended latency.
    {"sensor_stuck", Kind::SensorStuck, "unused: the reading freezes at its value at onset", kSensorClass, -1},
    {"sensor_dropout", Kind::SensorDropout, "the value read instead (e.g. 0)", kSensorClass, 1},
    {"actuator_stuck", Kind::ActuatorStuck, "the output u the actuator sticks at", kModelClass, 5},
    {"actuator_gain", Kind::ActuatorGain, "factor on the output u (gain loss < 1)", kModelClass, 5},
    {"actuator_dead_zone", Kind::ActuatorDeadZone, "extra dead-band width on each side, command units", kModelClass, 5},
    {"actuator_drift", Kind::ActuatorDrift, "slope change reached after `duration` ticks (then held)", kModelClass, 5},
    {"plant_drift", Kind::PlantDrift, "relative change of every plant coefficient", kModelClass, 5},
    {"clock_overrun", Kind::ClockOverrun, "extra clock counts spent in the onset tick", bit(FaultCode::DeadlineMiss),
     1},
    {"blob_corrupt", Kind::BlobCorrupt, "byte offset of the flipped byte (CRC not resealed)", bit(FaultCode::BadParams),
     0},
    {"blob_truncate", Kind::BlobTruncate, "bytes cut off the end", bit(FaultCode::BadParams), 0},
};

inline const TypeInfo* find_type(const std::string& name) noexcept {
  for (const auto& t : kTypes)
    if (name == t.name) return &t;
  return nullptr;
}

// The row of a known name (the schedule reader refuses unknown ones first).
inline const TypeInfo& type_info(const std::string& name) {
  if (const TypeInfo* t = find_type(name)) return *t;
  throw std::logic_error("unknown fault type " + name);
}

inline bool is_actuator(Kind k) { return k >= Kind::ActuatorStuck && k <= Kind::ActuatorDrift; }
inline bool is_blob(Kind k) { return k == Kind::BlobCorrupt || k == Kind::BlobTruncate; }

}  // namespace adp::cli::faults
