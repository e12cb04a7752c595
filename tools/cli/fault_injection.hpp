// The injectors of `adp faults`: the fault hooks of sim::run_sil
// (adp/sim/sil.hpp) that corrupt one run's sensor readings, actuator
// outputs, plant and clock as its fault type says, on top of the campaign's
// sensor noise.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "adp/sim/plant.hpp"
#include "fault_schedule.hpp"
#include "fault_types.hpp"
#include "random.hpp"

namespace adp::cli::faults {

using adp::cli::Gauss;  // random.hpp

// The fault hooks of one run (adp/sim/sil.hpp's NoFaults names them).
struct Injector {
  const TypeInfo* type = nullptr;  // nullptr: fault-free
  FaultSpec spec;
  std::uint32_t onset = 0, end = 0;  // active on [onset, end)
  std::vector<sim::DeadZone> dead_zones;
  const sim::Plant* drifted = nullptr;  // plant_drift: the plant while active
  Eigen::VectorXd sigma;
  Gauss noise{1};
  Gauss burst{2};
  float frozen = 0.0f;
  std::uint32_t clock_offset = 0;
  std::uint32_t clock_tick = ~0u;
  int clock_calls = 0;

  bool active(std::uint32_t k) const noexcept { return type != nullptr && k >= onset && k < end; }

  void sensor(std::uint32_t k, float* x) noexcept {
    for (Eigen::Index i = 0; i < sigma.size(); ++i)
      x[i] = static_cast<float>(static_cast<double>(x[i]) + sigma(i) * noise());
    const double b = burst();  // drawn every tick, so the stream does not depend on the fault
    if (!active(k)) return;
    float& xi = x[spec.channel];
    switch (type->kind) {
      case Kind::SensorNaN: xi = std::numeric_limits<float>::quiet_NaN(); break;
      case Kind::SensorInf: xi = (spec.magnitude < 0 ? -1.0f : 1.0f) * std::numeric_limits<float>::infinity(); break;
      case Kind::SensorBias: xi = static_cast<float>(static_cast<double>(xi) + spec.magnitude); break;
      case Kind::SensorNoise: xi = static_cast<float>(static_cast<double>(xi) + spec.magnitude * b); break;
      case Kind::SensorStuck:
        if (k == onset) frozen = xi;
        xi = frozen;
        break;
      case Kind::SensorDropout: xi = static_cast<float>(spec.magnitude); break;
      default: break;
    }
  }

  void actuator(std::uint32_t k, const float* v, double* u) noexcept {
    if (!active(k) || !is_actuator(type->kind)) return;
    const int j = spec.channel;
    const double vj = static_cast<double>(v[j]);
    switch (type->kind) {
      case Kind::ActuatorStuck: u[j] = spec.magnitude; break;
      case Kind::ActuatorGain: u[j] *= spec.magnitude; break;
      case Kind::ActuatorDeadZone: {
        const double w = spec.magnitude;
        const double shifted = vj > 0.0 ? std::max(0.0, vj - w) : std::min(0.0, vj + w);
        u[j] = dead_zones[static_cast<std::size_t>(j)].output(shifted);
        break;
      }
      case Kind::ActuatorDrift: {
        const double ramp = spec.duration > 0 ? std::min(1.0, (k - onset + 1.0) / spec.duration) : 1.0;
        u[j] *= 1.0 + spec.magnitude * ramp;
        break;
      }
      default: break;
    }
  }

  void clock(std::uint32_t k, std::uint32_t& counts) noexcept {
    if (k != clock_tick) {
      clock_tick = k;
      clock_calls = 0;
    }
    ++clock_calls;
    // The overrun happens inside the onset tick: its second reading is late.
    if (type != nullptr && type->kind == Kind::ClockOverrun && k >= onset && k < end && clock_calls == 2)
      clock_offset += static_cast<std::uint32_t>(spec.magnitude);
    counts += clock_offset;
  }

  const sim::Plant& plant(std::uint32_t k, const sim::Plant& true_plant) const noexcept {
    return type != nullptr && type->kind == Kind::PlantDrift && drifted != nullptr && active(k) ? *drifted : true_plant;
  }
};

}  // namespace adp::cli::faults
