// A pack of kLanes doubles (GCC/Clang vector extension) for kernels that process several
// independent contacts at once. Plain IEEE arithmetic per lane, no fused multiply-add
// (the project compiles with -ffp-contract=off), so a lane computes exactly what the
// scalar (double) instantiation of the same kernel computes.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

// Pack values never cross a translation unit or library boundary (every function taking or
// returning one is inline), so the ABI note GCC gives for 32-byte vectors passed without
// AVX enabled does not apply.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace pelletcal::core::dem {

inline constexpr int kLanes = 4;
typedef double Pack __attribute__((vector_size(8 * kLanes)));
typedef std::int64_t PackMask __attribute__((vector_size(8 * kLanes)));

inline double Abs(double v) { return std::abs(v); }
inline Pack Abs(Pack v) {
  return std::bit_cast<Pack>(std::bit_cast<PackMask>(v) & (PackMask{} + 0x7fffffffffffffffLL));
}
// Lane-wise square root (correctly rounded like std::sqrt, so lanes match the scalar path).
inline Pack Sqrt(Pack v) {
  Pack r;
  for (int l = 0; l < kLanes; ++l) r[l] = std::sqrt(v[l]);
  return r;
}
inline double Min(double a, double b) { return b < a ? b : a; }
inline Pack Min(Pack a, Pack b) { return b < a ? b : a; }

// Loads and stores for the two instantiations of a kernel block: one item (double) or
// kLanes consecutive items (Pack).
template <class T>
struct Lanes;

template <>
struct Lanes<double> {
  static constexpr int kWidth = 1;
  static double Gather(const double* a, const std::int32_t* index) { return a[*index]; }
  static double Load(const double* a) { return *a; }
  static void Store(double* a, double v) { *a = v; }
  static double Lane(double v, int) { return v; }
};

template <>
struct Lanes<Pack> {
  static constexpr int kWidth = kLanes;
  // Built in registers: element-wise insertion through memory would stall on store
  // forwarding when the pack is read back whole.
  static_assert(kLanes == 4);
  static Pack Gather(const double* a, const std::int32_t* index) {
    return Pack{a[index[0]], a[index[1]], a[index[2]], a[index[3]]};
  }
  static Pack Load(const double* a) {
    Pack p;
    std::memcpy(&p, a, sizeof p);
    return p;
  }
  static void Store(double* a, Pack v) { std::memcpy(a, &v, sizeof v); }
  static double Lane(Pack v, int l) { return v[l]; }
};

// Broadcasts a double to every lane of T (identity for T = double).
template <class T>
inline T Splat(double v) {
  return T{} + v;
}

}  // namespace pelletcal::core::dem
