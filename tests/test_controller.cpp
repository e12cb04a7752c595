// labels: unit
// The controller tick (adp/controller.hpp) behind a host backend defined
// here: arming, the command contract under hostile sensor readings, the
// fault latch, telemetry, and the nominal command against an independent
// double-precision recomputation.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "adp/controller.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "support/reference_params.hpp"

namespace {

using adp::Controller;
using adp::FaultCode;
using adp::PaperShape;
using adp::Params;
using adp::Shape;
using adp::blob::Status;
using Bytes = std::vector<std::uint8_t>;
using MultiShape = Shape<3, 2, 6, 5, 7, 9>;

// Clock from a counter (each now() advances it by `clock_step` counts),
// state from a settable array, command and telemetry captured.
template <class S>
struct Backend {
  static constexpr int n = S::n, m = S::m;
  std::uint32_t clock = 0;
  std::uint32_t clock_step = 1;
  float state[n] = {};
  float command[m] = {};
  std::uint64_t writes = 0, records = 0, reads = 0;
  adp::Telemetry<n, m> last{};

  std::uint32_t now() noexcept { return clock += clock_step; }
  void read_state(float* x) noexcept {
    ++reads;
    for (int i = 0; i < n; ++i) x[i] = state[i];
  }
  void write_command(const float* v) noexcept {
    ++writes;
    for (int j = 0; j < m; ++j) command[j] = v[j];
  }
  void record(const adp::Telemetry<n, m>& t) noexcept {
    ++records;
    last = t;
  }
};

template <class S>
Params<S> params_for(const adp::sim::DeadZone& dz, double v_min, double v_max, std::uint32_t seed = 5u) {
  return adp::test::reference_params<S>(dz, v_min, v_max, seed);
}

template <class S>
Bytes blob_of(const Params<S>& p) {
  return adp::test::reference_blob(p);
}

// A hostile reading: NaN, +-Inf, huge, out of envelope, denormal, signed
// zero, or an ordinary in-envelope value.
float hostile(std::mt19937& rng) {
  std::uniform_int_distribution<int> kind(0, 11);
  std::uniform_real_distribution<float> in(-5.0f, 5.0f);
  std::uniform_real_distribution<float> mant(1.0f, 2.0f);
  std::uniform_int_distribution<int> expo(-149, 127);
  switch (kind(rng)) {
    case 0: return std::numeric_limits<float>::quiet_NaN();
    case 1: return std::numeric_limits<float>::infinity();
    case 2: return -std::numeric_limits<float>::infinity();
    case 3: return (rng() & 1u ? 1.0f : -1.0f) * std::numeric_limits<float>::max();
    case 4: return (rng() & 1u ? 1.0f : -1.0f) * std::ldexp(mant(rng), expo(rng));  // any magnitude
    case 5:
      return (rng() & 1u ? 1.0f : -1.0f) * std::numeric_limits<float>::denorm_min() * static_cast<float>(rng() % 1000u);
    case 6: return rng() & 1u ? 5.0001f : -5.0001f;  // just outside
    case 7: return rng() & 1u ? 0.0f : -0.0f;
    case 8: {  // any bit pattern
      const std::uint32_t bits = static_cast<std::uint32_t>(rng());
      float f;
      std::memcpy(&f, &bits, 4);
      return f;
    }
    default: return in(rng);
  }
}

// Utility of one tick recomputed in double from the telemetry: x'Qx on the
// state with non-finite readings replaced by 0 and the others clamped to the
// envelope, plus W(u_pred) of the linear dead-zone in closed form,
// R(u^2 + 0.2|u|).
template <class S>
double utility_linear(const Params<S>& p, const adp::Telemetry<S::n, S::m>& t) {
  double xs[S::n];
  for (int i = 0; i < S::n; ++i)
    xs[i] = std::isfinite(t.x[i])
                ? std::min(std::max(static_cast<double>(t.x[i]), static_cast<double>(p.envelope_min[i])),
                           static_cast<double>(p.envelope_max[i]))
                : 0.0;
  double xqx = 0.0;
  for (int i = 0; i < S::n; ++i)
    for (int k = 0; k < S::n; ++k) xqx += xs[i] * static_cast<double>(p.q[i * S::n + k]) * xs[k];
  double w = 0.0;
  for (int j = 0; j < S::m; ++j) {
    const double u = t.u_pred[j], r = p.r[j * S::m + j];
    w += r * (u * u + 0.2 * std::abs(u));
  }
  return xqx + w;
}

// The action network in double with std::tanh, from the parameters' weights.
template <class S>
Eigen::VectorXd action_reference(const Params<S>& p, const float* x) {
  constexpr int n = S::n, m = S::m, h = S::action_hidden;
  Eigen::VectorXd xn(n);
  for (int i = 0; i < n; ++i)
    xn(i) = (static_cast<double>(x[i]) - p.state_offset[i]) * static_cast<double>(p.state_scale[i]);
  Eigen::MatrixXd w1(h, n), w2(m, h);
  Eigen::VectorXd b1(h), b2(m);
  for (int o = 0; o < h; ++o) {
    for (int i = 0; i < n; ++i) w1(o, i) = p.action.layer.w[o * n + i];
    b1(o) = p.action.layer.b[o];
  }
  for (int o = 0; o < m; ++o) {
    for (int i = 0; i < h; ++i) w2(o, i) = p.action.rest.layer.w[o * h + i];
    b2(o) = p.action.rest.layer.b[o];
  }
  const Eigen::VectorXd hid = (w1 * xn + b1).array().tanh().matrix();
  return (w2 * hid + b2).array().tanh().matrix();
}

}  // namespace

TEST_CASE("Controller arms on a valid blob, starts disarmed", "[controller]") {
  Backend<PaperShape> hal;
  Controller<PaperShape, Backend<PaperShape>> c(hal);
  CHECK_FALSE(c.armed());
  CHECK(c.status() == Status::NotLoaded);
  CHECK(c.fault() == FaultCode::BadParams);
  c.tick();
  CHECK(hal.writes == 1);
  CHECK(hal.command[0] == 0.0f);

  const auto p = params_for<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1);
  const Bytes b = blob_of(p);
  REQUIRE(c.init(b.data(), b.size()) == Status::Ok);
  CHECK(c.armed());
  CHECK(c.status() == Status::Ok);
  CHECK(c.fault() == FaultCode::None);
  hal.state[0] = 0.3f;
  hal.state[1] = -0.2f;
  c.tick();
  CHECK(hal.last.armed == 1u);
  CHECK(hal.last.fault == 0u);
  CHECK(hal.last.tick == 0u);  // tick index restarts at init
  CHECK(hal.command[0] != 0.0f);
}

TEST_CASE("One finite, bounded command per tick for any sensor reading", "[controller]") {
  const auto p = params_for<PaperShape>(adp::sim::DeadZone::paper_nonlinear(), -2.33, 2.58);
  const Bytes b = blob_of(p);
  Backend<PaperShape> hal;
  Controller<PaperShape, Backend<PaperShape>> c(hal);
  REQUIRE(c.init(b.data(), b.size()) == Status::Ok);
  std::mt19937 rng(2024u);
  std::uint64_t bad_count = 0, bad_bounds = 0, not_neutral_when_faulted = 0, bad_telemetry = 0;
  std::uint64_t faulted = 0, nominal = 0;
  const int ticks = 100000;
  for (int k = 0; k < ticks; ++k) {
    // Mostly hostile; every few ticks a clean run so faults clear again.
    const bool clean = (k / 7) % 3 == 0;
    for (float& x : hal.state) x = clean ? std::uniform_real_distribution<float>(-4.0f, 4.0f)(rng) : hostile(rng);
    const std::uint64_t w0 = hal.writes, r0 = hal.records;
    c.tick();
    bad_count += (hal.writes == w0 + 1 && hal.records == r0 + 1) ? 0u : 1u;
    const float v = hal.command[0];
    bad_bounds += (std::isfinite(v) && v >= p.command_min[0] && v <= p.command_max[0]) ? 0u : 1u;
    const bool f = c.fault() != FaultCode::None;
    faulted += f ? 1u : 0u;
    nominal += f ? 0u : 1u;
    not_neutral_when_faulted += (f && v != p.command_neutral[0]) ? 1u : 0u;
    bad_telemetry += (hal.last.v[0] == v && hal.last.fault == static_cast<std::uint32_t>(c.fault()) &&
                      std::isfinite(hal.last.u_pred[0]) && hal.last.tick == static_cast<std::uint32_t>(k))
                         ? 0u
                         : 1u;
  }
  CHECK(bad_count == 0);
  CHECK(bad_bounds == 0);
  CHECK(not_neutral_when_faulted == 0);
  CHECK(bad_telemetry == 0);
  // Both regimes were exercised.
  CHECK(faulted > ticks / 2);
  CHECK(nominal > ticks / 10);
}

TEST_CASE("Two-input controller: bounded commands under hostile readings", "[controller]") {
  const auto p = params_for<MultiShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, 8u);
  const Bytes b = blob_of(p);
  Backend<MultiShape> hal;
  Controller<MultiShape, Backend<MultiShape>> c(hal);
  REQUIRE(c.init(b.data(), b.size()) == Status::Ok);
  std::mt19937 rng(77u);
  std::uint64_t bad = 0;
  for (int k = 0; k < 20000; ++k) {
    const bool clean = (k / 5) % 2 == 0;
    for (float& x : hal.state) x = clean ? std::uniform_real_distribution<float>(-4.0f, 4.0f)(rng) : hostile(rng);
    const std::uint64_t w0 = hal.writes;
    c.tick();
    bad += hal.writes == w0 + 1 ? 0u : 1u;
    for (int j = 0; j < MultiShape::m; ++j) {
      const float v = hal.command[j];
      bad += (std::isfinite(v) && v >= p.command_min[j] && v <= p.command_max[j]) ? 0u : 1u;
    }
  }
  CHECK(bad == 0);
}

TEST_CASE("A refused blob leaves the controller disarmed with command 0", "[controller]") {
  const auto p = params_for<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1);
  const Bytes good = blob_of(p);
  Bytes bad = good;
  bad[100] ^= 0x10u;  // payload bit: CRC mismatch
  Backend<PaperShape> hal;
  Controller<PaperShape, Backend<PaperShape>> c(hal);

  SECTION("refused at boot") { CHECK(c.init(bad.data(), bad.size()) == Status::BadCrc); }
  SECTION("refused after a good one: the new blob disarms") {
    REQUIRE(c.init(good.data(), good.size()) == Status::Ok);
    hal.state[0] = 1.0f;
    c.tick();
    REQUIRE(hal.command[0] != 0.0f);
    CHECK(c.init(bad.data(), bad.size()) == Status::BadCrc);
  }
  SECTION("a blob for another shape") {
    const Bytes other = blob_of(params_for<MultiShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1));
    CHECK(c.init(other.data(), other.size()) == Status::ShapeMismatch);
  }
  SECTION("no blob at all") { CHECK(c.init(nullptr, 0) == Status::TooShort); }
  CHECK_FALSE(c.armed());
  CHECK(c.fault() == FaultCode::BadParams);
  std::mt19937 rng(3u);
  std::uint64_t nonzero = 0, bad_telemetry = 0;
  for (int k = 0; k < 5000; ++k) {
    // Nominal states included: nothing may bring the command back.
    for (float& x : hal.state) x = k % 2 ? std::uniform_real_distribution<float>(-1.0f, 1.0f)(rng) : hostile(rng);
    c.tick();
    nonzero += hal.command[0] == 0.0f ? 0u : 1u;
    bad_telemetry += (hal.last.armed == 0u && hal.last.fault == static_cast<std::uint32_t>(FaultCode::BadParams) &&
                      hal.last.u_pred[0] == 0.0f)
                         ? 0u
                         : 1u;
  }
  CHECK(nonzero == 0);
  CHECK(bad_telemetry == 0);
  CHECK(c.fault() == FaultCode::BadParams);  // fatal: never clears
  // Only a good blob re-arms.
  REQUIRE(c.init(good.data(), good.size()) == Status::Ok);
  CHECK(c.armed());
  CHECK(c.fault() == FaultCode::None);
}

TEST_CASE("Non-finite and out-of-envelope states fault to the neutral command", "[controller]") {
  auto p = params_for<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1);
  p.command_neutral[0] = 0.05f;  // inside the band, but not 0: a neutral command is recognisable
  const Bytes b = blob_of(p);
  Backend<PaperShape> hal;
  Controller<PaperShape, Backend<PaperShape>> c(hal);
  REQUIRE(c.init(b.data(), b.size()) == Status::Ok);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();

  struct Case {
    float x0, x1;
    FaultCode want;
  };
  const Case cases[] = {
      {nan, 0.5f, FaultCode::NonFiniteState}, {0.5f, -nan, FaultCode::NonFiniteState},
      {inf, 0.0f, FaultCode::NonFiniteState}, {0.0f, -inf, FaultCode::NonFiniteState},
      {5.5f, 0.0f, FaultCode::OutOfEnvelope}, {0.0f, -1e30f, FaultCode::OutOfEnvelope},
      {nan, 7.0f, FaultCode::NonFiniteState},  // both raised: the higher priority wins
  };
  std::uint32_t k = 0;
  for (const auto& cs : cases) {
    INFO("state " << cs.x0 << ", " << cs.x1);
    REQUIRE(c.init(b.data(), b.size()) == Status::Ok);
    k = 0;
    hal.state[0] = 1.0f;
    hal.state[1] = 1.0f;
    c.tick();
    ++k;
    REQUIRE(c.fault() == FaultCode::None);
    hal.state[0] = cs.x0;
    hal.state[1] = cs.x1;
    c.tick();
    CHECK(c.fault() == cs.want);
    CHECK(hal.command[0] == 0.05f);
    CHECK(hal.last.fault == static_cast<std::uint32_t>(cs.want));
    CHECK(hal.last.fault_since == k);
    CHECK(hal.last.u_pred[0] == 0.0f);
    CHECK(std::isfinite(hal.last.utility));
    CHECK(std::isfinite(hal.last.running_cost));
  }
  // A lower-priority fault does not replace a latched higher one.
  REQUIRE(c.init(b.data(), b.size()) == Status::Ok);
  hal.state[0] = nan;
  c.tick();
  hal.state[0] = 9.0f;
  c.tick();
  CHECK(c.fault() == FaultCode::NonFiniteState);
  CHECK(hal.last.fault_since == 0u);
}

TEST_CASE("A fault clears after exactly the configured clean ticks", "[controller]") {
  for (float clear : {1.0f, 2.0f, 5.0f, 17.0f}) {
    INFO("clear ticks " << clear);
    auto p = params_for<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1);
    p.monitor_ticks[adp::kFaultClear] = clear;
    const Bytes b = blob_of(p);
    Backend<PaperShape> hal;
    Controller<PaperShape, Backend<PaperShape>> c(hal);
    REQUIRE(c.init(b.data(), b.size()) == Status::Ok);
    const int clear_ticks = static_cast<int>(clear);
    // Nominal command for the clean state, for comparison.
    hal.state[0] = 0.7f;
    hal.state[1] = -0.4f;
    c.tick();
    const float nominal = hal.command[0];
    REQUIRE(nominal != 0.0f);

    for (int round = 0; round < 3; ++round) {
      hal.state[0] = std::numeric_limits<float>::quiet_NaN();
      c.tick();
      REQUIRE(c.fault() == FaultCode::NonFiniteState);
      hal.state[0] = 0.7f;
      // Round 1: a second fault half-way through restarts the count.
      if (round == 1 && clear_ticks > 1) {
        for (int q = 0; q < clear_ticks - 1; ++q) c.tick();
        hal.state[0] = 6.0f;  // out of envelope: lower priority, still restarts the quiet count
        c.tick();
        CHECK(c.fault() == FaultCode::NonFiniteState);
        hal.state[0] = 0.7f;
      }
      for (int q = 1; q < clear_ticks; ++q) {
        c.tick();
        CHECK(c.fault() == FaultCode::NonFiniteState);
        CHECK(hal.command[0] == 0.0f);
      }
      c.tick();  // the clear_ticks-th clean tick
      CHECK(c.fault() == FaultCode::None);
      CHECK(hal.command[0] == nominal);
      CHECK(hal.last.fault == 0u);
    }
  }
}

TEST_CASE("A slow tick raises DeadlineMiss on the next one", "[controller]") {
  auto p = params_for<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1);
  const Bytes b = blob_of(p);
  Backend<PaperShape> hal;
  Controller<PaperShape, Backend<PaperShape>> c(hal);
  REQUIRE(c.init(b.data(), b.size()) == Status::Ok);
  const auto budget = static_cast<std::uint32_t>(p.monitor_ticks[adp::kTickBudget]);
  hal.clock_step = budget;  // a tick spans two now() calls: exactly the budget
  c.tick();
  c.tick();
  CHECK(hal.last.tick_duration == budget);
  CHECK(c.fault() == FaultCode::None);
  hal.clock_step = budget + 1;
  c.tick();  // takes budget + 1 counts
  CHECK(c.fault() == FaultCode::None);
  c.tick();
  CHECK(hal.last.tick_duration == budget + 1);
  CHECK(c.fault() == FaultCode::DeadlineMiss);
  CHECK(hal.command[0] == 0.0f);
  // Durations are differences of a wrapping clock.
  hal.clock_step = 3;
  hal.clock = 0xFFFFFFFEu;
  c.tick();
  c.tick();
  CHECK(hal.last.tick_duration == 3u);
}

TEST_CASE("Telemetry: utility, discounted running cost, u_pred", "[controller]") {
  const auto p = params_for<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, 11u);
  const Bytes b = blob_of(p);
  Backend<PaperShape> hal;
  Controller<PaperShape, Backend<PaperShape>> c(hal);
  REQUIRE(c.init(b.data(), b.size()) == Status::Ok);
  std::mt19937 rng(5u);
  std::uniform_real_distribution<float> in(-3.0f, 3.0f);
  double sum = 0.0, discount = 1.0, worst_util = 0.0, worst_cost = 0.0;
  int faulted = 0;
  for (int k = 0; k < 60; ++k) {
    for (float& x : hal.state) x = in(rng);
    if (k % 9 == 4) hal.state[1] = std::numeric_limits<float>::quiet_NaN();
    if (k % 13 == 6) hal.state[0] = -1e30f;
    c.tick();
    const auto& t = hal.last;
    REQUIRE(t.tick == static_cast<std::uint32_t>(k));
    if (t.fault != 0u) {
      ++faulted;
      CHECK(t.u_pred[0] == 0.0f);
    } else {
      // u_pred is the desired output the command aims for: Phi(v) = u_pred
      // for the linear dead-zone (when the command is not clamped).
      CHECK(std::abs(adp::sim::DeadZone::paper_linear().output(t.v[0]) - t.u_pred[0]) <= 1e-6);
    }
    const double u = utility_linear(p, t);
    worst_util = std::max(worst_util, std::abs(u - t.utility) / std::max(1.0, u));
    sum += discount * u;
    discount *= static_cast<double>(p.gamma);
    worst_cost = std::max(worst_cost, std::abs(sum - t.running_cost) / std::max(1.0, sum));
  }
  INFO("max rel utility error " << worst_util << ", running cost error " << worst_cost);
  CHECK(faulted > 0);
  CHECK(worst_util <= 1e-6);
  CHECK(worst_cost <= 1e-6);
}

TEST_CASE("Telemetry stays finite after absurd readings", "[controller]") {
  const auto p = params_for<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1);
  const Bytes b = blob_of(p);
  Backend<PaperShape> hal;
  Controller<PaperShape, Backend<PaperShape>> c(hal);
  REQUIRE(c.init(b.data(), b.size()) == Status::Ok);
  std::mt19937 rng(99u);
  std::uint64_t nonfinite = 0;
  for (int k = 0; k < 2000; ++k) {
    for (float& x : hal.state) x = hostile(rng);
    c.tick();
    nonfinite += (std::isfinite(hal.last.utility) && std::isfinite(hal.last.running_cost)) ? 0u : 1u;
  }
  CHECK(nonfinite == 0);
}

TEST_CASE("The nominal command is the table's inverse of the action output, clamped", "[controller]") {
  // Tolerance on |v - v_ref|: fast_tanh's error through the output scale
  // (<= 1.6) and the inverse's slope (<= 1.7) stays below 1e-5 for these
  // small weights; the nonlinear zone adds the table's own interpolation
  // error, up to 1.1e-4 in u, i.e. 1.7e-4 in v (see test_inverse_table).
  const struct {
    const char* name;
    adp::sim::DeadZone dz;
    double v_min, v_max, tol;
  } zones[] = {{"linear", adp::sim::DeadZone::paper_linear(), -2.1, 2.1, 1e-5},
               {"nonlinear", adp::sim::DeadZone::paper_nonlinear(), -2.33, 2.58, 1e-5 + 1.7e-4}};
  for (const auto& z : zones) {
    INFO(z.name);
    auto p = params_for<PaperShape>(z.dz, z.v_min, z.v_max, 13u);
    // Tighter command limits than the table covers, so clamping happens.
    p.command_min[0] = -1.5f;
    p.command_max[0] = 1.2f;
    const Bytes b = blob_of(p);
    Backend<PaperShape> hal;
    Controller<PaperShape, Backend<PaperShape>> c(hal);
    REQUIRE(c.init(b.data(), b.size()) == Status::Ok);
    std::mt19937 rng(17u);
    std::uniform_real_distribution<float> in(-4.9f, 4.9f);
    double worst_ref = 0.0;
    std::uint64_t mismatch = 0;
    int clamped_hi = 0, clamped_lo = 0;
    for (int k = 0; k < 5000; ++k) {
      for (float& x : hal.state) x = in(rng);
      c.tick();
      REQUIRE(c.fault() == FaultCode::None);
      // (1) The same float building blocks, composed here: bit-exact.
      float xn[2], y[1];
      for (int i = 0; i < 2; ++i) xn[i] = (hal.state[i] - p.state_offset[i]) * p.state_scale[i];
      c.params().action.forward(xn, y);
      const float uf = p.action_out_offset[0] + p.action_out_scale[0] * y[0];
      const float vf = std::min(std::max(c.params().table[0].lookup(uf).v, p.command_min[0]), p.command_max[0]);
      mismatch += vf == hal.command[0] ? 0u : 1u;
      // (2) Independently in double: std::tanh network, the true inverse.
      const Eigen::VectorXd ya = action_reference(p, hal.state);
      const double u = static_cast<double>(p.action_out_offset[0]) + static_cast<double>(p.action_out_scale[0]) * ya(0);
      const double v = std::min(std::max(z.dz.inverse(u, z.v_min, z.v_max), -1.5), 1.2);
      worst_ref = std::max(worst_ref, std::abs(v - static_cast<double>(hal.command[0])));
      clamped_hi += v == 1.2 ? 1 : 0;
      clamped_lo += v == -1.5 ? 1 : 0;
    }
    INFO("max |v - v_ref| = " << worst_ref);
    CHECK(mismatch == 0);
    CHECK(worst_ref <= z.tol);
    CHECK(clamped_hi > 0);
    CHECK(clamped_lo > 0);
  }
}
