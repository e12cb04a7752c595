// The real-time application on the host, for tests: the Application over
// the simulated board (sim/app_board.hpp) and the host NOR model, driven
// in lockstep: tick() is one timer interrupt and one main-loop pass,
// send() one frame into the link, and every frame the application sent is
// decoded into `frames` with the firmware's own decoder.
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <vector>

#include "adp/app/application.hpp"
#include "adp/app/frame.hpp"
#include "adp/app/link.hpp"
#include "adp/blob_layout.hpp"
#include "adp/sim/app_board.hpp"
#include "adp/sim/nor_flash.hpp"

namespace adp::test {

struct LinkFrame {
  std::uint8_t type;
  std::uint16_t sequence;
  std::vector<std::uint8_t> payload;
};

template <class S>
class AppHost {
 public:
  using Board = sim::AppSimBoard<S::n, S::m>;
  using App = app::Application<S, Board>;

  explicit AppHost(sim::NorFlashModel& flash) : flash_(flash), board(flash), app(std::make_unique<App>(board)) {}

  void boot(const typename App::Options& o = {}) {
    app->boot(o);
    board.deliver_tx(*app);
    collect();
  }
  // A reset: a new application on the same flash (the board's clock goes on).
  void reboot(const typename App::Options& o = {}) {
    ++board.boot_count;
    app = std::make_unique<App>(board);
    boot(o);
  }

  // One timer interrupt `dt` counts after the last (default: one period),
  // then one main-loop pass.
  void tick(std::uint32_t dt = 0) {
    board.clock += dt == 0 ? board.period : dt;
    app->on_tick();
    board.deliver_tx(*app);
    step();
  }
  void step() {
    app->step();
    board.deliver_tx(*app);
    collect();
  }

  // Raw bytes into the link (as the UART's receive interrupt would), then a pass.
  void receive(const std::vector<std::uint8_t>& bytes) {
    for (std::uint8_t b : bytes) app->on_uart_rx(b);
    step();
  }
  static std::vector<std::uint8_t> encode(app::link::Type type, const std::vector<std::uint8_t>& payload,
                                          std::uint16_t sequence = 0) {
    std::vector<std::uint8_t> scratch(app::frame::kHeaderBytes + payload.size() + app::frame::kCrcBytes);
    std::vector<std::uint8_t> wire(1 + app::frame::wire_bytes(payload.size()));
    wire[0] = 0u;
    const std::size_t n = app::frame::encode(static_cast<std::uint8_t>(type), sequence, payload.data(), payload.size(),
                                             scratch.data(), wire.data() + 1);
    wire.resize(1 + n);
    return wire;
  }
  void send(app::link::Type type, const std::vector<std::uint8_t>& payload = {}) { receive(encode(type, payload)); }

  // The last Ack for `type` since the frames were last cleared.
  std::optional<app::link::Ack> ack(app::link::Type type) const {
    std::optional<app::link::Ack> a;
    for (const LinkFrame& f : frames)
      if (f.type == static_cast<std::uint8_t>(app::link::Type::Ack) && f.payload.size() == app::link::Ack::kBytes) {
        const app::link::Ack x = app::link::Ack::decode(f.payload.data());
        if (x.acked == static_cast<std::uint8_t>(type)) a = x;
      }
    return a;
  }
  std::size_t count(app::link::Type type) const {
    std::size_t k = 0;
    for (const LinkFrame& f : frames) k += f.type == static_cast<std::uint8_t>(type);
    return k;
  }

  static std::vector<std::uint8_t> begin_payload(const std::vector<std::uint8_t>& blob, std::uint32_t crc) {
    std::vector<std::uint8_t> p(8);
    app::frame::put_u32(p.data(), static_cast<std::uint32_t>(blob.size()));
    app::frame::put_u32(p.data() + 4, crc);
    return p;
  }
  static std::vector<std::uint8_t> chunk_payload(const std::vector<std::uint8_t>& blob, std::size_t offset,
                                                 std::size_t size) {
    std::vector<std::uint8_t> p(4 + size);
    app::frame::put_u32(p.data(), static_cast<std::uint32_t>(offset));
    std::memcpy(p.data() + 4, blob.data() + offset, size);
    return p;
  }

  // A whole update as adp update sends it, lock-step, then ticks until the
  // switch (at most `ticks`). Returns the commit's Ack, or the first refusal.
  app::link::Ack update(const std::vector<std::uint8_t>& blob, int ticks = 3) {
    using app::link::Type;
    frames.clear();
    send(Type::UpdateBegin, begin_payload(blob, blob::crc32(blob.data(), blob.size())));
    auto a = ack(Type::UpdateBegin);
    if (!a || a->result != 0u) return a.value_or(app::link::Ack{});
    for (std::size_t at = 0; at < blob.size(); at += app::link::kChunkBytes) {
      const std::size_t take = std::min(app::link::kChunkBytes, blob.size() - at);
      send(Type::UpdateChunk, chunk_payload(blob, at, take));
      a = ack(Type::UpdateChunk);
      if (!a || a->result != 0u) return a.value_or(app::link::Ack{});
    }
    send(Type::UpdateCommit);
    for (int k = 0; k < ticks && !ack(Type::UpdateCommit); ++k) tick();
    return ack(Type::UpdateCommit).value_or(app::link::Ack{0, 0xFF, 0, 0, 0});
  }

  sim::NorFlashModel& flash() { return flash_; }

  sim::NorFlashModel& flash_;
  Board board;
  std::unique_ptr<App> app;
  std::vector<LinkFrame> frames;

 private:
  void collect() {
    for (; wire_at_ < board.wire.size(); ++wire_at_)
      if (decoder_.feed(board.wire[wire_at_]))
        frames.push_back({decoder_.type(), decoder_.sequence(),
                          std::vector<std::uint8_t>(decoder_.payload(), decoder_.payload() + decoder_.size())});
  }
  std::size_t wire_at_ = 0;
  app::frame::Decoder<app::link::kMaxPayload> decoder_;
};

}  // namespace adp::test
