#include "alloc_counter.hpp"

#include <cstdlib>
#include <new>

namespace {
thread_local std::size_t t_allocations = 0;

void* counted_allocate(std::size_t size) noexcept {
  ++t_allocations;
  return std::malloc(size == 0 ? 1 : size);
}

void* counted_allocate_aligned(std::size_t size, std::size_t alignment) noexcept {
  ++t_allocations;
  void* p = nullptr;
  if (alignment < sizeof(void*)) alignment = sizeof(void*);
  if (posix_memalign(&p, alignment, size == 0 ? 1 : size) != 0) return nullptr;
  return p;
}
}  // namespace

namespace capstep_test {
std::size_t allocation_count() noexcept { return t_allocations; }
}  // namespace capstep_test

#if defined(CAPSTEP_COUNTS_MALLOC)
// Linked with --wrap=malloc etc.: calls to malloc from this executable's objects land here.
extern "C" {
void* __real_malloc(std::size_t size);
void* __real_calloc(std::size_t n, std::size_t size);
void* __real_realloc(void* p, std::size_t size);

void* __wrap_malloc(std::size_t size) {
  ++t_allocations;
  return __real_malloc(size);
}
void* __wrap_calloc(std::size_t n, std::size_t size) {
  ++t_allocations;
  return __real_calloc(n, size);
}
void* __wrap_realloc(void* p, std::size_t size) {
  ++t_allocations;
  return __real_realloc(p, size);
}
}
#endif

// Replacement global allocation functions. operator new goes through std::malloc; with
// --wrap=malloc that call is itself counted, so the replacement undoes the double count.
#if defined(CAPSTEP_COUNTS_MALLOC)
#define CAPSTEP_UNCOUNT_MALLOC() --t_allocations
#else
#define CAPSTEP_UNCOUNT_MALLOC() (void)0
#endif

void* operator new(std::size_t size) {
  void* p = counted_allocate(size);
  CAPSTEP_UNCOUNT_MALLOC();
  if (p == nullptr) std::abort();  // tests build with exceptions; an OOM here is fatal anyway
  return p;
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  void* p = counted_allocate(size);
  CAPSTEP_UNCOUNT_MALLOC();
  return p;
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return ::operator new(size, tag);
}
void* operator new(std::size_t size, std::align_val_t alignment) {
  void* p = counted_allocate_aligned(size, static_cast<std::size_t>(alignment));
  if (p == nullptr) std::abort();
  return p;
}
void* operator new[](std::size_t size, std::align_val_t alignment) { return ::operator new(size, alignment); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
