// labels: unit
// The controller's two members for the real-time application
// (adp/controller.hpp): adopt(), the parameter switch between two ticks,
// and raise(), faults found outside the tick. adopt keeps every latched
// fault, the tick count and the monitor history, restarts the running
// cost, arms a disarmed controller, and changes nothing when the network
// backend refuses; raise latches through the same held / report-only split
// as the tick's monitors. The switch never goes through init(). An adaptive
// controller's adopt also restarts its dead-zone estimates.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "adp/adaptation.hpp"
#include "adp/controller.hpp"
#include "adp/fixed_networks.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "blob_io.hpp"
#include "support/reference_params.hpp"

namespace {

using adp::Controller;
using adp::FaultCode;
using adp::PaperShape;
using adp::Params;
using adp::blob::Status;

struct Backend {
  std::uint32_t clock = 0;
  float state[2] = {0.5f, -0.25f};
  float command[1] = {};
  adp::Telemetry<2, 1> last{};
  std::uint32_t now() noexcept { return clock += 1; }
  void read_state(float* x) noexcept { x[0] = state[0], x[1] = state[1]; }
  void write_command(const float* v) noexcept { command[0] = v[0]; }
  void record(const adp::Telemetry<2, 1>& t) noexcept { last = t; }
};

Params<PaperShape> params(std::uint32_t seed) {
  return adp::test::reference_params<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, seed);
}

// The blob of p with the estimator on: gains in [0.5, 1.5], each breakpoint
// free to move by half of itself (the exporter's defaults).
std::vector<std::uint8_t> adaptive_blob(const Params<PaperShape>& p) {
  auto a = adp::adaptation_off<PaperShape::m>();
  a.setting(adp::kAdaptEnabled) = 1.0f;
  const float b[2] = {p.table[0].v_neg[0], p.table[0].v_pos[0]};
  for (int s = 0; s < 2; ++s) {
    a.range(0)[adp::kGainMin + 2 * s] = 0.5f;
    a.range(0)[adp::kGainMax + 2 * s] = 1.5f;
    a.range(0)[adp::kShiftMin + 2 * s] = -0.5f * std::fabs(b[s]);
    a.range(0)[adp::kShiftMax + 2 * s] = 0.5f * std::fabs(b[s]);
  }
  return adp::blobio::write(PaperShape::dims(), adp::blobio::sections_of(p, a));
}

// A controller armed with seed 7 through init(), ticked `ticks` times.
struct Armed {
  Backend hal;
  Controller<PaperShape, Backend> c{hal};
  explicit Armed(int ticks = 5) {
    const auto blob = adp::test::reference_blob(params(7));
    REQUIRE(c.init(blob.data(), blob.size()) == Status::Ok);
    for (int k = 0; k < ticks; ++k) c.tick();
  }
};

}  // namespace

TEST_CASE("adopt switches the parameters between two ticks and restarts the running cost only") {
  Armed a;
  const std::uint32_t tick_before = a.hal.last.tick;
  REQUIRE(a.hal.last.running_cost > a.hal.last.utility);
  const auto next = params(8);
  REQUIRE(a.c.adopt(next) == Status::Ok);
  CHECK(std::memcmp(&a.c.params(), &next, sizeof next) == 0);
  a.c.tick();
  CHECK(a.hal.last.tick == tick_before + 1u);            // the tick count goes on
  CHECK(a.hal.last.running_cost == a.hal.last.utility);  // the cost restarts at the switch
  CHECK(a.c.armed());
  // The command is the new parameters' (a fresh controller on them agrees).
  Backend fresh_hal;
  Controller<PaperShape, Backend> fresh(fresh_hal);
  const auto blob = adp::test::reference_blob(next);
  REQUIRE(fresh.init(blob.data(), blob.size()) == Status::Ok);
  fresh.tick();
  CHECK(fresh_hal.command[0] == a.hal.command[0]);
}

TEST_CASE("adopt keeps a latched fault, held or report-only, which clears only as it would have") {
  Armed a;
  Armed b;  // the same, without the switch
  for (Armed* x : {&a, &b}) {
    x->hal.state[0] = std::numeric_limits<float>::quiet_NaN();
    x->c.tick();
    x->hal.state[0] = 0.5f;
    x->c.tick();
    REQUIRE(x->c.fault() == FaultCode::NonFiniteState);
  }
  REQUIRE(a.c.adopt(params(8)) == Status::Ok);
  CHECK(a.c.fault() == FaultCode::NonFiniteState);
  CHECK(a.hal.command[0] == b.hal.command[0]);  // both neutral while the fault holds
  // Both clear at the same tick.
  int ticks_a = 0, ticks_b = 0;
  while (a.c.fault() != FaultCode::None && ticks_a < 50) a.c.tick(), ++ticks_a;
  while (b.c.fault() != FaultCode::None && ticks_b < 50) b.c.tick(), ++ticks_b;
  CHECK(ticks_a == ticks_b);
  CHECK(ticks_a > 0);
}

TEST_CASE("adopt arms a disarmed controller; init is never needed for the switch") {
  Backend hal;
  Controller<PaperShape, Backend> c(hal);
  c.tick();
  CHECK_FALSE(c.armed());
  CHECK(c.fault() == FaultCode::BadParams);
  const std::uint32_t ticks = hal.last.tick;
  REQUIRE(c.adopt(params(7)) == Status::Ok);
  CHECK(c.armed());
  CHECK(c.fault() == FaultCode::None);
  c.tick();
  CHECK(hal.last.tick == ticks + 1u);
  CHECK(hal.last.armed == 1u);
}

TEST_CASE("adopt changes nothing when the network backend refuses the set") {
  Backend hal;
  Controller<PaperShape, Backend, adp::FixedNetworks> c(hal);
  const auto good = adp::test::reference_blob(params(7));
  REQUIRE(c.init(good.data(), good.size()) == Status::Ok);
  c.tick();
  auto bad = params(8);
  bad.action.layer.w[1] = 1.0e5f;  // not representable in the fixed-point format
  const Params<PaperShape> before = c.params();
  CHECK(c.adopt(bad) == Status::NotQuantisable);
  CHECK(std::memcmp(&c.params(), &before, sizeof before) == 0);
  CHECK(c.armed());
  CHECK(c.status() == Status::Ok);
}

TEST_CASE("raise latches a fault found outside the tick, held or report-only as the blob says") {
  SECTION("held: the neutral command until fault_clear quiet ticks") {
    Armed a;
    a.c.raise(adp::fault_bit(FaultCode::DeadlineMiss));
    CHECK(a.c.fault() == FaultCode::DeadlineMiss);
    a.c.tick();
    CHECK(a.hal.command[0] == a.c.params().command_neutral[0]);
    for (int k = 0; k < 10; ++k) a.c.tick();
    CHECK(a.c.fault() == FaultCode::None);
  }
  SECTION("report-only: reported, the policy's command kept") {
    Backend hal;
    Controller<PaperShape, Backend> c(hal);
    auto p = params(7);
    p.fault_report_only = static_cast<float>(adp::fault_bit(FaultCode::DeadlineMiss));
    const auto blob = adp::test::reference_blob(p);
    REQUIRE(c.init(blob.data(), blob.size()) == Status::Ok);
    c.tick();
    const float policy = hal.command[0];
    c.raise(adp::fault_bit(FaultCode::DeadlineMiss));
    c.tick();
    CHECK(c.fault() == FaultCode::DeadlineMiss);
    CHECK(hal.last.fault == static_cast<std::uint32_t>(FaultCode::DeadlineMiss));
    CHECK(hal.command[0] == policy);
  }
  SECTION("a mask of 0 changes nothing") {
    Armed a;
    const std::uint32_t t = a.hal.last.tick;
    a.c.raise(0u);
    a.c.tick();
    CHECK(a.c.fault() == FaultCode::None);
    CHECK(a.hal.last.tick == t + 1u);
  }
}

TEST_CASE("adopt of an adaptive controller restarts its estimates and refuses a band its ranges do not fit") {
  using Adaptive = Controller<PaperShape, Backend, adp::FloatNetworks, adp::DeadZoneAdaptation>;
  Backend hal;
  Adaptive c(hal);
  const auto blob = adaptive_blob(params(7));
  REQUIRE(c.init(blob.data(), blob.size()) == Status::Ok);
  // The plant is the blob's own model behind an actuator that gives 80% of
  // the output asked for, a gain inside the range: the estimator explains
  // the residual by moving its estimates.
  const Params<PaperShape>& p = c.params();
  for (int k = 0; k < 50; ++k) {
    const float x[2] = {hal.state[0], hal.state[1]};
    c.tick();
    const float u = 0.8f * hal.last.u_pred[0];
    const float z[3] = {(x[0] - p.model_in_offset[0]) * p.model_in_scale[0],
                        (x[1] - p.model_in_offset[1]) * p.model_in_scale[1],
                        (u - p.model_in_offset[2]) * p.model_in_scale[2]};
    float dx[2];
    p.model.forward(z, dx);
    for (int i = 0; i < 2; ++i) hal.state[i] = x[i] + p.model_out_offset[i] + p.model_out_scale[i] * dx[i];
  }
  REQUIRE(c.fault() == FaultCode::None);
  double moved = 0.0;
  for (int s = 0; s < 2; ++s)
    moved += std::fabs(c.adaptation().gain(0, s) - 1.0f) + std::fabs(c.adaptation().shift(0, s));
  REQUIRE(moved > 1e-4);

  // A band of +-0.02 cannot hold shifts of +-0.05 around the neutral command:
  // refused, and nothing changes.
  adp::sim::DeadZone narrow = adp::sim::DeadZone::paper_linear();
  narrow.b_l = -0.02;
  narrow.b_r = 0.02;
  const auto narrow_params = adp::test::reference_params<PaperShape>(narrow, -2.1, 2.1, 8);
  const Params<PaperShape> before = c.params();
  const float gain_before = c.adaptation().gain(0, 1), shift_before = c.adaptation().shift(0, 1);
  CHECK(c.adopt(narrow_params) == Status::BadRange);
  CHECK(std::memcmp(&c.params(), &before, sizeof before) == 0);
  CHECK(c.adaptation().gain(0, 1) == gain_before);
  CHECK(c.adaptation().shift(0, 1) == shift_before);

  // Accepted parameters restart the estimates at their own table.
  REQUIRE(c.adopt(params(8)) == Status::Ok);
  for (int s = 0; s < 2; ++s) {
    CHECK(c.adaptation().gain(0, s) == 1.0f);
    CHECK(c.adaptation().shift(0, s) == 0.0f);
  }
  c.tick();
  CHECK(c.armed());
  CHECK(c.fault() == FaultCode::None);
}
