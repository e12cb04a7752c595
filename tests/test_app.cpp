// labels: unit
// The real-time application (app/include/adp/app/application.hpp) on the
// host board: boot from the slot store, the parameter switch at a tick
// boundary (latched faults kept, running cost restarted), the tick's own
// deadline checks, the update protocol and every way it can be refused
// (running parameters untouched), the real-time settings check, telemetry
// decimation and overflow, the watchdog's gate, the stress mode.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "adp/app/application.hpp"
#include "adp/app/realtime.hpp"
#include "adp/fault.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "support/app_host.hpp"
#include "support/reference_params.hpp"

namespace {

using adp::FaultCode;
using adp::PaperShape;
using adp::Params;
using adp::app::link::Ack;
using adp::app::link::Result;
using adp::app::link::Type;
using Host = adp::test::AppHost<PaperShape>;
using Bytes = std::vector<std::uint8_t>;

Params<PaperShape> params(std::uint32_t seed) {
  return adp::test::reference_params<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, seed);
}
Bytes blob(std::uint32_t seed) { return adp::test::reference_blob(params(seed)); }
template <class F>
Bytes blob_with(std::uint32_t seed, F&& change) {
  auto p = params(seed);
  change(p);
  return adp::test::reference_blob(p);
}

// The running parameters, as bytes, to see that nothing touched them.
Bytes running(const Host& h) {
  const auto& p = h.app->controller().params();
  Bytes b(sizeof p);
  std::memcpy(b.data(), &p, sizeof p);
  return b;
}

// A host with blob A (seed 7) provisioned over the link and running.
struct Provisioned {
  adp::sim::NorFlashModel flash;
  Host h{flash};
  Provisioned() {
    h.boot();
    const Ack a = h.update(blob(7));
    REQUIRE(a.result == 0u);
    h.board.state[0] = 0.5f;
    h.board.state[1] = -0.25f;
    h.tick();
  }
};

}  // namespace

TEST_CASE("an empty store boots disarmed at the boot period, says hello, and takes parameters over the link") {
  adp::sim::NorFlashModel flash;
  Host h(flash);
  h.boot();
  CHECK_FALSE(h.app->controller().armed());
  CHECK(h.app->boot_status() == adp::blob::Status::NotLoaded);
  CHECK(h.board.period == adp::app::period_counts(adp::app::kBootPeriod, 25000000u));
  REQUIRE(h.count(Type::Hello) == 1);
  const auto hello = adp::app::link::Hello::decode(h.frames[0].payload.data());
  CHECK(hello.record_bytes == sizeof(adp::Telemetry<2, 1>));
  CHECK(hello.dims[2] == 8);
  for (int k = 0; k < 3; ++k) h.tick();
  CHECK(h.board.command[0] == 0.0f);  // neutral while disarmed

  const std::uint32_t ticks_before = h.app->ticks();
  const Ack a = h.update(blob(7));
  CHECK(a.result == 0u);
  CHECK(a.value == 1u);  // the first sequence
  CHECK(h.app->controller().armed());
  CHECK(h.app->active_sequence() == 1u);
  CHECK(h.board.period == adp::app::period_counts(0.05f, 25000000u));  // the blob's sample period
  CHECK(h.app->ticks() > ticks_before);

  // A reboot finds the committed slot.
  h.reboot();
  CHECK(h.app->controller().armed());
  CHECK(h.app->active_slot() == 0);
  CHECK(h.app->boot_status() == adp::blob::Status::Ok);
}

TEST_CASE("the switch happens at a tick boundary, keeps latched faults and restarts the running cost") {
  Provisioned p;
  Host& h = p.h;
  for (int k = 0; k < 10; ++k) h.tick();
  // A NaN reading latches NonFiniteState (held: it selects the neutral command).
  h.board.state[0] = std::numeric_limits<float>::quiet_NaN();
  h.tick();
  REQUIRE(h.app->controller().fault() == FaultCode::NonFiniteState);
  h.board.state[0] = 0.5f;
  h.tick();
  REQUIRE(h.app->controller().fault() == FaultCode::NonFiniteState);  // fault_clear = 5 quiet ticks

  // Update to B while the fault holds: the switch does not clear it.
  const Bytes before = running(h);
  h.frames.clear();
  const Ack a = h.update(blob(8));
  REQUIRE(a.result == 0u);
  CHECK(running(h) != before);
  CHECK(h.app->active_sequence() == 2u);
  CHECK(h.app->controller().fault() == FaultCode::NonFiniteState);
  // The tick after the switch: its running cost is its own utility alone.
  adp::Telemetry<2, 1> rec{};
  bool found = false;
  for (const auto& f : h.frames)
    if (f.type == static_cast<std::uint8_t>(Type::Telemetry) && f.payload.size() == sizeof rec) {
      std::memcpy(&rec, f.payload.data(), sizeof rec);
      if (rec.tick == h.app->switch_tick()) {
        found = true;
        CHECK(rec.running_cost == rec.utility);
        CHECK(rec.fault == static_cast<std::uint32_t>(FaultCode::NonFiniteState));
      }
    }
  CHECK(found);
  // It clears as it would have: after fault_clear quiet ticks in all.
  int quiet = 0;
  while (h.app->controller().fault() != FaultCode::None && quiet < 20) {
    h.tick();
    ++quiet;
  }
  CHECK(h.app->controller().fault() == FaultCode::None);
  CHECK(quiet <= 5);
}

TEST_CASE("a tick more than 1% off its period, or an interrupt over half the period, is a deadline miss") {
  Provisioned p;
  Host& h = p.h;
  const std::uint32_t period = h.board.period;
  for (int k = 0; k < 5; ++k) h.tick();
  CHECK(h.app->status().deadline_misses == 0u);
  h.tick(period + period / 200);  // 0.5% late: within the tolerance
  CHECK(h.app->status().deadline_misses == 0u);
  h.tick(period + period / 50);  // 2% late
  CHECK(h.app->status().late_ticks == 1u);
  CHECK(h.app->status().deadline_misses == 1u);
  CHECK(h.app->controller().fault() == FaultCode::DeadlineMiss);
  h.tick(period - period / 50);  // early counts too (relative to the late one)
  CHECK(h.app->status().late_ticks == 2u);

  // An interrupt that runs longer than half the period: seen at the next
  // tick, which itself comes on time.
  for (int k = 0; k < 10; ++k) h.tick();
  const std::uint32_t misses = h.app->status().deadline_misses, late = h.app->status().late_ticks;
  const std::uint32_t t = h.board.clock + period;
  h.board.clock = t;
  h.board.counts_per_reading = period / 4;  // each of the tick's four clock readings moves it a quarter period
  h.app->on_tick();
  h.board.counts_per_reading = 0;
  h.board.clock = t + period;
  h.app->on_tick();
  CHECK(h.app->status().overruns == 1u);
  CHECK(h.app->status().late_ticks == late);
  CHECK(h.app->status().deadline_misses == misses + 1u);
}

TEST_CASE("a refused or interrupted update leaves the running parameters untouched and says why") {
  Provisioned p;
  Host& h = p.h;
  const Bytes before = running(h);
  const Bytes b = blob(8);

  SECTION("a blob for another shape is refused at its first chunk, before it is written") {
    using Wide = adp::Shape<2, 1, 16, 16, 12>;
    const Bytes w =
        adp::test::reference_blob(adp::test::reference_params<Wide>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, 3u));
    const Ack a = h.update(w);
    CHECK(a.acked == static_cast<std::uint8_t>(Type::UpdateChunk));
    CHECK(a.result == static_cast<std::uint8_t>(Result::Refused));
    CHECK(a.detail == static_cast<std::uint8_t>(adp::blob::Status::ShapeMismatch));
  }
  SECTION("a wrong CRC is refused at the commit") {
    h.frames.clear();
    h.send(Type::UpdateBegin, Host::begin_payload(b, 0x12345678u));
    for (std::size_t at = 0; at < b.size(); at += 128)
      h.send(Type::UpdateChunk, Host::chunk_payload(b, at, std::min<std::size_t>(128, b.size() - at)));
    h.send(Type::UpdateCommit);
    REQUIRE(h.ack(Type::UpdateCommit));
    CHECK(h.ack(Type::UpdateCommit)->result == static_cast<std::uint8_t>(Result::BadCrc));
  }
  SECTION("a corrupted byte that keeps the blob's own CRC wrong is refused by blob::load") {
    Bytes bad = b;
    bad[100] ^= 0x40u;  // the announced CRC is of the bad bytes, the blob's own is not
    const Ack a = h.update(bad);
    CHECK(a.result == static_cast<std::uint8_t>(Result::Refused));
    CHECK(a.detail == static_cast<std::uint8_t>(adp::blob::Status::BadCrc));
  }
  SECTION("chunks out of order are refused, with the offset expected") {
    h.frames.clear();
    h.send(Type::UpdateBegin, Host::begin_payload(b, adp::blob::crc32(b.data(), b.size())));
    h.send(Type::UpdateChunk, Host::chunk_payload(b, 128, 128));
    REQUIRE(h.ack(Type::UpdateChunk));
    CHECK(h.ack(Type::UpdateChunk)->result == static_cast<std::uint8_t>(Result::OutOfOrder));
    CHECK(h.ack(Type::UpdateChunk)->value == 0u);
    h.send(Type::UpdateCommit);
    CHECK(h.ack(Type::UpdateCommit)->result == static_cast<std::uint8_t>(Result::Incomplete));
  }
  SECTION("an oversize chunk or blob is refused") {
    h.frames.clear();
    h.send(Type::UpdateBegin, Host::begin_payload(Bytes(20000), 0u));
    CHECK(h.ack(Type::UpdateBegin)->result == static_cast<std::uint8_t>(Result::TooLarge));
    const Bytes small(b.begin(), b.begin() + 64);
    h.send(Type::UpdateBegin, Host::begin_payload(small, adp::blob::crc32(small.data(), small.size())));
    // 128 bytes at offset 0 of a 64-byte blob: past the announced size.
    h.send(Type::UpdateChunk, Host::chunk_payload(b, 0, 128));
    REQUIRE(h.ack(Type::UpdateChunk));
    CHECK(h.ack(Type::UpdateChunk)->result == static_cast<std::uint8_t>(Result::Oversize));
    // A chunk of more than 128 bytes does not fit the receiver's frame: it
    // is dropped as too long and counted.
    const std::uint32_t errors = h.app->status().link_errors;
    h.frames.clear();
    h.receive(Host::encode(Type::UpdateChunk, Bytes(4 + 129, 0x11u)));
    CHECK(h.app->status().link_errors == errors + 1u);
    CHECK_FALSE(h.ack(Type::UpdateChunk));
  }
  SECTION("an update that stops half way, or is aborted, changes nothing") {
    h.frames.clear();
    h.send(Type::UpdateBegin, Host::begin_payload(b, adp::blob::crc32(b.data(), b.size())));
    h.send(Type::UpdateChunk, Host::chunk_payload(b, 0, 128));
    for (int k = 0; k < 50; ++k) h.tick();
    h.send(Type::UpdateAbort);
    CHECK(h.ack(Type::UpdateAbort)->result == 0u);
    h.send(Type::UpdateCommit);
    CHECK(h.ack(Type::UpdateCommit)->result == static_cast<std::uint8_t>(Result::NoUpdate));
  }
  SECTION("garbage on the link never becomes a command") {
    std::uint32_t lcg = 99u;
    Bytes junk(5000);
    for (auto& x : junk) x = static_cast<std::uint8_t>((lcg = lcg * 1664525u + 1013904223u) >> 24);
    for (std::size_t at = 0; at < junk.size(); at += 64) {
      h.receive(Bytes(junk.begin() + static_cast<long>(at),
                      junk.begin() + static_cast<long>(std::min(at + 64, junk.size()))));
      h.tick();
    }
    CHECK(h.app->status().link_errors > 0u);
  }
  CHECK(running(h) == before);
  CHECK(h.app->active_sequence() == 1u);
  CHECK(h.app->controller().armed());
  CHECK(h.app->status().deadline_misses == 0u);
  // The slot that runs is still the one that boots.
  h.reboot();
  CHECK(running(h) == before);
}

TEST_CASE("a blob whose real-time settings this firmware cannot run is refused") {
  Provisioned p;
  Host& h = p.h;
  const Bytes before = running(h);
  SECTION("another baud rate") {
    const Ack a = h.update(blob_with(8, [](auto& q) { q.real_time[adp::kLinkBaud] = 9600.0f; }));
    CHECK(a.result == static_cast<std::uint8_t>(Result::BadRealTime));
    CHECK(a.detail == static_cast<std::uint8_t>(adp::app::RealTimeCheck::BadBaud));
  }
  SECTION("telemetry the line cannot carry") {
    const Ack a = h.update(blob_with(8, [](auto& q) { q.real_time[adp::kSamplePeriod] = 0.001f; }));
    CHECK(a.result == static_cast<std::uint8_t>(Result::BadRealTime));
    CHECK(a.detail == static_cast<std::uint8_t>(adp::app::RealTimeCheck::OverBudget));
  }
  SECTION("a period out of range, a decimation that is not a count") {
    CHECK(h.update(blob_with(8, [](auto& q) { q.real_time[adp::kSamplePeriod] = 20.0f; })).detail ==
          static_cast<std::uint8_t>(adp::app::RealTimeCheck::BadPeriod));
    CHECK(h.update(blob_with(8, [](auto& q) { q.real_time[adp::kTelemetryDecimation] = 1.5f; })).detail ==
          static_cast<std::uint8_t>(adp::app::RealTimeCheck::BadDecimation));
  }
  CHECK(running(h) == before);
}

TEST_CASE("the link budget is sized from the record as built") {
  const std::size_t frame = adp::app::telemetry_wire_bytes<2, 1>();
  CHECK(frame == adp::app::frame::wire_bytes(sizeof(adp::Telemetry<2, 1>)));
  // Example 1 at 20 Hz: every tick fits; 1 kHz of full frames does not.
  const auto at20 = adp::app::link_budget(frame, 0.05f, 1u, 115200u);
  CHECK(at20.fits);
  const auto at1k = adp::app::link_budget(frame, 0.001f, 1u, 115200u);
  CHECK_FALSE(at1k.fits);
  REQUIRE(at1k.min_decimation > 1u);
  CHECK(adp::app::link_budget(frame, 0.001f, at1k.min_decimation, 115200u).fits);
  CHECK_FALSE(adp::app::link_budget(frame, 0.001f, at1k.min_decimation - 1u, 115200u).fits);
}

TEST_CASE("telemetry: one frame every decimation ticks; a full ring drops and counts, the tick never waits") {
  adp::sim::NorFlashModel flash;
  Host h(flash);
  h.boot();
  REQUIRE(h.update(blob_with(7, [](auto& q) { q.real_time[adp::kTelemetryDecimation] = 3.0f; })).result == 0u);
  h.frames.clear();
  const std::size_t before = h.count(Type::Telemetry);
  for (int k = 0; k < 30; ++k) h.tick();
  CHECK(h.count(Type::Telemetry) - before == 10);
  // The main loop stops (no step): the ring holds 15 and drops the rest.
  const std::uint32_t dropped = h.app->status().frames_dropped;
  for (int k = 0; k < 60; ++k) {
    h.board.clock += h.board.period;
    h.app->on_tick();
  }
  CHECK(h.app->status().frames_dropped - dropped == 20u - 15u);
  h.step();
  CHECK(h.app->status().deadline_misses == 0u);
}

TEST_CASE("the watchdog is fed only after the tick has run since the last feed") {
  Provisioned p;
  Host& h = p.h;
  const std::uint64_t feeds = h.board.feeds;
  for (int k = 0; k < 5; ++k) h.tick();
  CHECK(h.board.feeds > feeds);
  const std::uint64_t fed = h.board.feeds;
  // The main loop runs on, the tick does not.
  for (int k = 0; k < 20; ++k) {
    h.board.clock += h.board.period;
    h.step();
  }
  CHECK(h.board.feeds == fed);
  h.tick();
  CHECK(h.board.feeds == fed + 1u);
  CHECK(h.board.watchdog_timeout == adp::app::kWatchdogPeriods * h.board.period);
}

TEST_CASE("the stress mode runs the same parameters at its own period, with the decimation the link carries") {
  adp::sim::NorFlashModel flash;
  {
    Host h(flash);
    h.boot();
    REQUIRE(h.update(blob(7)).result == 0u);
  }
  Host h(flash);
  Host::App::Options o;
  o.stress_period = 1e-4f;
  h.boot(o);
  CHECK(h.app->controller().armed());
  CHECK(h.board.period == 2500u);
  const auto b = adp::app::link_budget(adp::app::telemetry_wire_bytes<2, 1>(), 1e-4f, 1u, 115200u);
  CHECK(h.app->decimation() == b.min_decimation);
  CHECK(adp::app::link_budget(adp::app::telemetry_wire_bytes<2, 1>(), 1e-4f, h.app->decimation(), 115200u).fits);
}

TEST_CASE("an update goes through while the clock moves between readings, and times out after a silence") {
  adp::sim::NorFlashModel flash;
  Host h(flash);
  h.boot();
  h.board.counts_per_reading = 7;  // every clock reading moves it on
  const Ack a = h.update(blob(7));
  CHECK(a.result == 0u);
  CHECK(h.app->controller().armed());

  const Bytes b = blob(8);
  h.frames.clear();
  h.send(Type::UpdateBegin, Host::begin_payload(b, adp::blob::crc32(b.data(), b.size())));
  REQUIRE(h.ack(Type::UpdateBegin)->result == 0u);
  // 79 s of silence: still waiting; past 80 s: abandoned, and said so.
  const std::uint32_t second = 25000000u;
  for (int s = 0; s < 79; ++s) {
    h.board.clock += second;
    h.step();
  }
  CHECK_FALSE(h.ack(Type::UpdateAbort));
  for (int s = 0; s < 2; ++s) {
    h.board.clock += second;
    h.step();
  }
  REQUIRE(h.ack(Type::UpdateAbort));
  CHECK(h.ack(Type::UpdateAbort)->result == static_cast<std::uint8_t>(Result::Timeout));
  h.send(Type::UpdateChunk, Host::chunk_payload(b, 0, 128));
  CHECK(h.ack(Type::UpdateChunk)->result == static_cast<std::uint8_t>(Result::NoUpdate));
  CHECK(h.app->active_sequence() == 1u);
}
