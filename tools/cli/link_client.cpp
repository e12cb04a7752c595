#include "link_client.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>
#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace adp::cli {

namespace {

std::string error_text() { return std::strerror(errno); }

int connect_unix(const std::string& path) {
  sockaddr_un addr{};
  if (path.size() >= sizeof addr.sun_path)
    throw std::runtime_error("socket path '" + path + "' is longer than a Unix socket path can be");
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error("cannot create a socket: " + error_text());
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const std::string why = error_text();
    ::close(fd);
    throw std::runtime_error("cannot connect to the socket '" + path + "': " + why);
  }
  return fd;
}

int connect_tcp(const std::string& where) {
  // tcp:HOST:PORT
  const std::string rest = where.substr(4);
  const std::size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size())
    throw std::runtime_error("'" + where + "' is not tcp:HOST:PORT");
  const std::string host = rest.substr(0, colon), port = rest.substr(colon + 1);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &found);
  if (rc != 0) throw std::runtime_error("cannot resolve '" + where + "': " + ::gai_strerror(rc));
  std::string why = "no address";
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) continue;
    if (::connect(fd, a->ai_addr, a->ai_addrlen) == 0) {
      ::freeaddrinfo(found);
      return fd;
    }
    why = error_text();
    ::close(fd);
  }
  ::freeaddrinfo(found);
  throw std::runtime_error("cannot connect to '" + where + "': " + why);
}

}  // namespace

LinkStream::LinkStream(const std::string& where, bool allow_file) : name_(where), buffer_(4096) {
  if (where.rfind("tcp:", 0) == 0) {
    fd_ = connect_tcp(where);
    socket_ = true;
    return;
  }
  struct stat st {};
  if (::stat(where.c_str(), &st) != 0) throw std::runtime_error("cannot open '" + where + "': " + error_text());
  if (S_ISSOCK(st.st_mode)) {
    fd_ = connect_unix(where);
    socket_ = true;
    return;
  }
  if (!allow_file) throw std::runtime_error("'" + where + "' is not a socket (a Unix socket's path, or tcp:HOST:PORT)");
  if (!S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode) && !S_ISCHR(st.st_mode))
    throw std::runtime_error("'" + where + "' is neither a socket, a file nor a FIFO");
  // A FIFO opens without waiting for its writer (a blocking open would
  // ignore the timeout); reads then block again, after next() has polled.
  const bool fifo = S_ISFIFO(st.st_mode);
  fd_ = ::open(where.c_str(), O_RDONLY | O_CLOEXEC | (fifo ? O_NONBLOCK : 0));
  if (fd_ < 0) throw std::runtime_error("cannot open '" + where + "': " + error_text());
  if (fifo && ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) & ~O_NONBLOCK) != 0) {
    const std::string why = error_text();
    ::close(fd_);
    throw std::runtime_error("cannot read '" + where + "': " + why);
  }
}

LinkStream::~LinkStream() {
  if (fd_ >= 0) ::close(fd_);
}

LinkStream::Read LinkStream::next(Frame& out, double timeout_s, const std::atomic<bool>* stop) {
  using clock = std::chrono::steady_clock;
  const auto until = clock::now() + std::chrono::duration<double>(std::max(0.0, timeout_s));
  const std::uint64_t bytes_at_entry = bytes_;
  for (;;) {
    while (at_ < used_) {
      const std::uint8_t b = buffer_[at_++];
      if (decoder_.feed(b)) {
        out.type = decoder_.type();
        out.sequence = decoder_.sequence();
        out.payload.assign(decoder_.payload(), decoder_.payload() + decoder_.size());
        return Read::Frame;
      }
    }
    at_ = used_ = 0;
    if (stop != nullptr && stop->load()) return Read::Stopped;
    if (timeout_s >= 0.0) {
      // Bytes keep coming but make no frame (a file or device always ready).
      if (bytes_ != bytes_at_entry && clock::now() >= until) return Read::Timeout;
      pollfd p{fd_, POLLIN, 0};
      int ready = 0;
      for (;;) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - clock::now()).count();
        ready = ::poll(&p, 1, left > 0 ? static_cast<int>(left) : 0);
        if (ready >= 0 || errno != EINTR) break;
      }
      if (ready < 0) throw std::runtime_error("reading '" + name_ + "': " + error_text());
      if (ready == 0) return Read::Timeout;
    }
    ssize_t got;
    do {
      got = ::read(fd_, buffer_.data(), buffer_.size());
    } while (got < 0 && errno == EINTR);
    if (got < 0) {
      if (errno == ECONNRESET) return Read::End;
      throw std::runtime_error("reading '" + name_ + "': " + error_text());
    }
    if (got == 0) return Read::End;
    used_ = static_cast<std::size_t>(got);
    bytes_ += static_cast<std::uint64_t>(got);
  }
}

void LinkStream::send(app::link::Type type, const std::uint8_t* payload, std::size_t size) {
  if (!socket_) throw std::runtime_error("'" + name_ + "' is not a socket: nothing can be sent to it");
  if (size > app::link::kMaxPayload) throw std::runtime_error("a frame payload of " + std::to_string(size) + " bytes");
  std::uint8_t scratch[app::frame::kHeaderBytes + app::link::kMaxPayload + app::frame::kCrcBytes];
  std::uint8_t wire[1 + app::frame::wire_bytes(app::link::kMaxPayload)];
  wire[0] = 0u;
  const std::size_t n =
      1 + app::frame::encode(static_cast<std::uint8_t>(type), sequence_++, payload, size, scratch, wire + 1);
  std::size_t sent = 0;
  while (sent < n) {
    const ssize_t w = ::send(fd_, wire + sent, n - sent, MSG_NOSIGNAL);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) throw std::runtime_error("writing to '" + name_ + "': " + error_text());
    sent += static_cast<std::size_t>(w);
  }
}

}  // namespace adp::cli
