// labels: unit
// The controller's two members for the real-time application
// (adp/controller.hpp): adopt(), the parameter switch between two ticks,
// and raise(), faults found outside the tick. adopt keeps every latched
// fault, the tick count and the monitor history, restarts the running
// cost, arms a disarmed controller, and changes nothing when the network
// backend refuses; raise latches through the same held / report-only split
// as the tick's monitors. The switch never goes through init().
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "adp/controller.hpp"
#include "adp/fixed_networks.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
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
