// The host end of the real-time application's serial link (app/include/
// adp/app/link.hpp): a connection to a Unix socket or a TCP port (QEMU's
// `-serial unix:PATH,server=on` or `tcp:HOST:PORT,server=on`), or a capture
// read back from a file or a FIFO, and the frames it carries, decoded with
// the firmware's own decoder. adp monitor and adp update use it.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "adp/app/frame.hpp"
#include "adp/app/link.hpp"

namespace adp::cli {

class LinkStream {
 public:
  // `where`: a Unix socket's path, tcp:HOST:PORT, or (allow_file) a file or
  // FIFO to read. Throws std::runtime_error with one line saying why not.
  LinkStream(const std::string& where, bool allow_file);
  ~LinkStream();
  LinkStream(const LinkStream&) = delete;
  LinkStream& operator=(const LinkStream&) = delete;

  bool writable() const noexcept { return socket_; }
  const std::string& name() const noexcept { return name_; }

  struct Frame {
    std::uint8_t type = 0;
    std::uint16_t sequence = 0;
    std::vector<std::uint8_t> payload;
  };
  enum class Read { Frame, End, Timeout, Stopped };
  // The next valid frame, waiting at most timeout_s for it (a negative
  // timeout waits for ever): bytes that make no frame, such as a stream of
  // zeros, do not extend the wait. End: the peer closed, or the file ended.
  // Stopped: *stop became true (checked at least once per read).
  Read next(Frame& out, double timeout_s, const std::atomic<bool>* stop = nullptr);

  // Sends one frame (a 0x00 first: whatever half frame the firmware holds
  // ends there). Throws if the connection is gone.
  void send(app::link::Type type, const std::uint8_t* payload, std::size_t size);

  const app::frame::DecodeErrors& errors() const noexcept { return decoder_.errors(); }
  // Bytes of a frame the stream has begun and not ended.
  std::size_t pending() const noexcept { return decoder_.pending(); }
  std::uint64_t bytes() const noexcept { return bytes_; }

 private:
  int fd_ = -1;
  bool socket_ = false;
  std::string name_;
  std::uint16_t sequence_ = 0;
  std::uint64_t bytes_ = 0;
  std::vector<std::uint8_t> buffer_;
  std::size_t used_ = 0, at_ = 0;
  app::frame::Decoder<app::link::kMaxPayload> decoder_;
};

}  // namespace adp::cli
