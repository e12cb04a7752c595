// labels: unit
// The fixed-point network backend (adp/fixed_mlp.hpp, adp/fixed_networks.hpp):
// the integer tanh and logistic against std::tanh / std::exp and the float
// fast_tanh, the float conversions at the boundary, what quantisation
// refuses, the accumulator bound driven to its worst case, the accuracy of
// the paper's action (2-8-1) and model (3-12-2) networks against their float
// originals, and the controller with the fixed backend: arming, refusal,
// and the neutral command under faults. Measured maxima are printed.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "adp/controller.hpp"
#include "adp/fixed_mlp.hpp"
#include "adp/fixed_networks.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "fixed_point.hpp"
#include "support/reference_params.hpp"

namespace {

using adp::PaperShape;
using adp::blob::Status;
using Params = adp::Params<PaperShape>;
namespace fx = adp::fx;

// Budgets: tanh within 3e-5 of std::tanh (interpolation 1.2e-5 after the
// node correction, plus the Q16 rounding of nodes and interpolation); the
// action network within 1e-3 (the target) and the model within 5e-4 of its
// float original in its own (normalised increment) units (measured 2.0e-4
// and 1.3e-4), on random weights of the size the trainer produces (|w| up
// to 2); tests/test_fixed_sil.cpp measures the trained Example 1 networks.
constexpr double kTanhBudget = 3.0e-5;
constexpr double kActionBudget = 1.0e-3;
constexpr double kModelBudget = 5.0e-4;

double q16(std::int32_t v) { return static_cast<double>(v) / 65536.0; }

template <class S>
struct Backend {
  static constexpr int n = S::n, m = S::m;
  std::uint32_t clock = 0;
  float state[n] = {};
  float command[m] = {};
  adp::Telemetry<n, m> last{};
  std::uint32_t now() noexcept { return ++clock; }
  void read_state(float* x) noexcept {
    for (int i = 0; i < n; ++i) x[i] = state[i];
  }
  void write_command(const float* v) noexcept {
    for (int j = 0; j < m; ++j) command[j] = v[j];
  }
  void record(const adp::Telemetry<n, m>& t) noexcept { last = t; }
};

// Weights like the trained ones and the timing image's: hidden |w| <= 2,
// |b| <= 0.5, output |w| <= 2, |b| <= 0.1 (seeded).
template <class Net>
void fill_net(Net& net, std::uint64_t seed, float w1, float b1, float w2, float b2) {
  adp::test::SplitMix64 rng(seed);
  for (auto& w : net.layer.w) w = static_cast<float>(w1 * rng.symmetric());
  for (auto& b : net.layer.b) b = static_cast<float>(b1 * rng.symmetric());
  for (auto& w : net.rest.layer.w) w = static_cast<float>(w2 * rng.symmetric());
  for (auto& b : net.rest.layer.b) b = static_cast<float>(b2 * rng.symmetric());
}

// Max |fixed - float| over random inputs in [-bound, bound]^In and the corners.
template <class Net>
double max_error(const Net& net, float bound, int samples, std::uint32_t seed) {
  fx::QuantisedT<Net> q{};
  REQUIRE(fx::quantise(net, bound, q));
  float lo[Net::in], hi[Net::in];
  for (int i = 0; i < Net::in; ++i) {
    lo[i] = -bound;
    hi[i] = bound;
  }
  const auto worst = adp::cli::fixed_point_errors(net, q, lo, hi, samples, seed);
  return *std::max_element(worst.begin(), worst.end());
}

}  // namespace

TEST_CASE("Integer tanh and logistic against std::tanh, std::exp and fast_tanh", "[fixed]") {
  double worst = 0.0, worst_fast = 0.0, worst_logistic = 0.0;
  std::int32_t prev = std::numeric_limits<std::int32_t>::min();
  bool odd = true, monotone = true;
  for (std::int32_t s = -8 * 65536; s <= 8 * 65536; s += 3) {
    const std::int32_t y = fx::tanh_q16(s);
    const double x = q16(s);
    worst = std::max(worst, std::fabs(q16(y) - std::tanh(x)));
    worst_fast = std::max(worst_fast, std::fabs(q16(y) - static_cast<double>(adp::fast_tanh(static_cast<float>(x)))));
    // logistic(2h) for the argument h = s (the layer halves by its shift)
    worst_logistic =
        std::max(worst_logistic, std::fabs(q16(fx::logistic_q16_of_half(s)) - 1.0 / (1.0 + std::exp(-2.0 * x))));
    odd = odd && fx::tanh_q16(-s) == -y;
    monotone = monotone && y >= prev;
    prev = y;
  }
  std::printf("fixed tanh: max |error| %.3g against tanh, %.3g against fast_tanh; logistic %.3g\n", worst, worst_fast,
              worst_logistic);
  CHECK(worst <= kTanhBudget);
  CHECK(worst_fast <= kTanhBudget);
  CHECK(worst_logistic <= kTanhBudget);
  CHECK(odd);
  CHECK(monotone);
  // Extreme arguments saturate inside [-1, 1].
  CHECK(fx::tanh_q16(0x7FFFFFFF) == fx::tanh_table::value[fx::tanh_table::points - 1] - 0);
  CHECK(fx::tanh_q16(-0x7FFFFFFF) == -fx::tanh_q16(0x7FFFFFFF));
  CHECK(fx::tanh_q16(0) == 0);
  CHECK(fx::logistic_q16_of_half(0) == 32768);
}

TEST_CASE("The tanh table is what tools/python/fx_tanh_table.py describes", "[fixed]") {
  const double h = 1.0 / 64.0;
  for (int i = 0; i < fx::tanh_table::points; ++i) {
    const double t = std::tanh(i * h), second = -2.0 * t * (1.0 - t * t);
    const double want = std::min(65535.0, std::round((t - h * h / 16.0 * second) * 65536.0));
    INFO("node " << i);
    CHECK(fx::tanh_table::value[i] == static_cast<std::uint16_t>(want));
  }
}

TEST_CASE("Float conversions at the boundary: rounding, saturation, exact powers of two", "[fixed]") {
  adp::test::SplitMix64 rng(3);
  for (int frac : {1, 8, 14, 15, 20, 30}) {
    const std::int32_t bias = 150 - frac;
    for (int k = 0; k < 20000; ++k) {
      const float x = static_cast<float>(std::ldexp(1.2 * rng.symmetric(), 17 - frac));
      // round half up on |x|, the sign put back, saturated
      const double mag = std::min(65535.0, std::floor(std::fabs(std::ldexp(static_cast<double>(x), frac)) + 0.5));
      const double want = x < 0.0f ? -mag : mag;
      INFO("x " << x << " frac " << frac);
      REQUIRE(static_cast<double>(fx::detail::to_fixed(x, bias)) == want);
    }
    CHECK(fx::detail::to_fixed(0.0f, bias) == 0);
    CHECK(fx::detail::to_fixed(-0.0f, bias) == 0);
    CHECK(fx::detail::to_fixed(1e-40f, bias) == 0);
    CHECK(fx::detail::to_fixed(std::numeric_limits<float>::infinity(), bias) == 65535);
    CHECK(fx::detail::to_fixed(-std::numeric_limits<float>::infinity(), bias) == -65535);
    CHECK(std::abs(fx::detail::to_fixed(std::numeric_limits<float>::quiet_NaN(), bias)) == 65535);
    CHECK(fx::detail::to_fixed(3.0e38f, bias) == 65535);
  }
  for (std::int32_t e : {0, 15, 16, 31, 60, 120}) {
    for (std::int32_t v : {0, 1, -1, 3, 65535, -65536, 0xFFFFFF, -0xFFFFFF}) {
      CHECK(static_cast<double>(fx::detail::to_float(v, e)) == std::ldexp(static_cast<double>(v), -e));
    }
    for (int k = 0; k < 20000; ++k) {
      const auto v = static_cast<std::int32_t>(rng.next() >> 33) * ((k & 1) ? 1 : -1);
      const double want = std::ldexp(static_cast<double>(v), -e);
      REQUIRE(std::fabs(static_cast<double>(fx::detail::to_float(v, e)) - want) <= std::fabs(want) * 0x1.0p-23);
    }
    CHECK(fx::detail::to_float(0x7FFFFFFF, e) > 0.0f);
    CHECK(fx::detail::to_float(-0x7FFFFFFF, e) < 0.0f);
  }
}

TEST_CASE("Quantisation refuses what it cannot represent", "[fixed]") {
  Params::Action a{};
  fill_net(a, 5, 2.0f, 0.5f, 2.0f, 0.1f);
  fx::QuantisedT<Params::Action> q{};
  REQUIRE(fx::quantise(a, 2.0f, q));

  SECTION("input bound not a positive normal float up to 32768, or too wide for the weights") {
    for (float bound : {0.0f, -1.0f, 1e-40f, 65536.0f, std::numeric_limits<float>::infinity(),
                        std::numeric_limits<float>::quiet_NaN()}) {
      INFO("bound " << bound);
      CHECK_FALSE(fx::quantise(a, bound, q));
      CHECK(q.input_exp_bias == 0);  // left zeroed
    }
    CHECK(fx::quantise(a, 64.0f, q));
    // A bound the format takes, but too wide for these weights: the
    // argument would be resolved more coarsely than 2^-16.
    CHECK_FALSE(fx::quantise(a, 32768.0f, q));
  }
  SECTION("a non-finite weight or bias") {
    Params::Action bad = a;
    bad.layer.w[3] = std::numeric_limits<float>::quiet_NaN();
    CHECK_FALSE(fx::quantise(bad, 2.0f, q));
    bad = a;
    bad.rest.layer.b[0] = std::numeric_limits<float>::infinity();
    CHECK_FALSE(fx::quantise(bad, 2.0f, q));
  }
  SECTION("a weight or bias too large for int16 / the accumulator at the argument's resolution") {
    Params::Action bad = a;
    bad.layer.w[0] = 1.0e5f;  // needs a weight scale below 2^-2, whose argument resolution is too coarse
    CHECK_FALSE(fx::quantise(bad, 2.0f, q));
    bad = a;
    bad.rest.layer.b[0] = 1.0e6f;
    CHECK_FALSE(fx::quantise(bad, 2.0f, q));
    // The model's identity output has no argument to resolve: a large
    // output weight only coarsens the scale (relative precision kept), up
    // to the smallest weight scale, 2^-8.
    Params::Model model{};
    fill_net(model, 6, 0.5f, 0.1f, 0.1f, 0.01f);
    fx::QuantisedT<Params::Model> qm{};
    CHECK(fx::quantise(model, 4.0f, qm));
    model.rest.layer.w[5] = 1.0e5f;
    CHECK(fx::quantise(model, 4.0f, qm));
    model.rest.layer.w[5] = 1.0e8f;
    CHECK_FALSE(fx::quantise(model, 4.0f, qm));
  }
  SECTION("large but representable weights are accepted") {
    Params::Action big = a;
    big.layer.w[0] = 300.0f;
    big.rest.layer.w[1] = -300.0f;
    CHECK(fx::quantise(big, 2.0f, q));
  }
}

TEST_CASE("Accumulator bound: every row driven to its worst case stays exact in int32", "[fixed]") {
  // Weights near the int16 limit at their scale and inputs at +-65535 with
  // the weights' signs: the accumulator reaches the largest magnitude the
  // bound allows for that row; an int64 sum must agree with the int32 one.
  auto check_layer = [](const auto& layer, const char* name) {
    using L = std::decay_t<decltype(layer)>;
    constexpr int In = L::in, Out = L::out, k = L::kProductShift;
    double largest = 0.0;
    for (int o = 0; o < Out; ++o) {
      std::int64_t bound = std::abs(static_cast<std::int64_t>(layer.b[o]));
      for (int sgn : {1, -1}) {
        std::int32_t x[In];
        std::int64_t exact = layer.b[o];
        for (int i = 0; i < In; ++i) {
          const std::int64_t hi = layer.w_hi[o * In + i], lo = layer.w_lo[o * In + i];
          x[i] = (hi >= 0 ? sgn : -sgn) * fx::kInputLimit;  // the sign of W = hi 2^15 + lo
          exact += ((hi * x[i]) >> k) + ((lo * x[i]) >> (15 + k));
          if (sgn == 1) bound += ((std::abs(hi) * fx::kInputLimit) >> k) + 1 + ((lo * fx::kInputLimit) >> (15 + k)) + 1;
          REQUIRE(lo >= 0);
          REQUIRE(lo < 32768);
        }
        const std::int32_t got = layer.accumulate(x, o);
        REQUIRE(static_cast<std::int64_t>(got) == exact);
        largest = std::max(largest, std::fabs(static_cast<double>(exact)));
      }
      REQUIRE(bound <= 0x7FFFFFFF);
    }
    std::printf("fixed %s: largest worst-case |accumulator| %.4g of 2^31 = %.4g\n", name, largest, 2147483648.0);
    return largest;
  };
  // The bias takes what the weights leave: a large bias with large weights
  // pushes the bound to the limit.
  Params::Action a{};
  fill_net(a, 9, 2.0f, 0.5f, 2.0f, 0.1f);
  for (auto& w : a.layer.w) w = w < 0.0f ? -1.99f : 1.99f;
  a.layer.b[0] = 500.0f;
  for (auto& w : a.rest.layer.w) w = w < 0.0f ? -1.99f : 1.99f;
  a.rest.layer.b[0] = -5.0f;
  fx::QuantisedT<Params::Action> q{};
  REQUIRE(fx::quantise(a, 2.0f, q));
  const double h = check_layer(q.hidden, "action hidden");
  check_layer(q.output, "action output");
  CHECK(h > 0.5 * 2147483648.0);  // the case does come near the limit

  Params::Model model{};
  fill_net(model, 10, 0.5f, 0.1f, 0.1f, 0.01f);
  for (auto& w : model.rest.layer.w) w = w < 0.0f ? -3.0f : 3.0f;
  model.rest.layer.b[1] = 40.0f;
  fx::QuantisedT<Params::Model> qm{};
  REQUIRE(fx::quantise(model, 3.0f, qm));
  check_layer(qm.hidden, "model hidden");
  check_layer(qm.output, "model output");

  // Nearly dead units at a narrow input bound: the finest weight scales
  // leave an activation shift of 30 or 31, where the rounding constant is
  // 2^29 or 2^30 and the bias is near 2^30. A constant computed as
  // (1 << 31) >> 1 came out as -2^30 and let such a row overflow; every
  // row's bias must be the rounded float bias plus half the shift's step.
  int shift31 = 0;
  const float cases[2][2] = {{3.0e-5f, 1.2e-5f}, {1.0e-5f, 2.0e-6f}};  // hidden weight, bias
  for (const auto& c : cases) {
    const float bias = c[1];
    Params::Action dead{};
    for (auto& w : dead.layer.w) w = c[0];
    for (int o = 0; o < 8; ++o) dead.layer.b[o] = (o & 1) != 0 ? bias : -bias;
    for (auto& w : dead.rest.layer.w) w = 0.1f;
    fx::QuantisedT<Params::Action> qd{};
    REQUIRE(fx::quantise(dead, 0.1f, qd));
    check_layer(qd.hidden, "dead-unit hidden");
    for (int o = 0; o < 8; ++o) {
      const int r = qd.hidden.shift[o];
      shift31 += r == 31;
      const std::int64_t expected = std::llround(std::ldexp(static_cast<double>(dead.layer.b[o]), r + 16)) +
                                    (r > 0 ? std::int64_t{1} << (r - 1) : 0);
      INFO("bias " << bias << ", row " << o << ", shift " << r);
      CHECK(static_cast<std::int64_t>(qd.hidden.b[o]) == expected);
    }
    for (float x0 : {-0.1f, 0.0f, 0.1f})
      for (float x1 : {-0.1f, 0.0f, 0.1f}) {
        const float x[2] = {x0, x1};
        float yq[1], yf[1];
        qd.forward(x, yq);
        dead.forward(x, yf);
        CHECK(std::fabs(static_cast<double>(yq[0]) - yf[0]) < 1e-3);
      }
  }
  CHECK(shift31 > 0);  // the case reaches the last shift
}

TEST_CASE("Accuracy of the paper's action and model networks against the float ones", "[fixed]") {
  // 8 seeds each, 2e4 random inputs over the normalised envelope (+-2, as
  // the timing image's state scale 0.5 on +-4 gives) plus its corners.
  double action = 0.0, model = 0.0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    Params::Action a{};
    fill_net(a, seed, 2.0f, 0.5f, 2.0f, 0.1f);
    action = std::max(action, max_error(a, 2.0f, 20000, 100 + seed));
    Params::Model mdl{};
    fill_net(mdl, 50 + seed, 2.0f, 0.5f, 1.0f, 0.1f);
    model = std::max(model, max_error(mdl, 2.0f, 20000, 200 + seed));
  }
  std::printf("fixed networks: action max |error| %.3g (budget %.1g), model max |error| %.3g (budget %.1g)\n", action,
              kActionBudget, model, kModelBudget);
  CHECK(action <= kActionBudget);
  CHECK(model <= kModelBudget);

  // The reference parameters the SIL and controller tests use.
  const auto p = adp::test::reference_params<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.0, 2.0, 7);
  const double ra = max_error(p.action, 5.0f, 20000, 11), rm = max_error(p.model, 5.0f, 20000, 12);
  std::printf("fixed networks, reference parameters (inputs +-5): action %.3g, model %.3g\n", ra, rm);
  CHECK(ra <= kActionBudget);
  CHECK(rm <= kModelBudget);
}

TEST_CASE("Controller with the fixed backend: arms, refuses, faults to neutral", "[fixed]") {
  using FixedController = adp::Controller<PaperShape, Backend<PaperShape>, adp::FixedNetworks>;
  using FloatController = adp::Controller<PaperShape, Backend<PaperShape>>;
  auto p = adp::test::reference_params<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.0, 2.0, 7);
  p.command_neutral[0] = 0.05f;  // a neutral command that is not 0, inside the band
  const auto blob = adp::test::reference_blob(p);

  SECTION("arms, and the commands follow the float controller's") {
    Backend<PaperShape> hf, hq;
    FloatController cf(hf);
    FixedController cq(hq);
    REQUIRE(cf.init(blob.data(), blob.size()) == Status::Ok);
    REQUIRE(cq.init(blob.data(), blob.size()) == Status::Ok);
    CHECK(cq.armed());
    adp::test::SplitMix64 rng(17);
    double worst = 0.0;
    for (int k = 0; k < 5000; ++k) {
      for (int i = 0; i < 2; ++i) hf.state[i] = hq.state[i] = static_cast<float>(4.9 * rng.symmetric());
      cf.tick();
      cq.tick();
      REQUIRE(hf.last.fault == hq.last.fault);
      worst = std::max(worst, std::fabs(static_cast<double>(hq.command[0]) - hf.command[0]));
    }
    std::printf("fixed controller: max |command difference| %.3g over 5000 random states\n", worst);
    // the command is the inverse table of 0.8 * reach * action output (slope 1 beyond the band)
    CHECK(worst <= 2.0 * kActionBudget * p.action_out_scale[0]);
  }
  SECTION("a blob whose networks cannot be represented is refused, disarmed, neutral 0") {
    auto bad = p;
    bad.action.layer.w[1] = 1.0e5f;
    const auto bad_blob = adp::test::reference_blob(bad);
    Backend<PaperShape> hf, hq;
    FloatController cf(hf);
    FixedController cq(hq);
    CHECK(cf.init(bad_blob.data(), bad_blob.size()) == Status::Ok);  // fine in float
    CHECK(cq.init(bad_blob.data(), bad_blob.size()) == Status::NotQuantisable);
    CHECK_FALSE(cq.armed());
    CHECK(cq.status() == Status::NotQuantisable);
    CHECK(std::string(adp::blob::status_name(Status::NotQuantisable)) == "networks not representable in fixed point");
    hq.state[0] = 0.3f;
    cq.tick();
    CHECK(hq.command[0] == 0.0f);
    CHECK(cq.fault() == adp::FaultCode::BadParams);
    // and a good blob afterwards arms it
    CHECK(cq.init(blob.data(), blob.size()) == Status::Ok);
    CHECK(cq.armed());
  }
  SECTION("NaN, Inf and out-of-envelope readings give the neutral command") {
    Backend<PaperShape> h;
    FixedController c(h);
    REQUIRE(c.init(blob.data(), blob.size()) == Status::Ok);
    const float bad[][2] = {{std::numeric_limits<float>::quiet_NaN(), 0.1f},
                            {0.2f, std::numeric_limits<float>::infinity()},
                            {-std::numeric_limits<float>::infinity(), 0.0f},
                            {7.0f, 0.0f},
                            {0.0f, -1.0e30f}};
    const adp::FaultCode want[] = {adp::FaultCode::NonFiniteState, adp::FaultCode::NonFiniteState,
                                   adp::FaultCode::NonFiniteState, adp::FaultCode::OutOfEnvelope,
                                   adp::FaultCode::OutOfEnvelope};
    for (int k = 0; k < 5; ++k) {
      INFO("reading " << k);
      REQUIRE(c.init(blob.data(), blob.size()) == Status::Ok);
      h.state[0] = 0.5f;
      h.state[1] = -0.5f;
      c.tick();
      CHECK(h.command[0] != p.command_neutral[0]);
      h.state[0] = bad[k][0];
      h.state[1] = bad[k][1];
      c.tick();
      CHECK(h.command[0] == p.command_neutral[0]);
      CHECK(c.fault() == want[k]);
      CHECK(std::isfinite(h.last.running_cost));
    }
  }
}
