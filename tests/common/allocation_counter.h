#pragma once
// Counts heap allocations by replacing the global operator new, for tests of code that
// promises to allocate nothing. Include it in exactly one file of a test executable (it
// defines the replacement operators). Eigen's fixed-size types never reach the heap; std
// containers and strings come through operator new.

#include <atomic>
#include <cstdlib>
#include <new>

namespace cellpath_allocation {
inline std::atomic<long> allocations{0};
}  // namespace cellpath_allocation

void* operator new(std::size_t size) {
  cellpath_allocation::allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// The nothrow and array forms too (std::stable_sort's temporary buffer takes the nothrow
// one): every form allocates with malloc, so every delete below matches it, under ASan too.
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  cellpath_allocation::allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return operator new(size, tag);
}
// GCC cannot see that the replaced operator new above allocates with malloc.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#pragma GCC diagnostic pop
