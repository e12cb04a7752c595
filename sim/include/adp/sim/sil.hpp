// Software in the loop: the firmware Controller, unchanged, ticking against a
// host HAL backend that holds the true plant (double precision) and the true
// actuator dead-zones.
//
// Lockstep, per tick k:
//   1. Controller::tick(): the backend's sensor hands over x_k cast to float,
//      the controller writes the float command v_k, the backend applies the
//      true dead-zone in double, u_k = Phi(v_k), and keeps the telemetry.
//   2. the plant steps: x_{k+1} = f(x_k) + g(x_k) u_k.
// The clock is a counter advanced by a fixed amount per reading, never the
// wall clock, so a rerun is bit-identical.
//
// Fault hooks: the backend calls them at the sensor reading, the actuator
// output, the plant step and the clock. The default NoFaults does nothing
// and compiles away; a fault campaign (adp faults) passes its own type with
// the same four members (deriving from NoFaults keeps the ones it does not
// change). run_sil is the one lockstep loop: `adp sil`, `adp run` and
// `adp faults` all run it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "adp/blob_layout.hpp"
#include "adp/controller.hpp"
#include "adp/hal/interfaces.hpp"
#include "adp/sim/plant.hpp"
#include "adp/telemetry.hpp"

namespace adp::sim {

// The fault hooks; k is the tick index (0 for the first tick). They run
// inside noexcept HAL calls, so they must not throw.
struct NoFaults {
  // The n floats the controller is about to read (the true state, cast).
  void sensor(std::uint32_t /*k*/, float* /*x*/) noexcept {}
  // The m outputs u the plant is about to receive, given the m commands v.
  void actuator(std::uint32_t /*k*/, const float* /*v*/, double* /*u*/) noexcept {}
  // One clock reading, in counts, about to be returned by now().
  void clock(std::uint32_t /*k*/, std::uint32_t& /*counts*/) noexcept {}
  // The plant that steps x_k to x_{k+1}: the true one, or one put in its
  // place (a drifted plant); it must have the true plant's n and m.
  const Plant& plant(std::uint32_t /*k*/, const Plant& true_plant) noexcept { return true_plant; }
};

// What the world did at tick k: the true state, the command, the output.
struct TrajectoryRow {
  std::uint32_t k;
  Vec x;  // true state x_k (double)
  Vec v;  // command v_k written by the controller
  Vec u;  // actuator output u_k the plant received
};

struct Trajectory {
  int n = 0, m = 0;
  std::vector<TrajectoryRow> rows;
  // Columns written after the contract's k,x..,v..,u.. (for example the
  // utility and the critic's value per tick): extra[c][r] is column
  // extra_names[c] of row r, one value per row.
  std::vector<std::string> extra_names;
  std::vector<std::vector<double>> extra;
};

struct SilSetup {
  const Plant* plant = nullptr;      // the true plant
  std::vector<DeadZone> dead_zones;  // the true actuator, one per input
  // Per input: the command range on which the true dead-zone is monotone;
  // W_true is the integral of its inverse there, and the blob's command
  // limits must lie inside it.
  std::vector<double> v_min, v_max;
  const std::uint8_t* blob = nullptr;  // the parameter blob the controller boots from
  std::size_t blob_size = 0;
  Vec x0;
  int steps = 0;
  // The true cost sum_k gamma^k (x_k' Q x_k + W_true(u_k)); R must be
  // diagonal (W is the sum of one integral per input).
  double gamma = 1.0;
  Mat Q, R;
  std::uint32_t clock_counts_per_reading = 1;
  // What a fault campaign turns off. boot_must_succeed = false: a blob the
  // controller refuses (or none at all) is a result, not an error; the
  // disarmed controller runs every tick and SilResult::status says why.
  // true_cost = false: no discounted cost is summed (an injected output may
  // lie outside the range on which W_true is defined).
  bool boot_must_succeed = true;
  bool true_cost = true;
};

template <int N, int M>
struct SilResult {
  Trajectory trajectory;                          // one row per tick, k = 0 .. steps - 1
  double discounted_cost = 0.0;                   // 0 unless setup.true_cost
  Vec final_state;                                // x_steps
  std::vector<Telemetry<N, M>> telemetry;         // one record per tick
  blob::Status status = blob::Status::NotLoaded;  // the controller's init() result
};

// Throws std::invalid_argument naming the first inconsistency of the setup
// against a controller with n states and m inputs.
void validate(const SilSetup& setup, int n, int m);

// Throws std::invalid_argument if the blob's command limits [lo, hi] of
// input j (0-based) leave the setup's monotone range of that input.
void check_command_limits(const SilSetup& setup, int j, double lo, double hi);

// x' Q x + sum_j W_true,j(u_j) with the setup's Q, R and dead-zones.
double stage_cost(const SilSetup& setup, const Vec& x, const Vec& u);

// "k,x1,...,xn,v,u" for one input, "k,x1,...,xn,v1,...,vm,u1,...,um" otherwise,
// then the extra column names.
std::string trajectory_csv_header(int n, int m, const std::vector<std::string>& extra_names = {});

// The trajectory as CSV text: the header with the extra column names, then
// one line per tick with its extra columns, every number at full precision
// (%.17g). Throws std::invalid_argument on a row or an extra column that does
// not match n, m and the row count. (The host tools write it with their one
// file writer, adp::files::Transaction.)
std::string trajectory_csv(const Trajectory& trajectory);

// The host HAL backend: clock, state sensor, actuator, telemetry sink and
// parameter store of hal/include/adp/hal/interfaces.hpp.
template <int N, int M, class Faults = NoFaults>
class HostBackend {
 public:
  HostBackend(const Plant& plant, std::vector<DeadZone> dead_zones, const Vec& x0, hal::ParamView blob, Faults& faults,
              std::uint32_t counts_per_reading = 1)
      : plant_(plant),
        dead_zones_(std::move(dead_zones)),
        x_(x0),
        blob_(blob),
        faults_(faults),
        counts_per_reading_(counts_per_reading) {
    if (plant_.n() != N || plant_.m() != M)
      throw std::invalid_argument("plant '" + plant_.name() + "' has " + std::to_string(plant_.n()) + " states and " +
                                  std::to_string(plant_.m()) + " inputs, the backend " + std::to_string(N) + " and " +
                                  std::to_string(M));
    if (dead_zones_.size() != static_cast<std::size_t>(M))
      throw std::invalid_argument("expected " + std::to_string(M) + " dead-zones, got " +
                                  std::to_string(dead_zones_.size()));
    if (x_.size() != N) throw std::invalid_argument("initial state has the wrong size");
  }

  // HAL members.
  std::uint32_t now() noexcept {
    std::uint32_t t = clock_;
    clock_ += counts_per_reading_;
    faults_.clock(tick_, t);
    return t;
  }

  void read_state(float* x) noexcept {
    for (int i = 0; i < N; ++i) x[i] = static_cast<float>(x_(i));
    faults_.sensor(tick_, x);
  }

  void write_command(const float* v) noexcept {
    for (int j = 0; j < M; ++j) {
      v_[j] = v[j];
      u_[j] = dead_zones_[static_cast<std::size_t>(j)].output(static_cast<double>(v[j]));
    }
    faults_.actuator(tick_, v, u_);
  }

  // Within the reserved capacity a record is always kept; beyond it records
  // are counted as dropped (the sink never allocates inside a tick).
  void record(const Telemetry<N, M>& t) noexcept {
    if (records_.size() < records_.capacity()) records_.push_back(t);
    else ++dropped_;
  }

  hal::ParamView params() noexcept { return blob_; }

  // Simulation side.
  void reserve_records(std::size_t count) { records_.reserve(count); }

  // x_{k+1} = f(x_k) + g(x_k) u_k with the output of the last command,
  // by the plant the fault hook names for this tick (the true one).
  void advance() {
    Vec u(M);
    for (int j = 0; j < M; ++j) u(j) = u_[j];
    x_ = faults_.plant(tick_, plant_).step(x_, u);
    ++tick_;
  }

  const Vec& state() const noexcept { return x_; }
  const float* command() const noexcept { return v_; }
  const double* output() const noexcept { return u_; }
  std::uint32_t tick() const noexcept { return tick_; }
  std::uint32_t clock_counts() const noexcept { return clock_; }
  std::size_t dropped_records() const noexcept { return dropped_; }
  std::vector<Telemetry<N, M>>& records() noexcept { return records_; }

 private:
  const Plant& plant_;
  std::vector<DeadZone> dead_zones_;
  Vec x_;
  hal::ParamView blob_;
  Faults& faults_;
  std::uint32_t counts_per_reading_;
  std::uint32_t clock_ = 0;
  std::uint32_t tick_ = 0;
  float v_[M] = {};
  double u_[M] = {};
  std::vector<Telemetry<N, M>> records_;
  std::size_t dropped_ = 0;
};

// Boots Controller<S, HostBackend> from setup.blob and runs setup.steps
// lockstep ticks. Throws std::invalid_argument for an inconsistent setup,
// std::runtime_error if the controller refuses the blob (with the firmware's
// reason; unless !setup.boot_must_succeed) or W_true cannot be evaluated for
// an output (e.g. one an injector pushed outside the monotone range; unless
// !setup.true_cost).
// Nets: the controller's network backend (FloatNetworks, FixedNetworks).
template <class S, class Nets = FloatNetworks, class Faults>
SilResult<S::n, S::m> run_sil(const SilSetup& setup, Faults& faults) {
  constexpr int n = S::n, m = S::m;
  validate(setup, n, m);
  using Backend = HostBackend<n, m, Faults>;
  Backend world(*setup.plant, setup.dead_zones, setup.x0, hal::ParamView{setup.blob, setup.blob_size}, faults,
                setup.clock_counts_per_reading);
  world.reserve_records(static_cast<std::size_t>(setup.steps));
  Controller<S, Backend, Nets> controller(world);
  const hal::ParamView store = world.params();
  const blob::Status status = controller.init(store.data, store.size);
  if (status != blob::Status::Ok && setup.boot_must_succeed)
    throw std::runtime_error(std::string("controller refused the parameter blob: ") + blob::status_name(status));
  if (status == blob::Status::Ok)
    for (int j = 0; j < m; ++j)
      check_command_limits(setup, j, controller.params().command_min[j], controller.params().command_max[j]);

  SilResult<n, m> result;
  result.status = status;
  result.trajectory.n = n;
  result.trajectory.m = m;
  result.trajectory.rows.reserve(static_cast<std::size_t>(setup.steps));
  double discount = 1.0;
  for (int k = 0; k < setup.steps; ++k) {
    controller.tick();
    TrajectoryRow row{static_cast<std::uint32_t>(k), world.state(), Vec(m), Vec(m)};
    for (int j = 0; j < m; ++j) {
      row.v(j) = static_cast<double>(world.command()[j]);
      row.u(j) = world.output()[j];
    }
    if (setup.true_cost) {
      double cost = 0.0;
      try {
        cost = stage_cost(setup, row.x, row.u);
      } catch (const std::domain_error& e) {
        throw std::runtime_error("tick " + std::to_string(k) + ": " + e.what());
      }
      result.discounted_cost += discount * cost;
      discount *= setup.gamma;
    }
    result.trajectory.rows.push_back(std::move(row));
    world.advance();
  }
  result.final_state = world.state();
  result.telemetry = std::move(world.records());
  return result;
}

template <class S, class Nets = FloatNetworks>
SilResult<S::n, S::m> run_sil(const SilSetup& setup) {
  NoFaults none;
  return run_sil<S, Nets>(setup, none);
}

}  // namespace adp::sim
