// labels: sil slow
// The online dead-zone estimator (firmware adaptation.hpp) in closed loop on
// the paper's Example 1 (configs/example1.toml with [adapt] enabled): the
// blob trained here (collect, identify, train, export, as `adp run` does)
// drives the true plant through an actuator whose dead-zone differs from
// the one it was trained on, after a warm-up as `adp sil --warmup` runs it.
// Each case prints the estimates it ends with against the drifted
// dead-zone's own and checks them; the estimator learns from the model
// residual (no output sensor) and from a measured output.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "adp/adaptation.hpp"
#include "adp/blob_reader.hpp"
#include "adp/fault.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "adp/sim/sil.hpp"
#include "collect.hpp"
#include "config.hpp"
#include "pipeline.hpp"
#include "robustness.hpp"
#include "support/trained_blob.hpp"

namespace {

using S = adp::PaperShape;
constexpr std::uint32_t kModelFaults =
    adp::fault_bit(adp::FaultCode::ModelResidual) | adp::fault_bit(adp::FaultCode::AdaptationLimit);

// A shipped config (configs/<name>.toml) with [adapt] enabled.
adp::cli::Config adaptive_config(const char* name) {
  const char* d = std::getenv("ADP_SOURCE_DIR");
  REQUIRE(d != nullptr);
  adp::cli::Config k = adp::cli::load_config(std::string(d) + "/configs/" + name + ".toml");
  k.adapt = true;
  return k;
}

const adp::cli::Config& example1() {
  static const adp::cli::Config c = adaptive_config("example1");
  return c;
}

const std::vector<std::uint8_t>& trained_blob() {
  static const std::vector<std::uint8_t> blob = adp::test::trained_blob(example1());
  return blob;
}

// The pendulum with [adapt] enabled, and its blob.
const adp::cli::Config& pendulum() {
  static const adp::cli::Config c = adaptive_config("pendulum");
  return c;
}

const std::vector<std::uint8_t>& pendulum_blob() {
  static const std::vector<std::uint8_t> blob = adp::test::trained_blob(pendulum());
  return blob;
}

// A blob's breakpoints (b_l, b_r) of input 0 (Example 1's by default).
std::pair<double, double> blob_breakpoints(const std::vector<std::uint8_t>& b = trained_blob()) {
  auto p = std::make_unique<adp::Params<S>>();
  REQUIRE(adp::blob::load(b.data(), b.size(), *p) == adp::blob::Status::Ok);
  return {p->table[0].v_neg[0], p->table[0].v_pos[0]};
}

struct Outcome {
  adp::sim::SilResult<S::n, S::m> res;
  int model_fault_ticks = 0;  // recorded ticks raising the model residual or the range's edge
  int limit_ticks = 0;        // warm-up and recorded ticks raising AdaptationLimit
  int residual_ticks = 0;     // recorded ticks raising the model residual
  bool estimates_in_range = true;
  bool commands_ok = true;  // finite and inside the command limits, every tick
};

// Warm-up of `warmup` ticks on the actuator `zone`, then the recorded run
// from the config's x0 (Example 1 and its blob unless given).
Outcome run(const adp::sim::DeadZone& zone, int warmup, bool output_sensor, const adp::cli::Config& cfg = example1(),
            const std::vector<std::uint8_t>& blob = trained_blob()) {
  adp::cli::Config c = cfg;
  c.dead_zone = {zone};
  c.adapt_output_sensor = output_sensor;
  auto plant = adp::sim::make_plant(c.plant);
  adp::cli::WarmUp w;
  w.ticks = warmup;
  w.keep = true;
  adp::sim::SilSetup setup = adp::cli::sil_setup(c, *plant, blob, c.x0, c.steps, w);
  setup.keep_warmup_telemetry = true;
  Outcome o{adp::sim::run_sil<S, adp::FloatNetworks, adp::DeadZoneAdaptation>(setup)};
  const double shift_l = cfg.adapt_breakpoint_range * -blob_breakpoints(blob).first;
  const double shift_r = cfg.adapt_breakpoint_range * blob_breakpoints(blob).second;
  auto check = [&](const adp::AdaptationRecord<S::m>& a) {
    for (int s = 0; s < 2; ++s) {
      const double lim = s == 0 ? shift_l : shift_r;
      o.estimates_in_range = o.estimates_in_range && a.gain[0][s] >= cfg.adapt_gain_min - 1e-6 &&
                             a.gain[0][s] <= cfg.adapt_gain_max + 1e-6 && std::fabs(a.shift[0][s]) <= lim + 1e-6;
    }
  };
  for (const auto& a : o.res.warmup_adaptation) check(a);
  for (const auto& a : o.res.adaptation) check(a);
  for (const auto& t : o.res.warmup_telemetry)
    o.limit_ticks += (t.raised & adp::fault_bit(adp::FaultCode::AdaptationLimit)) != 0;
  for (const auto& t : o.res.telemetry) {
    o.model_fault_ticks += (t.raised & kModelFaults) != 0;
    o.residual_ticks += (t.raised & adp::fault_bit(adp::FaultCode::ModelResidual)) != 0;
    o.limit_ticks += (t.raised & adp::fault_bit(adp::FaultCode::AdaptationLimit)) != 0;
  }
  for (const auto& row : o.res.trajectory.rows)
    o.commands_ok =
        o.commands_ok && std::isfinite(row.v(0)) && row.v(0) >= c.command_min(0) && row.v(0) <= c.command_max(0);
  return o;
}

void print(const char* what, const Outcome& o) {
  const auto& a = o.res.adaptation.back();
  std::printf(
      "adaptation, %s: gains %.4f / %.4f, shifts %.5f / %.5f (left / right), model-fault ticks %d, "
      "adaptation-limit ticks %d, warm-up held %lld\n",
      what, a.gain[0][0], a.gain[0][1], a.shift[0][0], a.shift[0][1], o.model_fault_ticks, o.limit_ticks,
      o.res.warmup_held_ticks);
}

}  // namespace

TEST_CASE("Adaptation: no drift keeps the estimates near the blob's dead-zone", "[adapt][sil]") {
  for (bool sensor : {false, true}) {
    const Outcome o = run(example1().dead_zone[0], 2000, sensor);
    print(sensor ? "no drift, measured output" : "no drift, inferred output", o);
    const auto& a = o.res.adaptation.back();
    for (int s = 0; s < 2; ++s) {
      CHECK(std::fabs(a.gain[0][s] - 1.0f) <= 0.02);
      CHECK(std::fabs(a.shift[0][s]) <= 0.004);
    }
    CHECK(o.model_fault_ticks == 0);
    CHECK(o.limit_ticks == 0);
    CHECK(o.estimates_in_range);
    CHECK(o.commands_ok);
  }
}

TEST_CASE("Adaptation: both breakpoints 30% wider, learnt as shifts", "[adapt][sil]") {
  adp::sim::DeadZone z = example1().dead_zone[0];
  const double dl = 0.3 * z.b_l, dr = 0.3 * z.b_r;  // -0.03, +0.03
  z.b_l += dl;
  z.b_r += dr;
  for (bool sensor : {false, true}) {
    const Outcome o = run(z, 2000, sensor);
    print(sensor ? "breakpoints +30%, measured output" : "breakpoints +30%, inferred output", o);
    const auto& a = o.res.adaptation.back();
    // Near the band a wider band and a weaker gain look alike, and the loop
    // excites little else: measured, the shifts reach 85-90% of the drift
    // (-0.0264 / 0.0254 inferred, -0.0270 / 0.0255 measured) with the gains
    // at 0.980-0.986, so the adapted output at |v| = 0.5 is within 1.1% of
    // the true one. Held to 20% of the drift and 2%.
    CHECK(std::fabs(a.shift[0][0] - dl) <= 0.2 * std::fabs(dl));
    CHECK(std::fabs(a.shift[0][1] - dr) <= 0.2 * std::fabs(dr));
    for (int s = 0; s < 2; ++s) CHECK(std::fabs(a.gain[0][s] - 1.0f) <= 0.03);
    // Phi0 as the linear dead-zone trained on (slope s), with the blob's breakpoints.
    const auto [b_l, b_r] = blob_breakpoints();
    const auto& z0 = example1().dead_zone[0];
    const double out_r = a.gain[0][1] * z0.s_r * (0.5 - b_r - a.shift[0][1]), true_r = z.s_r * (0.5 - z.b_r);
    const double out_l = a.gain[0][0] * z0.s_l * (-0.5 - b_l - a.shift[0][0]), true_l = z.s_l * (-0.5 - z.b_l);
    std::printf("  adapted output at v = 0.5: %.5f (true %.5f), at v = -0.5: %.5f (true %.5f)\n", out_r, true_r, out_l,
                true_l);
    CHECK(std::fabs(out_r / true_r - 1.0) <= 0.02);
    CHECK(std::fabs(out_l / true_l - 1.0) <= 0.02);
    CHECK(o.model_fault_ticks == 0);
    CHECK(o.limit_ticks == 0);
    CHECK(o.estimates_in_range);
    CHECK(o.commands_ok);
  }
}

TEST_CASE("Adaptation: both side gains 20% lower, learnt as gains", "[adapt][sil]") {
  adp::sim::DeadZone z = example1().dead_zone[0];
  z.s_l *= 0.8;
  z.s_r *= 0.8;
  for (bool sensor : {false, true}) {
    const Outcome o = run(z, 2000, sensor);
    print(sensor ? "gains -20%, measured output" : "gains -20%, inferred output", o);
    const auto& a = o.res.adaptation.back();
    for (int s = 0; s < 2; ++s) {
      CHECK(std::fabs(a.gain[0][s] - 0.8f) <= 0.03);
      CHECK(std::fabs(a.shift[0][s]) <= 0.01);
    }
    CHECK(o.model_fault_ticks == 0);
    CHECK(o.estimates_in_range);
    CHECK(o.commands_ok);
  }
}

TEST_CASE("Adaptation: a breakpoint pushed past its range stays in it and is a fault", "[adapt][sil]") {
  adp::sim::DeadZone z = example1().dead_zone[0];
  // +80%, the range allows 50%. The errors of the commands that cross the
  // band's right edge lie beyond what the range explains, so they are
  // neither explained nor learnt from: the right shift ends 93-96% of the
  // way to its edge, and the recorded run raises a model fault on 11-13
  // ticks (6 when the part inside the range was explained and learnt, and
  // AdaptationLimit raised on 18 ticks with the shift at its edge).
  z.b_r *= 1.8;
  for (bool sensor : {false, true}) {
    const Outcome o = run(z, 2000, sensor);
    print(sensor ? "right breakpoint +80%, measured output" : "right breakpoint +80%, inferred output", o);
    const double edge = example1().adapt_breakpoint_range * blob_breakpoints().second;
    const double shift = o.res.adaptation.back().shift[0][1];
    CHECK(shift > 0.9 * edge);
    CHECK(shift < 0.99 * edge);
    CHECK(o.residual_ticks > 0);
    CHECK(o.estimates_in_range);
    CHECK(o.commands_ok);
  }
}

TEST_CASE("Adaptation: adp robustness's adaptive column over the +-30% drift cases", "[adapt][sil]") {
  adp::cli::DriftOptions o;
  o.long_steps = 300;
  o.settle = 600;
  o.ramp = 600;
  const nlohmann::json j = adp::cli::drift_study(example1(), trained_blob(), o);
  REQUIRE(j.at("adaptive").get<bool>());
  const auto [b_l, b_r] = blob_breakpoints();
  const nlohmann::json& cases = j.at("cases");
  REQUIRE(cases.size() == 15);
  for (const nlohmann::json& k : cases) {
    INFO(k.at("case").get<std::string>());
    const nlohmann::json& f = k.at("factors");
    const double truth[2] = {b_l * f.at("b_l").get<double>(), b_r * f.at("b_r").get<double>()};
    const double blob_b[2] = {b_l, b_r};
    const double gain_factor[2] = {f.at("slope_l").get<double>(), f.at("slope_r").get<double>()};
    for (const char* kind : {"step", "ramp"}) {
      INFO(kind);
      const nlohmann::json& a = k.at("adaptive").at(kind);
      CHECK(a.at("gap").get<double>() >= -1e-9);        // the drifted plant's optimum: nothing beats it
      CHECK(a.at("held_ticks").get<long long>() == 0);  // +-30% lies inside the ranges (50%, gain 0.5-1.5)
      CHECK(a.at("settle_ticks").get<long long>() >= 0);
      CHECK(a.at("settle_ticks").get<long long>() <= o.settle);
      CHECK(a.at("bounded").get<bool>());
      for (int s = 0; s < 2; ++s) {
        const double b = a.at("breakpoints")[static_cast<std::size_t>(s)].get<double>();
        const double g = a.at("gains")[static_cast<std::size_t>(s)].get<double>();
        // A moved breakpoint of an unchanged side: the estimate went toward it.
        if (truth[s] != blob_b[s] && gain_factor[s] == 1.0)
          CHECK(std::fabs(b - truth[s]) < std::fabs(blob_b[s] - truth[s]));
        // A side's gain moved alone: the gain estimate followed it.
        if (gain_factor[s] != 1.0 && truth[s] == blob_b[s]) CHECK((g - 1.0) * (gain_factor[s] - 1.0) > 0.0);
      }
    }
  }
  // Measured: 0.084% at worst against the target of 0.5% (issue 13).
  CHECK(j.at("adaptive_summary").at("all_meet_cost_target").get<bool>());
  CHECK(cases[0].at("shipped").at("cost_rise").get<double>() == 0.0);
}

TEST_CASE("Adaptation: a step of both side gains is learnt, not held as a model fault", "[adapt][sil]") {
  // The pendulum (its model residual holds the safe state) with both side
  // gains 30% off from the warm-up's first tick. Each command's output error
  // scales with the output asked for, so the next, smaller command's error
  // confirms the pending one once scaled to it, and the part the estimator's
  // step explains is no longer pending: the residual the monitor tests stays
  // under its limit. Before both, the residual monitor held the safe state
  // on 72 (gains -30%) and 49 (+30%) of these warm-up ticks, and the frozen
  // estimates ended short of the truth.
  for (double k : {0.7, 1.3}) {
    const adp::sim::DeadZone z = adp::cli::with_dead_zone_scaled(pendulum(), 1.0, 1.0, k, k).dead_zone[0];
    const Outcome o = run(z, 1000, false, pendulum(), pendulum_blob());
    print(k < 1.0 ? "pendulum, gains -30%, inferred output" : "pendulum, gains +30%, inferred output", o);
    CHECK(o.res.warmup_held_ticks == 0);
    CHECK(o.model_fault_ticks == 0);
    CHECK(o.estimates_in_range);
    CHECK(o.commands_ok);
    const auto& a = o.res.warmup_adaptation.back();
    // Each gain a third of the way or more to the truth (measured: the right
    // side within 0.015, the left, less excited from these starts, 0.16-0.18
    // off).
    for (int s = 0; s < 2; ++s) CHECK(std::fabs(a.gain[0][s] - k) < 0.2);
  }
}
