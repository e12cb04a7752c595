// labels: sil
// Software in the loop: the firmware controller against the host backend
// with the true plant and true dead-zone, booted from a reference blob.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "adp/controller.hpp"
#include "adp/fault.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "adp/sim/sil.hpp"
#include "support/reference_params.hpp"

using adp::sim::DeadZone;
using adp::sim::Mat;
using adp::sim::SilSetup;
using adp::sim::Vec;

namespace {

struct World {
  std::unique_ptr<adp::sim::Plant> plant;
  std::vector<std::uint8_t> blob;
  SilSetup setup;
};

template <class S>
World make_world(const std::string& plant, const DeadZone& dz, double v_min, double v_max, Vec x0, int steps,
                 std::uint32_t seed = 7) {
  World w;
  w.plant = adp::sim::make_plant(plant);
  w.blob = adp::test::reference_blob(adp::test::reference_params<S>(dz, v_min, v_max, seed));
  w.setup.plant = w.plant.get();
  w.setup.dead_zones.assign(S::m, dz);
  w.setup.v_min.assign(S::m, v_min);
  w.setup.v_max.assign(S::m, v_max);
  w.setup.blob = w.blob.data();
  w.setup.blob_size = w.blob.size();
  w.setup.x0 = std::move(x0);
  w.setup.steps = steps;
  w.setup.gamma = 0.35;
  w.setup.Q = Mat::Identity(S::n, S::n);
  w.setup.R = 0.05 * Mat::Identity(S::m, S::m);
  return w;
}

Vec vec(std::initializer_list<double> v) {
  Vec out(static_cast<int>(v.size()));
  int i = 0;
  for (double x : v) out(i++) = x;
  return out;
}

template <int N, int M>
void require_identical(const adp::sim::SilResult<N, M>& a, const adp::sim::SilResult<N, M>& b) {
  REQUIRE(a.trajectory.rows.size() == b.trajectory.rows.size());
  REQUIRE(a.telemetry.size() == b.telemetry.size());
  CHECK(a.discounted_cost == b.discounted_cost);
  CHECK((a.final_state.array() == b.final_state.array()).all());
  bool same = true;
  for (std::size_t k = 0; k < a.trajectory.rows.size(); ++k) {
    const auto &ra = a.trajectory.rows[k], &rb = b.trajectory.rows[k];
    same = same && ra.k == rb.k && (ra.x.array() == rb.x.array()).all() && (ra.v.array() == rb.v.array()).all() &&
           (ra.u.array() == rb.u.array()).all();
    const auto &ta = a.telemetry[k], &tb = b.telemetry[k];
    same = same && ta.tick == tb.tick && ta.utility == tb.utility && ta.running_cost == tb.running_cost &&
           ta.fault == tb.fault && ta.tick_duration == tb.tick_duration;
    for (int i = 0; i < N; ++i) same = same && ta.x[i] == tb.x[i];
    for (int j = 0; j < M; ++j) same = same && ta.v[j] == tb.v[j] && ta.u_pred[j] == tb.u_pred[j];
  }
  CHECK(same);
}

}  // namespace

TEST_CASE("SIL on example1 from [1, -1]: finite, within limits, true dead-zone applied") {
  const DeadZone dz = DeadZone::paper_linear();
  World w = make_world<adp::PaperShape>("example1", dz, -2.0, 2.0, vec({1.0, -1.0}), 200);
  const auto params = adp::test::reference_params<adp::PaperShape>(dz, -2.0, 2.0, 7);
  const auto r = adp::sim::run_sil<adp::PaperShape>(w.setup);

  REQUIRE(r.trajectory.rows.size() == 200);
  REQUIRE(r.telemetry.size() == 200);
  CHECK(std::isfinite(r.discounted_cost));
  CHECK(r.discounted_cost > 0.0);
  CHECK(r.final_state.allFinite());
  CHECK(r.trajectory.rows[0].x(0) == 1.0);
  CHECK(r.trajectory.rows[0].x(1) == -1.0);

  const float v_lo = params.command_min[0], v_hi = params.command_max[0];
  CHECK(v_lo >= -2.0f);
  CHECK(v_hi <= 2.0f);
  double cost = 0.0, discount = 1.0;
  int moving = 0;
  for (std::size_t k = 0; k < r.trajectory.rows.size(); ++k) {
    const auto& row = r.trajectory.rows[k];
    const auto& t = r.telemetry[k];
    INFO("tick " << k);
    REQUIRE(row.k == k);
    REQUIRE(t.tick == k);
    REQUIRE(row.x.allFinite());
    REQUIRE(t.armed == 1);
    CHECK(t.fault == 0u);
    // Commands within limits; the plant received the true dead-zone's output.
    CHECK(row.v(0) >= v_lo);
    CHECK(row.v(0) <= v_hi);
    CHECK(row.v(0) == static_cast<double>(t.v[0]));
    CHECK(row.u(0) == dz.output(row.v(0)));
    // The sensor handed over the true state, cast to float.
    CHECK(t.x[0] == static_cast<float>(row.x(0)));
    CHECK(t.x[1] == static_cast<float>(row.x(1)));
    // Lockstep: the next row is one plant step from this one.
    const Vec next = w.plant->step(row.x, row.u);
    const Vec& want = k + 1 < r.trajectory.rows.size() ? r.trajectory.rows[k + 1].x : r.final_state;
    CHECK((next.array() == want.array()).all());
    // Cost with the linear dead-zone's closed-form W(u) = R (u^2 + 0.2 |u|).
    const double u = row.u(0);
    cost += discount * (row.x.squaredNorm() + 0.05 * (u * u + 0.2 * std::fabs(u)));
    discount *= 0.35;
    moving += u != 0.0 ? 1 : 0;
  }
  CHECK(r.discounted_cost == Approx(cost).epsilon(1e-12));
  CHECK(moving > 100);  // the controller commands outside the dead band most of the time
}

TEST_CASE("SIL is bit-identical on rerun, CSV included") {
  const DeadZone dz = DeadZone::paper_linear();
  World w = make_world<adp::PaperShape>("example1", dz, -2.0, 2.0, vec({1.0, -1.0}), 200);
  const auto a = adp::sim::run_sil<adp::PaperShape>(w.setup);
  const auto b = adp::sim::run_sil<adp::PaperShape>(w.setup);
  require_identical(a, b);
  const std::string ca = adp::sim::trajectory_csv(a.trajectory);
  CHECK(!ca.empty());
  CHECK(ca == adp::sim::trajectory_csv(b.trajectory));
}

TEST_CASE("trajectory CSV: header, one line per tick, full precision") {
  const DeadZone dz = DeadZone::paper_linear();
  World w = make_world<adp::PaperShape>("example1", dz, -2.0, 2.0, vec({1.0, -1.0}), 200);
  const auto r = adp::sim::run_sil<adp::PaperShape>(w.setup);
  std::istringstream in(adp::sim::trajectory_csv(r.trajectory));
  std::string line;
  REQUIRE(std::getline(in, line));
  CHECK(line == "k,x1,x2,v,u");
  std::size_t rows = 0;
  bool exact = true;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> vals;
    while (std::getline(ss, cell, ',')) vals.push_back(std::strtod(cell.c_str(), nullptr));
    REQUIRE(vals.size() == 5);
    const auto& row = r.trajectory.rows[rows];
    exact = exact && vals[0] == row.k && vals[1] == row.x(0) && vals[2] == row.x(1) && vals[3] == row.v(0) &&
            vals[4] == row.u(0);
    ++rows;
  }
  CHECK(rows == 200);
  CHECK(exact);  // %.17g round-trips every double

  CHECK(adp::sim::trajectory_csv_header(3, 1) == "k,x1,x2,x3,v,u");
  CHECK(adp::sim::trajectory_csv_header(2, 2) == "k,x1,x2,v1,v2,u1,u2");
  adp::sim::Trajectory bad = r.trajectory;
  bad.rows[3].x.resize(3);
  CHECK_THROWS_AS(adp::sim::trajectory_csv(bad), std::invalid_argument);
  CHECK(adp::sim::trajectory_csv_header(2, 1, {"utility", "critic_value"}) == "k,x1,x2,v,u,utility,critic_value");

  // Extra columns follow the contract's, one value per row, at full precision.
  adp::sim::Trajectory t = r.trajectory;
  t.extra_names = {"twice_x1"};
  t.extra.emplace_back();
  for (const auto& row : t.rows) t.extra[0].push_back(2.0 * row.x(0) + 1e-17);
  {
    std::istringstream extra(adp::sim::trajectory_csv(t));
    REQUIRE(std::getline(extra, line));
    CHECK(line == "k,x1,x2,v,u,twice_x1");
    REQUIRE(std::getline(extra, line));
    CHECK(std::strtod(line.substr(line.rfind(',') + 1).c_str(), nullptr) == t.extra[0][0]);
  }
  t.extra[0].pop_back();  // one value short
  CHECK_THROWS_AS(adp::sim::trajectory_csv(t), std::invalid_argument);
  t.extra_names.push_back("unnamed");  // a name without a column
  CHECK_THROWS_AS(adp::sim::trajectory_csv(t), std::invalid_argument);
}

TEST_CASE("SIL refuses a bad blob and an inconsistent setup") {
  const DeadZone dz = DeadZone::paper_linear();
  World w = make_world<adp::PaperShape>("example1", dz, -2.0, 2.0, vec({1.0, -1.0}), 10);
  {
    std::vector<std::uint8_t> bad = w.blob;
    bad[40] ^= 0x10u;
    SilSetup s = w.setup;
    s.blob = bad.data();
    try {
      adp::sim::run_sil<adp::PaperShape>(s);
      FAIL("corrupted blob accepted");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find("CRC mismatch") != std::string::npos);
    }
  }
  {
    const auto cubic = adp::sim::make_plant("cubic3");
    SilSetup s = w.setup;
    s.plant = cubic.get();
    CHECK_THROWS_AS(adp::sim::run_sil<adp::PaperShape>(s), std::invalid_argument);
  }
  {
    SilSetup s = w.setup;
    s.R = Mat::Constant(1, 1, 0.05);
    s.x0 = vec({1.0});
    CHECK_THROWS_AS(adp::sim::run_sil<adp::PaperShape>(s), std::invalid_argument);
  }
  {
    // The blob commands up to 2.0 but the true range is declared narrower.
    SilSetup s = w.setup;
    s.v_max.assign(1, 1.5);
    CHECK_THROWS_AS(adp::sim::run_sil<adp::PaperShape>(s), std::invalid_argument);
  }
  {
    // The pendulum's dead-zone is not monotone on [-6, 6]: no true W there.
    SilSetup s = w.setup;
    s.dead_zones.assign(1, DeadZone::paper_nonlinear());
    s.v_min.assign(1, -6.0);
    s.v_max.assign(1, 6.0);
    CHECK_THROWS_AS(adp::sim::run_sil<adp::PaperShape>(s), std::invalid_argument);
  }
}

namespace {

// Corrupts the sensor with NaN on ticks [50, 60), delays the clock on tick
// 100, and sticks the actuator at zero on ticks [150, 160).
struct Faults : adp::sim::NoFaults {
  void sensor(std::uint32_t k, float* x) noexcept {
    if (k >= 50 && k < 60) x[0] = std::nanf("");
  }
  void actuator(std::uint32_t k, const float*, double* u) noexcept {
    if (k >= 150 && k < 160) u[0] = 0.0;
  }
  void clock(std::uint32_t k, std::uint32_t& t) noexcept {
    ++readings;
    if (k == 100 && ++readings_of_100 == 2) t += 1000;  // the tick's closing reading is late
  }
  int readings = 0;
  int readings_of_100 = 0;
};

}  // namespace

TEST_CASE("fault hooks corrupt the sensor, the clock and the actuator per tick") {
  const DeadZone dz = DeadZone::paper_linear();
  World w = make_world<adp::PaperShape>("example1", dz, -2.0, 2.0, vec({1.0, -1.0}), 200);
  Faults f;
  const auto r = adp::sim::run_sil<adp::PaperShape>(w.setup, f);
  REQUIRE(r.telemetry.size() == 200);
  CHECK(f.readings == 400);  // two clock readings per tick
  const auto nonfinite = static_cast<std::uint32_t>(adp::FaultCode::NonFiniteState);
  const auto deadline = static_cast<std::uint32_t>(adp::FaultCode::DeadlineMiss);
  for (int k = 0; k < 50; ++k) CHECK(r.telemetry[k].fault == 0u);
  for (int k = 50; k < 60; ++k) {
    INFO("tick " << k);
    CHECK(std::isnan(r.telemetry[k].x[0]));
    CHECK(r.telemetry[k].fault == nonfinite);
    CHECK(r.trajectory.rows[k].v(0) == 0.0);  // neutral command
    CHECK(r.trajectory.rows[k].u(0) == 0.0);
  }
  // Tick 100 lasted 1001 counts: the next tick flags the deadline miss.
  CHECK(r.telemetry[100].fault == 0u);
  CHECK(r.telemetry[101].tick_duration == 1001u);
  CHECK(r.telemetry[101].fault == deadline);
  // The stuck actuator: the controller still commands, the plant gets 0.
  int commanded = 0;
  for (int k = 150; k < 160; ++k) {
    CHECK(r.trajectory.rows[k].u(0) == 0.0);
    commanded += r.trajectory.rows[k].v(0) != 0.0 ? 1 : 0;
  }
  CHECK(commanded > 0);
  CHECK(r.final_state.allFinite());

  // Without faults the same ticks run normally.
  const auto clean = adp::sim::run_sil<adp::PaperShape>(w.setup);
  for (int k = 50; k < 60; ++k) CHECK(clean.telemetry[k].fault == 0u);
  CHECK(clean.telemetry[101].tick_duration == 1u);
}

namespace {

// Steps the plant with another one from tick 100 on (a drifted plant).
struct PlantSwap : adp::sim::NoFaults {
  const adp::sim::Plant* other = nullptr;
  const adp::sim::Plant& plant(std::uint32_t k, const adp::sim::Plant& true_plant) noexcept {
    return k >= 100 ? *other : true_plant;
  }
};

}  // namespace

TEST_CASE("the plant hook steps the state with the plant it names") {
  const DeadZone dz = DeadZone::paper_linear();
  World w = make_world<adp::PaperShape>("example1", dz, -2.0, 2.0, vec({1.0, -1.0}), 200);
  const auto drifted = adp::sim::make_plant("example1", 0.5);
  PlantSwap swap;
  swap.other = drifted.get();
  const auto r = adp::sim::run_sil<adp::PaperShape>(w.setup, swap);
  const auto clean = adp::sim::run_sil<adp::PaperShape>(w.setup);
  const auto& rows = r.trajectory.rows;
  for (int k = 0; k <= 100; ++k) CHECK((rows[k].x.array() == clean.trajectory.rows[k].x.array()).all());
  // x_101 = the drifted plant's step from x_100; x_100 the true plant's from x_99.
  CHECK((rows[100].x.array() == w.plant->step(rows[99].x, rows[99].u).array()).all());
  CHECK((rows[101].x.array() == drifted->step(rows[100].x, rows[100].u).array()).all());
  CHECK((rows[101].x.array() != clean.trajectory.rows[101].x.array()).any());
}

TEST_CASE("boot_must_succeed off: a refused blob is a result, the disarmed controller runs every tick") {
  const DeadZone dz = DeadZone::paper_linear();
  World w = make_world<adp::PaperShape>("example1", dz, -2.0, 2.0, vec({1.0, -1.0}), 50);
  w.blob[w.blob.size() / 2] ^= 0x5Au;  // the CRC no longer matches
  CHECK_THROWS_WITH(adp::sim::run_sil<adp::PaperShape>(w.setup),
                    Catch::Matchers::Contains("controller refused the parameter blob"));
  w.setup.boot_must_succeed = false;
  w.setup.true_cost = false;
  const auto r = adp::sim::run_sil<adp::PaperShape>(w.setup);
  CHECK(r.status == adp::blob::Status::BadCrc);
  REQUIRE(r.trajectory.rows.size() == 50);
  REQUIRE(r.telemetry.size() == 50);
  for (int k = 0; k < 50; ++k) {
    INFO("tick " << k);
    CHECK(r.trajectory.rows[k].v(0) == 0.0);
    CHECK(r.telemetry[k].fault == static_cast<std::uint32_t>(adp::FaultCode::BadParams));
  }
  CHECK(r.discounted_cost == 0.0);
  // No blob at all is refused the same way.
  w.setup.blob = nullptr;
  w.setup.blob_size = 0;
  CHECK(adp::sim::run_sil<adp::PaperShape>(w.setup).status == adp::blob::Status::TooShort);
}

TEST_CASE("SIL with two inputs and with three states") {
  using TwoInputShape = adp::Shape<2, 2, 8, 8, 12>;
  using Cubic3Shape = adp::Shape<3, 1, 8, 8, 12>;
  const DeadZone dz = DeadZone::paper_nonlinear();
  {
    World w = make_world<TwoInputShape>("twoinput", dz, -4.0, 4.5, vec({1.0, -1.0}), 150, 11);
    const auto r = adp::sim::run_sil<TwoInputShape>(w.setup);
    REQUIRE(r.trajectory.rows.size() == 150);
    CHECK(r.final_state.allFinite());
    CHECK(std::isfinite(r.discounted_cost));
    for (const auto& row : r.trajectory.rows)
      for (int j = 0; j < 2; ++j) CHECK(row.u(j) == dz.output(row.v(j)));
    std::istringstream in(adp::sim::trajectory_csv(r.trajectory));
    std::string header;
    std::getline(in, header);
    CHECK(header == "k,x1,x2,v1,v2,u1,u2");
  }
  {
    World w = make_world<Cubic3Shape>("cubic3", dz, -4.0, 4.5, vec({0.5, -0.5, 0.2}), 150, 13);
    const auto r = adp::sim::run_sil<Cubic3Shape>(w.setup);
    REQUIRE(r.trajectory.rows.size() == 150);
    CHECK(r.final_state.allFinite());
    CHECK(r.trajectory.rows[0].x.size() == 3);
    // Discounted cost is at least the first stage, x0' x0.
    CHECK(r.discounted_cost >= 0.5 * 0.5 + 0.5 * 0.5 + 0.2 * 0.2);
  }
}
