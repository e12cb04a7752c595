// labels: sil
// The fault-injection campaign (tools/cli/faults.cpp) on a small schedule:
// the firmware controller against example 1's true plant under every fault
// type, with realistic sensor noise. The blob's model network is fitted to
// the plant here (fixed hidden layer, least-squares output layer) and its
// monitor limits follow the exporter's rules, so the residual monitor sees
// what it would see with an identified model.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "config.hpp"
#include "fault_scoring.hpp"
#include "faults.hpp"
#include "pipeline.hpp"
#include "support/reference_params.hpp"

namespace {

using adp::PaperShape;
using adp::cli::Campaign;
using adp::cli::Config;
using Catch::Matchers::Contains;
using S = PaperShape;

std::string source_dir() {
  const char* d = std::getenv("ADP_SOURCE_DIR");
  REQUIRE(d != nullptr);
  return d;
}

const Config& example1() {
  static const Config c = adp::cli::load_config(source_dir() + "/configs/example1.toml");
  return c;
}

// Reference parameters whose model network predicts example 1's plant.
std::vector<std::uint8_t> fitted_blob(const Config& c) {
  auto p = adp::test::reference_params<S>(adp::sim::DeadZone::paper_linear(), c.command_min(0), c.command_max(0), 7u);
  constexpr int h = S::model_hidden;
  adp::test::SplitMix64 rng(31);
  for (int i = 0; i < 3; ++i) {
    p.model_in_offset[i] = 0.0f;
    p.model_in_scale[i] = 0.5f;
  }
  static_assert(h == 12, "the hand-made hidden layer below has 12 units");
  // The plant's increment is a sum of odd functions of x1, x2 and u: give
  // each input a few hidden units of different slopes (no bias), so the
  // output layer can combine them into x1, x1^3, x2 and u.
  const struct {
    int input;
    float slope;
  } units[h] = {{0, 0.25f}, {0, 0.5f}, {0, 0.75f}, {0, 1.0f}, {0, 1.25f}, {0, 1.5f},
                {1, 0.2f},  {1, 0.4f}, {1, 0.6f},  {2, 0.2f}, {2, 0.4f},  {2, 0.6f}};
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < 3; ++i) p.model.layer.w[j * 3 + i] = i == units[j].input ? units[j].slope : 0.0f;
    p.model.layer.b[j] = 0.0f;
  }
  const auto plant = adp::sim::make_plant(c.plant);
  auto sample = [&](int count, Eigen::MatrixXd& H, Eigen::MatrixXd& D, Eigen::VectorXd& max_inc) {
    H.resize(count, h + 1);
    D.resize(count, 2);
    max_inc = Eigen::VectorXd::Zero(2);
    for (int s = 0; s < count; ++s) {
      Eigen::VectorXd x(2), u(1);
      x << 2.0 * rng.symmetric(), 2.0 * rng.symmetric();
      u << 2.0 * rng.symmetric();
      const Eigen::VectorXd d = plant->step(x, u) - x;
      max_inc = max_inc.cwiseMax(d.cwiseAbs());
      const float z[3] = {0.5f * static_cast<float>(x(0)), 0.5f * static_cast<float>(x(1)),
                          0.5f * static_cast<float>(u(0))};
      for (int j = 0; j < h; ++j) {
        double a = p.model.layer.b[j];
        for (int i = 0; i < 3; ++i) a += static_cast<double>(p.model.layer.w[j * 3 + i]) * z[i];
        H(s, j) = std::tanh(a);
      }
      H(s, h) = 1.0;
      D.row(s) = d.transpose();
    }
  };
  Eigen::MatrixXd H, D, Ht, Dt;
  Eigen::VectorXd max_inc, unused;
  sample(3000, H, D, max_inc);
  const Eigen::MatrixXd W = H.colPivHouseholderQr().solve(D);  // (h+1) x 2
  for (int o = 0; o < 2; ++o) {
    for (int j = 0; j < h; ++j) p.model.rest.layer.w[o * h + j] = static_cast<float>(W(j, o));
    p.model.rest.layer.b[o] = static_cast<float>(W(h, o));
    p.model_out_offset[o] = 0.0f;
    p.model_out_scale[o] = 1.0f;
  }
  sample(1000, Ht, Dt, unused);
  const Eigen::VectorXd rms = ((Ht * W - Dt).array().square().colwise().mean()).sqrt().transpose();
  const auto lim = adp::cli::monitor_limits(c, rms, max_inc);
  for (int i = 0; i < 2; ++i) {
    p.residual_limit[i] = static_cast<float>(lim.residual(i));
    p.spike_limit[i] = static_cast<float>(lim.spike(i));
    p.bias_limit[i] = static_cast<float>(lim.bias(i));
  }
  p.monitor_ticks[adp::kResidualPersist] = static_cast<float>(c.residual_persist);
  p.monitor_ticks[adp::kFaultClear] = static_cast<float>(c.fault_clear);
  p.monitor_ticks[adp::kStuckWindow] = static_cast<float>(c.stuck_window);
  p.monitor_ticks[adp::kTickBudget] = static_cast<float>(c.tick_budget);
  p.monitor_ticks[adp::kBiasWindow] = static_cast<float>(c.bias_window);
  p.fault_report_only = 0.0f;
  return adp::test::reference_blob(p);
}

const char* kSchedule = R"(
[campaign]
steps = 1500
seed = 3
noise_sigma = [4e-4, 4e-4]
initial_states = [[1.0, -1.0], [-1.2, 0.8], [0.6, 1.1]]
onsets = [5, 40]
fault_free_runs = 4
window = 50
loop_tolerance = 0.01

[[fault]]
type = "sensor_nan"
channel = 0
duration = 1
[[fault]]
type = "sensor_inf"
channel = 1
magnitude = 1
duration = 2
[[fault]]
type = "sensor_bias"
channel = 0
magnitude = 0.5
[[fault]]
type = "sensor_noise"
channel = 1
magnitude = 0.3
duration = 10
[[fault]]
type = "sensor_stuck"
channel = 1
[[fault]]
type = "sensor_dropout"
channel = 0
magnitude = 0.0
[[fault]]
type = "actuator_stuck"
channel = 0
magnitude = 1.0
[[fault]]
type = "actuator_gain"
channel = 0
magnitude = 0.0
[[fault]]
type = "plant_drift"
magnitude = 0.5
[[fault]]
type = "clock_overrun"
magnitude = 500000
duration = 1
[[fault]]
type = "blob_corrupt"
magnitude = 100
[[fault]]
type = "blob_truncate"
magnitude = 1
)";

}  // namespace

TEST_CASE("Fault campaign: every injected fault detected in time, no false positives", "[faults]") {
  const Config& c = example1();
  const auto blob = fitted_blob(c);
  const Campaign k = adp::cli::parse_campaign(kSchedule, "schedule", c);
  const auto out = adp::cli::run_campaign(c, blob, k);
  INFO(out.dump(1));
  CHECK(out["runs"].get<int>() == 3 * 4 + 3 * (10 * 2 + 2));
  CHECK(out["faults_injected"].get<int>() == 3 * (10 * 2 + 2));
  CHECK(out["false_positive_ticks"].get<long long>() == 0);
  CHECK(out["command_out_of_bounds"].get<long long>() == 0);
  CHECK(out["nonfinite_commands"].get<long long>() == 0);
  CHECK(out["crashes"].get<long long>() == 0);
  CHECK(out["target_violations"].get<long long>() == 0);
  const auto& per = out["per_fault"];
  for (const char* t : {"sensor_nan", "sensor_inf", "sensor_bias", "sensor_noise", "sensor_dropout", "actuator_stuck",
                        "actuator_gain", "plant_drift", "clock_overrun", "blob_corrupt", "blob_truncate"}) {
    INFO(t);
    CHECK(per[t]["detected"] == per[t]["injected"]);
    CHECK(per[t]["max_detection_latency_ticks"].get<int>() <= per[t]["target_latency_ticks"].get<int>());
  }
  for (const char* t : {"sensor_nan", "sensor_inf", "sensor_bias", "sensor_noise", "sensor_dropout"})
    CHECK(per[t]["max_detection_latency_ticks"].get<int>() <= 1);
  // Frozen at the true value, a stuck reading is caught by the stuck window
  // or by the residual once the plant moves away from it.
  CHECK(per["sensor_stuck"]["detected"].get<int>() == per["sensor_stuck"]["injected"].get<int>());
  CHECK(per["sensor_stuck"]["max_detection_latency_ticks"].get<int>() <= c.stuck_window);
}

TEST_CASE("Fault campaign: fault-free runs under noise raise nothing", "[faults]") {
  const Config& c = example1();
  const auto blob = fitted_blob(c);
  const Campaign k = adp::cli::parse_campaign(R"(
[campaign]
steps = 20000
noise_sigma = [4e-4, 4e-4]
initial_states = [[1.0, -1.0], [-1.5, 1.5], [1.9, 0.3]]
fault_free_runs = 5
)",
                                              "schedule", c);
  const auto out = adp::cli::run_campaign(c, blob, k);
  CHECK(out["runs"].get<int>() == 15);
  CHECK(out["ticks"].get<long long>() == 300000);
  CHECK(out["false_positive_ticks"].get<long long>() == 0);
  CHECK(out["command_out_of_bounds"].get<long long>() == 0);
  CHECK(out["nonfinite_commands"].get<long long>() == 0);
}

TEST_CASE("Fault schedules: malformed, unknown or out-of-run entries are one-line errors", "[faults]") {
  const Config& c = example1();
  struct Bad {
    const char* text;
    const char* says;
  };
  const Bad bad[] = {
      {"[campaign\nsteps = 10\n", "schedule:"},
      {"[campaign]\nsteps = 100\nonsets = [100]\n[[fault]]\ntype = \"sensor_nan\"\n", "outside the run"},
      {"[campaign]\nsteps = 100\nonsets = [-1]\n[[fault]]\ntype = \"sensor_nan\"\n", "outside the run"},
      {"[[fault]]\ntype = \"sensor_wobble\"\n", "unknown fault type 'sensor_wobble'"},
      {"[[fault]]\nkind = \"sensor_nan\"\n", "unknown key 'fault.kind'"},
      {"[[fault]]\nmagnitude = 1.0\n", "needs a 'type'"},
      {"[[fault]]\ntype = \"sensor_bias\"\nchannel = 2\n", "'fault.channel' = 2 is outside [0, 1]"},
      {"[[fault]]\ntype = \"actuator_gain\"\nchannel = 1\n", "'fault.channel' = 1 is outside [0, 0]"},
      {"[[fault]]\ntype = \"clock_overrun\"\n", "clock_overrun needs a magnitude"},
      {"[[fault]]\ntype = \"blob_truncate\"\nmagnitude = 2e19\n",
       "blob_truncate needs an integer magnitude (bytes) in [1, 1e9]"},
      {"[[fault]]\ntype = \"blob_truncate\"\nmagnitude = 0\n",
       "blob_truncate needs an integer magnitude (bytes) in [1, 1e9]"},
      {"[[fault]]\ntype = \"blob_corrupt\"\nmagnitude = -1\n",
       "blob_corrupt needs an integer magnitude (bytes) in [0, 1e9]"},
      {"[campaign]\nnoise_sigma = [1e-3]\n", "has 1 entries, expected 2"},
      {"[campaign]\ninitial_states = [[9.0, 0.0]]\n[[fault]]\ntype = \"sensor_nan\"\n",
       "outside the firmware envelope"},
      {"[campaign]\nfault_free_runs = 0\n", "no runs"},
      {"[trials]\n", "unknown key 'trials'"},
      // The same rules as the config reader: a non-finite number is refused, naming the key.
      {"[campaign]\nloop_tolerance = inf\n", "'campaign.loop_tolerance' must be a finite number"},
      {"[campaign]\nnoise_sigma = [nan, 0.0]\n", "'campaign.noise_sigma' entries must be finite numbers"},
      {"[[fault]]\ntype = \"sensor_bias\"\nmagnitude = -inf\n", "'fault.magnitude' must be a finite number"},
  };
  for (const auto& b : bad) {
    INFO(b.text);
    try {
      adp::cli::parse_campaign(b.text, "schedule", c);
      FAIL("accepted a bad schedule");
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      CHECK(what.find(b.says) != std::string::npos);
      CHECK(what.find('\n') == std::string::npos);
    }
  }
  // The built-in schedule is valid and covers every known type.
  const Campaign d = adp::cli::default_campaign(c);
  CHECK(d.faults.size() >= adp::cli::fault_types().size());
  for (const auto& [name, meaning] : adp::cli::fault_types()) {
    bool found = false;
    for (const auto& f : d.faults) found = found || f.type == name;
    CHECK(found);
  }
}

// The campaign's scoring of an actuator change an adaptive controller did
// not detect in its run (tools/cli/fault_scoring.cpp): adapted, detected
// only when the loop restarted on it, or silent.
TEST_CASE("Fault scoring: an undetected actuator change is adapted, detected at the restart, or silent", "[faults]") {
  namespace f = adp::cli::faults;
  Campaign k;
  k.steps = 100;
  k.window = 50;
  k.loop_tolerance = 0.01;
  const f::TypeInfo& type = f::type_info("actuator_dead_zone");
  const int onset = 30;
  // A run of k.steps ticks whose true state follows the reference's, off
  // by `off` from onset on, with no monitor raised.
  auto run = [&](double off) {
    f::RunResult r;
    for (int t = 0; t < k.steps; ++t) {
      r.x.push_back(Eigen::VectorXd::Constant(2, t >= onset ? off : 0.0));
      r.raised.push_back(0u);
      r.fault.push_back(0u);
      r.residual_ratio.push_back(0.0);
      r.bias_ratio.push_back(0.0);
      r.step_ratio.push_back(0.0);
      r.moved.push_back(0.0);
    }
    r.ticks = k.steps;
    return r;
  };
  const f::RunResult reference = run(0.0), at_rest = run(0.001), moved_loop = run(0.05);
  adp::cli::FaultSpec spec{"actuator_dead_zone", 0, 0.3, 0};
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(2);
  f::AdaptedCheck caught;  // beyond the ranges, caught 4 ticks into the restart
  caught.restart_latency = 4;
  f::AdaptedCheck missed;   // beyond the ranges, never caught
  f::AdaptedCheck adapted;  // inside the ranges: the estimates moved, the cost came back
  adapted.explainable = true;
  adapted.moved = 0.05;
  adapted.gap = 0.001;
  f::Scoreboard board(k, 10, 3);
  for (int i = 0; i < 6; ++i) board.injected(type);
  board.faulty(type, spec, x0, onset, at_rest, reference, &caught);      // no effect in its run: at the restart
  board.faulty(type, spec, x0, onset, moved_loop, reference, &caught);   // moved the loop undetected: silent, late
  board.faulty(type, spec, x0, onset, at_rest, reference, &missed);      // never caught: silent
  board.faulty(type, spec, x0, onset, moved_loop, reference, &adapted);  // adapted
  adapted.gap = 0.02;                                                    // the cost did not come back: silent
  board.faulty(type, spec, x0, onset, at_rest, reference, &adapted);
  adapted.tolerance = 0.025;  // a scenario whose own gap at x0 is 2.3%: the same cost is adapted
  board.faulty(type, spec, x0, onset, at_rest, reference, &adapted);
  const auto out = board.summary();
  INFO(out.dump(1));
  CHECK(out["faults_detected"].get<int>() == 0);
  CHECK(out["faults_detected_at_restart"].get<int>() == 1);
  CHECK(out["faults_adapted"].get<int>() == 2);
  CHECK(out["faults_silent"].get<int>() == 3);
  CHECK(out["target_violations"].get<int>() == 1);  // the loop moved and nothing caught it in time
  const auto& per = out["per_fault"]["actuator_dead_zone"];
  CHECK(per["detected_at_restart"].get<int>() == 1);
  CHECK(per["max_restart_latency_ticks"].get<int>() == 4);
  CHECK(per["undetected_runs_adaptation"].size() == 6);
  CHECK(per["undetected_runs_adaptation"][0]["detected_at_restart"].get<bool>());
  CHECK(out["faulty_runs_left_envelope"].get<int>() == 0);

  // A run whose true state left the fault envelope is counted, per type too.
  f::Scoreboard gone(k, 10, 3);
  f::RunResult away = moved_loop;
  away.left_envelope = true;
  gone.injected(type);
  gone.faulty(type, spec, x0, onset, away, reference);
  gone.fault_free(away);
  const auto out2 = gone.summary();
  CHECK(out2["faulty_runs_left_envelope"].get<int>() == 1);
  CHECK(out2["fault_free_runs_left_envelope"].get<int>() == 1);
  CHECK(out2["per_fault"]["actuator_dead_zone"]["runs_left_envelope"].get<int>() == 1);
  // Its reason says the state left the envelope, and when the envelope
  // monitor held, not that the monitors' thresholds were not reached.
  const std::string why = out2["per_fault"]["actuator_dead_zone"]["undetected"][0]["reason"].get<std::string>();
  CHECK_THAT(why, Contains("the true state left the fault envelope before a monitor of this fault fired"));
  CHECK_THAT(why, !Contains("below the monitors' thresholds"));
  f::Scoreboard held(k, 10, 3);
  away.raised[static_cast<std::size_t>(onset + 2)] = adp::fault_bit(adp::FaultCode::OutOfEnvelope);
  held.injected(type);
  held.faulty(type, spec, x0, onset, away, reference);
  CHECK_THAT(held.summary()["per_fault"]["actuator_dead_zone"]["undetected"][0]["reason"].get<std::string>(),
             Contains("the envelope or finiteness monitor raised a fault 2 ticks after onset"));
}

// record(): the true state against the fault envelope, a NaN state counting
// as outside it, the final state included.
TEST_CASE("Fault scoring: a run whose true state leaves the envelope, or is not finite, is counted", "[faults]") {
  namespace f = adp::cli::faults;
  f::Limits lim;
  lim.command_min = {-2.0};
  lim.command_max = {2.0};
  lim.residual = lim.spike = lim.bias = {1.0, 1.0};
  lim.band_width = {0.2};
  lim.envelope_min = Eigen::Vector2d(-4.0, -4.0);
  lim.envelope_max = Eigen::Vector2d(4.0, 4.0);
  auto sil = [](std::vector<Eigen::Vector2d> xs, Eigen::Vector2d last) {
    adp::sim::SilResult<2, 1> r;
    r.status = adp::blob::Status::Ok;
    for (std::size_t k = 0; k < xs.size(); ++k) {
      r.trajectory.rows.push_back(
          {static_cast<std::uint32_t>(k), xs[k], Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1)});
      r.telemetry.emplace_back();
    }
    r.final_state = last;
    return r;
  };
  const Eigen::Vector2d in(1.0, -3.9), out(1.0, 4.1), nan(std::nan(""), 0.0);
  CHECK_FALSE(f::record(sil({in, in, in}, in), lim).left_envelope);
  CHECK(f::record(sil({in, out, in}, in), lim).left_envelope);
  CHECK(f::record(sil({in, nan, in}, in), lim).left_envelope);
  CHECK(f::record(sil({in, in, in}, out), lim).left_envelope);  // the state after the last tick
  lim.envelope_min.resize(0);                                   // no envelope: nothing is checked
  lim.envelope_max.resize(0);
  CHECK_FALSE(f::record(sil({in, out, in}, in), lim).left_envelope);
}
