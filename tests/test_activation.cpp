// labels: unit
// The activation policies against double-precision std::tanh / std::exp:
// max abs error on dense grids, exact and extreme points, oddness, range and
// the size of the rounding jitter of fast_tanh, and the logistic derived
// from it. fast_tanh is not monotone on a fine grid near |y| = 1 (the plain
// quotient's rounding error jitters by a few ulp there, see activation.hpp):
// every drop between neighbouring grid points must stay within kMaxDrop.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

#include "adp/activation.hpp"
#include "support/reference_params.hpp"

namespace {

constexpr double kBudget = 5e-7;  // max abs error allowed for fast_tanh and Logistic
constexpr int kGridPoints = 2'000'001;
// Largest drop allowed between increasing arguments: 8 ulp of 1.0 (4.8e-7).
constexpr double kMaxDrop = 8.0 * 0x1.0p-23;
// The result is clamped to [-1, 1].
constexpr double kRangeLimit = 1.0;

// i-th point of a uniform grid over [lo, hi], rounded once to float.
float grid_point(double lo, double hi, int i) { return static_cast<float>(lo + (hi - lo) * i / (kGridPoints - 1)); }

std::uint32_t bits(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

double logistic_ref(double x) { return 1.0 / (1.0 + std::exp(-x)); }

// Hides a constant from the optimiser, so every call below is evaluated at run
// time: a call folded at compile time skips the a * b + c contraction a build
// with FMA applies at run time, and the two may differ in the last bit.
float at_run_time(float x) {
  volatile float v = x;
  return v;
}

float tanh_rt(float x) { return adp::fast_tanh(at_run_time(x)); }

}  // namespace

TEST_CASE("fast_tanh: max abs error, oddness, bounded jitter and range on [-10, 10]") {
  double max_err = 0.0, max_drop = 0.0;
  float worst_x = 0.0f;
  long odd_failures = 0, out_of_range = 0;
  float prev = -1.0f;
  for (int i = 0; i < kGridPoints; ++i) {
    const float x = grid_point(-10.0, 10.0, i);
    const float y = adp::fast_tanh(x);
    const double err = std::fabs(static_cast<double>(y) - std::tanh(static_cast<double>(x)));
    if (err > max_err) {
      max_err = err;
      worst_x = x;
    }
    max_drop = std::fmax(max_drop, static_cast<double>(prev) - static_cast<double>(y));
    odd_failures += bits(adp::fast_tanh(-x)) != bits(-y);
    out_of_range += !(std::fabs(static_cast<double>(y)) <= kRangeLimit);
    prev = y;
  }
  std::printf(
      "fast_tanh: max abs error %.3e at x = %.7g over %d points on [-10, 10] (budget %.1e); "
      "largest drop %.2g ulp of 1\n",
      max_err, static_cast<double>(worst_x), kGridPoints, kBudget, max_drop / 0x1.0p-23);
  INFO("max abs error " << max_err << " at x = " << worst_x << ", largest drop " << max_drop);
  CHECK(max_err <= kBudget);
  CHECK(max_drop <= kMaxDrop);
  CHECK(odd_failures == 0);
  CHECK(out_of_range == 0);
}

TEST_CASE("fast_tanh: exact points") {
  const float c = adp::tanh_fit::clamp;

  SECTION("signed zeros keep their sign") {
    CHECK(bits(tanh_rt(0.0f)) == bits(0.0f));
    CHECK(bits(tanh_rt(-0.0f)) == bits(-0.0f));
  }

  SECTION("at the clamp and beyond it the result is the clamp's, within the budget of +-1") {
    const float yc = tanh_rt(c);
    CHECK(std::fabs(static_cast<double>(yc) - std::tanh(static_cast<double>(c))) <= kBudget);
    CHECK(std::fabs(1.0 - static_cast<double>(yc)) <= kBudget);
    CHECK(static_cast<double>(yc) <= kRangeLimit);
    const float beyond[] = {std::nextafter(c, 20.0f),
                            10.0f,
                            87.5f,
                            1e30f,
                            std::numeric_limits<float>::max(),
                            std::numeric_limits<float>::infinity()};
    for (float x : beyond) {
      INFO("x = " << x);
      CHECK(bits(tanh_rt(x)) == bits(yc));
      CHECK(bits(tanh_rt(-x)) == bits(-yc));
    }
    // Not necessarily <= yc: the quotient's rounding jitter (see kMaxDrop).
    const float below = std::nextafter(c, 0.0f);
    CHECK(std::fabs(static_cast<double>(tanh_rt(below)) - std::tanh(static_cast<double>(below))) <= kBudget);
  }

  SECTION("tiny arguments keep relative accuracy") {
    const float tiny[] = {std::numeric_limits<float>::min(), 1e-30f, 1e-20f, 1e-10f, 1e-6f, 1.0f / 4096.0f, 0.01f};
    for (float x : tiny) {
      for (float s : {x, -x}) {
        const double ref = std::tanh(static_cast<double>(s));
        INFO("x = " << s);
        CHECK(std::fabs(static_cast<double>(tanh_rt(s)) - ref) <=
              4.0 * static_cast<double>(std::numeric_limits<float>::epsilon()) * std::fabs(ref));
      }
    }
    const float sub = std::numeric_limits<float>::denorm_min() * 1000.0f;  // subnormal
    CHECK(std::fabs(static_cast<double>(tanh_rt(sub)) - sub) <=
          static_cast<double>(std::numeric_limits<float>::denorm_min()));
    CHECK(bits(tanh_rt(-sub)) == bits(-tanh_rt(sub)));
  }

  SECTION("a NaN argument gives a NaN") {
    CHECK(std::isnan(tanh_rt(std::numeric_limits<float>::quiet_NaN())));
    CHECK(std::isnan(tanh_rt(-std::numeric_limits<float>::quiet_NaN())));
  }
}

TEST_CASE("fast_tanh: beyond the fit range the result clamp gives 1; monotone on [-1, 1]") {
  // The quotient exceeds 1 by 1.8e-6 at 10 and more up to the argument
  // clamp (16), far above its rounding error: the result is exactly +-1.
  long not_one = 0;
  for (int i = 0; i <= 100'000; ++i) {
    const float x = static_cast<float>(10.0 + 10.0 * i / 100'000.0);
    not_one += tanh_rt(x) != 1.0f;
    not_one += tanh_rt(-x) != -1.0f;
  }
  CHECK(not_one == 0);
  // On [-1, 1] the result is monotone on a 1e-5 grid.
  long descents = 0;
  float prev = tanh_rt(-1.0f);
  for (int i = 1; i <= 200'000; ++i) {
    const float y = tanh_rt(static_cast<float>(-1.0 + 2.0 * i / 200'000.0));
    descents += y < prev;
    prev = y;
  }
  CHECK(descents == 0);
}

TEST_CASE("act::Logistic: max abs error, bounded jitter and range on [-20, 20]") {
  double max_err = 0.0, max_drop = 0.0;
  float worst_x = 0.0f;
  long out_of_range = 0;
  float prev = 0.0f;
  for (int i = 0; i < kGridPoints; ++i) {
    const float x = grid_point(-20.0, 20.0, i);
    const float y = adp::act::Logistic::apply(x);
    const double err = std::fabs(static_cast<double>(y) - logistic_ref(static_cast<double>(x)));
    if (err > max_err) {
      max_err = err;
      worst_x = x;
    }
    max_drop = std::fmax(max_drop, static_cast<double>(prev) - static_cast<double>(y));
    out_of_range += !(std::fabs(static_cast<double>(y) - 0.5) <= 0.5 * kRangeLimit);
    prev = y;
  }
  std::printf("logistic: max abs error %.3e at x = %.7g over %d points on [-20, 20] (budget %.1e)\n", max_err,
              static_cast<double>(worst_x), kGridPoints, kBudget);
  INFO("max abs error " << max_err << " at x = " << worst_x << ", largest drop " << max_drop);
  CHECK(max_err <= kBudget);
  CHECK(max_drop <= kMaxDrop);
  CHECK(out_of_range == 0);
  CHECK(adp::act::Logistic::apply(at_run_time(0.0f)) == 0.5f);
}

TEST_CASE("act::Identity and act::Tanh apply what they name") {
  const float xs[] = {-0.0f, 0.0f, -3.25f, 1e-20f, 0.5f, 7.0f, 42.0f, std::numeric_limits<float>::infinity()};
  for (float x : xs) {
    INFO("x = " << x);
    CHECK(bits(adp::act::Identity::apply(at_run_time(x))) == bits(x));
    CHECK(bits(adp::act::Tanh::apply(at_run_time(x))) == bits(tanh_rt(x)));
  }
  static_assert(noexcept(adp::act::Identity::apply(0.0f)), "policies are noexcept");
  static_assert(noexcept(adp::act::Tanh::apply(0.0f)), "policies are noexcept");
  static_assert(noexcept(adp::act::Logistic::apply(0.0f)), "policies are noexcept");
}

TEST_CASE("detail::clamp_nan_low and clamp_nan_through: NaN, bounds, infinities") {
  using adp::detail::clamp_nan_low;
  using adp::detail::clamp_nan_through;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  CHECK(clamp_nan_low(at_run_time(nan), -2.0f, 3.0f) == -2.0f);
  CHECK(clamp_nan_low(at_run_time(-inf), -2.0f, 3.0f) == -2.0f);
  CHECK(clamp_nan_low(at_run_time(inf), -2.0f, 3.0f) == 3.0f);
  CHECK(clamp_nan_low(at_run_time(0.25f), -2.0f, 3.0f) == 0.25f);
  CHECK(clamp_nan_low(at_run_time(-2.5f), -2.0f, 3.0f) == -2.0f);
  CHECK(clamp_nan_low(at_run_time(3.5f), -2.0f, 3.0f) == 3.0f);
  // At a bound the bound itself comes back: only the sign of a zero shows it.
  CHECK(bits(clamp_nan_low(at_run_time(-0.0f), 0.0f, 1.0f)) == bits(0.0f));
  CHECK(bits(clamp_nan_low(at_run_time(0.0f), -1.0f, -0.0f)) == bits(-0.0f));
  CHECK(std::isnan(clamp_nan_through(at_run_time(nan), -1.0f, 1.0f)));
  CHECK(clamp_nan_through(at_run_time(-inf), -1.0f, 1.0f) == -1.0f);
  CHECK(clamp_nan_through(at_run_time(inf), -1.0f, 1.0f) == 1.0f);
  CHECK(clamp_nan_through(at_run_time(0.5f), -1.0f, 1.0f) == 0.5f);
}

// The integer compares a core without an FPU uses (ADP_SOFT_COMPARE,
// branchless.hpp) against the float compares: every pair of edge values
// (zeros of both signs, subnormals, the extreme normals, infinities, NaNs
// of both signs) and 4 x 10^6 random bit patterns, half of them near each
// other.
TEST_CASE("detail::soft compares give the float compares' results") {
  namespace soft = adp::detail::soft;
  const std::uint32_t edges[] = {0x00000000u, 0x80000000u, 0x00000001u, 0x80000001u, 0x007fffffu,
                                 0x807fffffu, 0x00800000u, 0x80800000u, 0x3f800000u, 0xbf800000u,
                                 0x7f7fffffu, 0xff7fffffu, 0x7f800000u, 0xff800000u, 0x7f800001u,
                                 0xff800001u, 0x7fc00000u, 0xffc00000u, 0x7fffffffu, 0xffffffffu};
  long mismatches = 0, pairs = 0;
  const auto check_pair = [&](std::uint32_t x, std::uint32_t y) {
    float a, b;
    std::memcpy(&a, &x, sizeof a);
    std::memcpy(&b, &y, sizeof b);
    a = at_run_time(a);
    b = at_run_time(b);
    ++pairs;
    mismatches += soft::greater(a, b) != (a > b);
    mismatches += soft::greater_equal(a, b) != (a >= b);
    mismatches += soft::is_finite(a) != std::isfinite(a);
  };
  for (std::uint32_t x : edges)
    for (std::uint32_t y : edges) check_pair(x, y);
  adp::test::SplitMix64 rng(0x9e3779b97f4a7c15ull);
  const auto next = [&rng] { return static_cast<std::uint32_t>(rng.next() >> 32); };
  for (int i = 0; i < 2'000'000; ++i) {
    const std::uint32_t x = next();
    check_pair(x, next());
    check_pair(x, (x + (next() & 0xffu)) ^ (next() & 0x80000000u));
  }
  INFO(pairs << " pairs");
  CHECK(mismatches == 0);
}

// The gate a core without an FPU uses (soft::gate) against the multiply by
// 0 or 1 of the others: x itself, bit for bit, when open; +0 when closed,
// which equals the product 0 * x for every finite x (whose sign it drops).
TEST_CASE("detail::soft::gate is x or +0: the multiply by 0 or 1 for a finite x") {
  namespace soft = adp::detail::soft;
  adp::test::SplitMix64 rng(0x2545f4914f6cdd1dull);
  long wrong = 0, finite = 0;
  for (int i = 0; i < 1'000'000; ++i) {
    const auto bits = static_cast<std::uint32_t>(rng.next() >> 32);
    float x;
    std::memcpy(&x, &bits, sizeof x);
    x = at_run_time(x);
    const float open = soft::gate(true, x), closed = soft::gate(false, x);
    std::uint32_t open_bits, closed_bits;
    std::memcpy(&open_bits, &open, sizeof open_bits);
    std::memcpy(&closed_bits, &closed, sizeof closed_bits);
    wrong += open_bits != bits;
    wrong += closed_bits != 0u;
    if (!std::isfinite(x)) continue;
    ++finite;
    wrong += open != 1.0f * x;
    wrong += closed != 0.0f * x;
    wrong += adp::detail::gate(false, x) != 0.0f;
    wrong += adp::detail::gate(true, x) != x;
  }
  INFO(finite << " finite of 10^6");
  CHECK(finite > 900'000);
  CHECK(wrong == 0);
}

#ifdef ADP_SIMD
// The networks evaluate layers of a multiple of four units four lanes at a
// time (mlp.hpp): each lane must be the scalar function, bit for bit.
TEST_CASE("fast_tanh on four lanes (ADP_SIMD) is the scalar fast_tanh bit for bit") {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float special[] = {0.0f, -0.0f, 1e-40f, -1e-40f, 1e-30f, 8.999f, 9.0f, 16.0f, -16.0f, 17.0f, 1e30f, inf, -inf};
  long mismatches = 0, points = 0;
  auto check4 = [&](float a, float b, float c, float d) {
    const adp::f32x4 y = adp::fast_tanh(adp::f32x4{at_run_time(a), at_run_time(b), at_run_time(c), at_run_time(d)});
    const float x[4] = {a, b, c, d};
    for (int k = 0; k < 4; ++k) mismatches += bits(y[k]) != bits(tanh_rt(x[k]));
    points += 4;
  };
  for (int i = 0; i + 3 < kGridPoints; i += 4)
    check4(grid_point(-20.0, 20.0, i), grid_point(-20.0, 20.0, i + 1), grid_point(-20.0, 20.0, i + 2),
           grid_point(-20.0, 20.0, i + 3));
  for (float s : special) check4(s, -s, 0.5f * s, s);
  const adp::f32x4 yn = adp::fast_tanh(adp::f32x4{nan, 1.0f, -nan, -1.0f});
  CHECK(std::isnan(yn[0]));
  CHECK(std::isnan(yn[2]));
  CHECK(bits(yn[1]) == bits(tanh_rt(1.0f)));
  CHECK(bits(adp::act::Logistic::apply(adp::f32x4{0.0f, 1.0f, -3.0f, 40.0f})[2]) ==
        bits(adp::act::Logistic::apply(at_run_time(-3.0f))));
  INFO(mismatches << " of " << points << " lanes differ from the scalar result");
  CHECK(mismatches == 0);
}
#endif
