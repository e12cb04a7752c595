// The firmware side of a parameter update over the link (link.hpp):
// Begin erases the slot not running, each Chunk programs the next bytes of
// the blob into it, Commit checks what arrived (every byte, the announced
// CRC-32, then blob::load into a staging parameter set: today's blob
// checks, shape first) and hands the staged set to the caller, who checks
// its real-time settings and, if they pass, has the slot committed. The
// running parameters are never touched here: the switch itself happens in
// the tick's interrupt (application.hpp), from the staging set.
//
// Every command answers with an Ack; a command out of place is refused and
// changes nothing but the Ack. A chunk not at the offset expected says in
// its Ack which offset is (a lost Ack costs the host one resend). The
// first chunk's blob header is checked at once (magic, version, shape), so
// a blob for another build is refused before it is written.
#pragma once

#include <cstddef>
#include <cstdint>

#include "adp/app/link.hpp"
#include "adp/app/slot_store.hpp"
#include "adp/blob_reader.hpp"
#include "adp/params.hpp"

namespace adp::app {

template <class S, class Flash>
class UpdateReceiver {
 public:
  using Ack = link::Ack;
  using Result = link::Result;

  explicit UpdateReceiver(SlotStore<Flash>& store) noexcept : store_(store) {}

  bool active() const noexcept { return state_ != State::Idle; }
  bool verified() const noexcept { return state_ == State::Verified; }
  std::size_t slot() const noexcept { return slot_; }
  std::uint32_t received() const noexcept { return next_; }

  // UpdateBegin: u32 total bytes, u32 CRC-32. Erases `slot` (the one not
  // running). A Begin in the middle of an update starts it over.
  Ack begin(const std::uint8_t* p, std::size_t n, std::size_t slot) noexcept {
    Ack a = ack(link::Type::UpdateBegin);
    state_ = State::Idle;
    if (n != 8u) return refuse(a, Result::Malformed);
    const std::uint32_t total = frame::get_u32(p), crc = frame::get_u32(p + 4);
    if (total > store_.capacity()) return refuse(a, Result::TooLarge);
    if (total < blob::kHeaderBytes + blob::kCrcBytes) return refuse(a, Result::Refused, blob::Status::TooShort);
    slot_ = slot;
    if (!store_.erase(slot_)) return refuse(a, Result::FlashError);
    total_ = total;
    crc_ = crc;
    next_ = 0;
    state_ = State::Receiving;
    a.slot = static_cast<std::uint8_t>(slot_);
    return a;
  }

  // UpdateChunk: u32 offset, then 1 .. kChunkBytes bytes.
  Ack chunk(const std::uint8_t* p, std::size_t n) noexcept {
    Ack a = ack(link::Type::UpdateChunk);
    if (state_ != State::Receiving) return refuse(a, Result::NoUpdate);
    if (n < 5u) return refuse(a, Result::Malformed);
    const std::uint32_t offset = frame::get_u32(p);
    const std::size_t size = n - 4u;
    if (size > link::kChunkBytes || offset > total_ || size > total_ - offset) return refuse(a, Result::Oversize);
    if (offset != next_) return refuse(a, Result::OutOfOrder);
    if (offset == 0u) {
      const blob::Status s = check_header(p + 4, size);
      if (s != blob::Status::Ok) {
        state_ = State::Idle;
        return refuse(a, Result::Refused, s);
      }
    }
    if (!store_.write(slot_, offset, p + 4, size)) {
      state_ = State::Idle;
      return refuse(a, Result::FlashError);
    }
    next_ = offset + static_cast<std::uint32_t>(size);
    a.value = next_;
    return a;
  }

  // UpdateCommit, first half: every byte, the CRC-32, blob::load into
  // `staging`. On Ok the caller checks the real-time settings and calls
  // commit_slot() or refuse_staged().
  Ack verify(std::size_t n, Params<S>& staging) noexcept {
    Ack a = ack(link::Type::UpdateCommit);
    if (state_ != State::Receiving) return refuse(a, Result::NoUpdate);
    if (n != 0u) return refuse(a, Result::Malformed);
    if (next_ != total_) return refuse(a, Result::Incomplete);
    const std::uint8_t* bytes = store_.raw_payload(slot_);
    state_ = State::Idle;
    if (blob::crc32(bytes, total_) != crc_) return refuse(a, Result::BadCrc);
    const blob::Status s = blob::load(bytes, total_, staging);
    if (s != blob::Status::Ok) return refuse(a, Result::Refused, s);
    state_ = State::Verified;
    a.slot = static_cast<std::uint8_t>(slot_);
    return a;
  }

  // UpdateCommit, second half: header and commit word; the Ack's value is
  // the sequence the slot took.
  Ack commit_slot() noexcept {
    Ack a = ack(link::Type::UpdateCommit);
    if (state_ != State::Verified) return refuse(a, Result::NoUpdate);
    state_ = State::Idle;
    const std::uint32_t sequence = store_.next_sequence();
    if (!store_.commit(slot_, sequence, total_)) return refuse(a, Result::FlashError);
    a.slot = static_cast<std::uint8_t>(slot_);
    a.value = sequence;
    return a;
  }

  void abort() noexcept { state_ = State::Idle; }

 private:
  enum class State : std::uint8_t { Idle, Receiving, Verified };

  static Ack ack(link::Type t) noexcept {
    Ack a;
    a.acked = static_cast<std::uint8_t>(t);
    return a;
  }
  Ack refuse(Ack a, Result r, blob::Status detail = blob::Status::Ok) const noexcept {
    a.result = static_cast<std::uint8_t>(r);
    a.detail = static_cast<std::uint8_t>(detail);
    a.value = next_;
    return a;
  }
  // The blob header in the first chunk: a blob for another version or
  // shape is refused before any of it is written.
  blob::Status check_header(const std::uint8_t* p, std::size_t n) const noexcept {
    if (n < blob::kHeaderBytes) return blob::Status::TooShort;
    if (blob::read_u32(p) != blob::kMagic) return blob::Status::BadMagic;
    if (blob::read_u16(p + 4) != blob::kVersion) return blob::Status::BadVersion;
    if (blob::read_u16(p + 6) != blob::kHeaderBytes) return blob::Status::BadHeaderSize;
    if (blob::read_u32(p + 8) != total_) return blob::Status::BadLength;
    const blob::Dims d{blob::read_u16(p + 12), blob::read_u16(p + 14), blob::read_u16(p + 16),
                       blob::read_u16(p + 18), blob::read_u16(p + 20), blob::read_u16(p + 22)};
    if (!blob::same_dims(d, S::dims())) return blob::Status::ShapeMismatch;
    return blob::Status::Ok;
  }

  SlotStore<Flash>& store_;
  State state_ = State::Idle;
  std::size_t slot_ = 0;
  std::uint32_t total_ = 0;
  std::uint32_t crc_ = 0;
  std::uint32_t next_ = 0;
};

}  // namespace adp::app
