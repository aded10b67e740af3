#pragma once
// A bounded single-producer single-consumer ring (docs/runtime.md, "Threads"): one
// thread pushes, one pops, neither waits nor allocates after construction. A push onto a
// full ring fails (the caller counts it); nothing is overwritten.
#include <atomic>
#include <cstddef>
#include <vector>

namespace juggler::runtime {

template <typename T>
class SpscRing {
 public:
  explicit SpscRing(std::size_t capacity = 16) : slots_(capacity + 1) {}
  std::size_t capacity() const { return slots_.size() - 1; }
  /// Producer: false when full.
  bool push(const T& v) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t next = (tail + 1) % slots_.size();
    if (next == head_.load(std::memory_order_acquire)) return false;
    slots_[tail] = v;
    tail_.store(next, std::memory_order_release);
    return true;
  }
  /// Consumer: the oldest element, or nullptr when empty (valid until pop()).
  const T* front() const {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_.load(std::memory_order_acquire)) return nullptr;
    return &slots_[head];
  }
  /// Consumer: drops the oldest element (after front() returned it).
  void pop() { head_.store((head_.load(std::memory_order_relaxed) + 1) % slots_.size(), std::memory_order_release); }
  std::size_t size() const {
    const std::size_t h = head_.load(std::memory_order_acquire), t = tail_.load(std::memory_order_acquire);
    return (t + slots_.size() - h) % slots_.size();
  }
  /// Consumer side, with the producer idle: empties the ring.
  void clear() { head_.store(tail_.load(std::memory_order_acquire), std::memory_order_release); }

 private:
  std::vector<T> slots_;
  std::atomic<std::size_t> head_{0}, tail_{0};
};

}  // namespace juggler::runtime
