// A fixed-size single-producer single-consumer ring between an interrupt
// and the main loop (or two interrupts of different priority): no lock, no
// wait, no heap. The producer writes into slot() and publishes it; the
// consumer reads front() and pops it. At most N - 1 entries are published,
// so the slot the producer writes is never one the consumer may be reading.
//
// publish(want) is branch-free, so an interrupt that calls it every tick
// runs the same instructions whether it publishes, finds the ring full (the
// entry is dropped and counted) or has nothing to publish.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace adp::app {

template <class T, std::size_t N>
class SpscRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "the ring's size must be a power of two");
  static_assert(std::atomic<std::uint32_t>::is_always_lock_free, "the ring needs lock-free 32-bit atomics");

 public:
  static constexpr std::size_t kCapacity = N - 1;

  // Producer side.
  T& slot() noexcept { return buffer_[head_.load(std::memory_order_relaxed) & (N - 1)]; }
  // Publishes slot() if `want` and there is room; a wanted entry that finds
  // the ring full is dropped and counted. Returns whether it was published.
  bool publish(bool want) noexcept {
    const std::uint32_t head = head_.load(std::memory_order_relaxed);
    const std::uint32_t tail = tail_.load(std::memory_order_acquire);
    const bool full = head - tail >= kCapacity;
    const std::uint32_t go = static_cast<std::uint32_t>(want) & static_cast<std::uint32_t>(!full);
    dropped_.store(dropped_.load(std::memory_order_relaxed) + (static_cast<std::uint32_t>(want) & !go),
                   std::memory_order_relaxed);
    head_.store(head + go, std::memory_order_release);
    return go != 0u;
  }
  bool push(const T& value) noexcept {
    slot() = value;
    return publish(true);
  }

  // Consumer side.
  bool empty() const noexcept { return tail_.load(std::memory_order_relaxed) == head_.load(std::memory_order_acquire); }
  const T& front() const noexcept { return buffer_[tail_.load(std::memory_order_relaxed) & (N - 1)]; }
  void pop() noexcept { tail_.store(tail_.load(std::memory_order_relaxed) + 1u, std::memory_order_release); }
  bool pop(T& out) noexcept {
    if (empty()) return false;
    out = front();
    pop();
    return true;
  }

  // Either side.
  std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  std::size_t free() const noexcept { return kCapacity - size(); }
  std::uint32_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  T buffer_[N] = {};
  std::atomic<std::uint32_t> head_{0};     // written by the producer
  std::atomic<std::uint32_t> tail_{0};     // written by the consumer
  std::atomic<std::uint32_t> dropped_{0};  // written by the producer
};

}  // namespace adp::app
