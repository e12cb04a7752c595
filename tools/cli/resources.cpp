#include "resources.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "adp/files/files.hpp"
#include "config.hpp"

namespace adp::cli {

namespace {

InputLimits& limits() {
  static InputLimits l;
  return l;
}

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string duration_text(double s) {
  char buf[48];
  if (s < 120) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200) std::snprintf(buf, sizeof buf, "%.0f minutes", s / 60);
  else if (s < 172800) std::snprintf(buf, sizeof buf, "%.1f hours", s / 3600);
  else std::snprintf(buf, sizeof buf, "%.0f days", s / 86400);
  return buf;
}

// Weights of a one-hidden-layer in-h-out network.
double weights(int in, int hidden, int out) { return static_cast<double>(in) * hidden + hidden + out * hidden + out; }

// verify's horizon: the N with gamma^N < 1e-12 (0 for gamma >= 1).
long long horizon(double gamma) {
  if (!(gamma > 0.0 && gamma < 1.0)) return 0;
  return static_cast<long long>(std::ceil(std::log(1e-12) / std::log(gamma)));
}

// The rates below were measured on a 2-core x86-64 machine with the
// Release build (adp run on the shipped configs): they make estimates good
// to a factor of about two, which is what a warning before hours of work
// needs.
constexpr double kIdentifySecondsPerTransition = 4e-4;      // example1: 4000 transitions, 12 hidden, about 1.6 s
constexpr double kTrainSecondsPerSampleIteration = 2.5e-5;  // example1: 1000 samples, 8 hidden, 0.025 s/iteration
constexpr double kVerifySecondsPerPoint27 = 8e-4;           // example1: horizon 27, 0.8 ms per initial state
constexpr double kVerifyHorizonExponent = 1.3;              // example1-g095: horizon 539, 40 ms per initial state
constexpr double kSilSecondsPerTick = 2e-6;

}  // namespace

const InputLimits& input_limits() { return limits(); }

void raise_input_limits(std::uint64_t megabytes) {
  const std::uint64_t b = megabytes * 1000000ull;
  InputLimits& l = limits();
  for (std::uint64_t* v : {&l.config, &l.log, &l.artifact, &l.blob}) *v = std::max(*v, b);
}

std::string input_limit_hint() { return "--max-input-mb raises it"; }

Estimate estimate_collect(const Config& c, long long samples) {
  const double cols = 2.0 * c.n + 2.0 * c.m;
  // The matrices, and the CSV text (about 24 characters a number).
  return Estimate{"collect", std::to_string(samples) + " transitions", static_cast<double>(samples) * cols * (8 + 24),
                  1e-6 * static_cast<double>(samples)};
}

Estimate estimate_read_log(std::uint64_t file_bytes) {
  // About 20 characters a number become 8 bytes, twice while the vector
  // grows, and once more in the matrices.
  return Estimate{"reading the data log", files::size_text(file_bytes) + " of CSV",
                  1.2 * static_cast<double>(file_bytes), 2e-8 * static_cast<double>(file_bytes)};
}

Estimate estimate_identify(const Config& c, long long transitions) {
  const double N = static_cast<double>(std::min<long long>(transitions, c.collect_max_transitions));
  const double p_model = weights(c.n + c.m, c.model_hidden, c.n), p_dz = weights(1, c.dead_zone_hidden, 1);
  const double p0 = weights(3, 12, 2);
  // Levenberg-Marquardt's Jacobian (samples x outputs x weights), twice.
  const double bytes = 16.0 * N * (c.n * p_model + c.m * p_dz);
  const double seconds = kIdentifySecondsPerTransition * N * std::pow(p_model / p0, 2.0);
  return Estimate{"identify",
                  std::to_string(static_cast<long long>(N)) + " transitions (collect.max_transitions " +
                      std::to_string(c.collect_max_transitions) + ")",
                  bytes, seconds};
}

Estimate estimate_train(const Config& c) {
  const double samples = c.train_samples + train_holdout_rows(c.train_samples);
  const double p_c = weights(c.n, c.critic_hidden, 1), p_a = weights(c.n, c.action_hidden, c.m);
  const double iterations = c.until_converged ? std::max(c.iterations, c.max_iterations) : c.iterations;
  const double p0 = weights(2, 8, 1);
  const double bytes = 16.0 * samples * (p_c + c.m * p_a) + 64.0 * samples * (c.n + c.m);
  const double seconds = kTrainSecondsPerSampleIteration * c.train_samples * iterations *
                         std::max(1.0, std::pow(std::max(p_c, p_a) / p0, 2.0));
  return Estimate{"train",
                  std::to_string(static_cast<long long>(iterations)) + " iterations of " +
                      std::to_string(c.train_samples) + " samples",
                  bytes, seconds};
}

Estimate estimate_sil(const Config& c, long long steps, long long warmup, bool keep_warmup) {
  // A recorded tick: its telemetry record, and its trajectory row. Measured
  // on the paper's shape (n 2, m 1): 330 B a recorded tick against 448 here,
  // 90 B a kept warm-up tick against kRecord.
  constexpr double kRecord = 200;
  const double per = (c.n + 2.0 * c.m) * 8 * 4 + kRecord + (1.0 + c.n + 2.0 * c.m) * 24;
  const double held = per * static_cast<double>(steps) + (keep_warmup ? kRecord * static_cast<double>(warmup) : 0.0);
  return Estimate{"sil", std::to_string(steps + warmup) + " ticks", held,
                  kSilSecondsPerTick * static_cast<double>(steps + warmup)};
}

Estimate estimate_verify(const Config& c, long long points) {
  const double N = static_cast<double>(horizon(c.gamma));
  const double n = c.n, m = c.m;
  const double per_step = (3 * n * n + m * n * n + 3 * m * n + 10 * m + 2 * n) * 8 + 256;
  const double bytes = N * per_step + estimate_sil(c, static_cast<long long>(N)).bytes;
  const double seconds = static_cast<double>(points) * kVerifySecondsPerPoint27 *
                         std::pow(std::max(N, 1.0) / 27.0, kVerifyHorizonExponent);
  return Estimate{"verify",
                  std::to_string(points) + " initial states over a horizon of " +
                      std::to_string(static_cast<long long>(N)) + " steps (cost.gamma)",
                  bytes, seconds};
}

Estimate estimate_faults(const Config& c, long long runs, long long steps) {
  Estimate e = estimate_sil(c, steps);
  e.stage = "faults";
  e.what = std::to_string(runs) + " runs of " + std::to_string(steps) + " ticks";
  e.seconds *= static_cast<double>(runs);
  return e;
}

long long rows_of_log(std::uint64_t bytes, const Config& c) {
  const std::uint64_t row_bytes = std::uint64_t{40} * static_cast<std::uint64_t>(c.n + c.m);  // 20 characters a number
  const std::uint64_t rows = bytes / row_bytes + 1;
  return static_cast<long long>(rows);
}

std::vector<Estimate> estimate_run(const Config& c, long long log_bytes) {
  const long long points = 1 + (c.grid > 1 ? static_cast<long long>(c.grid) * c.grid : 0);
  std::vector<Estimate> out;
  if (log_bytes < 0) {
    out = {estimate_collect(c, c.collect.samples), estimate_identify(c, c.collect.samples)};
  } else {
    out = {estimate_read_log(static_cast<std::uint64_t>(log_bytes)),
           estimate_identify(c, rows_of_log(static_cast<std::uint64_t>(log_bytes), c))};
  }
  out.push_back(estimate_train(c));
  if (c.has_simulator()) {
    out.push_back(estimate_sil(c, c.steps));
    out.push_back(estimate_verify(c, points));
  }
  return out;
}

double available_memory_bytes() {
  if (const char* e = std::getenv("ADP_MEMORY_AVAILABLE_MB"); e != nullptr && *e != '\0') {
    char* end = nullptr;
    const double mb = std::strtod(e, &end);
    if (end != e && *end == '\0' && mb > 0 && std::isfinite(mb)) return mb * 1e6;
  }
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb * 1024.0;
  return 0.0;
}

void check_resources(const std::vector<Estimate>& estimates) {
  const double avail = available_memory_bytes();
  double seconds = 0.0;
  for (const Estimate& e : estimates) {
    if (avail > 0 && e.bytes > avail)
      throw std::runtime_error(e.stage + " would need about " + files::size_text(static_cast<std::uint64_t>(e.bytes)) +
                               " of memory (" + e.what + "), more than the " +
                               files::size_text(static_cast<std::uint64_t>(avail)) + " available");
    seconds += e.seconds;
  }
  if (seconds > 3600.0) {
    const Estimate* big = &estimates.front();
    for (const Estimate& e : estimates)
      if (e.seconds > big->seconds) big = &e;
    Progress::clear_line();
    std::fprintf(stderr,
                 "adp: warning: this may take about %s (most of it %s: %s); it starts now, and Ctrl-C stops it "
                 "without leaving files\n",
                 duration_text(seconds).c_str(), big->stage.c_str(), big->what.c_str());
    std::fflush(stderr);
  }
}

// ------------------------------------------------------------------ Progress

namespace {
std::atomic<bool> g_line_pending{false};
}

bool Progress::enabled() {
  static const bool tty = ::isatty(STDERR_FILENO) == 1;
  return tty;
}

Progress::Progress(std::string stage) : stage_(std::move(stage)) {}

Progress::~Progress() { clear_line(); }

void Progress::update(const std::string& text) {
  if (!enabled()) return;
  const double t = now_seconds();
  if (last_ >= 0 && t - last_ < 0.1) return;
  last_ = t;
  std::fprintf(stderr, "\r\033[K%s: %s", stage_.c_str(), text.c_str());
  std::fflush(stderr);
  g_line_pending = true;
}

void Progress::update(long long done, long long total) { update(std::to_string(done) + "/" + std::to_string(total)); }

void Progress::clear_line() noexcept {
  if (!g_line_pending.exchange(false)) return;
  std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
}

}  // namespace adp::cli
