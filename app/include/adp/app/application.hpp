// The controller as a real-time application: a timer interrupt runs the
// tick, the main loop does everything else and sleeps between events.
//
//   on_tick()        the control timer's interrupt, at the highest priority
//                    the application uses: checks its own deadline, switches
//                    parameters if a switch is pending (at this tick
//                    boundary, before the tick), runs Controller::tick(),
//                    whose record goes into the telemetry ring, and counts
//                    its progress for the watchdog
//   on_uart_rx/tx    the UART's interrupts, below the tick: bytes into and
//                    out of two byte rings, nothing else
//   step()           one pass of the main loop (thread mode): telemetry
//                    records into frames, received frames into commands
//                    (link.hpp: queries, updates), a status frame once a
//                    second, the watchdog fed only if the tick has run since
//                    the last feed, then sleep until the next interrupt
//   on_watchdog_nmi  the watchdog's first expiry: the neutral command to the
//                    actuator; the reset follows at its second expiry
//
// Deadline: each tick checks that the clock advanced by one period since the
// previous tick's entry, within 1% (else that tick came late: a tick was
// missed or delayed), and that the previous interrupt finished within its
// budget, half the period (the main loop keeps the other half). A miss is
// counted and raised as FaultCode::DeadlineMiss through the controller's
// fault latches (Controller::raise), held or report-only as the blob says.
// Both limits come from the blob's sample period (Params::real_time) in
// clock counts; the blob's tick_budget is the controller's own, coarser,
// check of the tick alone and stays as it is.
//
// The tick's interrupt does the same instructions every tick (the
// controller's tick is branch-free, the telemetry ring's publish and the
// deadline checks too), except the tick at which a parameter switch
// happens, which copies the staged set first.
//
// Board: the part's peripherals, all noexcept (app/mps2/board.hpp for the
// MPS2 boards, a simulated board in the host tests):
//   static constexpr std::uint32_t kClockHz;   clock counts per second
//   static constexpr std::uint32_t kBaud;      the UART's baud rate
//   using Flash = <a slot store, hal/interfaces.hpp>;   Flash& flash();
//   std::uint32_t now();                       free-running clock, wrapping
//   void read_state(float*); void write_command(const float*);   the part's IO
//   void start_tick(std::uint32_t period_counts); void set_tick_period(std::uint32_t);
//   void clear_tick();                         acknowledge the tick's interrupt
//   void start_watchdog(std::uint32_t counts); void set_watchdog(std::uint32_t counts);
//   void feed_watchdog();
//   void start_uart(std::uint32_t baud); void uart_write(std::uint8_t);
//   bool uart_ready();                         room in the transmit buffer
//   void mask_uart_tx(bool masked);            the UART TX interrupt off/on
//   void disable_interrupts(); void enable_interrupts();
//   void wait_for_interrupt();                 sleep (returns at once if one is pending)
//   std::uint32_t boots(); std::uint32_t reset_cause();
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "adp/app/frame.hpp"
#include "adp/app/link.hpp"
#include "adp/app/realtime.hpp"
#include "adp/app/slot_store.hpp"
#include "adp/app/spsc_ring.hpp"
#include "adp/app/update.hpp"
#include "adp/blob_reader.hpp"
#include "adp/controller.hpp"
#include "adp/fault.hpp"
#include "adp/params.hpp"
#include "adp/telemetry.hpp"

namespace adp::app {

// The period the tick runs at with no parameters (disarmed, neutral
// command): the link and the watchdog keep working so that parameters can
// be sent.
constexpr float kBootPeriod = 0.01f;
// The watchdog's timeout: this many periods, and at least kWatchdogMinSeconds.
constexpr std::uint32_t kWatchdogPeriods = 4;
constexpr float kWatchdogMinSeconds = 0.005f;
// An update that receives nothing for this long is abandoned (the clock's
// differences wrap at 2^32 counts, 171 s at 25 MHz: durations are compared
// as signed differences and saturate below 2^31 counts).
constexpr float kUpdateTimeoutSeconds = 80.0f;
// The tick must have at least this many clock counts per period (the
// interrupt's own instructions at one per count, with margin).
constexpr std::uint32_t kMinPeriodCounts = 1000;

template <class S, class Board, class Nets = FloatNetworks>
class Application {
 public:
  static constexpr int n = S::n, m = S::m;
  using Record = Telemetry<n, m>;
  using Flash = typename Board::Flash;

  struct Options {
    // > 0: run the tick at this period whatever the blob says (the stress
    // mode), with the smallest telemetry decimation the link carries.
    float stress_period = 0.0f;
  };

  // The controller's HAL: the board's IO and clock, the telemetry ring.
  struct TickHal {
    Application* app;
    std::uint32_t now() noexcept { return app->board_.now(); }
    void read_state(float* x) noexcept { app->board_.read_state(x); }
    void write_command(const float* v) noexcept { app->board_.write_command(v); }
    void record(const Record& r) noexcept { app->on_record(r); }
  };

  explicit Application(Board& board) noexcept
      : board_(board), store_(board.flash()), receiver_(store_), hal_{this}, controller_(hal_) {}
  Application(const Application&) = delete;
  Application& operator=(const Application&) = delete;

  // Selects and loads the newest valid slot, then starts the UART, the
  // tick and the watchdog. With no slot that loads, the controller stays
  // disarmed (BadParams, the reason in boot_status()) and the tick runs at
  // kBootPeriod with the neutral command.
  void boot(const Options& options = Options{}) noexcept {
    options_ = options;
    boot_status_ = blob::Status::NotLoaded;
    selection_ = store_.select();
    for (int i = 0; i < selection_.candidates; ++i) {
      const int slot = selection_.order[i];
      const hal::ParamView v = store_.payload(static_cast<std::size_t>(slot));
      blob::Status s = blob::load(v.data, v.size, staging_);
      if (s == blob::Status::Ok && check_staged() != RealTimeCheck::Ok) s = blob::Status::BadRange;
      if (s == blob::Status::Ok) s = controller_.adopt(staging_);
      boot_status_ = s;
      if (s != blob::Status::Ok) {
        selection_.fell_back = true;  // the newest valid slot did not load
        continue;
      }
      active_slot_ = slot;
      active_sequence_ = selection_.slots[slot].sequence;
      break;
    }
    apply_settings(active_slot_ >= 0 ? &staging_ : nullptr);
    board_.start_uart(Board::kBaud);
    send_hello();
    board_.start_tick(period_);
    feed_interval_ = watchdog_counts() / 4u;
    board_.start_watchdog(watchdog_counts());
  }

  // One pass of the main loop; then, with `may_sleep` and nothing to do, a
  // sleep until the next interrupt.
  void step(bool may_sleep = true) noexcept {
    const std::uint32_t wake = board_.now();
    drain_telemetry();
    std::uint8_t byte;
    while (rx_.pop(byte))
      if (decoder_.feed(byte)) handle_frame();
    if (switched_.load(std::memory_order_acquire)) finish_switch();
    // (The last message may be newer than `wake`: it was handled in this pass.)
    if (receiver_.active() && static_cast<std::int32_t>(board_.now() - last_update_message_) >
                                  static_cast<std::int32_t>(seconds_to_counts(kUpdateTimeoutSeconds))) {
      receiver_.abort();
      updating_.store(false, std::memory_order_relaxed);
      link::Ack a;
      a.acked = static_cast<std::uint8_t>(link::Type::UpdateAbort);
      a.result = static_cast<std::uint8_t>(link::Result::Timeout);
      send_ack(a);
    }
    if (wake - last_status_ >= Board::kClockHz) {
      last_status_ = wake;
      send_status();
    }
    // The watchdog: fed only if the tick has run since the last feed, and
    // at most every quarter timeout (no need to feed it every tick).
    const std::uint32_t progress = progress_.load(std::memory_order_acquire);
    if (progress != fed_progress_ && wake - last_feed_ >= feed_interval_) {
      board_.feed_watchdog();
      fed_progress_ = progress;
      last_feed_ = wake;
      ++watchdog_feeds_;
    }
    start_tx();
    // Sleep unless an interrupt brought work meanwhile: the check and the
    // WFI run with interrupts masked, and WFI wakes on a pending one.
    board_.disable_interrupts();
    const bool idle = may_sleep && telemetry_.empty() && rx_.empty() && !switched_.load(std::memory_order_relaxed);
    busy_counts_ += board_.now() - wake;
    if (idle) board_.wait_for_interrupt();
    board_.enable_interrupts();
  }

  [[noreturn]] void run() noexcept {
    for (;;) step();
  }

  // ---- Interrupt entry points.

  void on_tick() noexcept {
    const std::uint32_t t = board_.now();
    board_.clear_tick();
    const std::uint32_t dt = t - last_entry_;
    const std::uint32_t error = FaultManager::pick(dt > period_, dt - period_, period_ - dt);
    const bool late = have_last_ & (error > tolerance_);
    const bool overran = last_isr_ > budget_;
    const bool miss = late | overran;
    late_ticks_ += static_cast<std::uint32_t>(late);
    overruns_ += static_cast<std::uint32_t>(overran);
    deadline_misses_ += static_cast<std::uint32_t>(miss);
    missed_during_update_ +=
        static_cast<std::uint32_t>(miss) & static_cast<std::uint32_t>(updating_.load(std::memory_order_relaxed));
    max_period_error_ = FaultManager::pick(have_last_ & (error > max_period_error_), error, max_period_error_);
    controller_.raise(fault_bit(FaultCode::DeadlineMiss) * static_cast<std::uint32_t>(miss));
    last_entry_ = t;
    have_last_ = true;
    if (pending_switch_.load(std::memory_order_acquire)) switch_now();
    controller_.tick();
    progress_.store(progress_.load(std::memory_order_relaxed) + 1u, std::memory_order_release);
    const std::uint32_t d = board_.now() - t;
    last_isr_ = d;
    max_isr_ = FaultManager::pick(d > max_isr_, d, max_isr_);
  }

  void on_uart_rx(std::uint8_t byte) noexcept { rx_.push(byte); }

  // The UART's transmit buffer emptied: refill it while it has room (one
  // byte on a CMSDK UART at speed; a UART that drains at once, as QEMU's
  // does, takes a whole frame in one interrupt).
  void on_uart_tx_ready() noexcept {
    if (tx_.empty()) {
      tx_idle_ = true;
      return;
    }
    do {
      const std::uint8_t b = tx_.front();
      tx_.pop();
      board_.uart_write(b);
    } while (!tx_.empty() && board_.uart_ready());
  }

  // The watchdog's first expiry: the safe command now, the reset follows.
  void on_watchdog_nmi() noexcept {
    float v[m];
    for (int j = 0; j < m; ++j) v[j] = controller_.params().command_neutral[j];
    board_.write_command(v);
  }

  // ---- What the application reports (Status frames, tests).
  link::Status status() const noexcept {
    link::Status s;
    s.ticks = progress_.load(std::memory_order_relaxed);
    s.frames_sent = frames_sent_;
    s.frames_dropped = telemetry_.dropped();
    s.deadline_misses = deadline_misses_;
    s.late_ticks = late_ticks_;
    s.overruns = overruns_;
    s.max_isr_counts = max_isr_;
    s.max_period_error_counts = max_period_error_;
    s.period_counts = period_;
    s.decimation = decimation_;
    s.updates = updates_;
    s.updates_refused = updates_refused_;
    s.ticks_missed_during_update = missed_during_update_;
    s.active_sequence = active_sequence_;
    const frame::DecodeErrors& e = decoder_.errors();
    s.link_errors = e.too_long + e.malformed + e.bad_crc;
    s.rx_dropped = rx_.dropped();
    s.busy_counts = busy_counts_;
    s.watchdog_feeds = watchdog_feeds_;
    s.fault = static_cast<std::uint32_t>(controller_.fault());
    s.flags = (controller_.armed() ? link::Status::kArmed : 0u) |
              (selection_.fell_back ? link::Status::kFellBack : 0u) |
              (updating_.load(std::memory_order_relaxed) ? link::Status::kUpdating : 0u) |
              (options_.stress_period > 0.0f ? link::Status::kStress : 0u);
    s.slot_states = static_cast<std::uint32_t>(selection_.slots[0].state) |
                    (static_cast<std::uint32_t>(selection_.slots[1].state) << 8) |
                    (static_cast<std::uint32_t>(active_slot_ < 0 ? 0xFF : active_slot_) << 16);
    s.boot_status = static_cast<std::uint32_t>(boot_status_);
    return s;
  }

  const Controller<S, TickHal, Nets>& controller() const noexcept { return controller_; }
  blob::Status boot_status() const noexcept { return boot_status_; }
  const typename SlotStore<Flash>::Selection& selection() const noexcept { return selection_; }
  int active_slot() const noexcept { return active_slot_; }
  std::uint32_t active_sequence() const noexcept { return active_sequence_; }
  std::uint32_t period_counts() const noexcept { return period_; }
  // The tick index of the last parameter switch (the first tick that ran
  // the new set); 0 before any.
  std::uint32_t switch_tick() const noexcept { return switch_tick_; }
  std::uint32_t decimation() const noexcept { return decimation_; }
  std::uint32_t ticks() const noexcept { return progress_.load(std::memory_order_relaxed); }
  bool switch_pending() const noexcept { return pending_switch_.load(std::memory_order_relaxed); }
  // Every record framed and every byte handed to the UART.
  bool drained() const noexcept { return telemetry_.empty() && tx_.empty() && tx_idle_; }
  SlotStore<Flash>& store() noexcept { return store_; }
  std::uint32_t watchdog_counts() const noexcept {
    const std::uint32_t by_periods = kWatchdogPeriods * period_;
    const std::uint32_t floor = seconds_to_counts(kWatchdogMinSeconds);
    return by_periods > floor ? by_periods : floor;
  }

  static constexpr std::size_t kTelemetrySlots = 16;
  static constexpr std::size_t kTxBytes = 1024;
  static constexpr std::size_t kRxBytes = 256;

 private:
  static std::uint32_t seconds_to_counts(float s) noexcept {
    const float counts = s * static_cast<float>(Board::kClockHz);
    return counts >= 2147483520.0f ? 0x7FFFFF80u : static_cast<std::uint32_t>(counts);
  }

  RealTimeCheck check_staged() const noexcept {
    return check_real_time(staging_, Board::kBaud, Board::kClockHz, kMinPeriodCounts);
  }

  // Period, decimation and the deadline limits of a parameter set (nullptr:
  // none, the boot period), or of the stress mode.
  void apply_settings(const Params<S>* p) noexcept {
    float period = p != nullptr ? p->real_time[kSamplePeriod] : kBootPeriod;
    std::uint32_t decimation = p != nullptr ? static_cast<std::uint32_t>(p->real_time[kTelemetryDecimation]) : 1u;
    if (options_.stress_period > 0.0f) {
      period = options_.stress_period;
      const LinkBudget b = link_budget(telemetry_wire_bytes<n, m>(), period, 1u, Board::kBaud);
      decimation = b.min_decimation > 0u ? b.min_decimation : kMaxDecimation;
    } else if (p == nullptr) {
      const LinkBudget b = link_budget(telemetry_wire_bytes<n, m>(), period, 1u, Board::kBaud);
      decimation = b.min_decimation > 0u ? b.min_decimation : kMaxDecimation;
    }
    period_ = app::period_counts(period, Board::kClockHz);
    decimation_ = decimation;
    decimation_count_ = 0;
    tolerance_ = period_ / 100u;
    budget_ = period_ / 2u;
  }

  // The telemetry sink of the tick: always copies, publishes every
  // decimation-th record, without a branch.
  void on_record(const Record& r) noexcept {
    telemetry_.slot() = r;
    const std::uint32_t c = decimation_count_ + 1u;
    const bool hit = c >= decimation_;
    decimation_count_ = c * static_cast<std::uint32_t>(!hit);
    telemetry_.publish(hit);
  }

  // In the tick's interrupt, before the tick.
  void switch_now() noexcept {
    controller_.adopt(staging_);
    apply_settings(&staging_);
    board_.set_tick_period(period_);
    last_entry_ = board_.now();  // the timer counts the new period from the write
    ++updates_;
    switch_tick_ = progress_.load(std::memory_order_relaxed);
    updating_.store(false, std::memory_order_relaxed);
    pending_switch_.store(false, std::memory_order_relaxed);
    switched_.store(true, std::memory_order_release);
  }

  // In the main loop, after the switch.
  void finish_switch() noexcept {
    switched_.store(false, std::memory_order_relaxed);
    active_slot_ = static_cast<int>(commit_ack_.slot);
    active_sequence_ = commit_ack_.value;
    selection_ = store_.select();
    feed_interval_ = watchdog_counts() / 4u;
    board_.set_watchdog(watchdog_counts());
    send_ack(commit_ack_);
  }

  // The slot an update writes: the one not running.
  std::size_t inactive_slot() const noexcept { return active_slot_ == 0 ? 1u : 0u; }

  void handle_frame() noexcept {
    const auto type = static_cast<link::Type>(decoder_.type());
    const std::uint8_t* p = decoder_.payload();
    const std::size_t size = decoder_.size();
    link::Ack a;
    a.acked = decoder_.type();
    const bool was_updating = receiver_.active();
    switch (type) {
      case link::Type::Query:
        send_hello();
        send_status();
        return;
      case link::Type::UpdateBegin:
        last_update_message_ = board_.now();
        if (pending_switch_.load(std::memory_order_relaxed) || switched_.load(std::memory_order_relaxed)) {
          a.result = static_cast<std::uint8_t>(link::Result::Busy);
          break;
        }
        updating_.store(true, std::memory_order_relaxed);
        a = receiver_.begin(p, size, inactive_slot());
        break;
      case link::Type::UpdateChunk:
        last_update_message_ = board_.now();
        a = receiver_.chunk(p, size);
        break;
      case link::Type::UpdateCommit:
        last_update_message_ = board_.now();
        a = commit(size);
        if (a.result == 0u) return;  // acknowledged once the tick has switched
        break;
      case link::Type::UpdateAbort: receiver_.abort(); break;
      default: a.result = static_cast<std::uint8_t>(link::Result::UnknownType); break;
    }
    // An update that ended here without a switch was refused (or aborted).
    if (!receiver_.active() && !pending_switch_.load(std::memory_order_relaxed)) {
      if (a.result != 0u && (was_updating || type == link::Type::UpdateBegin)) ++updates_refused_;
      updating_.store(false, std::memory_order_relaxed);
    }
    send_ack(a);
  }

  link::Ack commit(std::size_t size) noexcept {
    link::Ack a = receiver_.verify(size, staging_);
    if (a.result != 0u) return a;
    const RealTimeCheck rt = check_staged();
    if (rt != RealTimeCheck::Ok) {
      receiver_.abort();
      a.result = static_cast<std::uint8_t>(link::Result::BadRealTime);
      a.detail = static_cast<std::uint8_t>(rt);
      return a;
    }
    // The network backend must take the set before it is committed (a
    // fixed-point backend quantises; the float one always does).
    {
      typename Nets::template For<S> probe{};
      const blob::Status s = probe.load(staging_);
      if (s != blob::Status::Ok) {
        receiver_.abort();
        a.result = static_cast<std::uint8_t>(link::Result::Refused);
        a.detail = static_cast<std::uint8_t>(s);
        return a;
      }
    }
    a = receiver_.commit_slot();
    if (a.result != 0u) return a;
    commit_ack_ = a;
    pending_switch_.store(true, std::memory_order_release);
    return a;
  }

  void drain_telemetry() noexcept {
    while (!telemetry_.empty() && tx_.free() >= frame::wire_bytes(sizeof(Record))) {
      send_frame(link::Type::Telemetry, &telemetry_.front(), sizeof(Record));
      telemetry_.pop();
      ++frames_sent_;
    }
  }

  void send_hello() noexcept {
    link::Hello h;
    const blob::Dims d = S::dims();
    h.dims[0] = d.n_states;
    h.dims[1] = d.m_inputs;
    h.dims[2] = d.action_hidden;
    h.dims[3] = d.critic_hidden;
    h.dims[4] = d.model_hidden;
    h.dims[5] = d.lut_points;
    h.blob_version = blob::kVersion;
    h.record_bytes = static_cast<std::uint16_t>(sizeof(Record));
    h.clock_hz = Board::kClockHz;
    h.baud = Board::kBaud;
    h.chunk_bytes = static_cast<std::uint16_t>(link::kChunkBytes);
    h.slot_bytes = static_cast<std::uint32_t>(store_.capacity());
    h.boots = board_.boots();
    h.reset_cause = board_.reset_cause();
    std::uint8_t p[link::Hello::kBytes];
    h.encode(p);
    send_frame(link::Type::Hello, p, sizeof p);
  }

  void send_status() noexcept {
    std::uint8_t p[link::Status::kBytes];
    status().encode(p);
    send_frame(link::Type::Status, p, sizeof p);
  }

  void send_ack(const link::Ack& a) noexcept {
    std::uint8_t p[link::Ack::kBytes];
    a.encode(p);
    send_frame(link::Type::Ack, p, sizeof p);
  }

  // Queues one frame for the UART, whole or not at all.
  void send_frame(link::Type type, const void* payload, std::size_t size) noexcept {
    const std::size_t bytes =
        frame::encode(static_cast<std::uint8_t>(type), tx_sequence_, payload, size, scratch_, wire_);
    if (tx_.free() < bytes) return;
    ++tx_sequence_;
    for (std::size_t i = 0; i < bytes; ++i) tx_.push(wire_[i]);
    start_tx();
  }

  void start_tx() noexcept {
    if (!tx_idle_ || tx_.empty()) return;  // sending already, or nothing to send
    board_.mask_uart_tx(true);
    if (tx_idle_ && !tx_.empty()) {
      tx_idle_ = false;
      const std::uint8_t b = tx_.front();
      tx_.pop();
      board_.uart_write(b);
    }
    board_.mask_uart_tx(false);
  }

  Board& board_;
  SlotStore<Flash> store_;
  UpdateReceiver<S, Flash> receiver_;
  TickHal hal_;
  Controller<S, TickHal, Nets> controller_;
  Params<S> staging_{};  // the next parameter set, checked; read by the tick only at a switch
  Options options_{};

  // The tick's state (written in the interrupt).
  std::uint32_t period_ = 0, tolerance_ = 0, budget_ = 0;
  std::uint32_t decimation_ = 1, decimation_count_ = 0;
  std::uint32_t last_entry_ = 0, last_isr_ = 0, max_isr_ = 0, max_period_error_ = 0;
  bool have_last_ = false;
  std::uint32_t late_ticks_ = 0, overruns_ = 0, deadline_misses_ = 0, missed_during_update_ = 0;
  std::uint32_t updates_ = 0, switch_tick_ = 0;
  std::atomic<std::uint32_t> progress_{0};
  std::atomic<bool> pending_switch_{false};
  std::atomic<bool> switched_{false};
  std::atomic<bool> updating_{false};

  // Rings between the interrupts and the main loop.
  SpscRing<Record, kTelemetrySlots> telemetry_;
  SpscRing<std::uint8_t, kTxBytes> tx_;
  SpscRing<std::uint8_t, kRxBytes> rx_;
  volatile bool tx_idle_ = true;

  // The main loop's state.
  frame::Decoder<link::kMaxHostPayload> decoder_;
  std::uint8_t scratch_[frame::kHeaderBytes + link::kMaxPayload + frame::kCrcBytes] = {};
  std::uint8_t wire_[frame::wire_bytes(link::kMaxPayload)] = {};
  std::uint16_t tx_sequence_ = 0;
  std::uint32_t frames_sent_ = 0, updates_refused_ = 0, watchdog_feeds_ = 0, busy_counts_ = 0;
  std::uint32_t last_status_ = 0, last_update_message_ = 0, fed_progress_ = 0, last_feed_ = 0, feed_interval_ = 0;
  link::Ack commit_ack_{};
  typename SlotStore<Flash>::Selection selection_{};
  int active_slot_ = -1;
  std::uint32_t active_sequence_ = 0;
  blob::Status boot_status_ = blob::Status::NotLoaded;
};

}  // namespace adp::app
