// labels: unit
// The controller's fault monitors one by one: each fires on its condition
// and stays quiet on nominal data; the fault manager latches, ranks, clears
// and keeps BadParams for good; a bad reading never poisons the next tick.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "adp/controller.hpp"
#include "adp/fault.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "support/reference_params.hpp"

namespace {

using adp::Controller;
using adp::fault_bit;
using adp::FaultCode;
using adp::FaultManager;
using adp::PaperShape;
using adp::Params;
using adp::blob::Status;
using Bytes = std::vector<std::uint8_t>;
using S = PaperShape;

struct Backend {
  static constexpr int n = S::n, m = S::m;
  std::uint32_t clock = 0;
  std::uint32_t step = 1;  // clock counts per reading: raise it to overrun the tick budget
  float state[n] = {};
  float command[m] = {};
  adp::Telemetry<n, m> last{};
  std::vector<adp::Telemetry<n, m>> log;
  std::uint32_t now() noexcept { return clock += step; }
  void read_state(float* x) noexcept {
    for (int i = 0; i < n; ++i) x[i] = state[i];
  }
  void write_command(const float* v) noexcept {
    for (int j = 0; j < m; ++j) command[j] = v[j];
  }
  void record(const adp::Telemetry<n, m>& t) noexcept {
    last = t;
    if (log.size() < log.capacity()) log.push_back(t);
  }
};

using Ctl = Controller<S, Backend>;
constexpr float kNeutral = 0.05f;  // inside the band, recognisable

// Reference parameters with a model network that predicts "no change"
// (second layer zero), so the residual is x_k - x_{k-1}; tight limits.
Params<S> still_model_params() {
  auto p = adp::test::reference_params<S>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, 5u);
  for (auto& w : p.model.rest.layer.w) w = 0.0f;
  for (auto& b : p.model.rest.layer.b) b = 0.0f;
  for (int i = 0; i < S::n; ++i) {
    p.model_out_offset[i] = 0.0f;
    p.residual_limit[i] = 0.01f;
    p.spike_limit[i] = 0.5f;
    p.bias_limit[i] = 1.0e3f;  // the filtered-residual check has its own test
  }
  p.command_neutral[0] = kNeutral;
  p.monitor_ticks[adp::kResidualPersist] = 3.0f;
  p.monitor_ticks[adp::kFaultClear] = 5.0f;
  p.monitor_ticks[adp::kStuckWindow] = 10.0f;
  p.monitor_ticks[adp::kTickBudget] = 100.0f;
  p.monitor_ticks[adp::kBiasWindow] = 8.0f;
  p.fault_report_only = 0.0f;
  return p;
}

struct Rig {
  Backend hal;
  Ctl c{hal};
  Bytes blob;
  explicit Rig(const Params<S>& p) : blob(adp::test::reference_blob(p)) {
    hal.log.reserve(4096);
    REQUIRE(c.init(blob.data(), blob.size()) == Status::Ok);
  }
  void tick(float x0, float x1) {
    hal.state[0] = x0;
    hal.state[1] = x1;
    c.tick();
  }
  bool raised(FaultCode f) const { return (hal.last.raised & fault_bit(f)) != 0u; }
};

// Nominal readings for the still model: a slow drift well under every
// limit, never bit-identical from one tick to the next.
float drift(int k, int i) { return 0.3f + 0.001f * static_cast<float>(k) * (i == 0 ? 1.0f : -0.5f); }

}  // namespace

TEST_CASE("Monitors stay quiet on nominal readings", "[monitors]") {
  Rig r(still_model_params());
  for (int k = 0; k < 2000; ++k) {
    r.tick(drift(k, 0), drift(k, 1));
    INFO("tick " << k);
    REQUIRE(r.hal.last.raised == 0u);
    REQUIRE(r.hal.last.fault == 0u);
  }
  CHECK(r.hal.command[0] != kNeutral);
}

TEST_CASE("Sensor spike: a one-tick jump over the limit, in either direction", "[monitors]") {
  for (float jump : {0.51f, -0.51f, 0.49f, -0.49f}) {
    INFO("jump " << jump);
    auto p = still_model_params();
    p.residual_limit[0] = p.residual_limit[1] = 10.0f;  // isolate the spike monitor
    Rig r(p);
    r.tick(0.2f, 0.1f);
    r.tick(0.2f + 0.001f, 0.1f + 0.001f);
    REQUIRE(r.hal.last.raised == 0u);
    r.tick(0.201f, 0.101f + jump);
    const bool over = std::abs(jump) > 0.5f;
    CHECK(r.raised(FaultCode::SensorSpike) == over);
    CHECK(r.c.fault() == (over ? FaultCode::SensorSpike : FaultCode::None));
    if (over) {
      CHECK(r.hal.command[0] == kNeutral);
      CHECK(r.hal.last.fault_since == 2u);
    }
  }
}

TEST_CASE("Non-finite readings do not poison the next tick's checks", "[monitors]") {
  auto p = still_model_params();
  p.residual_limit[0] = p.residual_limit[1] = 10.0f;
  Rig r(p);
  r.tick(3.0f, -3.0f);
  r.tick(3.001f, -3.001f);
  REQUIRE(r.hal.last.raised == 0u);
  r.tick(std::numeric_limits<float>::quiet_NaN(), -3.002f);
  CHECK(r.raised(FaultCode::NonFiniteState));
  CHECK(!r.raised(FaultCode::SensorSpike));
  CHECK(!r.raised(FaultCode::ModelResidual));
  // Sanitised, the NaN would read 0: a 3.0 jump back. No spike is raised.
  r.tick(3.003f, -3.003f);
  CHECK(r.hal.last.raised == 0u);
  r.tick(3.004f, -3.004f);
  CHECK(r.hal.last.raised == 0u);
  // Out of envelope likewise (clamped to 5): the next in-envelope reading is compared to nothing.
  r.tick(9.0f, -3.005f);
  CHECK(r.hal.last.raised == fault_bit(FaultCode::OutOfEnvelope));
  r.tick(3.006f, -3.006f);
  CHECK(r.hal.last.raised == 0u);
  for (int i = 0; i < 2; ++i) CHECK(std::isfinite(r.hal.last.residual[i]));
}

TEST_CASE("Model residual: raised after the persistence window, not before", "[monitors]") {
  for (int persist : {1, 3, 6}) {
    INFO("persistence " << persist);
    auto p = still_model_params();
    p.monitor_ticks[adp::kResidualPersist] = static_cast<float>(persist);
    Rig r(p);
    float x = 0.1f, y = 0.2f;
    r.tick(x, y);
    // An excursion one tick shorter than the window: nothing.
    for (int k = 0; k < persist - 1; ++k) {
      x += 0.011f;  // 1.1 limits
      y += 0.0001f;
      r.tick(x, y);
      CHECK(r.hal.last.raised == 0u);
      CHECK(r.hal.last.residual[0] == Approx(0.011).margin(1e-6));
    }
    x += 0.0005f;
    y += 0.0001f;
    r.tick(x, y);  // back under the limit: the count restarts
    CHECK(r.hal.last.raised == 0u);
    const std::uint32_t start = r.hal.last.tick + 1;
    for (int k = 0; k < persist; ++k) {
      x += 0.011f;
      y += 0.0001f;
      r.tick(x, y);
    }
    CHECK(r.raised(FaultCode::ModelResidual));
    CHECK(r.c.fault() == FaultCode::ModelResidual);
    CHECK(r.hal.last.fault_since == start + static_cast<std::uint32_t>(persist) - 1u);
    CHECK(r.hal.command[0] == kNeutral);
    CHECK(r.hal.last.u_pred[0] == 0.0f);
  }
}

TEST_CASE("Model residual: one tick far over the limit raises it at once", "[monitors]") {
  auto p = still_model_params();  // persistence 3, limit 0.01, spike limit 0.5
  for (float step : {0.029f, 0.031f, -0.031f}) {
    INFO("step " << step);
    Rig r(p);
    r.tick(0.1f, 0.2f);
    r.tick(0.1f + step, 0.2001f);
    CHECK(r.raised(FaultCode::ModelResidual) == (std::abs(step) > 0.03f));
    CHECK(!r.raised(FaultCode::SensorSpike));
  }
}

TEST_CASE("Report-only faults are latched and reported but keep the policy's command", "[monitors]") {
  auto p = still_model_params();
  p.fault_report_only = static_cast<float>(fault_bit(FaultCode::ModelResidual));
  Rig r(p);
  r.tick(0.1f, 0.2f);
  const float nominal = r.hal.command[0];
  REQUIRE(nominal != kNeutral);
  r.tick(0.15f, 0.2f);  // a residual of 0.05, five times the limit
  CHECK(r.raised(FaultCode::ModelResidual));
  CHECK(r.c.fault() == FaultCode::ModelResidual);
  CHECK(r.hal.last.fault == static_cast<std::uint32_t>(FaultCode::ModelResidual));
  CHECK(r.hal.command[0] != kNeutral);  // still the policy's command
  // A fault that is not report-only ranks over it and holds the safe state.
  r.tick(std::numeric_limits<float>::quiet_NaN(), 0.2f);
  CHECK(r.c.fault() == FaultCode::NonFiniteState);
  CHECK(r.hal.command[0] == kNeutral);
  // The same residual without the mask holds the safe state.
  p.fault_report_only = 0.0f;
  Rig h(p);
  h.tick(0.1f, 0.2f);
  h.tick(0.15f, 0.2f);
  CHECK(h.c.fault() == FaultCode::ModelResidual);
  CHECK(h.hal.command[0] == kNeutral);
}

TEST_CASE("Report-only: a residual raised every tick does not keep a held fault from clearing", "[monitors]") {
  auto p = still_model_params();
  p.fault_report_only = static_cast<float>(fault_bit(FaultCode::ModelResidual));
  for (int i = 0; i < S::n; ++i) p.bias_limit[i] = 0.03f;
  Rig r(p);
  float x = 0.0f;
  int k = 0;
  for (; k < 30; ++k) {  // a steady drift: the filtered residual stays over its limit
    x += 0.008f;
    r.tick(x, 0.2f + 0.001f * static_cast<float>(k));
  }
  REQUIRE(r.c.fault() == FaultCode::ModelResidual);
  REQUIRE(r.hal.command[0] != kNeutral);
  r.tick(std::numeric_limits<float>::quiet_NaN(), 0.2f);  // one bad reading holds the safe state
  ++k;
  CHECK(r.c.fault() == FaultCode::NonFiniteState);
  CHECK(r.hal.command[0] == kNeutral);
  int neutral = 0;
  for (int j = 0; j < 200; ++j, ++k) {
    x += 0.008f;
    r.tick(x, 0.2f + 0.001f * static_cast<float>(k));
    neutral += r.hal.command[0] == kNeutral ? 1 : 0;
    CHECK((r.hal.last.raised & fault_bit(FaultCode::ModelResidual)) != 0u);
  }
  // The hold ends after the clear time (5 ticks) plus the tick after the
  // NaN, whose comparison is off; the residual stays reported throughout.
  CHECK(neutral <= 6);
  CHECK(r.c.fault() == FaultCode::ModelResidual);
}

TEST_CASE("Report-only: a fault that holds is not hidden by a latched report-only one", "[monitors]") {
  auto p = still_model_params();
  p.fault_report_only = static_cast<float>(fault_bit(FaultCode::ModelResidual));
  Rig r(p);
  r.tick(0.1f, 0.2f);
  r.tick(0.15f, 0.2f);  // a residual five times the limit: latched, report-only
  REQUIRE(r.c.fault() == FaultCode::ModelResidual);
  REQUIRE(r.hal.command[0] != kNeutral);
  r.hal.step = 1000;  // every tick now overruns its budget of 100 counts
  for (int k = 0; k < 5; ++k) {
    r.tick(0.15f + 0.0001f * static_cast<float>(k), 0.2f);
    INFO("tick " << k);
    if (k >= 1) {  // the overrun is measured at the end of a tick, raised in the next
      CHECK((r.hal.last.raised & fault_bit(FaultCode::DeadlineMiss)) != 0u);
      CHECK(r.hal.command[0] == kNeutral);
    }
  }
  // While held, the fault reported is the one that holds the command.
  CHECK(r.c.fault() == FaultCode::DeadlineMiss);
  CHECK(r.hal.last.fault == static_cast<std::uint32_t>(FaultCode::DeadlineMiss));
}

TEST_CASE("Model residual: a persistent mismatch under the one-step limit adds up in the filtered residual",
          "[monitors]") {
  // Residual limit 0.01, filtered-residual limit 0.03 over a window of 8
  // (b_k = 0.875 b_{k-1} + r_k).
  auto p = still_model_params();
  for (int i = 0; i < S::n; ++i) p.bias_limit[i] = 0.03f;
  p.monitor_ticks[adp::kBiasWindow] = 8.0f;
  SECTION("a steady 0.005 per tick: half the one-step limit") {
    Rig r(p);
    int raised_at = -1;
    for (int k = 0; k < 40 && raised_at < 0; ++k) {
      r.tick(0.3f + 0.005f * static_cast<float>(k), 0.2f);
      if (r.raised(FaultCode::ModelResidual)) raised_at = k;
    }
    // b after j residuals is 0.04 (1 - 0.875^j): 0.0295 at j = 10, 0.0308 at j = 11.
    CHECK(raised_at == 11);
    CHECK(std::abs(r.hal.last.residual[0] - 0.005f) < 1e-6f);
  }
  SECTION("noise: readings alternating by 0.008, 0.8 of the one-step limit, do not add up") {
    Rig r(p);
    for (int k = 0; k < 400; ++k) {
      r.tick(0.3f + (k % 2 == 0 ? 0.004f : -0.004f), 0.2f + (k % 3 == 0 ? 0.003f : 0.0f));
      INFO("tick " << k);
      REQUIRE(r.hal.last.raised == 0u);
    }
  }
}

TEST_CASE("Residual telemetry is the measured state minus the model's one-step prediction", "[monitors]") {
  // Random model weights and scalings; the prediction recomputed in double
  // from (x_{k-1}, u_pred_{k-1}) of the telemetry.
  auto p = adp::test::reference_params<S>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, 23u);
  const float in_off[3] = {0.1f, -0.2f, 0.05f}, in_sc[3] = {0.8f, 1.3f, 0.6f};
  for (int i = 0; i < 3; ++i) {
    p.model_in_offset[i] = in_off[i];
    p.model_in_scale[i] = in_sc[i];
  }
  p.model_out_offset[0] = 0.01f;
  p.model_out_offset[1] = -0.02f;
  p.model_out_scale[0] = 0.05f;
  p.model_out_scale[1] = 0.2f;
  Rig r(p);
  const int h = S::model_hidden;
  auto predict = [&](const float* x, float u) {
    Eigen::VectorXd z(3);
    z << (x[0] - in_off[0]) * static_cast<double>(in_sc[0]), (x[1] - in_off[1]) * static_cast<double>(in_sc[1]),
        (u - in_off[2]) * static_cast<double>(in_sc[2]);
    Eigen::VectorXd out(2);
    for (int o = 0; o < 2; ++o) {
      double s = p.model.rest.layer.b[o];
      for (int j = 0; j < h; ++j) {
        double a = p.model.layer.b[j];
        for (int i = 0; i < 3; ++i) a += static_cast<double>(p.model.layer.w[j * 3 + i]) * z(i);
        s += static_cast<double>(p.model.rest.layer.w[o * h + j]) * std::tanh(a);
      }
      out(o) = static_cast<double>(x[o]) + p.model_out_offset[o] + static_cast<double>(p.model_out_scale[o]) * s;
    }
    return out;
  };
  adp::test::SplitMix64 rng(99);
  adp::Telemetry<2, 1> prev{};
  for (int k = 0; k < 200; ++k) {
    r.tick(static_cast<float>(2.0 * rng.symmetric()), static_cast<float>(2.0 * rng.symmetric()));
    const auto& t = r.hal.last;
    if (k == 0) {
      CHECK(t.residual[0] == 0.0f);
      CHECK(t.residual[1] == 0.0f);
    } else {
      const Eigen::VectorXd pred = predict(prev.x, prev.u_pred[0]);
      for (int i = 0; i < 2; ++i) CHECK(t.residual[i] == Approx(t.x[i] - pred(i)).margin(2e-3));
    }
    prev = t;
  }
}

// The still model shifted to predict a step of 0.02 per tick in each state:
// over half the residual limit of 0.03, so the model expects motion, and a
// frozen reading's residual (-0.02) stays under the limit itself.
Params<S> stepping_model_params() {
  auto p = still_model_params();
  for (int i = 0; i < S::n; ++i) {
    p.model_out_offset[i] = 0.02f;
    p.residual_limit[i] = 0.03f;
  }
  return p;
}

TEST_CASE("Stuck sensor: one channel bit-identical for the window while the model expects motion", "[monitors]") {
  const auto p = stepping_model_params();
  for (int channel : {0, 1}) {
    INFO("stuck channel " << channel);
    Rig r(p);
    for (int k = 0; k <= 10; ++k) {
      const float moving = 0.3f + 0.02f * static_cast<float>(k);
      r.tick(channel == 0 ? 0.4f : moving, channel == 1 ? 0.4f : moving);
      INFO("tick " << k);
      CHECK(r.raised(FaultCode::StuckSensor) == (k == 10));  // 10 repeats after the first reading
      CHECK(!r.raised(FaultCode::ModelResidual));
    }
    CHECK(r.c.fault() == FaultCode::StuckSensor);
    // Still stuck: stays raised while held neutral; a change resets the count.
    r.tick(channel == 0 ? 0.4f : 0.52f, channel == 1 ? 0.4f : 0.52f);
    CHECK(r.raised(FaultCode::StuckSensor));
    r.tick(0.41f, 0.41f);
    CHECK(!r.raised(FaultCode::StuckSensor));
  }
}

TEST_CASE("Stuck sensor: a plant the model expects at rest is not stuck", "[monitors]") {
  // A settled loop read by a noiseless (or coarsely quantised) sensor gives
  // bit-identical readings while the command is not neutral: no fault.
  Rig r(still_model_params());
  for (int k = 0; k < 200; ++k) {
    r.tick(0.4f, -0.2f);
    INFO("tick " << k);
    REQUIRE(r.hal.command[0] != kNeutral);
    CHECK(r.hal.last.raised == 0u);
  }
}

TEST_CASE("Stuck sensor: ticks without a valid comparison pause the count", "[monitors]") {
  // Channel 1 constant throughout, the model expecting motion: repeats count
  // except on ticks without a valid comparison.
  auto p = stepping_model_params();
  Rig r(p);
  int k = 0;
  for (; k < 5; ++k) r.tick(0.3f + 0.02f * static_cast<float>(k), 0.4f);  // repeats 1..4 count
  // A NaN: the comparison with the previous reading is off for two ticks
  // (this one, and the next, whose predecessor was invalid), so those
  // repeats do not count; the hold that follows does not stop the count.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  r.tick(nan, 0.4f);  // tick 5
  ++k;
  REQUIRE(r.c.fault() == FaultCode::NonFiniteState);
  int raised_at = -1;
  for (; k < 40 && raised_at < 0; ++k) {
    r.tick(0.5f + 0.02f * static_cast<float>(k), 0.4f);
    if (r.raised(FaultCode::StuckSensor)) raised_at = k;
  }
  // Repeats counted at ticks 1..4, reset by nothing (channel 1 never
  // changes), paused at ticks 5 and 6, then 5..10 at ticks 7..12.
  CHECK(raised_at == 12);
}

TEST_CASE("Fault manager: latching, priority, clearing, fatal BadParams", "[monitors]") {
  FaultManager f;
  const auto spike = fault_bit(FaultCode::SensorSpike), resid = fault_bit(FaultCode::ModelResidual),
             nonfin = fault_bit(FaultCode::NonFiniteState), late = fault_bit(FaultCode::DeadlineMiss);
  f.update(0, 0, 3);
  CHECK(f.active == 0u);
  f.update(resid | late, 1, 3);
  CHECK(f.active == static_cast<std::uint32_t>(FaultCode::ModelResidual));
  CHECK(f.since == 1u);
  f.update(spike, 2, 3);  // higher rank replaces
  CHECK(f.active == static_cast<std::uint32_t>(FaultCode::SensorSpike));
  CHECK(f.since == 2u);
  f.update(resid, 3, 3);  // lower rank does not, but restarts the quiet count
  CHECK(f.active == static_cast<std::uint32_t>(FaultCode::SensorSpike));
  CHECK(f.since == 2u);
  f.update(0, 4, 3);
  f.update(0, 5, 3);
  CHECK(f.holding());
  f.update(0, 6, 3);
  CHECK(!f.holding());
  f.update(nonfin | spike, 7, 3);
  CHECK(f.active == static_cast<std::uint32_t>(FaultCode::NonFiniteState));
  // Fatal: nothing clears BadParams.
  FaultManager g;
  g.active = static_cast<std::uint32_t>(FaultCode::BadParams);
  for (std::uint32_t t = 0; t < 1000; ++t) g.update(t % 7 == 0 ? spike : 0u, t, 1);
  CHECK(g.active == static_cast<std::uint32_t>(FaultCode::BadParams));
  CHECK(FaultManager::highest_priority(0) == 0u);
  CHECK(FaultManager::highest_priority(late | resid) == static_cast<std::uint32_t>(FaultCode::ModelResidual));
}

TEST_CASE("A spike ranks over a simultaneous residual; a hold clears after the clean ticks", "[monitors]") {
  auto p = still_model_params();
  p.monitor_ticks[adp::kResidualPersist] = 1.0f;
  Rig r(p);
  r.tick(0.1f, 0.1f);
  r.tick(0.101f, 0.1001f);
  const float nominal = r.hal.command[0];
  r.tick(0.9f, 0.1002f);  // a 0.8 jump: over both limits
  CHECK(r.raised(FaultCode::SensorSpike));
  CHECK(r.raised(FaultCode::ModelResidual));
  CHECK(r.c.fault() == FaultCode::SensorSpike);
  // Back on the old track: a spike back (raised), then 5 clean ticks.
  r.tick(0.102f, 0.1003f);
  CHECK(r.raised(FaultCode::SensorSpike));
  for (int q = 1; q <= 5; ++q) {
    r.tick(0.102f + 0.001f * static_cast<float>(q), 0.1003f + 0.0001f * static_cast<float>(q));
    CHECK(r.hal.last.raised == 0u);
    CHECK(r.c.fault() == (q < 5 ? FaultCode::SensorSpike : FaultCode::None));
  }
  CHECK(r.hal.command[0] != kNeutral);
  CHECK(std::abs(r.hal.command[0] - nominal) < 0.1f);
}

TEST_CASE("BadParams holds neutral for good; only a good init clears it, with fresh history", "[monitors]") {
  auto p = still_model_params();
  Bytes good = adp::test::reference_blob(p);
  Bytes bad = good;
  bad[100] ^= 0x01u;
  Backend hal;
  Ctl c(hal);
  REQUIRE(c.init(bad.data(), bad.size()) == Status::BadCrc);
  for (int k = 0; k < 500; ++k) {
    hal.state[0] = 0.2f + 0.001f * static_cast<float>(k);
    hal.state[1] = -0.1f;
    c.tick();
    REQUIRE(c.fault() == FaultCode::BadParams);
    REQUIRE(hal.command[0] == 0.0f);
    REQUIRE(hal.last.armed == 0u);
  }
  REQUIRE(c.init(good.data(), good.size()) == Status::Ok);
  // The first tick after init compares with nothing: a far reading is no spike.
  hal.state[0] = -4.0f;
  hal.state[1] = 4.0f;
  c.tick();
  CHECK(hal.last.raised == 0u);
  CHECK(c.fault() == FaultCode::None);
  CHECK(hal.last.residual[0] == 0.0f);
}

TEST_CASE("Commands stay finite and inside the limits under every monitor", "[monitors]") {
  auto p = still_model_params();
  Rig r(p);
  adp::test::SplitMix64 rng(4);
  const float specials[] = {std::numeric_limits<float>::quiet_NaN(),
                            std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(),
                            1e30f,
                            -1e30f,
                            0.0f};
  for (int k = 0; k < 5000; ++k) {
    const auto kind = rng.next() % 8u;
    float x0 = static_cast<float>(4.9 * rng.symmetric()), x1 = static_cast<float>(4.9 * rng.symmetric());
    if (kind < 2) x0 = specials[rng.next() % 6u];
    if (kind == 2) x1 = r.hal.state[1];  // stuck-ish
    r.tick(x0, x1);
    REQUIRE(std::isfinite(r.hal.command[0]));
    REQUIRE(r.hal.command[0] >= p.command_min[0]);
    REQUIRE(r.hal.command[0] <= p.command_max[0]);
    REQUIRE(std::isfinite(r.hal.last.residual[0]));
    REQUIRE(std::isfinite(r.hal.last.residual[1]));
    REQUIRE(((r.c.fault() != FaultCode::None) ? r.hal.command[0] == kNeutral : true));
  }
}
