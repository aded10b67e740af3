#pragma once
// Counts heap allocations made through global operator new / malloc-backed new, so a test
// can prove that a real-time call does not allocate:
//
//   juggler::test::AllocationCounter counter;   // starts counting
//   solver.solve(...);
//   EXPECT_EQ(counter.count(), 0u);
//
// Include this header in exactly ONE translation unit per test program (it defines the
// replacement global operator new/delete). Eigen allocations go through malloc (not
// operator new), so pair it with EIGEN_RUNTIME_NO_MALLOC where Eigen is involved:
//   #define EIGEN_RUNTIME_NO_MALLOC  (before any Eigen include)
//   Eigen::internal::set_is_malloc_allowed(false);  ...  set_is_malloc_allowed(true);
#include <atomic>
#include <cstdlib>
#include <new>

namespace juggler::test {
inline std::atomic<unsigned long>& allocation_count() {
  static std::atomic<unsigned long> n{0};
  return n;
}
inline std::atomic<bool>& allocation_counting() {
  static std::atomic<bool> on{false};
  return on;
}
class AllocationCounter {
 public:
  AllocationCounter() : start_(allocation_count().load()) { allocation_counting() = true; }
  ~AllocationCounter() { allocation_counting() = false; }
  unsigned long count() const { return allocation_count().load() - start_; }
 private:
  unsigned long start_;
};
}  // namespace juggler::test

// The replacements pair malloc with free by design; gcc's -Wmismatched-new-delete (seen
// with -O1 and the sanitizers) does not know that operator new here is malloc.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 11
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#define JUGGLER_ALLOC_COUNTER_POP 1
#endif
inline void* juggler_counted_alloc(std::size_t n) {
  if (juggler::test::allocation_counting()) ++juggler::test::allocation_count();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n) { return juggler_counted_alloc(n); }
void* operator new[](std::size_t n) { return juggler_counted_alloc(n); }
// The nothrow forms too, so that every allocation and release of the program pairs
// malloc with free (AddressSanitizer reports a nothrow new of its own released by this
// delete as an alloc-dealloc mismatch).
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (juggler::test::allocation_counting()) ++juggler::test::allocation_count();
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#ifdef JUGGLER_ALLOC_COUNTER_POP
#pragma GCC diagnostic pop
#undef JUGGLER_ALLOC_COUNTER_POP
#endif
