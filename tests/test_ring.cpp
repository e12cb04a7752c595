// labels: unit
// The single-producer single-consumer ring (app/include/adp/app/spsc_ring.hpp)
// between the tick's interrupt and the main loop: order, capacity, drops
// counted and never blocking, concurrent use from two threads, and the
// telemetry link at its budgeted rate against consumers slower than the
// UART, to show the margin the budget leaves.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <thread>
#include <vector>

#include "adp/app/realtime.hpp"
#include "adp/app/spsc_ring.hpp"
#include "adp/telemetry.hpp"

using adp::app::SpscRing;

TEST_CASE("the ring keeps order, holds N - 1 and counts what it drops") {
  SpscRing<int, 8> r;
  CHECK(r.empty());
  CHECK(SpscRing<int, 8>::kCapacity == 7);
  for (int i = 0; i < 7; ++i) CHECK(r.push(i));
  CHECK_FALSE(r.push(99));
  CHECK_FALSE(r.push(100));
  CHECK(r.dropped() == 2u);
  CHECK(r.size() == 7);
  int v = -1;
  for (int i = 0; i < 7; ++i) {
    REQUIRE(r.pop(v));
    CHECK(v == i);
  }
  CHECK_FALSE(r.pop(v));
  // Wrapping the indices many times over.
  for (int i = 0; i < 100000; ++i) {
    REQUIRE(r.push(i));
    REQUIRE(r.pop(v));
    REQUIRE(v == i);
  }
  // publish(false) writes the slot but publishes nothing and drops nothing.
  r.slot() = 5;
  CHECK_FALSE(r.publish(false));
  CHECK(r.empty());
  CHECK(r.dropped() == 2u);
}

TEST_CASE("one producer thread and one consumer thread: every value once, in order, drops counted") {
  SpscRing<std::uint32_t, 64> r;
  constexpr std::uint32_t kValues = 2000000;
  std::atomic<bool> done{false};
  std::uint32_t published = 0;
  std::thread producer([&] {
    for (std::uint32_t i = 0; i < kValues; ++i) published += r.push(i);
    done = true;
  });
  std::uint32_t last = 0, got = 0;
  bool ordered = true;
  for (;;) {
    std::uint32_t v;
    if (r.pop(v)) {
      ordered = ordered && (got == 0 || v > last);
      last = v;
      ++got;
    } else if (done) {
      if (r.empty()) break;
    }
  }
  producer.join();
  CHECK(ordered);
  CHECK(got == published);
  CHECK(got + r.dropped() == kValues);
}

namespace {

// The telemetry path in virtual time: a tick every `period` s publishes a
// record every `decimation` ticks into the 16-slot ring (as the
// Application's); the main loop moves a record into the UART's 1024-byte
// buffer when it has room for a whole frame; the UART sends `bytes_per_s`.
// Returns the records dropped over `ticks`.
std::uint32_t simulate(std::uint32_t ticks, double period, std::uint32_t decimation, double bytes_per_s) {
  SpscRing<adp::Telemetry<2, 1>, 16> ring;
  const double frame = static_cast<double>(adp::app::telemetry_wire_bytes<2, 1>());
  double buffered = 0.0;  // bytes waiting in the UART's buffer
  for (std::uint32_t k = 0; k < ticks; ++k) {
    ring.slot().tick = k;
    ring.publish(k % decimation == decimation - 1);
    // Until the next tick: the main loop frames what fits, the UART drains.
    buffered = buffered > bytes_per_s * period ? buffered - bytes_per_s * period : 0.0;
    while (!ring.empty() && buffered + frame <= 1024.0) {
      ring.pop();
      buffered += frame;
    }
  }
  return ring.dropped();
}

}  // namespace

TEST_CASE("at the budgeted rate the link drops nothing over 10^5 ticks; the margin is what the budget left") {
  const double line = 115200.0 / 10.0;  // bytes/s at 8N1
  const std::size_t frame = adp::app::telemetry_wire_bytes<2, 1>();
  // Example 1's rate and decimation, and the stress mode's 10 kHz at the
  // smallest decimation the budget allows.
  struct Case {
    const char* name;
    float period;
    std::uint32_t decimation;
  };
  const auto stress = adp::app::link_budget(frame, 1e-4f, 1u, 115200u);
  for (const Case c : {Case{"example1 20 Hz", 0.05f, 1u}, Case{"stress 10 kHz", 1e-4f, stress.min_decimation}}) {
    const auto b = adp::app::link_budget(frame, c.period, c.decimation, 115200u);
    REQUIRE(b.fits);
    CHECK(simulate(100000, c.period, c.decimation, line) == 0u);
    // The slowest consumer that still drops nothing: the margin.
    double slow = 1.0;
    while (slow < 1000.0 && simulate(100000, c.period, c.decimation, line / (slow * 1.05)) == 0u) slow *= 1.05;
    const double needed = b.frames_per_second * static_cast<double>(frame);
    std::printf(
        "ring at the budgeted rate (%s): %g frames/s of %zu bytes = %.0f bytes/s of %.0f on the line "
        "(%.0f%%); drops start with a consumer %.2fx slower than the UART\n",
        c.name, static_cast<double>(b.frames_per_second), frame, needed, line, 100.0 * needed / line, slow);
    CHECK(slow >= 1.05);
    // Beyond the budget's rate it does drop: the check can fail.
    CHECK(simulate(100000, c.period, c.decimation, line / (slow * 1.2)) > 0u);
  }
}
