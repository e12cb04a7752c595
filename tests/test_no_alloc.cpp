// labels: unit
// The controller never allocates: init (good and refused blobs) and 10^4
// ticks run inside a guarded region in which every heap allocation is
// counted, and the count must stay 0.
//
// How allocations are seen:
// - operator new/new[]/delete, all replaceable forms, are replaced in this
//   executable and count while the guard is up;
// - malloc/calloc/realloc/aligned_alloc/posix_memalign are replaced too,
//   forwarding to glibc's __libc_* entry points, so C allocations (and
//   anything a library does under the hood) count as well;
// - under AddressSanitizer the C allocator belongs to the sanitizer (its
//   interceptors would be bypassed by a replacement), so there the malloc
//   family is watched through the sanitizer's allocation hook instead.
// A self-test first proves that each route really counts.
#include <catch2/catch.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <vector>

#include "adp/controller.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "support/reference_params.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define ADP_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ADP_TEST_ASAN 1
#endif
#endif

namespace {

// Plain globals: the counters themselves must not allocate.
volatile bool g_guard = false;
volatile std::size_t g_new_calls = 0;
volatile std::size_t g_malloc_calls = 0;
volatile std::size_t g_first_size = 0;

inline void note(volatile std::size_t& counter, std::size_t size) noexcept {
  if (!g_guard) return;
  if (g_new_calls + g_malloc_calls == 0) g_first_size = size;
  counter = counter + 1;
}

void* checked_alloc(std::size_t size) {
  note(g_new_calls, size);
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

void* checked_alloc(std::size_t size, std::align_val_t al) {
  note(g_new_calls, size);
  void* p = nullptr;
  const std::size_t a = static_cast<std::size_t>(al) < sizeof(void*) ? sizeof(void*) : static_cast<std::size_t>(al);
  if (posix_memalign(&p, a, size == 0 ? 1 : size) != 0) throw std::bad_alloc();
  return p;
}

struct Guard {
  Guard() noexcept {
    g_new_calls = 0;
    g_malloc_calls = 0;
    g_first_size = 0;
    g_guard = true;
  }
  ~Guard() { g_guard = false; }
  Guard(const Guard&) = delete;
  Guard& operator=(const Guard&) = delete;
};

}  // namespace

// ---- operator new / delete ------------------------------------------------
void* operator new(std::size_t size) { return checked_alloc(size); }
void* operator new[](std::size_t size) { return checked_alloc(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  note(g_new_calls, size);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  note(g_new_calls, size);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t al) { return checked_alloc(size, al); }
void* operator new[](std::size_t size, std::align_val_t al) { return checked_alloc(size, al); }
void* operator new(std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return checked_alloc(size, al);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return checked_alloc(size, al);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }

// ---- the C allocator --------------------------------------------------------
#if defined(ADP_TEST_ASAN)
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void on_malloc(const volatile void*, std::size_t size) { note(g_malloc_calls, size); }
void on_free(const volatile void*) {}
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) noexcept {
  note(g_malloc_calls, size);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  note(g_malloc_calls, count * size);
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  note(g_malloc_calls, size);
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  note(g_malloc_calls, size);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  note(g_malloc_calls, size);
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return 22;  // EINVAL
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void free(void* p) noexcept { __libc_free(p); }
}
namespace {
const int g_hooks_installed = 1;
}  // namespace
#endif

namespace {

using adp::PaperShape;
using adp::blob::Status;
using S = PaperShape;

// A backend with fixed storage only: counter clock, scripted state, a
// captured command and a telemetry ring.
struct FixedBackend {
  std::uint32_t clock = 0;
  std::uint32_t seed = 1u;
  std::uint64_t ticks = 0, writes = 0;
  float command = 0.0f;
  std::uint32_t bad_commands = 0;
  adp::Telemetry<S::n, S::m> ring[16] = {};
  float command_min = 0.0f, command_max = 0.0f;

  std::uint32_t now() noexcept { return clock += 7u; }
  void read_state(float* x) noexcept {
    // xorshift32: nominal states, with NaN, Inf and out-of-envelope bursts.
    for (int i = 0; i < S::n; ++i) {
      seed ^= seed << 13;
      seed ^= seed >> 17;
      seed ^= seed << 5;
      const float r = static_cast<float>(seed >> 8) * (1.0f / 16777216.0f);  // [0, 1)
      x[i] = 8.0f * r - 4.0f;
    }
    const std::uint64_t phase = ticks % 97u;
    if (phase == 10u) x[0] = std::numeric_limits<float>::quiet_NaN();
    if (phase == 40u) x[1] = -std::numeric_limits<float>::infinity();
    if (phase == 70u) x[0] = 1e30f;
    if (phase == 80u) x[1] = std::numeric_limits<float>::denorm_min();
    ++ticks;
  }
  void write_command(const float* v) noexcept {
    ++writes;
    command = v[0];
    bad_commands += (v[0] >= command_min && v[0] <= command_max) ? 0u : 1u;
  }
  void record(const adp::Telemetry<S::n, S::m>& t) noexcept { ring[t.tick % 16u] = t; }
};

// Built outside the guarded region: the test's own vectors allocate.
const std::vector<std::uint8_t>& good_blob() {
  static const std::vector<std::uint8_t> b =
      adp::test::reference_blob(adp::test::reference_params<S>(adp::sim::DeadZone::paper_nonlinear(), -2.33, 2.58, 3u));
  return b;
}

}  // namespace

TEST_CASE("The allocation guard sees every route", "[no_alloc]") {
  REQUIRE(g_hooks_installed != 0);
  static void* volatile sink = nullptr;
  {
    Guard g;
    sink = ::operator new(24);
    ::operator delete(sink);
  }
  CHECK(g_new_calls == 1);
  {
    Guard g;
    sink = new int[5];
    delete[] static_cast<int*>(sink);
  }
  CHECK(g_new_calls == 1);
  {
    Guard g;
    sink = std::malloc(40);
    std::free(sink);
  }
  CHECK(g_malloc_calls == 1);
  CHECK(g_first_size == 40);
  {
    Guard g;
    sink = std::calloc(3, 8);
    sink = std::realloc(sink, 100);
    std::free(sink);
  }
  CHECK(g_malloc_calls == 2);
  {
    Guard g;
    std::vector<float> v(100);
    sink = v.data();
  }
  CHECK(g_new_calls + g_malloc_calls >= 1);
  { Guard g; }
  CHECK(g_new_calls + g_malloc_calls == 0);
}

TEST_CASE("init and 10^4 ticks allocate nothing", "[no_alloc]") {
  const auto& blob = good_blob();
  std::vector<std::uint8_t> refused = blob;
  refused[refused.size() / 2] ^= 0x01u;
  static FixedBackend hal;  // static: its telemetry ring is not small
  Status s_bad = Status::Ok, s_good = Status::NotLoaded;
  bool armed = false;
  std::uint32_t faults_seen = 0, nominal_seen = 0;
  {
    Guard g;
    adp::Controller<S, FixedBackend> c(hal);
    s_bad = c.init(refused.data(), refused.size());
    for (int k = 0; k < 100; ++k) c.tick();
    s_good = c.init(blob.data(), blob.size());
    hal.command_min = c.params().command_min[0];
    hal.command_max = c.params().command_max[0];
    armed = c.armed();
    for (int k = 0; k < 10000; ++k) {
      c.tick();
      const bool f = c.fault() != adp::FaultCode::None;
      faults_seen += f ? 1u : 0u;
      nominal_seen += f ? 0u : 1u;
    }
  }
  INFO("first allocation: " << g_first_size << " bytes");
  CHECK(g_new_calls == 0);
  CHECK(g_malloc_calls == 0);
  // The run did what it should: refused, then armed, every tick one command.
  CHECK(s_bad == Status::BadCrc);
  CHECK(s_good == Status::Ok);
  CHECK(armed);
  CHECK(hal.writes == 10100u);
  CHECK(hal.bad_commands == 0u);
  CHECK(faults_seen > 0u);
  CHECK(nominal_seen > 5000u);
}
