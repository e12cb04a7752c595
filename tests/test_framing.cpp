// labels: unit
// The serial link's framing (app/include/adp/app/crc16.hpp, cobs.hpp,
// frame.hpp): CRC-16/CCITT-FALSE and COBS against their published vectors,
// frames round trip, and the decoder survives what a serial line does to
// bytes (noise, cuts, a receiver joining mid-frame) without a false frame.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "adp/app/cobs.hpp"
#include "adp/app/crc16.hpp"
#include "adp/app/frame.hpp"

namespace {

using Bytes = std::vector<std::uint8_t>;
namespace cobs = adp::app::cobs;
namespace frame = adp::app::frame;

Bytes encode_cobs(const Bytes& in) {
  Bytes out(cobs::max_encoded(in.size()));
  out.resize(cobs::encode(in.data(), in.size(), out.data()));
  return out;
}

Bytes wire(std::uint8_t type, std::uint16_t seq, const Bytes& payload) {
  Bytes scratch(frame::kHeaderBytes + payload.size() + frame::kCrcBytes);
  Bytes out(frame::wire_bytes(payload.size()));
  out.resize(frame::encode(type, seq, payload.data(), payload.size(), scratch.data(), out.data()));
  return out;
}

}  // namespace

TEST_CASE("CRC-16/CCITT-FALSE gives the catalogue's check value") {
  const std::string check = "123456789";
  CHECK(adp::app::crc16(reinterpret_cast<const std::uint8_t*>(check.data()), check.size()) == 0x29B1u);
  CHECK(adp::app::crc16(nullptr, 0) == 0xFFFFu);
}

TEST_CASE("COBS encodes the published examples and decodes them back") {
  // Cheshire and Baker's examples (as listed on the COBS reference page).
  const std::vector<std::pair<Bytes, Bytes>> cases = {
      {{0x00}, {0x01, 0x01}},
      {{0x00, 0x00}, {0x01, 0x01, 0x01}},
      {{0x00, 0x11, 0x00}, {0x01, 0x02, 0x11, 0x01}},
      {{0x11, 0x22, 0x00, 0x33}, {0x03, 0x11, 0x22, 0x02, 0x33}},
      {{0x11, 0x22, 0x33, 0x44}, {0x05, 0x11, 0x22, 0x33, 0x44}},
      {{0x11, 0x00, 0x00, 0x00}, {0x02, 0x11, 0x01, 0x01, 0x01}},
  };
  for (const auto& [raw, enc] : cases) {
    CHECK(encode_cobs(raw) == enc);
    Bytes back(enc.size());
    const long n = cobs::decode(enc.data(), enc.size(), back.data());
    REQUIRE(n == static_cast<long>(raw.size()));
    back.resize(static_cast<std::size_t>(n));
    CHECK(back == raw);
  }
  // 254 non-zero bytes: one full block, then the trailing code.
  Bytes full(254);
  for (std::size_t i = 0; i < full.size(); ++i) full[i] = static_cast<std::uint8_t>(1 + i % 255);
  const Bytes e = encode_cobs(full);
  CHECK(e.size() == 256);
  CHECK(e.front() == 0xFF);
  CHECK(e.back() == 0x01);
  for (std::uint8_t b : e) CHECK(b != 0u);
}

TEST_CASE("COBS round trips random data of every length up to three blocks, with no zero byte on the wire") {
  std::mt19937 rng(5);
  for (std::size_t len = 0; len <= 800; len += (len < 300 ? 1 : 37)) {
    Bytes raw(len);
    for (auto& b : raw) b = static_cast<std::uint8_t>(rng() % 4 == 0 ? 0 : rng());
    const Bytes e = encode_cobs(raw);
    CHECK(e.size() <= cobs::max_encoded(len));
    for (std::uint8_t b : e) REQUIRE(b != 0u);
    Bytes back(e.size());
    const long n = cobs::decode(e.data(), e.size(), back.data());
    REQUIRE(n == static_cast<long>(len));
    back.resize(len);
    CHECK(back == raw);
  }
  // In place, as the frame decoder uses it.
  Bytes raw = {1, 0, 2, 0, 0, 3};
  Bytes e = encode_cobs(raw);
  const long n = cobs::decode(e.data(), e.size(), e.data());
  REQUIRE(n == 6);
  CHECK(Bytes(e.begin(), e.begin() + 6) == raw);
}

TEST_CASE("COBS refuses a zero inside, or a code running past the end") {
  Bytes out(8);
  const Bytes zero = {0x02, 0x00, 0x01};
  CHECK(cobs::decode(zero.data(), zero.size(), out.data()) == -1);
  const Bytes past = {0x05, 0x11, 0x22};
  CHECK(cobs::decode(past.data(), past.size(), out.data()) == -1);
}

TEST_CASE("a frame round trips through the decoder with its type, sequence and payload") {
  frame::Decoder<64> d;
  const Bytes payload = {0, 1, 2, 0, 255, 0};
  const Bytes w = wire(0x42, 0xBEEF, payload);
  CHECK(w.size() <= frame::wire_bytes(payload.size()));
  CHECK(w.back() == 0u);
  int got = 0;
  for (std::uint8_t b : w) got += d.feed(b);
  REQUIRE(got == 1);
  CHECK(d.type() == 0x42);
  CHECK(d.sequence() == 0xBEEF);
  CHECK(Bytes(d.payload(), d.payload() + d.size()) == payload);
  // An empty payload too.
  for (std::uint8_t b : wire(7, 1, {})) got += d.feed(b);
  CHECK(got == 2);
  CHECK(d.size() == 0);
}

TEST_CASE("the decoder drops bad CRCs, cut frames and frames too long, and finds the next frame") {
  frame::Decoder<16> d;
  const Bytes good = wire(1, 10, {1, 2, 3});
  auto feed = [&](const Bytes& bytes) {
    int frames = 0;
    for (std::uint8_t b : bytes) frames += d.feed(b);
    return frames;
  };
  SECTION("a flipped bit") {
    for (std::size_t i = 0; i + 1 < good.size(); ++i)
      for (int bit = 0; bit < 8; ++bit) {
        Bytes bad = good;
        bad[i] ^= static_cast<std::uint8_t>(1u << bit);
        // A flip can make a 0x00 (ending the frame early) or break COBS:
        // never a valid frame, whatever it does.
        CHECK(feed(bad) == 0);
        feed({0});
      }
    CHECK(d.errors().bad_crc + d.errors().malformed > 0u);
  }
  SECTION("a frame cut short, then the next one whole") {
    const Bytes cut(good.begin(), good.begin() + 3);
    CHECK(feed(cut) == 0);
    // Without a delimiter between them the cut frame and the next are one
    // bad frame: a sender starts with 0x00 to end what the receiver holds.
    Bytes next = {0};
    next.insert(next.end(), good.begin(), good.end());
    CHECK(feed(next) == 1);
    CHECK(d.sequence() == 10);
    CHECK(d.errors().malformed + d.errors().bad_crc == 1u);
  }
  SECTION("a frame longer than the decoder takes") {
    CHECK(feed(wire(1, 2, Bytes(17, 9))) == 0);
    CHECK(d.errors().too_long == 1u);
    CHECK(feed(good) == 1);
  }
  SECTION("a stream of random bytes with frames inside") {
    std::mt19937 rng(11);
    int found = 0, sent = 0;
    for (int round = 0; round < 2000; ++round) {
      Bytes noise(rng() % 40);
      for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
      found += feed(noise);
      if (round % 3 == 0) {
        found += feed({0});
        found += feed(good);
        ++sent;
      }
    }
    // Every frame sent after a delimiter arrives; noise may rarely pass the
    // 16-bit check (one in 65536 of its well-formed candidates): allow one.
    CHECK(found >= sent);
    CHECK(found <= sent + 1);
  }
}
