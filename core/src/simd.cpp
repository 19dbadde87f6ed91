#include "simd.h"

#include <atomic>
#include <cstdlib>
#include <cstring>

namespace pelletcal::core::dem {
namespace {

bool ProcessorHasWideLanes() {
#if defined(__x86_64__)
  // x86-64-v4: the AVX-512 subsets the compiler may use for PELLETCAL_WIDE_TARGET.
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512cd");
#else
  return false;
#endif
}

// PELLETCAL_VECTOR_LANES=4 keeps the four-lane kernels on a processor with AVX-512, so that
// one binary can be timed both ways side by side (the results are the same bits).
bool FourLanesRequested() {
  const char* lanes = std::getenv("PELLETCAL_VECTOR_LANES");
  return lanes != nullptr && std::strcmp(lanes, "4") == 0;
}

std::atomic<bool>& WideLanes() {
  static std::atomic<bool> wide{ProcessorHasWideLanes() && !FourLanesRequested()};
  return wide;
}

}  // namespace

bool UseWideLanes() { return WideLanes().load(std::memory_order_relaxed); }

bool SetWideLanes(bool wide) {
  return WideLanes().exchange(wide && ProcessorHasWideLanes(), std::memory_order_relaxed);
}

}  // namespace pelletcal::core::dem
