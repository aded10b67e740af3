#pragma once
// Counts malloc itself, for tests of code whose allocations do not go through operator
// new (tests/alloc_counter.h counts those): Eigen and NLopt allocate with malloc. Include
// it in exactly one source of a test program (it defines malloc, calloc and realloc).
//
//   g_mallocs = 0; g_count_malloc = true;  ...  g_count_malloc = false;  g_mallocs.load()
//
// Under AddressSanitizer JUGGLER_TEST_ASAN is defined and g_hooks_installed is 1 when
// the count comes from a live hook.
#include <atomic>
#include <cstddef>

// The library is compiled without EIGEN_RUNTIME_NO_MALLOC and Eigen allocates with
// malloc (not operator new): count malloc itself too, so that an allocation anywhere in
// a step (library or Eigen) is seen. glibc lets a program interpose malloc this way;
// under AddressSanitizer, which owns malloc (interposing it crashes ASan's start-up),
// the count comes from ASan's own allocation hook instead, which sees every malloc,
// calloc, realloc and operator new of the process: the proof is as strong in both builds.
#if defined(__SANITIZE_ADDRESS__)
#define JUGGLER_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define JUGGLER_TEST_ASAN 1
#endif
#endif
namespace {
std::atomic<bool> g_count_malloc{false};
std::atomic<unsigned long> g_mallocs{0};
}  // namespace
#ifdef JUGGLER_TEST_ASAN
// From compiler-rt's <sanitizer/allocator_interface.h> (gcc does not ship that header;
// libasan exports the function).
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                          void (*free_hook)(const volatile void*));
namespace {
void count_malloc_hook(const volatile void*, std::size_t) {
  if (g_count_malloc.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
}
void ignore_free_hook(const volatile void*) {}
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(count_malloc_hook, ignore_free_hook);
}  // namespace
#else
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void* malloc(std::size_t n) {
  if (g_count_malloc.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t s) {
  if (g_count_malloc.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, s);
}
extern "C" void* realloc(void* p, std::size_t n) {
  if (g_count_malloc.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
#endif
