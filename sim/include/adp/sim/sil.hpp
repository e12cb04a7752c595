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
//
// Warm-up (SilSetup::warmup): before the recorded run, that many ticks on the
// same plant and actuator, the plant put at a seeded random state of the
// warm-up box every warmup_restart ticks and the controller restarted there
// (Controller::restart: monitor history and latches afresh, parameters and
// dead-zone estimates kept); then the plant is put at x0, the controller
// restarted once more, and the run is recorded as without warm-up. The
// dead-zone may drift during the warm-up (warmup_ramp).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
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
  // Warm-up ticks before the recorded run (see the file comment), the ticks
  // between restarts, the box the restart states are drawn from (uniform,
  // splitmix64 from warmup_seed) and whether to keep its telemetry.
  // warmup_restart = 0: no restarts; warmup_start (if set) is where the
  // warm-up begins instead of a draw from the box.
  int warmup = 0;
  int warmup_restart = 200;
  Vec warmup_min, warmup_max;
  Vec warmup_start;
  std::uint64_t warmup_seed = 1;
  bool keep_warmup_telemetry = false;
  // A dead-zone that drifts during the warm-up: from warmup_ramp_from (one
  // per input) to dead_zones, every parameter linearly over the first
  // warmup_ramp warm-up ticks (0: dead_zones from the start).
  std::vector<DeadZone> warmup_ramp_from;
  int warmup_ramp = 0;
  // The HAL measures the actuator output (read_actuator_output: the output
  // of the last command, after any injected actuator fault, as a float); an
  // adaptive controller learns from it instead of the model residual.
  bool output_sensor = false;
};

template <int N, int M>
struct SilResult {
  Trajectory trajectory;                          // one row per tick, k = 0 .. steps - 1
  double discounted_cost = 0.0;                   // 0 unless setup.true_cost
  Vec final_state;                                // x_steps
  std::vector<Telemetry<N, M>> telemetry;         // one record per tick
  blob::Status status = blob::Status::NotLoaded;  // the controller's init() result
  // An adaptive controller's estimates per tick (empty otherwise).
  std::vector<AdaptationRecord<M>> adaptation;
  // The warm-up's telemetry when SilSetup::keep_warmup_telemetry, the
  // warm-up ticks on which a fault held the safe state, and the same by the
  // fault that held (index FaultCode).
  std::vector<Telemetry<N, M>> warmup_telemetry;
  std::vector<AdaptationRecord<M>> warmup_adaptation;
  long long warmup_held_ticks = 0;
  std::vector<long long> warmup_held_by_fault = std::vector<long long>(16, 0);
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
  // An adaptive controller's record: the estimates beside the rest.
  void record(const AdaptiveTelemetry<N, M>& t) noexcept {
    record(static_cast<const Telemetry<N, M>&>(t));
    if (adaptation_.size() < adaptation_.capacity()) adaptation_.push_back(t.adaptation);
  }

  hal::ParamView params() noexcept { return blob_; }

  // Simulation side.
  void reserve_records(std::size_t count) {
    records_.reserve(count);
    adaptation_.reserve(count);
  }
  // Replaces the true dead-zones (a drifting actuator).
  void set_dead_zones(std::vector<DeadZone> d) {
    if (d.size() != static_cast<std::size_t>(M)) throw std::invalid_argument("expected one dead-zone per input");
    dead_zones_ = std::move(d);
  }
  // Puts the plant at x (a restart; the command and output are kept).
  void set_state(const Vec& x) {
    if (x.size() != N) throw std::invalid_argument("state has the wrong size");
    x_ = x;
  }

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
  std::vector<AdaptationRecord<M>>& adaptation_records() noexcept { return adaptation_; }

 protected:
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
  std::vector<AdaptationRecord<M>> adaptation_;
  std::size_t dropped_ = 0;
};

// The same backend with an actuator output sensor: read_actuator_output
// hands the controller the output the last command produced (after the true
// dead-zone and any injected actuator fault), cast to float.
template <int N, int M, class Faults = NoFaults>
class HostBackendWithOutputSensor : public HostBackend<N, M, Faults> {
 public:
  using HostBackend<N, M, Faults>::HostBackend;
  void read_actuator_output(float* u) noexcept {
    for (int j = 0; j < M; ++j) u[j] = static_cast<float>(this->u_[j]);
  }
};

// The record's fault held the safe state: the record names the held fault
// while one holds, else the report-only one (report_only: the blob's mask).
template <int N, int M>
bool holding(const Telemetry<N, M>& t, std::uint32_t report_only) noexcept {
  return t.fault != 0u && (fault_bit(static_cast<FaultCode>(t.fault)) & report_only) == 0u;
}

namespace detail {

// The dead-zones a fraction t of the way from warmup_ramp_from to dead_zones.
inline std::vector<DeadZone> ramped(const SilSetup& s, double t) {
  std::vector<DeadZone> out = s.dead_zones;
  for (std::size_t j = 0; j < out.size(); ++j) {
    const DeadZone &a = s.warmup_ramp_from[j], &b = s.dead_zones[j];
    auto mix = [t](double x, double y) { return x + t * (y - x); };
    out[j].b_l = mix(a.b_l, b.b_l);
    out[j].b_r = mix(a.b_r, b.b_r);
    out[j].s_l = mix(a.s_l, b.s_l);
    out[j].a_l = mix(a.a_l, b.a_l);
    out[j].c_l = mix(a.c_l, b.c_l);
    out[j].s_r = mix(a.s_r, b.s_r);
    out[j].a_r = mix(a.a_r, b.a_r);
    out[j].c_r = mix(a.c_r, b.c_r);
  }
  return out;
}

// Uniform in [lo, hi] per entry from a splitmix64 stream: the same on every
// platform.
class WarmupStates {
 public:
  explicit WarmupStates(std::uint64_t seed) : s_(seed) {}
  Vec draw(const Vec& lo, const Vec& hi) {
    Vec x(lo.size());
    for (Eigen::Index i = 0; i < lo.size(); ++i) {
      std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      z ^= z >> 31;
      const double t = static_cast<double>(z >> 11) * 0x1.0p-53;
      x(i) = lo(i) + t * (hi(i) - lo(i));
    }
    return x;
  }

 private:
  std::uint64_t s_;
};

template <class S, class Nets, class Adapt, class Backend, class Faults>
SilResult<S::n, S::m> run_sil_on(const SilSetup& setup, Faults& faults) {
  constexpr int n = S::n, m = S::m;
  WarmupStates draws(setup.warmup_seed);
  const bool warm = setup.warmup > 0;
  Backend world(*setup.plant, setup.warmup_ramp > 0 ? setup.warmup_ramp_from : setup.dead_zones,
                !warm                           ? setup.x0
                : setup.warmup_start.size() > 0 ? setup.warmup_start
                                                : draws.draw(setup.warmup_min, setup.warmup_max),
                hal::ParamView{setup.blob, setup.blob_size}, faults, setup.clock_counts_per_reading);
  // The recorded run's records, and the warm-up's only where they are kept
  // (otherwise each warm-up tick's record is dropped once read).
  const bool keep_warmup = warm && setup.keep_warmup_telemetry;
  world.reserve_records(static_cast<std::size_t>(std::max(setup.steps, 1)) +
                        (keep_warmup ? static_cast<std::size_t>(setup.warmup) : 0u));
  auto controller = std::make_unique<Controller<S, Backend, Nets, Adapt>>(world);
  const hal::ParamView store = world.params();
  const blob::Status status = controller->init(store.data, store.size);
  if (status != blob::Status::Ok && setup.boot_must_succeed)
    throw std::runtime_error(std::string("controller refused the parameter blob: ") + blob::status_name(status));
  if (status == blob::Status::Ok)
    for (int j = 0; j < m; ++j)
      check_command_limits(setup, j, controller->params().command_min[j], controller->params().command_max[j]);

  SilResult<n, m> result;
  result.status = status;
  const auto report_only = static_cast<std::uint32_t>(controller->params().fault_report_only);
  for (int k = 0; k < setup.warmup; ++k) {
    if (k < setup.warmup_ramp) world.set_dead_zones(ramped(setup, (k + 1.0) / setup.warmup_ramp));
    if (k > 0 && setup.warmup_restart > 0 && k % setup.warmup_restart == 0) {
      world.set_state(draws.draw(setup.warmup_min, setup.warmup_max));
      controller->restart();
    }
    controller->tick();
    const auto& last = world.records().back();
    if (holding(last, report_only)) {
      ++result.warmup_held_ticks;
      ++result.warmup_held_by_fault[last.fault & 15u];
    }
    if (!keep_warmup) {
      world.records().clear();
      world.adaptation_records().clear();
    }
    world.advance();
  }
  if (warm) {
    auto& rec = world.records();
    auto& ad = world.adaptation_records();
    if (keep_warmup) {
      // Handed over, not copied; the recorded run gets a reservation of its own.
      result.warmup_telemetry = std::move(rec);
      result.warmup_adaptation = std::move(ad);
    }
    rec.clear();
    ad.clear();
    if (keep_warmup) world.reserve_records(static_cast<std::size_t>(std::max(setup.steps, 1)));
    world.set_state(setup.x0);
    controller->restart();
  }

  result.trajectory.n = n;
  result.trajectory.m = m;
  result.trajectory.rows.reserve(static_cast<std::size_t>(setup.steps));
  double discount = 1.0;
  for (int k = 0; k < setup.steps; ++k) {
    controller->tick();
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
  result.adaptation = std::move(world.adaptation_records());
  return result;
}

}  // namespace detail

// Boots Controller<S, HostBackend, Nets, Adapt> from setup.blob (the
// backend with an output sensor when setup.output_sensor), runs the warm-up
// if any, then setup.steps lockstep ticks. Throws std::invalid_argument for
// an inconsistent setup, std::runtime_error if the controller refuses the
// blob (with the firmware's reason; unless !setup.boot_must_succeed) or
// W_true cannot be evaluated for an output (e.g. one an injector pushed
// outside the monotone range; unless !setup.true_cost).
// Nets: the controller's network backend (FloatNetworks, FixedNetworks);
// Adapt: NoAdaptation or DeadZoneAdaptation (adaptation.hpp).
template <class S, class Nets = FloatNetworks, class Adapt = NoAdaptation, class Faults>
SilResult<S::n, S::m> run_sil(const SilSetup& setup, Faults& faults) {
  validate(setup, S::n, S::m);
  if (setup.output_sensor)
    return detail::run_sil_on<S, Nets, Adapt, HostBackendWithOutputSensor<S::n, S::m, Faults>>(setup, faults);
  return detail::run_sil_on<S, Nets, Adapt, HostBackend<S::n, S::m, Faults>>(setup, faults);
}

template <class S, class Nets = FloatNetworks, class Adapt = NoAdaptation>
SilResult<S::n, S::m> run_sil(const SilSetup& setup) {
  NoFaults none;
  return run_sil<S, Nets, Adapt>(setup, none);
}

}  // namespace adp::sim
