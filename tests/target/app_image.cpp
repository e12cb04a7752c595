// The real-time application (app/) under QEMU on the MPS2 boards, in closed
// loop with the simulated plant on the target (as pil_loop.cpp, but driven
// by the control timer's interrupt): the plant steps in PendSV, the lowest
// priority, once per command the tick writes. Telemetry and the link go out
// on UART0 (the runner connects it to a file or a socket); this image's own
// report goes out on semihosting. Minimal runtime, no heap.
//
//   app_image blob=A.bin plant=example1|pendulum dz=b_l,b_r,s_l,a_l,c_l,s_r,a_r,c_r
//             x0=x1,x2 ticks=N [stress=HZ] [update=B.bin@K] [garbage=BYTES@K]
//             [hang=main|isr|nvic@K] [cut=OP:TEAR] [flip=BYTE] [no-provision]
//             [until_updates=U]
//
// Boots, in the reset record's phases (the RETAINED memory survives a reset):
//   phase 0  power-on, store empty: the controller boots disarmed, blob A is
//            sent to it as link frames (the path adp update takes), it
//            switches, and the image resets (AIRCR.SYSRESETREQ)
//   phase 1  boot from the store: the world starts at x0 and runs N ticks;
//            at tick K the options act:
//              update   blob B sent as link frames, one per main-loop pass
//              garbage  that many pseudo-random bytes into the link
//              hang     the main loop spins, or the tick's sensor read
//                       spins, or the tick's interrupt is disabled in the
//                       NVIC: the watchdog must reset the part
//              cut      (with update) the flash cuts power at the update's
//                       operation OP, torn by TEAR (emulated_nor.hpp)
//              flip     (with update) once switched, one bit of the new slot's
//                       payload byte BYTE is inverted, then a reset
//            then `app_summary ...` and exit 0
//   phase 2  after a reset in phase 1 (watchdog, power cut, flip): the boot
//            from the store is reported (`app_boot ...`: which blob runs,
//            A, B, neither, or none) and the image exits 0
// `no-provision`: phase 0 runs without parameters (the boot state) until
// they come over the link (adp update); the world starts at x0 when the
// controller arms. `until_updates=U`: the run ends 20 ticks after the U-th
// update that switched or was refused (or at N ticks). Before its report
// the image stops the tick and sends what telemetry is left.
// Exit codes: 0 done (the runner checks the report), 2 a bad argument, 3 a
// blob file unreadable, 4 provisioning failed, 5 a reset that should not
// have happened or did not.
#include <cstdint>
#include <cstring>

#include "adp/app/application.hpp"
#include "adp/app/frame.hpp"
#include "adp/app/link.hpp"
#include "adp/app/mps2/board.hpp"
#include "adp/app/mps2/vectors.hpp"
#include "adp/blob_layout.hpp"
#include "adp/hal/cortex_m/console.hpp"
#include "adp/hal/cortex_m/nvic.hpp"
#include "adp/hal/cortex_m/retained.hpp"
#include "adp/hal/cortex_m/semihosting.hpp"
#include "adp/params.hpp"
#include "adp/sim/models.hpp"

namespace {

using Shape = adp::PaperShape;
constexpr int n = Shape::n, m = Shape::m;
namespace models = adp::sim::models;
namespace nvic = adp::hal::cortex_m::nvic;
namespace retained = adp::hal::cortex_m::retained;
namespace semihosting = adp::hal::cortex_m::semihosting;
namespace link = adp::app::link;
using adp::hal::cortex_m::Console;

constexpr int kUsage = 2, kBadFile = 3, kProvisionFailed = 4, kBadReset = 5;
constexpr std::uint8_t kWorldPriority = 0xC0;

// ---- The world: the plant and its true dead-zone, in double.
enum class Plant : std::uint8_t { Example1, Pendulum };
struct World {
  Plant plant = Plant::Example1;
  models::DeadZoneParams<double> dead_zone{};
  double x[n] = {};
  float v[m] = {};
  std::uint32_t steps = 0;
  bool running = false;
  // The state each of the last 64 steps started from, by step.
  double history[64][n] = {};
};
World g_world;

// Test hooks.
enum class Hang : std::uint8_t { None, Main, Isr, Nvic };
volatile Hang g_hang = Hang::None;
volatile bool g_hang_now = false;

struct WorldIo {
  void read_state(float* out) noexcept {
    if (g_hang == Hang::Isr && g_hang_now) {
      for (;;) asm volatile("" ::: "memory");
    }
    for (int i = 0; i < n; ++i) out[i] = static_cast<float>(g_world.x[i]);
  }
  void write_command(const float* v) noexcept {
    for (int j = 0; j < m; ++j) g_world.v[j] = v[j];
    if (g_world.running) nvic::pend_pendsv();
  }
};

WorldIo g_io;
using AppBoard = adp::app::mps2::Board<WorldIo>;
AppBoard g_board{g_io};
using App = adp::app::Application<Shape, AppBoard>;
App g_app{g_board};

// ---- Arguments.
struct Args {
  const char* blob = nullptr;
  const char* update = nullptr;
  std::uint32_t update_at = 0;
  std::uint32_t ticks = 0;
  std::uint32_t stress_hz = 0;
  std::uint32_t garbage = 0, garbage_at = 0;
  Hang hang = Hang::None;
  std::uint32_t hang_at = 0;
  bool cut = false;
  std::uint32_t cut_op = 0, cut_tear = 0;
  bool flip = false;
  std::uint32_t flip_byte = 0;
  bool provision = true;
  std::uint32_t until_updates = 0;
  double x0[n] = {};
};

// Decimal parsing without the C library's (whose strtod allocates).
bool parse_u32(const char* text, std::uint32_t& out, char stop = '\0') {
  std::uint64_t v = 0;
  const char* p = text;
  while (*p >= '0' && *p <= '9') {
    v = v * 10u + static_cast<std::uint64_t>(*p - '0');
    if (v > 0xFFFFFFFFu) return false;
    ++p;
  }
  if (p == text || *p != stop) return false;
  out = static_cast<std::uint32_t>(v);
  return true;
}

// [-]digits[.digits][e[-]digits], to a few ulps (the mantissa's 19 digits
// exactly, then powers of ten in double).
bool parse_double(const char* text, double& out, const char*& end) {
  const char* p = text;
  const bool negative = *p == '-';
  if (*p == '-' || *p == '+') ++p;
  std::uint64_t mantissa = 0;
  int digits = 0, exponent = 0;
  bool any = false;
  for (; *p >= '0' && *p <= '9'; ++p, any = true) {
    if (digits < 19) {
      mantissa = mantissa * 10u + static_cast<std::uint64_t>(*p - '0');
      if (mantissa != 0u) ++digits;
    } else {
      ++exponent;
    }
  }
  if (*p == '.') {
    for (++p; *p >= '0' && *p <= '9'; ++p, any = true) {
      if (digits < 19) {
        mantissa = mantissa * 10u + static_cast<std::uint64_t>(*p - '0');
        if (mantissa != 0u) ++digits;
        --exponent;
      }
    }
  }
  if (!any) return false;
  if (*p == 'e' || *p == 'E') {
    ++p;
    const bool neg_exp = *p == '-';
    if (*p == '-' || *p == '+') ++p;
    int e = 0;
    if (!(*p >= '0' && *p <= '9')) return false;
    for (; *p >= '0' && *p <= '9'; ++p) e = e < 1000 ? e * 10 + (*p - '0') : e;
    exponent += neg_exp ? -e : e;
  }
  if (exponent < -330 || exponent > 310) return false;
  double v = static_cast<double>(mantissa);
  double scale = 1.0;
  for (int i = 0; i < (exponent < 0 ? -exponent : exponent); ++i) scale *= 10.0;
  v = exponent < 0 ? v / scale : v * scale;
  out = negative ? -v : v;
  end = p;
  return true;
}

// "a,b,...": exactly count numbers.
bool parse_list(const char* text, double* out, int count) {
  const char* p = text;
  for (int i = 0; i < count; ++i) {
    const char* end = nullptr;
    if (!parse_double(p, out[i], end) || *end != (i + 1 < count ? ',' : '\0')) return false;
    p = end + 1;
  }
  return true;
}

// "value@tick": splits at '@'.
bool parse_at(char* text, char*& value, std::uint32_t& at) {
  char* sep = std::strchr(text, '@');
  if (sep == nullptr) return false;
  *sep = '\0';
  value = text;
  return parse_u32(sep + 1, at);
}

bool parse_args(int argc, char** argv, Args& a, Console& out) {
  bool have_plant = false, have_dz = false, have_x0 = false;
  for (int i = 1; i < argc; ++i) {
    char* arg = argv[i];
    char* eq = std::strchr(arg, '=');
    if (std::strcmp(arg, "no-provision") == 0) {
      a.provision = false;
      continue;
    }
    if (eq == nullptr) {
      out.put("app_image: argument '").put(arg).put("' is not key=value\n");
      return false;
    }
    *eq = '\0';
    const char* key = arg;
    char* value = eq + 1;
    bool ok = true;
    if (std::strcmp(key, "blob") == 0) {
      a.blob = value;
    } else if (std::strcmp(key, "plant") == 0) {
      have_plant = true;
      if (std::strcmp(value, "example1") == 0) g_world.plant = Plant::Example1;
      else if (std::strcmp(value, "pendulum") == 0) g_world.plant = Plant::Pendulum;
      else ok = false;
    } else if (std::strcmp(key, "dz") == 0) {
      double d[8];
      ok = have_dz = parse_list(value, d, 8);
      g_world.dead_zone = models::DeadZoneParams<double>{d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7]};
    } else if (std::strcmp(key, "x0") == 0) {
      ok = have_x0 = parse_list(value, a.x0, n);
    } else if (std::strcmp(key, "ticks") == 0) {
      ok = parse_u32(value, a.ticks);
    } else if (std::strcmp(key, "stress") == 0) {
      ok = parse_u32(value, a.stress_hz) && a.stress_hz > 0u;
    } else if (std::strcmp(key, "update") == 0) {
      char* file = nullptr;
      ok = parse_at(value, file, a.update_at);
      a.update = file;
    } else if (std::strcmp(key, "garbage") == 0) {
      char* count = nullptr;
      ok = parse_at(value, count, a.garbage_at) && parse_u32(count, a.garbage);
    } else if (std::strcmp(key, "hang") == 0) {
      char* what = nullptr;
      ok = parse_at(value, what, a.hang_at);
      if (ok && std::strcmp(what, "main") == 0) a.hang = Hang::Main;
      else if (ok && std::strcmp(what, "isr") == 0) a.hang = Hang::Isr;
      else if (ok && std::strcmp(what, "nvic") == 0) a.hang = Hang::Nvic;
      else ok = false;
    } else if (std::strcmp(key, "cut") == 0) {
      char* colon = std::strchr(value, ':');
      ok = colon != nullptr;
      if (ok) {
        *colon = '\0';
        ok = parse_u32(value, a.cut_op) && parse_u32(colon + 1, a.cut_tear);
      }
      a.cut = ok;
    } else if (std::strcmp(key, "until_updates") == 0) {
      ok = parse_u32(value, a.until_updates) && a.until_updates > 0u;
    } else if (std::strcmp(key, "flip") == 0) {
      ok = a.flip = parse_u32(value, a.flip_byte);
    } else {
      out.put("app_image: unknown key '").put(key).put("'\n");
      return false;
    }
    if (!ok) {
      out.put("app_image: bad value for '").put(key).put("'\n");
      return false;
    }
  }
  if (a.blob == nullptr || !have_plant || !have_dz || !have_x0 || a.ticks == 0u) {
    out.put("app_image: needs blob=, plant=, dz=, x0= and ticks=\n");
    return false;
  }
  if ((a.cut || a.flip) && a.update == nullptr) {
    out.put("app_image: cut= and flip= act on an update=\n");
    return false;
  }
  return true;
}

// ---- Blobs from the host.
constexpr std::size_t kMaxBlob = 8192;
std::uint8_t g_blob_a[kMaxBlob];
std::uint8_t g_blob_b[kMaxBlob];
std::size_t g_size_a = 0, g_size_b = 0;

bool read_file(const char* path, std::uint8_t* buffer, std::size_t& size) {
  const std::int32_t h = semihosting::open(path, semihosting::Mode::ReadBinary);
  if (h < 0) return false;
  const std::int32_t length = semihosting::file_length(h);
  bool ok = length > 0 && static_cast<std::size_t>(length) <= kMaxBlob;
  if (ok) ok = semihosting::read(h, buffer, static_cast<std::size_t>(length)) == length;
  semihosting::close(h);
  size = ok ? static_cast<std::size_t>(length) : 0u;
  return ok;
}

// ---- A blob as the link frames adp update sends, fed one frame per
// main-loop pass into the application's receive ring (as the UART's
// interrupt would).
class Feeder {
 public:
  void start(const std::uint8_t* blob, std::size_t size) {
    blob_ = blob;
    size_ = size;
    next_ = 0;
    stage_ = Stage::Begin;
  }
  bool done() const { return stage_ == Stage::Done; }
  // Feeds the next frame; false when there is none.
  bool feed(App& app) {
    std::uint8_t payload[link::kMaxHostPayload];
    std::size_t bytes = 0;
    link::Type type = link::Type::Query;
    switch (stage_) {
      case Stage::Begin:
        adp::app::frame::put_u32(payload, static_cast<std::uint32_t>(size_));
        adp::app::frame::put_u32(payload + 4, adp::blob::crc32(blob_, size_));
        bytes = 8;
        type = link::Type::UpdateBegin;
        stage_ = Stage::Chunks;
        break;
      case Stage::Chunks: {
        const std::size_t take = size_ - next_ < link::kChunkBytes ? size_ - next_ : link::kChunkBytes;
        adp::app::frame::put_u32(payload, static_cast<std::uint32_t>(next_));
        std::memcpy(payload + 4, blob_ + next_, take);
        bytes = 4 + take;
        type = link::Type::UpdateChunk;
        next_ += take;
        if (next_ == size_) stage_ = Stage::Commit;
        break;
      }
      case Stage::Commit:
        type = link::Type::UpdateCommit;
        stage_ = Stage::Done;
        break;
      case Stage::Done: return false;
    }
    const std::size_t wire =
        adp::app::frame::encode(static_cast<std::uint8_t>(type), sequence_++, payload, bytes, scratch_, out_);
    // A delimiter first, as adp update sends it: whatever half frame the
    // receiver holds ends there.
    app.on_uart_rx(0u);
    for (std::size_t i = 0; i < wire; ++i) app.on_uart_rx(out_[i]);
    return true;
  }

 private:
  enum class Stage : std::uint8_t { Begin, Chunks, Commit, Done };
  const std::uint8_t* blob_ = nullptr;
  std::size_t size_ = 0, next_ = 0;
  Stage stage_ = Stage::Done;
  std::uint16_t sequence_ = 0;
  std::uint8_t scratch_[adp::app::frame::kHeaderBytes + link::kMaxHostPayload + adp::app::frame::kCrcBytes];
  std::uint8_t out_[adp::app::frame::wire_bytes(link::kMaxHostPayload)];
};
Feeder g_feeder;

// ---- Reports.
enum Word : unsigned { kPhase, kUpdateOps, kScenarioTicks, kFlipDone };

void put_kv(Console& out, const char* key, std::uint32_t v) { out.put(' ').put(key).put('=').put_uint(v); }

void report(Console& out, const char* what) {
  const link::Status s = g_app.status();
  const retained::ResetRecord& r = retained::reset_record();
  out.put(what);
  put_kv(out, "ticks", s.ticks);
  put_kv(out, "frames_sent", s.frames_sent);
  put_kv(out, "frames_dropped", s.frames_dropped);
  put_kv(out, "deadline_misses", s.deadline_misses);
  put_kv(out, "late_ticks", s.late_ticks);
  put_kv(out, "overruns", s.overruns);
  put_kv(out, "max_isr_counts", s.max_isr_counts);
  put_kv(out, "max_period_error_counts", s.max_period_error_counts);
  put_kv(out, "period_counts", s.period_counts);
  put_kv(out, "decimation", s.decimation);
  put_kv(out, "updates", s.updates);
  put_kv(out, "updates_refused", s.updates_refused);
  put_kv(out, "ticks_missed_during_update", s.ticks_missed_during_update);
  put_kv(out, "active_sequence", s.active_sequence);
  put_kv(out, "link_errors", s.link_errors);
  put_kv(out, "rx_dropped", s.rx_dropped);
  put_kv(out, "busy_counts", s.busy_counts);
  put_kv(out, "watchdog_feeds", s.watchdog_feeds);
  put_kv(out, "fault", s.fault);
  put_kv(out, "armed", (s.flags & link::Status::kArmed) != 0u ? 1u : 0u);
  put_kv(out, "fell_back", (s.flags & link::Status::kFellBack) != 0u ? 1u : 0u);
  put_kv(out, "slot0", s.slot_states & 0xFFu);
  put_kv(out, "slot1", (s.slot_states >> 8) & 0xFFu);
  put_kv(out, "active_slot", (s.slot_states >> 16) & 0xFFu);
  put_kv(out, "boot_status", s.boot_status);
  put_kv(out, "boots", r.boots);
  put_kv(out, "reset_cause", r.cause);
  put_kv(out, "watchdog_resets", r.watchdog_resets);
  put_kv(out, "nmi_count", r.nmi_count);
  put_kv(out, "update_ops", r.user[kUpdateOps]);
  put_kv(out, "world_steps", g_world.steps);
  out.put(" x1=").put_sci(static_cast<float>(g_world.x[0]), 7).put(" x2=").put_sci(static_cast<float>(g_world.x[1]), 7);
  out.put('\n');
  out.flush();
}

// Which blob the active slot holds: 1 A, 2 B, 3 neither, 0 none.
std::uint32_t running_blob() {
  const int slot = g_app.active_slot();
  if (slot < 0 || !g_app.controller().armed()) return 0u;
  const adp::hal::ParamView v = g_app.store().payload(static_cast<std::size_t>(slot));
  if (v.size == g_size_a && std::memcmp(v.data, g_blob_a, g_size_a) == 0) return 1u;
  if (g_size_b != 0u && v.size == g_size_b && std::memcmp(v.data, g_blob_b, g_size_b) == 0) return 2u;
  return 3u;
}

[[noreturn]] void finish(int code) { semihosting::exit(code); }

// Steps the application until the fed update has switched (or n passes).
bool provision(const std::uint8_t* blob, std::size_t size) {
  g_feeder.start(blob, size);
  const std::uint32_t before = g_app.status().updates;
  for (std::uint32_t pass = 0; pass < 100000u; ++pass) {
    g_feeder.feed(g_app);
    g_app.step();
    if (g_feeder.done() && g_app.status().updates != before && !g_app.switch_pending()) return true;
  }
  return false;
}

}  // namespace

ADP_MPS2_APPLICATION_VECTORS(g_app)

// The world steps once per command written: x_{k+1} = f(x_k) + g(x_k) Phi(v_k).
extern "C" void PendSV_Handler() noexcept {
  for (int i = 0; i < n; ++i) g_world.history[g_world.steps % 64u][i] = g_world.x[i];
  const double u[m] = {models::dead_zone_output(g_world.dead_zone, static_cast<double>(g_world.v[0]))};
  double x_next[n];
  if (g_world.plant == Plant::Example1) models::Example1::step(g_world.x, u, x_next);
  else models::Pendulum::step(g_world.x, u, x_next);
  for (int i = 0; i < n; ++i) g_world.x[i] = x_next[i];
  ++g_world.steps;
}

int main(int argc, char** argv) {
  Console out;
  g_board.init();
  g_board.set_wake_companion(true);
  nvic::set_pendsv_priority(kWorldPriority);
  retained::ResetRecord& record = retained::reset_record();
  Args a;
  if (!parse_args(argc, argv, a, out)) finish(kUsage);
  if (!read_file(a.blob, g_blob_a, g_size_a) || (a.update != nullptr && !read_file(a.update, g_blob_b, g_size_b))) {
    out.put("app_image: cannot read ").put(a.blob).put(a.update != nullptr ? " or the update blob" : "").put('\n');
    finish(kBadFile);
  }
  adp::app::Application<Shape, AppBoard>::Options options;
  if (a.stress_hz != 0u) options.stress_period = 1.0f / static_cast<float>(a.stress_hz);
  const std::uint32_t phase = record.user[kPhase];
  out.put("app_image: ")
      .put(adp::hal::board::kName)
      .put(" boot ")
      .put_uint(record.boots)
      .put(" phase ")
      .put_uint(phase)
      .put(" cause ")
      .put_uint(record.cause)
      .put('\n');
  out.flush();

  if (phase == 0u && a.provision) {
    // An empty store: boot disarmed, take blob A over the link, reset.
    g_app.boot(options);
    if (g_app.controller().armed() || !provision(g_blob_a, g_size_a) || !g_app.controller().armed()) {
      report(out, "app_provision_failed");
      finish(kProvisionFailed);
    }
    report(out, "app_provisioned");
    record.user[kPhase] = 1u;
    record.pending_cause = static_cast<std::uint32_t>(retained::ResetCause::Software);
    nvic::system_reset();
  }

  if (phase == 2u) {
    // After a reset in phase 1: what boots.
    g_app.boot(options);
    out.put("app_boot running=").put_uint(running_blob());
    report(out, "");
    finish(0);
  }

  // Phase 1 (or an unprovisioned phase 0): the closed loop.
  for (int i = 0; i < n; ++i) g_world.x[i] = a.x0[i];
  g_hang = a.hang;
  g_app.boot(options);
  g_world.running = g_app.controller().armed();
  std::uint32_t stop_at = a.ticks;
  std::uint32_t garbage_left = a.garbage;
  std::uint32_t lcg = 12345u;
  bool updating = false, update_done = false;
  std::uint32_t updates_before = 0, refused_before = 0;
  for (;;) {
    const std::uint32_t k = g_app.ticks();
    if (a.update != nullptr && !updating && !update_done && k >= a.update_at) {
      updating = true;
      updates_before = g_app.status().updates;
      refused_before = g_app.status().updates_refused;
      g_feeder.start(g_blob_b, g_size_b);
      if (a.cut) g_board.flash().arm_cut(a.cut_op, a.cut_tear);
      else g_board.flash().arm_cut(adp::hal::EmulatedNor<adp::app::mps2::ResetPowerSupply>::kNoCut, 0);
      record.user[kPhase] = a.cut ? 2u : 1u;
    }
    if (updating) {
      g_feeder.feed(g_app);
      const link::Status now = g_app.status();
      if (g_feeder.done() && !g_app.switch_pending() &&
          now.updates + now.updates_refused != updates_before + refused_before) {
        updating = false;
        update_done = true;
        record.user[kUpdateOps] = g_board.flash().operations();
        // The world's state at the switch's tick, exactly (the world steps
        // once per tick from tick 0 of this boot).
        const std::uint32_t at = g_app.switch_tick();
        if (g_app.status().updates != updates_before && g_world.steps - at < 64u) {
          out.put("app_switch tick=").put_uint(at);
          for (int i = 0; i < n; ++i) {
            std::uint64_t bits;
            std::memcpy(&bits, &g_world.history[at % 64u][i], sizeof bits);
            out.put(i == 0 ? " x1_bits=" : " x2_bits=")
                .put_hex(static_cast<std::uint32_t>(bits >> 32))
                .put_hex(static_cast<std::uint32_t>(bits));
          }
          out.put('\n');
          out.flush();
        }
        if (a.cut) {
          out.put("app_image: the update ended before flash operation ").put_uint(a.cut_op).put('\n');
          report(out, "app_summary");
          finish(kBadReset);
        }
        if (a.flip && g_app.status().updates != updates_before) {
          // One bit of the new slot's payload, then a reset.
          const int newest = g_app.store().select().order[0];
          std::uint8_t* slot = const_cast<std::uint8_t*>(g_board.flash().read(static_cast<std::size_t>(newest)).data);
          slot[adp::app::SlotStore<adp::app::mps2::Flash>::kHeaderBytes + a.flip_byte] ^= 0x10u;
          record.user[kPhase] = 2u;
          record.pending_cause = static_cast<std::uint32_t>(retained::ResetCause::Software);
          report(out, "app_flipped");
          nvic::system_reset();
        }
      }
    }
    if (garbage_left != 0u && k >= a.garbage_at) {
      // A burst of up to 64 bytes per pass.
      for (int i = 0; i < 64 && garbage_left != 0u; ++i, --garbage_left) {
        lcg = lcg * 1664525u + 1013904223u;
        g_app.on_uart_rx(static_cast<std::uint8_t>(lcg >> 24));
      }
    }
    if (a.hang != Hang::None && k >= a.hang_at && !g_hang_now) {
      record.user[kPhase] = 2u;
      g_hang_now = true;
      out.put("app_image: hang ")
          .put(a.hang == Hang::Main  ? "main"
               : a.hang == Hang::Isr ? "isr"
                                     : "nvic")
          .put(" at tick ")
          .put_uint(k)
          .put('\n');
      out.flush();
      if (a.hang == Hang::Main) {
        for (;;) asm volatile("" ::: "memory");
      }
      if (a.hang == Hang::Nvic) nvic::disable(adp::hal::board::kTimer0Irq);
    }
    if (!g_world.running && g_app.controller().armed()) g_world.running = true;
    if (a.until_updates != 0u && stop_at == a.ticks) {
      const link::Status now = g_app.status();
      if (now.updates + now.updates_refused >= a.until_updates) stop_at = k + 20u;
    }
    if (k >= stop_at) break;
    g_app.step();
  }
  // The rest of the telemetry out, then the report.
  nvic::disable(adp::hal::board::kTimer0Irq);
  for (std::uint32_t pass = 0; pass < 100000u && !g_app.drained(); ++pass) g_app.step(false);
  if (a.hang != Hang::None) {
    out.put("app_image: no watchdog reset\n");
    report(out, "app_summary");
    finish(kBadReset);
  }
  report(out, "app_summary");
  finish(0);
}
