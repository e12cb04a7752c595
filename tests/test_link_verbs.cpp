// labels: unit
// adp monitor and adp update (tools/cli/link_verbs.cpp) against the
// real-time application running on the host (tests/support/app_host.hpp),
// served over a Unix socket by a thread of this test, and against a
// capture file: the blob goes over, the switch happens, a blob of another
// shape is refused with the firmware's reason, the telemetry decodes into
// data-log columns; and every failure (no such socket, not a socket, not a
// blob, an output that is the input, a peer that never answers) is one
// line on stderr and a non-zero exit. The CLI runs as a child process with
// an argument vector.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "adp/files/files.hpp"
#include "process.hpp"
#include "support/app_host.hpp"
#include "support/files.hpp"
#include "support/reference_params.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

using adp::PaperShape;
using Host = adp::test::AppHost<PaperShape>;
using Bytes = std::vector<std::uint8_t>;

fs::path adp_binary() { return fs::path(test_support::env("ADP_BUILD_DIR")) / "tools" / "adp"; }

Bytes blob(std::uint32_t seed) {
  return adp::test::reference_blob(
      adp::test::reference_params<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, seed));
}

class Scratch {
 public:
  Scratch() {
    root_ = fs::temp_directory_path() / ("adp-link-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  fs::path operator/(const std::string& name) const { return root_ / name; }

 private:
  fs::path root_;
  static inline int counter_ = 0;
};

struct Run {
  int code;
  std::string output;  // stdout and stderr
};

Run run_adp(const Scratch& s, std::vector<std::string> args) {
  args.insert(args.begin(), adp_binary().string());
  const fs::path log = s / ("log-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  const adp::cli::ChildExit exit = adp::cli::run_program(args, log);
  const int code = exit.signal != 0 ? 128 + exit.signal : exit.code;
  return Run{code, fs::exists(log) ? test_support::read_text(log) : std::string()};
}

void check_one_line_error(const Run& r, const std::string& mention) {
  INFO("output: " << r.output);
  CHECK(r.code != 0);
  CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
  CHECK_THAT(r.output, StartsWith("adp: error:"));
  CHECK_THAT(r.output, Contains(mention));
}

void write_bytes(const fs::path& p, const Bytes& b) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

int listen_unix(const fs::path& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  REQUIRE(fd >= 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  REQUIRE(path.string().size() < sizeof addr.sun_path);
  std::strcpy(addr.sun_path, path.c_str());
  REQUIRE(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0);
  REQUIRE(::listen(fd, 4) == 0);
  return fd;
}

// The application, running blob A, served on a Unix socket: bytes from a
// client go into its link, it ticks every millisecond of wall time, and
// what it sends goes back. `silent`: accept and never answer.
class AppServer {
 public:
  AppServer(const fs::path& path, bool silent) : host_(flash_), silent_(silent) {
    host_.boot();
    REQUIRE(host_.update(blob(7)).result == 0u);
    host_.frames.clear();
    sent_ = host_.board.wire.size();
    listener_ = listen_unix(path);
    thread_ = std::thread([this] { serve(); });
  }
  ~AppServer() {
    stop_ = true;
    thread_.join();
    ::close(listener_);
  }
  std::uint32_t active_sequence() {
    std::lock_guard<std::mutex> lock(mutex_);
    return host_.app->active_sequence();
  }
  std::uint32_t deadline_misses() {
    std::lock_guard<std::mutex> lock(mutex_);
    return host_.app->status().deadline_misses;
  }

 private:
  void serve() {
    while (!stop_) {
      pollfd p{listener_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0) continue;
      const int fd = ::accept(listener_, nullptr, nullptr);
      if (fd < 0) continue;
      sent_ = host_.board.wire.size();  // a new client hears from now on
      while (!stop_) {
        pollfd c{fd, POLLIN, 0};
        const int ready = ::poll(&c, 1, 1);
        Bytes in;
        if (ready > 0) {
          std::uint8_t buf[512];
          const ssize_t n = ::read(fd, buf, sizeof buf);
          if (n <= 0) break;
          in.assign(buf, buf + n);
        }
        if (silent_) continue;
        std::lock_guard<std::mutex> lock(mutex_);
        if (!in.empty()) host_.receive(in);
        host_.tick();
        const auto& wire = host_.board.wire;
        if (sent_ < wire.size()) {
          if (::send(fd, wire.data() + sent_, wire.size() - sent_, MSG_NOSIGNAL) < 0) break;
          sent_ = wire.size();
        }
      }
      ::close(fd);
    }
  }

  adp::sim::NorFlashModel flash_;
  Host host_;
  bool silent_;
  int listener_ = -1;
  std::size_t sent_ = 0;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::thread thread_;
};

// A firmware that answers an update's chunks wrongly: PingPong sends the
// host from offset 0 to 128 and back (OutOfOrder), Stall acknowledges each
// chunk without moving on. Its Hello is the real application's.
class RogueFirmware {
 public:
  enum class Mode { PingPong, Stall };
  RogueFirmware(const fs::path& path, Mode mode) : mode_(mode) {
    adp::sim::NorFlashModel flash;
    Host host(flash);
    host.boot();
    host.frames.clear();
    host.send(adp::app::link::Type::Query);
    for (const auto& f : host.frames)
      if (f.type == static_cast<std::uint8_t>(adp::app::link::Type::Hello)) hello_ = f.payload;
    REQUIRE(!hello_.empty());
    listener_ = listen_unix(path);
    thread_ = std::thread([this] { serve(); });
  }
  ~RogueFirmware() {
    stop_ = true;
    thread_.join();
    ::close(listener_);
  }
  long chunks() const { return chunks_; }

 private:
  void serve() {
    using adp::app::link::Type;
    while (!stop_) {
      pollfd p{listener_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0) continue;
      const int fd = ::accept(listener_, nullptr, nullptr);
      if (fd < 0) continue;
      adp::app::frame::Decoder<adp::app::link::kMaxPayload> in;
      while (!stop_) {
        pollfd c{fd, POLLIN, 0};
        if (::poll(&c, 1, 10) <= 0) continue;
        std::uint8_t buf[512];
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n <= 0) break;
        for (ssize_t i = 0; i < n; ++i) {
          if (!in.feed(buf[i])) continue;
          const auto type = static_cast<Type>(in.type());
          Bytes out;
          if (type == Type::Query) {
            out = Host::encode(Type::Hello, hello_);
          } else {
            adp::app::link::Ack a;
            a.acked = in.type();
            if (type == Type::UpdateChunk) {
              ++chunks_;
              const std::uint32_t offset = adp::app::frame::get_u32(in.payload());
              if (mode_ == Mode::PingPong) {
                a.result = static_cast<std::uint8_t>(adp::app::link::Result::OutOfOrder);
                a.value = offset == 0u ? 128u : 0u;
              } else {
                a.value = offset;
              }
            }
            Bytes payload(adp::app::link::Ack::kBytes);
            a.encode(payload.data());
            out = Host::encode(Type::Ack, payload);
          }
          if (::send(fd, out.data(), out.size(), MSG_NOSIGNAL) < 0) break;
        }
      }
      ::close(fd);
    }
  }

  Mode mode_;
  Bytes hello_;
  int listener_ = -1;
  std::atomic<bool> stop_{false};
  std::atomic<long> chunks_{0};
  std::thread thread_;
};

}  // namespace

TEST_CASE("adp update gives up on a firmware that keeps moving its offset or never moves it") {
  Scratch s;
  write_bytes(s / "b.bin", blob(8));
  {
    RogueFirmware f(s / "pingpong.sock", RogueFirmware::Mode::PingPong);
    const Run r = run_adp(s, {"update", "--connect", (s / "pingpong.sock").string(), (s / "b.bin").string(),
                              "--timeout", "1", "--retries", "1"});
    check_one_line_error(r, "the firmware kept asking for other offsets");
    CHECK_THAT(r.output, Contains("nothing committed"));
    CHECK(f.chunks() < 200);  // bounded: 4 times the blob's chunks and 16
  }
  {
    RogueFirmware f(s / "stall.sock", RogueFirmware::Mode::Stall);
    const Run r = run_adp(s, {"update", "--connect", (s / "stall.sock").string(), (s / "b.bin").string(), "--timeout",
                              "1", "--retries", "1"});
    check_one_line_error(r, "acknowledged the chunk at offset 0 with offset 0, not 128");
    CHECK(f.chunks() == 1);
  }
}

TEST_CASE("adp update sends a blob to the running application, which switches to it") {
  Scratch s;
  AppServer server(s / "link.sock", false);
  write_bytes(s / "b.bin", blob(8));
  const Run r = run_adp(s, {"update", "--connect", (s / "link.sock").string(), (s / "b.bin").string()});
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.output, Contains("committed as sequence 2"));
  CHECK(server.active_sequence() == 2u);
  CHECK(server.deadline_misses() == 0u);

  // A blob for another shape: the firmware's reason, as one line.
  using Wide = adp::Shape<2, 1, 16, 16, 12>;
  write_bytes(s / "wide.bin",
              adp::test::reference_blob(
                  adp::test::reference_params<Wide>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, 3u)));
  const Run w = run_adp(s, {"update", "--connect", (s / "link.sock").string(), (s / "wide.bin").string()});
  check_one_line_error(w, "network shapes do not match the firmware");
  CHECK_THAT(w.output, Contains("action 16"));
  CHECK(server.active_sequence() == 2u);

  // adp monitor over the same socket: a count of records, the status.
  const Run m = run_adp(s, {"monitor", "--connect", (s / "link.sock").string(), "--count", "20", "--json",
                            (s / "m.json").string()});
  INFO(m.output);
  REQUIRE(m.code == 0);
  const auto j = nlohmann::json::parse(test_support::read_text(s / "m.json"));
  CHECK(j["telemetry_records"] == 20);
  CHECK(j["hello"]["record_bytes"] == sizeof(adp::Telemetry<2, 1>));
  CHECK(j["status"]["active_sequence"] == 2);
  CHECK(j["sequence_gaps"] == 0);
}

TEST_CASE("adp monitor counts a repeated frame, a frame cut short at the end, and names a capture of no telemetry") {
  Scratch s;
  adp::sim::NorFlashModel flash;
  Host h(flash);
  h.boot();
  for (int k = 0; k < 20; ++k) h.tick();
  // The wire cut into its frames, each with its delimiter.
  std::vector<Bytes> wire_frames;
  Bytes current;
  for (const std::uint8_t b : h.board.wire) {
    current.push_back(b);
    if (b == 0u) {
      if (current.size() > 1) wire_frames.push_back(current);
      current.clear();
    }
  }
  REQUIRE(wire_frames.size() == h.frames.size());
  REQUIRE(h.frames.back().type == static_cast<std::uint8_t>(adp::app::link::Type::Telemetry));
  const auto summary = [&](const std::vector<Bytes>& frames, std::size_t cut, const std::string& name) {
    Bytes bytes;
    for (const Bytes& f : frames) bytes.insert(bytes.end(), f.begin(), f.end());
    bytes.resize(bytes.size() - cut);
    write_bytes(s / name, bytes);
    const Run r = run_adp(s, {"monitor", "--connect", (s / name).string(), "--json", (s / (name + ".json")).string()});
    INFO(r.output);
    REQUIRE(r.code == 0);
    return nlohmann::json::parse(test_support::read_text(s / (name + ".json")));
  };
  const auto plain = summary(wire_frames, 0, "plain.bin");
  CHECK(plain["sequence_gaps"] == 0);
  CHECK(plain["sequence_repeats"] == 0);
  CHECK(plain["link_errors"]["cut_short_at_end"] == 0);
  // The last frame heard twice: a repeat, not 65535 lost frames.
  std::vector<Bytes> twice = wire_frames;
  twice.push_back(wire_frames.back());
  const auto repeated = summary(twice, 0, "repeated.bin");
  CHECK(repeated["sequence_gaps"] == 0);
  CHECK(repeated["sequence_repeats"] == 1);
  // The last frame cut short by the end of the capture.
  const auto cut = summary(wire_frames, 5, "cut.bin");
  CHECK(cut["link_errors"]["cut_short_at_end"] == 1);
  CHECK(cut["telemetry_records"].get<long long>() == plain["telemetry_records"].get<long long>() - 1);
  // A capture of the firmware's Hello alone: no telemetry, one line saying what it had.
  REQUIRE(h.frames.front().type == static_cast<std::uint8_t>(adp::app::link::Type::Hello));
  write_bytes(s / "hello.bin", wire_frames.front());
  check_one_line_error(run_adp(s,
                               {"monitor", "--connect", (s / "hello.bin").string(), "--csv", (s / "h.csv").string()}),
                       "carried no telemetry frame (only 1 hello)");
  CHECK(!fs::exists(s / "h.csv"));
  // A capture whose name has a newline: the CSV's first line stays one line.
  const fs::path odd = s / "cap\nk,x1,x2.bin";
  fs::copy_file(s / "plain.bin", odd);
  const Run r = run_adp(s, {"monitor", "--connect", odd.string(), "--csv", (s / "odd.csv").string()});
  INFO(r.output);
  REQUIRE(r.code == 0);
  std::istringstream csv(test_support::read_text(s / "odd.csv"));
  std::string first, header;
  std::getline(csv, first);
  std::getline(csv, header);
  CHECK_THAT(first, StartsWith("# adp monitor: ") && Contains("cap\\x0Ak,x1,x2.bin"));
  CHECK_THAT(header, StartsWith("episode,tick,x1,x2"));
}

TEST_CASE("adp monitor decodes a capture into data-log columns, record by record") {
  Scratch s;
  adp::sim::NorFlashModel flash;
  Host h(flash);
  h.boot();
  REQUIRE(h.update(blob(7)).result == 0u);
  for (int k = 0; k < 40; ++k) {
    h.board.state[0] = 0.01f * static_cast<float>(k);
    h.board.state[1] = -0.5f;
    h.tick();
  }
  write_bytes(s / "capture.bin", h.board.wire);
  const Run r = run_adp(s, {"monitor", "--connect", (s / "capture.bin").string(), "--csv", (s / "t.csv").string(),
                            "--json", (s / "t.json").string()});
  INFO(r.output);
  REQUIRE(r.code == 0);
  std::istringstream csv(test_support::read_text(s / "t.csv"));
  std::string provenance, header;
  std::getline(csv, provenance);
  CHECK_THAT(provenance, StartsWith("# adp monitor: "));  // so a later monitor may replace the file
  std::getline(csv, header);
  CHECK_THAT(header, StartsWith("episode,tick,x1,x2,v1,u_pred1,utility,running_cost"));
  // The records as the firmware made them: compare with the decoded frames.
  std::vector<adp::Telemetry<2, 1>> records;
  for (const auto& f : h.frames)
    if (f.type == static_cast<std::uint8_t>(adp::app::link::Type::Telemetry)) {
      adp::Telemetry<2, 1> t{};
      std::memcpy(&t, f.payload.data(), sizeof t);
      records.push_back(t);
    }
  std::string line;
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    REQUIRE(rows < records.size());
    const auto& t = records[rows];
    CHECK(std::stoul(cells[1]) == t.tick);
    CHECK(std::stof(cells[2]) == t.x[0]);
    CHECK(std::stof(cells[4]) == t.v[0]);
    ++rows;
  }
  CHECK(rows == records.size());
  CHECK(rows >= 40);
  const auto j = nlohmann::json::parse(test_support::read_text(s / "t.json"));
  CHECK(j["ended"] == "end of stream");
  CHECK(j["telemetry_records"] == rows);
  CHECK(j["tick_steps_uneven"] == 0);

  // The same capture through a FIFO whose writer comes later: the open does
  // not wait for it, the wait for a frame does; without a writer, the
  // timeout ends it.
  const fs::path fifo = s / "capture.fifo";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  check_one_line_error(run_adp(s, {"monitor", "--connect", fifo.string(), "--timeout", "0.2"}),
                       "timeout: no telemetry");
  std::thread writer([&] {
    // Once the monitor holds the read end (a write end opens without
    // waiting only then), and at most 10 s on: no hang if it never does.
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    for (int tries = 0; tries < 1000; ++tries) {
      const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
      if (fd < 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        continue;
      }
      ::fcntl(fd, F_SETFL, 0);
      for (std::size_t sent = 0; sent < h.board.wire.size();) {
        const ssize_t w = ::write(fd, h.board.wire.data() + sent, h.board.wire.size() - sent);
        if (w <= 0) break;
        sent += static_cast<std::size_t>(w);
      }
      ::close(fd);
      return;
    }
  });
  const Run f = run_adp(s, {"monitor", "--connect", fifo.string(), "--json", (s / "f.json").string()});
  writer.join();
  INFO(f.output);
  REQUIRE(f.code == 0);
  CHECK(nlohmann::json::parse(test_support::read_text(s / "f.json"))["telemetry_records"] == rows);
}

TEST_CASE("adp monitor and adp update: one-line errors on a wrong socket, a wrong blob or a timeout") {
  Scratch s;
  write_bytes(s / "b.bin", blob(8));
  write_bytes(s / "junk.bin", Bytes(300, 0x5A));
  check_one_line_error(run_adp(s, {"monitor", "--connect", (s / "nowhere.sock").string()}), "cannot open");
  check_one_line_error(run_adp(s, {"update", "--connect", (s / "nowhere.sock").string(), (s / "b.bin").string()}),
                       "cannot open");
  check_one_line_error(run_adp(s, {"update", "--connect", (s / "b.bin").string(), (s / "b.bin").string()}),
                       "is not a socket");
  check_one_line_error(run_adp(s, {"update", "--connect", "tcp:no-port", (s / "b.bin").string()}), "tcp:HOST:PORT");
  check_one_line_error(run_adp(s, {"monitor", "--connect", (s / "junk.bin").string()}), "carried no telemetry frame");
  check_one_line_error(run_adp(s,
                               {"monitor", "--connect", (s / "junk.bin").string(), "--csv", (s / "junk.bin").string()}),
                       "is also the input --connect");
  CHECK(fs::file_size(s / "junk.bin") == 300);  // the input is untouched
  // A device that never stops sending bytes that make no frame: the timeout
  // is for a frame, not for a byte.
  check_one_line_error(run_adp(s, {"monitor", "--connect", "/dev/zero", "--timeout", "0.2"}),
                       "timeout: no telemetry from '/dev/zero' within 0.2 s");
  // A timeout that is no number would never expire: refused before anything is read.
  for (const char* bad : {"nan", "inf", "-1", "0"})
    check_one_line_error(run_adp(s, {"monitor", "--connect", "/dev/zero", "--timeout", bad}), "--timeout");
  check_one_line_error(run_adp(s, {"monitor", "--connect", "/dev/zero", "--timeout", "nan"}),
                       "'nan' is not a finite number");
  check_one_line_error(run_adp(s, {"update", "--connect", (s / "nowhere.sock").string(), (s / "b.bin").string(),
                                   "--timeout", "nan"}),
                       "--timeout: 'nan' is not a finite number");
  {
    AppServer silent(s / "silent.sock", true);
    check_one_line_error(run_adp(s, {"update", "--connect", (s / "silent.sock").string(), (s / "junk.bin").string()}),
                         "not a parameter blob");
    check_one_line_error(run_adp(s, {"update", "--connect", (s / "silent.sock").string(), (s / "b.bin").string(),
                                     "--timeout", "0.2", "--retries", "1"}),
                         "timeout");
    check_one_line_error(run_adp(s, {"monitor", "--connect", (s / "silent.sock").string(), "--timeout", "0.2"}),
                         "timeout");
  }
  CHECK_FALSE(fs::exists(s / "t.csv"));
}

TEST_CASE("the first SIGINT asks a soft-stopping verb to finish instead of ending the process") {
  // adp monitor ends on Ctrl-C and writes what it decoded: the signal
  // cleanup sets its flag once and goes back to waiting.
  adp::files::install_signal_cleanup(nullptr);
  std::atomic<bool> stop{false};
  adp::files::stop_softly(&stop);
  REQUIRE(::kill(::getpid(), SIGINT) == 0);
  for (int i = 0; i < 200 && !stop.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  CHECK(stop.load());
  CHECK_FALSE(adp::files::stopping());  // still running: no cleanup, no exit
  adp::files::stop_softly(nullptr);
}
