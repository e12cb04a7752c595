// labels: unit
// The emulated NOR flash (hal/include/adp/hal/emulated_nor.hpp through the
// host model, sim/include/adp/sim/nor_flash.hpp) and the A/B slot store
// over it (app/include/adp/app/slot_store.hpp): NOR semantics, torn
// operations, slot states, selection by sequence, fallback on a flipped
// bit, and none valid.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>
#include <vector>

#include "adp/app/slot_store.hpp"
#include "adp/blob_layout.hpp"
#include "adp/sim/nor_flash.hpp"

namespace {

using adp::app::SlotState;
using adp::sim::NorFlashModel;
using Store = adp::app::SlotStore<NorFlashModel::Device>;
using Bytes = std::vector<std::uint8_t>;

Bytes payload(std::size_t n, std::uint8_t seed) {
  Bytes b(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = static_cast<std::uint8_t>(seed + 31 * i);
  return b;
}

bool write_slot(Store& s, std::size_t slot, const Bytes& data, std::uint32_t sequence) {
  if (!s.erase(slot)) return false;
  for (std::size_t at = 0; at < data.size(); at += 128)
    if (!s.write(slot, at, data.data() + at, std::min<std::size_t>(128, data.size() - at))) return false;
  return s.commit(slot, sequence, static_cast<std::uint32_t>(data.size()));
}

}  // namespace

TEST_CASE("NOR semantics: erase sets 0xFF, a program only clears bits, and says so") {
  NorFlashModel f;
  auto& d = f.device();
  CHECK(adp::hal::is_slot_store<NorFlashModel::Device>::value);
  REQUIRE(d.erase(0, 0));
  for (std::size_t i = 0; i < 4096; ++i) REQUIRE(d.read(0).data[i] == 0xFF);
  const std::uint8_t a[4] = {0x0F, 0xF0, 0x55, 0xAA};
  CHECK(d.program(0, 8, a, 4));
  CHECK(std::memcmp(d.read(0).data + 8, a, 4) == 0);
  // Programming ones over zeros does nothing, and the read-back says so.
  const std::uint8_t b[4] = {0xFF, 0xFF, 0xFF, 0x00};
  CHECK_FALSE(d.program(0, 8, b, 4));
  const std::uint8_t expect[4] = {0x0F, 0xF0, 0x55, 0x00};
  CHECK(std::memcmp(d.read(0).data + 8, expect, 4) == 0);
  // Misaligned, too long, or out of the slot: refused without effect.
  CHECK_FALSE(d.program(0, 2, a, 4));
  CHECK_FALSE(d.program(0, 0, a, 3));
  Bytes big(260, 0);
  CHECK_FALSE(d.program(0, 0, big.data(), big.size()));
  CHECK_FALSE(d.program(0, 16384 - 2, a, 4));
  CHECK_FALSE(d.erase(2, 0));
  CHECK_FALSE(d.erase(0, 4));
  CHECK(d.operations() == 3u);  // the erase and the two programs that ran; refused calls do not count
}

TEST_CASE("a torn operation does part of its work, then the power is off until it comes back") {
  NorFlashModel f;
  auto& d = f.device();
  const Bytes zeros(256, 0);
  REQUIRE(d.erase(0, 0));
  SECTION("a program torn at word 10: words 0..9 done, word 10 partly, the rest untouched") {
    d.arm_cut(0, 10);
    CHECK_FALSE(d.program(0, 0, zeros.data(), zeros.size()));
    CHECK_FALSE(f.powered());
    for (std::size_t i = 0; i < 40; ++i) CHECK(d.read(0).data[i] == 0);
    std::uint32_t w;
    std::memcpy(&w, d.read(0).data + 40, 4);
    CHECK(w != 0u);
    CHECK(w != 0xFFFFFFFFu);
    for (std::size_t i = 44; i < 256; ++i) CHECK(d.read(0).data[i] == 0xFF);
    // Off: nothing happens until the power returns.
    CHECK_FALSE(d.erase(0, 0));
    CHECK(d.read(0).data[0] == 0);
    f.power_on();
    CHECK(d.erase(0, 0));
    CHECK(d.read(0).data[0] == 0xFF);
  }
  SECTION("an erase torn at word 100: the sector partly erased") {
    REQUIRE(d.program(0, 0, zeros.data(), 256));
    REQUIRE(d.program(0, 256, zeros.data(), 256));
    d.arm_cut(0, 100);
    CHECK_FALSE(d.erase(0, 0));
    for (std::size_t i = 0; i < 400; ++i) CHECK(d.read(0).data[i] == 0xFF);
    std::uint32_t w;
    std::memcpy(&w, d.read(0).data + 400, 4);
    CHECK(w != 0u);
    CHECK(w != 0xFFFFFFFFu);
    CHECK(d.read(0).data[404] == 0);
  }
  SECTION("tear none and tear complete") {
    d.arm_cut(0, NorFlashModel::Device::kTearNone);
    CHECK_FALSE(d.program(0, 0, zeros.data(), 8));
    CHECK(d.read(0).data[0] == 0xFF);
    f.power_on();
    d.arm_cut(0, NorFlashModel::Device::kTearComplete);
    CHECK_FALSE(d.program(0, 0, zeros.data(), 8));
    CHECK(d.read(0).data[7] == 0);
  }
}

TEST_CASE("slot states: empty, incomplete, valid, corrupt") {
  NorFlashModel f;
  Store s(f.device());
  CHECK(s.inspect(0).state == SlotState::Empty);
  const Bytes p = payload(2332, 3);
  REQUIRE(s.erase(0));
  REQUIRE(s.write(0, 0, p.data(), 128));
  CHECK(s.inspect(0).state == SlotState::Empty);  // the header is still erased
  REQUIRE(write_slot(s, 0, p, 5));
  auto info = s.inspect(0);
  CHECK(info.state == SlotState::Valid);
  CHECK(info.sequence == 5u);
  CHECK(info.length == p.size());
  CHECK(std::memcmp(s.payload(0).data, p.data(), p.size()) == 0);
  // A memory never erased (QEMU's RAM at power-on) is incomplete, not valid.
  NorFlashModel zeroed(NorFlashModel::kMps2, 0x00);
  Store z(zeroed.device());
  CHECK(z.inspect(0).state == SlotState::Incomplete);
  CHECK(z.select().candidates == 0);
}

TEST_CASE("boot takes the newest valid slot; a flipped bit in it falls back to the other and says so") {
  NorFlashModel f;
  Store s(f.device());
  const Bytes a = payload(2332, 1), b = payload(2332, 2);
  REQUIRE(write_slot(s, 0, a, 1));
  REQUIRE(write_slot(s, 1, b, 2));
  auto sel = s.select();
  REQUIRE(sel.candidates == 2);
  CHECK(sel.order[0] == 1);
  CHECK(sel.order[1] == 0);
  CHECK_FALSE(sel.fell_back);
  CHECK(s.next_sequence() == 3u);

  SECTION("a bit of the payload") {
    f.memory()[16384 + Store::kHeaderBytes + 700] ^= 0x10u;
    sel = s.select();
    CHECK(sel.slots[1].state == SlotState::Corrupt);
    CHECK(sel.slots[1].sequence_known);
    CHECK(sel.order[0] == 0);
    CHECK(sel.fell_back);
  }
  SECTION("a bit of the header (its CRC fails: the sequence is not trusted)") {
    f.memory()[16384 + 8] ^= 0x01u;
    sel = s.select();
    CHECK(sel.slots[1].state == SlotState::Corrupt);
    CHECK_FALSE(sel.slots[1].sequence_known);
    CHECK(sel.order[0] == 0);
    CHECK(sel.fell_back);
  }
  SECTION("a bit of the older slot: the newer boots, no fallback") {
    f.memory()[Store::kHeaderBytes + 5] ^= 0x01u;
    sel = s.select();
    CHECK(sel.order[0] == 1);
    CHECK(sel.candidates == 1);
    CHECK_FALSE(sel.fell_back);
  }
  SECTION("both: nothing boots") {
    f.memory()[Store::kHeaderBytes + 5] ^= 0x01u;
    f.memory()[16384 + Store::kHeaderBytes + 5] ^= 0x01u;
    sel = s.select();
    CHECK(sel.candidates == 0);
    CHECK(sel.fell_back);
  }
}

TEST_CASE("sequences compare modulo 2^32") {
  CHECK(adp::app::newer(1u, 0xFFFFFFFFu));
  CHECK_FALSE(adp::app::newer(0xFFFFFFFFu, 1u));
  NorFlashModel f;
  Store s(f.device());
  REQUIRE(write_slot(s, 0, payload(100, 1), 0xFFFFFFFFu));
  REQUIRE(write_slot(s, 1, payload(100, 2), s.next_sequence()));
  CHECK(s.inspect(1).sequence == 1u);  // 0 is skipped
  CHECK(s.select().order[0] == 1);
}
