// adp monitor and adp update: the host ends of the real-time application's
// serial link (link_client.hpp, app/include/adp/app/link.hpp).
#include "link_verbs.hpp"

#include <unistd.h>
#include <fmt/core.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "adp/app/link.hpp"
#include "adp/app/realtime.hpp"
#include "adp/app/slot_store.hpp"
#include "adp/blob_layout.hpp"
#include "adp/fault.hpp"
#include "adp/files/files.hpp"
#include "adp/telemetry.hpp"
#include "artifacts.hpp"
#include "blob_io.hpp"
#include "datalog.hpp"
#include "link_client.hpp"
#include "options.hpp"
#include "outputs.hpp"
#include "resources.hpp"
#include "shapes.hpp"
#include "text.hpp"

namespace adp::cli {

namespace {

namespace link = app::link;
using Clock = std::chrono::steady_clock;

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "telemetry payloads are the firmware's records as built: a little-endian host reads them as they are");

// Set by the first SIGINT or SIGTERM (files::stop_softly): the monitor ends
// and writes what it decoded; a second signal ends the process, writing
// nothing.
std::atomic<bool> g_stop{false};

const char* type_name(std::uint8_t t) {
  switch (static_cast<link::Type>(t)) {
    case link::Type::Hello: return "hello";
    case link::Type::Telemetry: return "telemetry";
    case link::Type::Status: return "status";
    case link::Type::Ack: return "ack";
    case link::Type::Query: return "query";
    case link::Type::UpdateBegin: return "update_begin";
    case link::Type::UpdateChunk: return "update_chunk";
    case link::Type::UpdateCommit: return "update_commit";
    case link::Type::UpdateAbort: return "update_abort";
  }
  return "unknown";
}

json status_json(const link::Status& s) {
  return json{{"ticks", s.ticks},
              {"frames_sent", s.frames_sent},
              {"frames_dropped", s.frames_dropped},
              {"deadline_misses", s.deadline_misses},
              {"late_ticks", s.late_ticks},
              {"overruns", s.overruns},
              {"max_isr_counts", s.max_isr_counts},
              {"max_period_error_counts", s.max_period_error_counts},
              {"period_counts", s.period_counts},
              {"decimation", s.decimation},
              {"updates", s.updates},
              {"updates_refused", s.updates_refused},
              {"ticks_missed_during_update", s.ticks_missed_during_update},
              {"active_sequence", s.active_sequence},
              {"link_errors", s.link_errors},
              {"rx_dropped", s.rx_dropped},
              {"busy_counts", s.busy_counts},
              {"watchdog_feeds", s.watchdog_feeds},
              {"fault", fault_name(static_cast<FaultCode>(s.fault))},
              {"armed", (s.flags & link::Status::kArmed) != 0u},
              {"fell_back", (s.flags & link::Status::kFellBack) != 0u},
              {"updating", (s.flags & link::Status::kUpdating) != 0u},
              {"stress", (s.flags & link::Status::kStress) != 0u},
              {"slot_states",
               {app::slot_state_name(static_cast<app::SlotState>(s.slot_states & 0xFFu)),
                app::slot_state_name(static_cast<app::SlotState>((s.slot_states >> 8) & 0xFFu))}},
              {"active_slot",
               ((s.slot_states >> 16) & 0xFFu) == 0xFFu ? -1 : static_cast<int>((s.slot_states >> 16) & 0xFFu)},
              {"boot_status", blob::status_name(static_cast<blob::Status>(s.boot_status))}};
}

json hello_json(const link::Hello& h) {
  return json{{"dims", {h.dims[0], h.dims[1], h.dims[2], h.dims[3], h.dims[4], h.dims[5]}},
              {"blob_version", h.blob_version},
              {"record_bytes", h.record_bytes},
              {"clock_hz", h.clock_hz},
              {"baud", h.baud},
              {"chunk_bytes", h.chunk_bytes},
              {"slot_bytes", h.slot_bytes},
              {"boots", h.boots},
              {"reset_cause", h.reset_cause}};
}

blob::Dims dims_of(const link::Hello& h) {
  return blob::Dims{h.dims[0], h.dims[1], h.dims[2], h.dims[3], h.dims[4], h.dims[5]};
}

// The telemetry record of n states and m inputs as these tools (and the
// firmware) are built: calls f with a Telemetry<N, M> value-initialised
// object for the shipped shape of those sizes.
template <class F, std::size_t I = 0>
bool with_record_of_size(std::size_t bytes, F&& f) {
  if constexpr (I == std::tuple_size_v<ShippedShapes>) {
    return false;
  } else {
    using S = std::tuple_element_t<I, ShippedShapes>;
    if (sizeof(Telemetry<S::n, S::m>) == bytes) {
      f(Telemetry<S::n, S::m>{});
      return true;
    }
    return with_record_of_size<F, I + 1>(bytes, std::forward<F>(f));
  }
}

// The CSV columns of a record: the data log's names where the signal is
// one of its columns (x1..xn, v1..vm; `episode` counts the firmware's boots
// seen in the stream, so no transition spans a reset), the record's own
// names otherwise.
template <int N, int M>
std::string csv_header(const Telemetry<N, M>&) {
  std::string h = "episode,tick";
  for (int i = 1; i <= N; ++i) h += ",x" + std::to_string(i);
  for (int j = 1; j <= M; ++j) h += ",v" + std::to_string(j);
  for (int j = 1; j <= M; ++j) h += ",u_pred" + std::to_string(j);
  h += ",utility,running_cost";
  for (int i = 1; i <= N; ++i) h += ",residual" + std::to_string(i);
  for (int i = 1; i <= N; ++i) h += ",residual_filtered" + std::to_string(i);
  h += ",tick_duration,raised,fault,fault_since,armed";
  return h;
}

template <int N, int M>
void csv_row(std::string& out, long long episode, const Telemetry<N, M>& r) {
  char b[48];
  auto num = [&](float v) {
    std::snprintf(b, sizeof b, ",%.9g", static_cast<double>(v));
    out += b;
  };
  out += std::to_string(episode) + "," + std::to_string(r.tick);
  for (int i = 0; i < N; ++i) num(r.x[i]);
  for (int j = 0; j < M; ++j) num(r.v[j]);
  for (int j = 0; j < M; ++j) num(r.u_pred[j]);
  num(r.utility);
  num(r.running_cost);
  for (int i = 0; i < N; ++i) num(r.residual[i]);
  for (int i = 0; i < N; ++i) num(r.residual_filtered[i]);
  out += "," + std::to_string(r.tick_duration) + "," + std::to_string(r.raised) + "," + std::to_string(r.fault) + "," +
         std::to_string(r.fault_since) + "," + std::to_string(static_cast<unsigned>(r.armed));
  out += "\n";
}

struct MonitorArgs {
  std::string connect, csv, json_out;
  long long count = 0;
  double timeout = 10.0;
  bool force = false;
};

// "2 Hello, 1 Status": the frames heard, by type.
std::string frame_list(const std::map<std::string, long long>& frames) {
  std::string out;
  for (const auto& [type, count] : frames) out += (out.empty() ? "" : ", ") + std::to_string(count) + " " + type;
  return out;
}

void verb_monitor(const MonitorArgs& a) {
  Outputs outputs({{"--connect", a.connect}}, a.force, "adp monitor");
  if (!a.csv.empty()) outputs.declare("--csv", a.csv, OutputKind::Csv);
  if (!a.json_out.empty()) outputs.declare("--json", a.json_out, OutputKind::Json);
  LinkStream s(a.connect, true);
  const bool terminal = ::isatty(STDOUT_FILENO) == 1;
  files::stop_softly(&g_stop);
  if (s.writable()) s.send(link::Type::Query, nullptr, 0);

  std::map<std::string, long long> frames;
  std::optional<link::Hello> hello;
  std::optional<link::Status> status;
  std::string csv, header;
  std::size_t record_bytes = 0;
  long long records = 0, sequence_gaps = 0, sequence_repeats = 0, tick_steps_uneven = 0, wrong_size = 0, episode = 0,
            boots_seen = 0;
  std::optional<std::uint16_t> last_sequence;
  std::optional<std::uint32_t> first_tick, last_tick, step;
  std::uint32_t max_duration = 0, last_fault = 0;
  float last_cost = 0.0f;
  auto last_print = Clock::now();
  LinkStream::Frame f;
  bool timed_out = false;

  auto print_status = [&](bool final_line) {
    const double us = hello && hello->clock_hz != 0u ? 1e6 * max_duration / hello->clock_hz : 0.0;
    const std::string line = fmt::format(
        "ticks {}  fault {}  running cost {:.6g}  max tick {} counts ({:.1f} us)  frames dropped {} (firmware) {} "
        "(link)",
        last_tick ? std::to_string(*last_tick) : std::string("-"), fault_name(static_cast<FaultCode>(last_fault)),
        last_cost, max_duration, us, status ? std::to_string(status->frames_dropped) : std::string("-"), sequence_gaps);
    if (terminal && !final_line) std::fprintf(stdout, "\r%s\033[K", line.c_str());
    else std::fprintf(stdout, "%smonitor: %s\n", terminal ? "\r" : "", line.c_str());
    std::fflush(stdout);
  };

  while (!g_stop.load()) {
    const LinkStream::Read r = s.next(f, a.timeout, &g_stop);
    if (r == LinkStream::Read::End || r == LinkStream::Read::Stopped) break;
    if (r == LinkStream::Read::Timeout) {
      timed_out = true;
      break;
    }
    ++frames[type_name(f.type)];
    // A Hello of a new boot (its boot count differs) starts a new episode:
    // the sequence and the ticks start again.
    if (f.type == static_cast<std::uint8_t>(link::Type::Hello) && f.payload.size() == link::Hello::kBytes) {
      const link::Hello h = link::Hello::decode(f.payload.data());
      if (!hello || hello->boots != h.boots) {
        if (hello || records > 0) ++episode;
        ++boots_seen;
        last_sequence.reset();
        last_tick.reset();
        step.reset();
      }
      hello = h;
    }
    // Frames lost between two sequence numbers; a frame heard again (the
    // same number, or one from up to half the sequence space back) is a
    // repeat, not 65535 lost frames.
    if (last_sequence) {
      const auto ahead = static_cast<std::uint16_t>(f.sequence - *last_sequence);
      if (ahead == 0u || ahead >= 0x8000u) ++sequence_repeats;
      else sequence_gaps += ahead - 1;
    }
    if (!last_sequence || static_cast<std::uint16_t>(f.sequence - *last_sequence) < 0x8000u) last_sequence = f.sequence;
    switch (static_cast<link::Type>(f.type)) {
      case link::Type::Hello: break;
      case link::Type::Status:
        if (f.payload.size() == link::Status::kBytes) status = link::Status::decode(f.payload.data());
        break;
      case link::Type::Telemetry: {
        if (record_bytes == 0) {
          if (hello && hello->record_bytes != f.payload.size())
            throw std::runtime_error(fmt::format("the firmware announced {}-byte records and sent {} bytes",
                                                 hello->record_bytes, f.payload.size()));
          record_bytes = f.payload.size();
          if (!with_record_of_size(record_bytes, [&](auto rec) { header = csv_header(rec); }))
            throw std::runtime_error(
                fmt::format("no telemetry record of {} bytes in these tools (a firmware built from other sources?)",
                            record_bytes));
        }
        if (f.payload.size() != record_bytes) {
          ++wrong_size;
          break;
        }
        with_record_of_size(record_bytes, [&](auto rec) {
          std::memcpy(&rec, f.payload.data(), sizeof rec);
          if (last_tick) {
            const std::uint32_t d = rec.tick - *last_tick;
            if (step && d != *step) ++tick_steps_uneven;
            if (!step) step = d;
          }
          if (!first_tick) first_tick = rec.tick;
          last_tick = rec.tick;
          max_duration = rec.tick_duration > max_duration ? rec.tick_duration : max_duration;
          last_fault = rec.fault;
          last_cost = rec.running_cost;
          if (!a.csv.empty()) csv_row(csv, episode, rec);
        });
        ++records;
        break;
      }
      default: break;
    }
    if (terminal && Clock::now() - last_print >= std::chrono::seconds(1)) {
      last_print = Clock::now();
      print_status(false);
    }
    if (a.count > 0 && records >= a.count) break;
  }
  if (records == 0 && (timed_out || frames.empty() || !g_stop.load()))
    throw std::runtime_error(timed_out
                                 ? fmt::format("timeout: no telemetry from '{}' within {} s", a.connect, a.timeout)
                                 : fmt::format("'{}' carried no telemetry frame{}", a.connect,
                                               frames.empty() ? "" : " (only " + frame_list(frames) + ")"));
  files::stop_softly(nullptr);
  if (!a.csv.empty())
    outputs.write(a.csv, "# adp monitor: " + printable(a.connect) + ", " + std::to_string(records) + " records\n" +
                             header + "\n" + csv);
  if (!a.json_out.empty()) {
    json j{{"source", a.connect},
           {"bytes", s.bytes()},
           {"frames", frames},
           {"telemetry_records", records},
           {"episodes", episode + 1},
           {"boots_seen", boots_seen},
           {"records_of_wrong_size", wrong_size},
           {"sequence_gaps", sequence_gaps},
           {"sequence_repeats", sequence_repeats},
           {"link_errors",
            {{"too_long", s.errors().too_long},
             {"malformed", s.errors().malformed},
             {"bad_crc", s.errors().bad_crc},
             {"cut_short_at_end", s.pending() > 0 ? 1 : 0}}},
           {"first_tick", first_tick ? json(*first_tick) : json(nullptr)},  // of the first episode
           {"last_tick", last_tick ? json(*last_tick) : json(nullptr)},     // of the last
           {"tick_step", step ? json(*step) : json(nullptr)},
           {"tick_steps_uneven", tick_steps_uneven},
           {"max_tick_duration_counts", max_duration},
           {"ended", g_stop.load()                       ? "interrupted"
                     : timed_out                         ? "timeout"
                     : a.count > 0 && records >= a.count ? "count"
                                                         : "end of stream"},
           {"hello", hello ? hello_json(*hello) : json(nullptr)},
           {"status", status ? status_json(*status) : json(nullptr)}};
    j["provenance"] = {{"made_by", "adp monitor"}, {"source", a.connect}};
    outputs.write(a.json_out, json_text(j));
  }
  outputs.commit();
  print_status(true);
}

struct UpdateArgs {
  std::string connect, params;
  double timeout = 5.0;
  int retries = 3;
};

// Sends one command and waits for its Ack (resending after a timeout).
link::Ack exchange(LinkStream& s, link::Type type, const std::vector<std::uint8_t>& payload, const UpdateArgs& a,
                   std::optional<link::Hello>* hello = nullptr) {
  for (int attempt = 0; attempt <= a.retries; ++attempt) {
    s.send(type, payload.data(), payload.size());
    const auto until = Clock::now() + std::chrono::duration<double>(a.timeout);
    LinkStream::Frame f;
    for (;;) {
      const double left = std::chrono::duration<double>(until - Clock::now()).count();
      if (left <= 0.0) break;
      const LinkStream::Read r = s.next(f, left);
      if (r == LinkStream::Read::End) throw std::runtime_error("'" + a.connect + "' closed the connection");
      if (r == LinkStream::Read::Timeout) break;
      if (hello != nullptr && f.type == static_cast<std::uint8_t>(link::Type::Hello) &&
          f.payload.size() == link::Hello::kBytes) {
        *hello = link::Hello::decode(f.payload.data());
        return link::Ack{};
      }
      if (hello == nullptr && f.type == static_cast<std::uint8_t>(link::Type::Ack) &&
          f.payload.size() == link::Ack::kBytes) {
        const link::Ack ack = link::Ack::decode(f.payload.data());
        if (ack.acked == static_cast<std::uint8_t>(type)) return ack;
        if (ack.acked == static_cast<std::uint8_t>(link::Type::UpdateAbort) &&
            ack.result == static_cast<std::uint8_t>(link::Result::Timeout))
          throw std::runtime_error("the firmware abandoned the update (it heard nothing for too long)");
      }
    }
  }
  throw std::runtime_error(fmt::format("timeout: no answer from '{}' to {} within {} s ({} attempts)", a.connect,
                                       type_name(static_cast<std::uint8_t>(type)), a.timeout, a.retries + 1));
}

std::string refusal(const link::Ack& ack, const std::optional<link::Hello>& hello, const blob::Dims& mine) {
  const auto result = static_cast<link::Result>(ack.result);
  std::string why = link::result_name(result);
  if (result == link::Result::Refused) {
    const auto st = static_cast<blob::Status>(ack.detail);
    why += std::string(": ") + blob::status_name(st);
    if (st == blob::Status::ShapeMismatch && hello)
      why += " (the blob is " + dims_text(mine) + ", the firmware " + dims_text(dims_of(*hello)) + ")";
  } else if (result == link::Result::BadRealTime) {
    why += std::string(": ") + app::real_time_check_name(static_cast<app::RealTimeCheck>(ack.detail));
  }
  return why;
}

void verb_update(const UpdateArgs& a) {
  const std::string text = files::read_file(a.params, input_limits().blob, "parameter blob", input_limit_hint());
  const std::vector<std::uint8_t> bytes(text.begin(), text.end());
  blobio::Decoded decoded;
  try {
    decoded = blobio::read(bytes);
  } catch (const std::exception& e) {
    throw std::runtime_error("'" + a.params + "' is not a parameter blob: " + e.what());
  }
  LinkStream s(a.connect, false);
  std::optional<link::Hello> hello;
  exchange(s, link::Type::Query, {}, a, &hello);
  const std::size_t chunk = hello && hello->chunk_bytes > 0 && hello->chunk_bytes <= link::kChunkBytes
                                ? hello->chunk_bytes
                                : link::kChunkBytes;
  if (hello && hello->slot_bytes < bytes.size())
    throw std::runtime_error(
        fmt::format("the blob is {} bytes, a slot of the firmware holds {}", bytes.size(), hello->slot_bytes));
  auto fail = [&](const char* step, const link::Ack& ack) {
    throw std::runtime_error(
        fmt::format("the firmware refused the update at {}: {}", step, refusal(ack, hello, decoded.dims)));
  };
  std::vector<std::uint8_t> p(8);
  app::frame::put_u32(p.data(), static_cast<std::uint32_t>(bytes.size()));
  app::frame::put_u32(p.data() + 4, blob::crc32(bytes.data(), bytes.size()));
  link::Ack ack = exchange(s, link::Type::UpdateBegin, p, a);
  if (ack.result != 0u) fail("begin", ack);
  std::size_t offset = 0, chunks = 0;
  // Lost acknowledgements move the offset back a chunk at a time; a firmware
  // that keeps sending it elsewhere is given up on, uncommitted.
  const std::size_t needed = (bytes.size() + chunk - 1) / chunk, most = 4 * needed + 16;
  while (offset < bytes.size()) {
    if (chunks >= most)
      throw std::runtime_error(
          fmt::format("the firmware kept asking for other offsets ({} chunks sent for a blob of "
                      "{}): the update was abandoned, nothing committed",
                      chunks, needed));
    const std::size_t take = std::min(chunk, bytes.size() - offset);
    std::vector<std::uint8_t> c(4 + take);
    app::frame::put_u32(c.data(), static_cast<std::uint32_t>(offset));
    std::memcpy(c.data() + 4, bytes.data() + offset, take);
    ack = exchange(s, link::Type::UpdateChunk, c, a);
    ++chunks;
    if (ack.result == static_cast<std::uint8_t>(link::Result::OutOfOrder) && ack.value <= bytes.size() &&
        ack.value != offset) {
      offset = ack.value;  // an Ack was lost: go on from where the firmware is
      continue;
    }
    if (ack.result != 0u) fail(fmt::format("offset {}", offset).c_str(), ack);
    if (ack.value != offset + take)
      throw std::runtime_error(
          fmt::format("the firmware acknowledged the chunk at offset {} with offset {}, not {}: "
                      "the update was abandoned, nothing committed",
                      offset, ack.value, offset + take));
    offset = ack.value;
  }
  ack = exchange(s, link::Type::UpdateCommit, {}, a);
  if (ack.result != 0u) fail("commit", ack);
  fmt::print(
      "update: {} bytes in {} chunks to slot {}, committed as sequence {}; the controller runs them since the "
      "tick after the commit\n",
      bytes.size(), chunks, static_cast<unsigned>(ack.slot), ack.value);
}

}  // namespace

void register_link_verbs(CLI::App& app) {
  {
    auto a = std::make_shared<MonitorArgs>();
    CLI::App* s =
        app.add_subcommand("monitor",
                           "Decode the real-time application's telemetry, live from a socket or from a capture");
    s->add_option("--connect", a->connect, "A Unix socket's path, tcp:HOST:PORT, or a file or FIFO to read")
        ->required();
    s->add_option("--csv", a->csv, "Decoded records to write (CSV: tick, x1..xn, v1..vm, ...)");
    s->add_option("--json", a->json_out, "Summary to write (frames, gaps, the firmware's last status)");
    s->add_flag("--force", a->force, "Replace an existing --csv or --json file that adp did not make");
    s->add_option("--count", a->count, "Stop after this many telemetry records")->check(integer_in(1, 1000000000000LL));
    s->add_option("--timeout", a->timeout, "Seconds to wait for a frame before giving up (default 10)")
        ->check(number_in(0.01, 86400.0));
    s->callback([a] { verb_monitor(*a); });
  }
  {
    auto a = std::make_shared<UpdateArgs>();
    CLI::App* s =
        app.add_subcommand("update",
                           "Send a parameter blob to the running firmware: it checks it, commits it to its other slot, "
                           "switches at a tick boundary");
    s->add_option("--connect", a->connect, "A Unix socket's path or tcp:HOST:PORT")->required();
    s->add_option("params", a->params, "Parameter blob (params.bin)")->required()->check(CLI::ExistingFile);
    s->add_option("--timeout", a->timeout, "Seconds to wait for each acknowledgement (default 5)")
        ->check(number_in(0.01, 3600.0));
    s->add_option("--retries", a->retries, "Resends of a command that got no answer (default 3)")
        ->check(integer_in(0, 100));
    s->callback([a] { verb_update(*a); });
  }
}

}  // namespace adp::cli
