// Counts heap allocations made through operator new while g_counting is set (std::vector and
// friends; Eigen matrices use malloc and are checked through their data pointers instead).
// Replaces the global operator new: include it in exactly one file of a test executable.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

static std::atomic<bool> g_counting{false};
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  if (g_counting) ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
