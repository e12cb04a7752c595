// labels: unit
// The online dead-zone estimator (firmware adaptation.hpp) on its own, on a
// linear plant x' = A x + B u whose model is exact, so that what the
// estimator sees is what its dead-zone explains: the residual of a reading
// is B (u - u^) (plus the sensor noise), and the measured output is u. It is
// driven as Controller::tick drives it (explain, update, command) with
// desired outputs held for random durations over both sides of the band,
// and the actuator's dead-zone differs from the blob's (the paper's linear
// one, breakpoints -+0.1, slopes 1). Checked: convergence to the drifted
// dead-zone's gains and breakpoints with a measured and an inferred output,
// the estimates' spread under sensor noise, a drift past the range held at
// the range's edge with AdaptationLimit raised, and, whatever the readings,
// estimates inside their ranges and commands finite and inside the limits.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

#include "adp/adaptation.hpp"
#include "adp/fault.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "blob_io.hpp"
#include "support/reference_params.hpp"

namespace {

using S = adp::PaperShape;
constexpr double kVMin = -2.1, kVMax = 2.1;
constexpr float kGainMin = 0.5f, kGainMax = 1.5f, kShiftRange = 0.05f;  // the shift range: half a breakpoint

// The blob's dead-zone and parameters, and the Adaptation section of an
// exported blob with the given settings (forgetting 0.995, p0 1, 3 edge
// ticks, as `adp export` writes by default).
struct Blob {
  std::unique_ptr<adp::Params<S>> p;
  std::vector<std::uint8_t> bytes;
};

Blob make_blob() {
  Blob b{std::make_unique<adp::Params<S>>(
             adp::test::reference_params<S>(adp::sim::DeadZone::paper_linear(), kVMin, kVMax, 3u)),
         {}};
  adp::AdaptationSettings<S::m> a = adp::adaptation_off<S::m>();
  a.setting(adp::kAdaptEnabled) = 1.0f;
  for (int s = 0; s < 2; ++s) {
    float* r = a.range(0);
    r[adp::kGainMin + 2 * s] = kGainMin;
    r[adp::kGainMax + 2 * s] = kGainMax;
    r[adp::kShiftMin + 2 * s] = -kShiftRange;
    r[adp::kShiftMax + 2 * s] = kShiftRange;
  }
  b.bytes = adp::blobio::write(S::dims(), adp::blobio::sections_of(*b.p, a));
  return b;
}

// The drifted actuator: each side's breakpoint and slope.
adp::sim::DeadZone drifted(double b_l, double b_r, double s_l, double s_r) {
  adp::sim::DeadZone z = adp::sim::DeadZone::paper_linear();
  z.b_l = b_l;
  z.b_r = b_r;
  z.s_l = s_l;
  z.s_r = s_r;
  return z;
}

// Gaussian from the portable generator (Box-Muller), so that every
// standard library draws the same sequence.
double gauss(adp::test::SplitMix64& rng) {
  const double a = 0.5 * (rng.symmetric() + 1.0) + 0x1.0p-60, b = 0.5 * (rng.symmetric() + 1.0);
  return std::sqrt(-2.0 * std::log(a)) * std::cos(6.283185307179586 * b);
}

struct Run {
  double gain[2] = {}, breakpoint[2] = {};        // at the end
  int adapting_ticks = 0;                         // ticks on which it learnt (the adapting flag)
  double gain_sd[2] = {}, breakpoint_sd[2] = {};  // over the last half
  int limit_ticks = 0;                            // ticks raising AdaptationLimit
  bool in_range = true, commands_ok = true;
};

// `ticks` ticks of the estimator on the linear plant with actuator z: the
// desired output is held for 5-40 ticks at a uniform value in [-1.5, 1.5];
// the readings carry Gaussian noise of `sigma`.
template <bool Measured>
Run run(const adp::sim::DeadZone& z, int ticks, double sigma, std::uint32_t seed = 1) {
  const Blob blob = make_blob();
  const adp::Params<S>& p = *blob.p;
  auto est = std::make_unique<typename adp::DeadZoneAdaptation::For<S, Measured>>();
  REQUIRE(est->load(blob.bytes.data(), blob.bytes.size(), p) == adp::blob::Status::Ok);
  // x' = A x + B u: a damped oscillator, stable open loop.
  const double A[2][2] = {{1.0, 0.05}, {-0.05, 0.95}}, B[2] = {0.0, 0.1};
  const float gain[S::n * S::m] = {static_cast<float>(B[0]), static_cast<float>(B[1])};
  adp::test::SplitMix64 rng(seed);
  double x[2] = {0.0, 0.0}, read_prev[2] = {0.0, 0.0};
  float u_aimed[S::m] = {0.0f}, u_true[S::m] = {0.0f};
  double desired = 0.0;
  int left = 0;
  std::vector<adp::AdaptationRecord<S::m>> rec(static_cast<std::size_t>(ticks));
  Run out;
  for (int k = 0; k < ticks; ++k) {
    // This tick's reading, and the residual of the exact model's prediction
    // from the last reading and the output the last command aimed for.
    double read[2];
    for (int i = 0; i < 2; ++i) read[i] = x[i] + sigma * gauss(rng);
    float r[S::n];
    for (int i = 0; i < 2; ++i)
      r[i] = static_cast<float>(
          read[i] - (A[i][0] * read_prev[0] + A[i][1] * read_prev[1] + B[i] * static_cast<double>(u_aimed[0])));
    est->explain(gain, r, u_aimed, Measured ? u_true : nullptr, k > 0);
    out.limit_ticks += (est->raised() & adp::fault_bit(adp::FaultCode::AdaptationLimit)) != 0u;
    est->update(true);
    if (left-- <= 0) {
      desired = 1.5 * rng.symmetric();
      left = 5 + static_cast<int>(rng.next() % 36);
    }
    const auto c = est->command(0, p, static_cast<float>(desired), true);
    out.commands_ok = out.commands_ok && std::isfinite(c.v) && c.v >= kVMin && c.v <= kVMax;
    u_aimed[0] = c.u;
    u_true[0] = static_cast<float>(z.output(static_cast<double>(c.v)));
    const double next[2] = {A[0][0] * x[0] + A[0][1] * x[1] + B[0] * static_cast<double>(u_true[0]),
                            A[1][0] * x[0] + A[1][1] * x[1] + B[1] * static_cast<double>(u_true[0])};
    for (int i = 0; i < 2; ++i) {
      read_prev[i] = read[i];
      x[i] = next[i];
    }
    est->record(rec[static_cast<std::size_t>(k)]);
    out.adapting_ticks += rec[static_cast<std::size_t>(k)].adapting != 0u;
    for (int s = 0; s < 2; ++s) {
      const auto& a = rec[static_cast<std::size_t>(k)];
      out.in_range = out.in_range && a.gain[0][s] >= kGainMin && a.gain[0][s] <= kGainMax &&
                     std::fabs(a.shift[0][s]) <= kShiftRange;
    }
  }
  const double b0[2] = {p.table[0].v_neg[0], p.table[0].v_pos[0]};
  for (int s = 0; s < 2; ++s) {
    out.gain[s] = rec.back().gain[0][s];
    out.breakpoint[s] = b0[s] + rec.back().shift[0][s];
    double sg = 0, sg2 = 0, sb = 0, sb2 = 0;
    const auto from = rec.size() / 2;
    for (std::size_t k = from; k < rec.size(); ++k) {
      const double g = rec[k].gain[0][s], b = rec[k].shift[0][s];
      sg += g, sg2 += g * g, sb += b, sb2 += b * b;
    }
    const auto count = static_cast<double>(rec.size() - from);
    out.gain_sd[s] = std::sqrt(std::max(0.0, sg2 / count - (sg / count) * (sg / count)));
    out.breakpoint_sd[s] = std::sqrt(std::max(0.0, sb2 / count - (sb / count) * (sb / count)));
  }
  std::printf(
      "estimator (%s output, sigma %g): gains %.4f / %.4f, breakpoints %.5f / %.5f, spread gains %.2e / %.2e, "
      "breakpoints %.2e / %.2e, AdaptationLimit ticks %d\n",
      Measured ? "measured" : "inferred", sigma, out.gain[0], out.gain[1], out.breakpoint[0], out.breakpoint[1],
      out.gain_sd[0], out.gain_sd[1], out.breakpoint_sd[0], out.breakpoint_sd[1], out.limit_ticks);
  return out;
}

// The band of the blob's dead-zone, b_r - b_l.
constexpr double kBand = 0.2;

// After `ticks` ticks without noise: each gain within `gain_tol` of the
// drifted slope, each breakpoint within `band_tol` of the band of the truth.
template <bool Measured>
void converges(const adp::sim::DeadZone& z, int ticks, double gain_tol, double band_tol) {
  const Run r = run<Measured>(z, ticks, 0.0);
  CHECK(r.in_range);
  CHECK(r.commands_ok);
  CHECK(r.limit_ticks == 0);
  CHECK(r.adapting_ticks > ticks / 2);
  CHECK(r.gain[0] == Approx(z.s_l).margin(gain_tol));
  CHECK(r.gain[1] == Approx(z.s_r).margin(gain_tol));
  CHECK(r.breakpoint[0] == Approx(z.b_l).margin(band_tol * kBand));
  CHECK(r.breakpoint[1] == Approx(z.b_r).margin(band_tol * kBand));
}

}  // namespace

TEST_CASE("Estimator on a linear plant: a drifted dead-zone inside the ranges is learnt", "[unit]") {
  // Breakpoints -0.12 and 0.075 (the band 20% wider on the left, 25%
  // narrower on the right), slopes 0.8 and 1.25.
  // 4000 ticks leave the left breakpoint about 0.004 short of the wider
  // band (a band edge is learnt only as far as commands reach past it);
  // 20000 bring every estimate to the truth.
  const adp::sim::DeadZone z = drifted(-0.12, 0.075, 0.8, 1.25);
  SECTION("measured output, 4000 ticks") { converges<true>(z, 4000, 0.005, 0.025); }
  SECTION("inferred from the model residual, 4000 ticks") { converges<false>(z, 4000, 0.005, 0.025); }
  SECTION("inferred from the model residual, 20000 ticks") { converges<false>(z, 20000, 5e-4, 1e-3); }
}

TEST_CASE("Estimator on a linear plant: the blob's own dead-zone stays put", "[unit]") {
  const Run r = run<false>(adp::sim::DeadZone::paper_linear(), 4000, 0.0);
  CHECK(r.adapting_ticks > 2000);  // it learns, and what it learns is the blob's dead-zone
  for (int s = 0; s < 2; ++s) {
    CHECK(r.gain[s] == Approx(1.0).margin(1e-3));
    CHECK(r.breakpoint[s] == Approx(s == 0 ? -0.1 : 0.1).margin(1e-3 * kBand));
  }
  CHECK(r.limit_ticks == 0);
}

TEST_CASE("Estimator on a linear plant: under sensor noise the estimates spread by under 1%", "[unit]") {
  // The campaign's sensor noise, sigma 4e-4 on each reading.
  const adp::sim::DeadZone z = drifted(-0.12, 0.075, 0.8, 1.25);
  const Run r = run<false>(z, 20000, 4e-4);
  CHECK(r.in_range);
  CHECK(r.commands_ok);
  CHECK(r.limit_ticks == 0);
  for (int s = 0; s < 2; ++s) {
    CHECK(r.gain_sd[s] < 0.01);
    CHECK(r.breakpoint_sd[s] < 0.01 * kBand);
  }
  CHECK(r.gain[0] == Approx(0.8).margin(0.03));
  CHECK(r.gain[1] == Approx(1.25).margin(0.03));
}

TEST_CASE("Estimator on a linear plant: a breakpoint past its range stays at the edge and raises AdaptationLimit",
          "[unit]") {
  // The right breakpoint at 0.2: a shift of 0.1 against a range of 0.05.
  // The commands here reach far past the band, and there the output error
  // (-0.1) lies inside the box of what the ranges allow (the gain's range
  // takes up what the shift's cannot), so it is learnt and the shift runs
  // to its edge. In a closed loop that keeps its commands near the band the
  // errors lie beyond the box, and are not learnt (test_adaptation.cpp).
  const adp::sim::DeadZone z = drifted(-0.1, 0.2, 1.0, 1.0);
  for (const Run& r : {run<true>(z, 4000, 0.0), run<false>(z, 4000, 0.0)}) {
    CHECK(r.in_range);
    CHECK(r.commands_ok);
    CHECK(r.breakpoint[1] == Approx(0.1 + kShiftRange).margin(0.005 * kBand));
    CHECK(r.limit_ticks > 0);
  }
}

TEST_CASE("Estimator: whatever it is fed, estimates stay in their ranges and commands finite and in limits", "[unit]") {
  const Blob blob = make_blob();
  const adp::Params<S>& p = *blob.p;
  constexpr float kInf = std::numeric_limits<float>::infinity(), kNaN = std::numeric_limits<float>::quiet_NaN();
  const float odd[] = {kNaN, kInf, -kInf, 1e30f, -1e30f, 1e-30f, 0.0f, -0.0f, 3.0f, -3.0f};
  adp::test::SplitMix64 rng(7);
  auto weird = [&] { return rng.next() % 10 < 3; };  // 30% of the draws
  auto value = [&] { return weird() ? odd[rng.next() % std::size(odd)] : static_cast<float>(2.0 * rng.symmetric()); };
  auto check = [&](auto& est) {
    REQUIRE(est.load(blob.bytes.data(), blob.bytes.size(), p) == adp::blob::Status::Ok);
    bool ok = true;
    float u_aimed[S::m] = {0.0f};
    for (int k = 0; k < 20000; ++k) {
      float gain[S::n * S::m] = {value(), value()}, r[S::n] = {value(), value()}, u_read[S::m] = {value()};
      est.explain(gain, r, u_aimed, u_read, weird());
      est.update(!weird());
      const auto c = est.command(0, p, value(), !weird());
      ok = ok && std::isfinite(c.v) && c.v >= kVMin && c.v <= kVMax && std::isfinite(c.u) && std::isfinite(c.w);
      u_aimed[0] = c.u;
      adp::AdaptationRecord<S::m> a{};
      est.record(a);
      for (int s = 0; s < 2; ++s)
        ok = ok && a.gain[0][s] >= kGainMin && a.gain[0][s] <= kGainMax && std::fabs(a.shift[0][s]) <= kShiftRange;
    }
    CHECK(ok);
  };
  SECTION("measured output") {
    auto est = std::make_unique<adp::DeadZoneAdaptation::For<S, true>>();
    check(*est);
  }
  SECTION("inferred output") {
    auto est = std::make_unique<adp::DeadZoneAdaptation::For<S, false>>();
    check(*est);
  }
}
