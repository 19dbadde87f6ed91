// A pack of kLanes doubles (GCC/Clang vector extension) for kernels that process several
// independent contacts at once. Plain IEEE arithmetic per lane, no fused multiply-add
// (the project compiles with -ffp-contract=off), so a lane computes exactly what the
// scalar (double) instantiation of the same kernel computes.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstddef>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

// Pack values never cross a translation unit or library boundary (every function taking or
// returning one is inline), so the ABI note GCC gives for 32-byte vectors passed without
// AVX enabled does not apply.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

// The helpers below are always inlined: a kernel compiled for AVX-512 or AVX2 must not call
// an out-of-line copy compiled for the baseline ISA, which would take its vector arguments by
// another convention (an unoptimised build does not inline plain `inline` functions).
#define PELLETCAL_SIMD inline __attribute__((always_inline))

// The targets of the kernels' builds. Clang before 18 mishandles target_clones with an
// "arch=" entry, so it gets the AVX2 and baseline clones only and the explicit AVX-512 feature
// list for the eight-lane build.
#if defined(__clang__)
#define PELLETCAL_CLONES __attribute__((target_clones("avx2", "default")))
#define PELLETCAL_WIDE_TARGET __attribute__((target("avx2,avx512f,avx512vl,avx512dq,avx512bw,avx512cd")))
#else
#define PELLETCAL_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#define PELLETCAL_WIDE_TARGET __attribute__((target("arch=x86-64-v4")))
#endif

namespace pelletcal::core::dem {

// Whether the kernels run eight lanes (WidePack, compiled for AVX-512, x86-64-v4) or four
// (Pack, AVX2 or the baseline ISA). Every width gives the same bits, so this is a speed
// choice: eight lanes where the processor has AVX-512. SetWideLanes(false) forces four lanes
// (tests and benchmarks compare the two on one machine); true is honoured only on a
// processor that has AVX-512. Returns the previous setting.
bool UseWideLanes();
bool SetWideLanes(bool wide);

inline constexpr int kLanes = 4;
typedef double Pack __attribute__((vector_size(8 * kLanes)));
typedef std::int64_t PackMask __attribute__((vector_size(8 * kLanes)));
// Eight lanes, for the kernels' AVX-512 builds (one zmm register). Compiled for a narrower
// ISA the same type is split into two or four registers, with the same per-lane results.
inline constexpr int kWideLanes = 8;
typedef double WidePack __attribute__((vector_size(8 * kWideLanes)));
typedef std::int64_t WidePackMask __attribute__((vector_size(8 * kWideLanes)));

// Lanes i0..i3 of the eight lanes of a then b (one shuffle instruction).
template <int i0, int i1, int i2, int i3>
PELLETCAL_SIMD Pack Shuffle(Pack a, Pack b) {
#if defined(__clang__)
  return __builtin_shufflevector(a, b, i0, i1, i2, i3);
#else
  return __builtin_shuffle(a, b, PackMask{i0, i1, i2, i3});
#endif
}

inline double Abs(double v) { return std::abs(v); }
PELLETCAL_SIMD Pack Abs(Pack v) {
  return __builtin_bit_cast(Pack, __builtin_bit_cast(PackMask, v) & (PackMask{} + 0x7fffffffffffffffLL));
}
PELLETCAL_SIMD WidePack Abs(WidePack v) {
  return __builtin_bit_cast(WidePack, __builtin_bit_cast(WidePackMask, v) & (WidePackMask{} + 0x7fffffffffffffffLL));
}
// Square roots for the hot loops. std::sqrt must set errno for negative arguments (GCC's
// default -fmath-errno), which costs a compare and branch around every call; the SSE2
// instruction is the same correctly rounded IEEE square root without it, so results are
// bit-identical to std::sqrt. SSE2 is part of x86-64; other targets use std::sqrt.
#if defined(__SSE2__)
inline double Sqrt(double v) { return _mm_cvtsd_f64(_mm_sqrt_sd(_mm_set_sd(v), _mm_set_sd(v))); }
#else
inline double Sqrt(double v) { return std::sqrt(v); }
#endif
// core/ compiles with -fno-math-errno, so GCC turns this lane loop into one vector square
// root of the width the calling kernel is compiled for (vsqrtpd ymm in the AVX2 clone, two
// sqrtpd in the baseline one); correctly rounded in every lane either way.
PELLETCAL_SIMD Pack Sqrt(Pack v) {
  Pack r;
  for (int l = 0; l < kLanes; ++l) r[l] = __builtin_sqrt(v[l]);
  return r;
}
PELLETCAL_SIMD WidePack Sqrt(WidePack v) {
  WidePack r;
  for (int l = 0; l < kWideLanes; ++l) r[l] = __builtin_sqrt(v[l]);
  return r;
}
inline double Min(double a, double b) { return b < a ? b : a; }
PELLETCAL_SIMD Pack Min(Pack a, Pack b) { return b < a ? b : a; }
PELLETCAL_SIMD WidePack Min(WidePack a, WidePack b) { return b < a ? b : a; }

// The lanes 0-3 and 4-7 of a wide pack, and the wide pack of two packs: one shuffle each
// (GCC 12 and clang take __builtin_shufflevector of another length). Through memory they
// would stall on store forwarding at every block.
PELLETCAL_SIMD Pack LowHalf(WidePack v) { return __builtin_shufflevector(v, v, 0, 1, 2, 3); }
PELLETCAL_SIMD Pack HighHalf(WidePack v) { return __builtin_shufflevector(v, v, 4, 5, 6, 7); }
PELLETCAL_SIMD WidePack Join(Pack lo, Pack hi) { return __builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7); }

// Loads and stores for the instantiations of a kernel block: one item (double), kLanes
// consecutive items (Pack) or kWideLanes (WidePack). The vector ones are always inlined, so that
// a kernel compiled for AVX-512 or AVX2 never calls a baseline-ISA copy that passes its vectors
// by another convention (an unoptimised build would not inline them otherwise).
template <class T>
struct Lanes;

template <>
struct Lanes<double> {
  static constexpr int kWidth = 1;
  static double Gather(const double* a, const std::int32_t* index) { return a[*index]; }
  // a[index * kStride]: one column of row-wise data (particles.h, PackedState).
  template <int kStride>
  static double Gather(const double* a, const std::int32_t* index) {
    return a[static_cast<std::size_t>(*index) * kStride];
  }
  static double Load(const double* a) { return *a; }
  static void Store(double* a, double v) { *a = v; }
  static double Lane(double v, int) { return v; }
  static bool Below(const std::int32_t* index, std::int32_t limit) { return *index < limit; }
  // The four consecutive doubles at a + index * kStride (one row, particles.h).
  template <int kStride>
  static void GatherRow4(const double* a, const std::int32_t* index, double* c0, double* c1,
                         double* c2, double* c3) {
    const double* row = a + static_cast<std::size_t>(*index) * kStride;
    *c0 = row[0];
    *c1 = row[1];
    *c2 = row[2];
    *c3 = row[3];
  }
};

template <>
struct Lanes<Pack> {
  static constexpr int kWidth = kLanes;
  // Built in registers: element-wise insertion through memory would stall on store
  // forwarding when the pack is read back whole.
  static_assert(kLanes == 4);
  PELLETCAL_SIMD static Pack Gather(const double* a, const std::int32_t* index) {
    return Pack{a[index[0]], a[index[1]], a[index[2]], a[index[3]]};
  }
  template <int kStride>
  PELLETCAL_SIMD static Pack Gather(const double* a, const std::int32_t* index) {
    auto at = [&](int l) { return a[static_cast<std::size_t>(index[l]) * kStride]; };
    return Pack{at(0), at(1), at(2), at(3)};
  }
  PELLETCAL_SIMD static Pack Load(const double* a) {
    Pack p;
    std::memcpy(&p, a, sizeof p);
    return p;
  }
  PELLETCAL_SIMD static void Store(double* a, Pack v) { std::memcpy(a, &v, sizeof v); }
  PELLETCAL_SIMD static double Lane(Pack v, int l) { return v[l]; }
  // Four rows of four doubles (a + index[l] * kStride), loaded whole and transposed so that
  // c_m holds element m of every row: 4 vector loads and 8 shuffles instead of 16 scalar
  // loads and 12 inserts. The values are the same, so results are unchanged.
  template <int kStride>
  PELLETCAL_SIMD static void GatherRow4(const double* a, const std::int32_t* index, Pack* c0, Pack* c1,
                                        Pack* c2, Pack* c3) {
    // Loads spelled out, not through a lambda (a lambda is a function of its own, not inlined
    // into an AVX-512 caller in an unoptimised build).
    const Pack r0 = Load(a + static_cast<std::size_t>(index[0]) * kStride);
    const Pack r1 = Load(a + static_cast<std::size_t>(index[1]) * kStride);
    const Pack r2 = Load(a + static_cast<std::size_t>(index[2]) * kStride);
    const Pack r3 = Load(a + static_cast<std::size_t>(index[3]) * kStride);
    const Pack t0 = Shuffle<0, 4, 2, 6>(r0, r1);  // e0 of 0,1; e2 of 0,1
    const Pack t1 = Shuffle<1, 5, 3, 7>(r0, r1);  // e1 of 0,1; e3 of 0,1
    const Pack t2 = Shuffle<0, 4, 2, 6>(r2, r3);
    const Pack t3 = Shuffle<1, 5, 3, 7>(r2, r3);
    *c0 = Shuffle<0, 1, 4, 5>(t0, t2);
    *c1 = Shuffle<0, 1, 4, 5>(t1, t3);
    *c2 = Shuffle<2, 3, 6, 7>(t0, t2);
    *c3 = Shuffle<2, 3, 6, 7>(t1, t3);
  }
  PELLETCAL_SIMD static PackMask Below(const std::int32_t* index, std::int32_t limit) {
    return PackMask{index[0] < limit ? -1 : 0, index[1] < limit ? -1 : 0, index[2] < limit ? -1 : 0,
                    index[3] < limit ? -1 : 0};
  }
};

// rows[l] = {a[l], b[l], c[l], d[l]}: the lanes of four packs as four rows (the inverse of
// GatherRow4's transposition), for adding a block's results to row-wise particle data.
PELLETCAL_SIMD void Transpose4(Pack a, Pack b, Pack c, Pack d, Pack rows[4]) {
  const Pack t0 = Shuffle<0, 4, 2, 6>(a, b);
  const Pack t1 = Shuffle<1, 5, 3, 7>(a, b);
  const Pack t2 = Shuffle<0, 4, 2, 6>(c, d);
  const Pack t3 = Shuffle<1, 5, 3, 7>(c, d);
  rows[0] = Shuffle<0, 1, 4, 5>(t0, t2);
  rows[1] = Shuffle<0, 1, 4, 5>(t1, t3);
  rows[2] = Shuffle<2, 3, 6, 7>(t0, t2);
  rows[3] = Shuffle<2, 3, 6, 7>(t1, t3);
}
// The same for eight lanes: rows[0..7], each half transposed on its own.
PELLETCAL_SIMD void Transpose4(WidePack a, WidePack b, WidePack c, WidePack d, Pack rows[8]) {
  Transpose4(LowHalf(a), LowHalf(b), LowHalf(c), LowHalf(d), rows);
  Transpose4(HighHalf(a), HighHalf(b), HighHalf(c), HighHalf(d), rows + 4);
}

template <>
struct Lanes<WidePack> {
  static constexpr int kWidth = kWideLanes;
  PELLETCAL_SIMD static WidePack Gather(const double* a, const std::int32_t* index) {
    return WidePack{a[index[0]], a[index[1]], a[index[2]], a[index[3]],
                    a[index[4]], a[index[5]], a[index[6]], a[index[7]]};
  }
  template <int kStride>
  PELLETCAL_SIMD static WidePack Gather(const double* a, const std::int32_t* index) {
    auto at = [&](int l) { return a[static_cast<std::size_t>(index[l]) * kStride]; };
    return WidePack{at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7)};
  }
  PELLETCAL_SIMD static WidePack Load(const double* a) {
    WidePack p;
    std::memcpy(&p, a, sizeof p);
    return p;
  }
  PELLETCAL_SIMD static void Store(double* a, WidePack v) { std::memcpy(a, &v, sizeof v); }
  PELLETCAL_SIMD static double Lane(WidePack v, int l) { return v[l]; }
  // Two four-row transpositions (Lanes<Pack>::GatherRow4), joined.
  template <int kStride>
  PELLETCAL_SIMD static void GatherRow4(const double* a, const std::int32_t* index, WidePack* c0,
                                        WidePack* c1, WidePack* c2, WidePack* c3) {
    Pack lo[4], hi[4];
    Lanes<Pack>::GatherRow4<kStride>(a, index, &lo[0], &lo[1], &lo[2], &lo[3]);
    Lanes<Pack>::GatherRow4<kStride>(a, index + 4, &hi[0], &hi[1], &hi[2], &hi[3]);
    *c0 = Join(lo[0], hi[0]);
    *c1 = Join(lo[1], hi[1]);
    *c2 = Join(lo[2], hi[2]);
    *c3 = Join(lo[3], hi[3]);
  }
  PELLETCAL_SIMD static WidePackMask Below(const std::int32_t* index, std::int32_t limit) {
    WidePackMask m;
    for (int l = 0; l < kWideLanes; ++l) m[l] = index[l] < limit ? -1 : 0;
    return m;
  }
};

// row[0..3] += v, one IEEE addition per element.
PELLETCAL_SIMD void AddToRow(double* row, Pack v) { Lanes<Pack>::Store(row, Lanes<Pack>::Load(row) + v); }

// Whether any lane of a comparison holds: lets a kernel skip work whose every lane would
// leave its input unchanged (the result is the same either way).
inline bool Any(bool mask) { return mask; }
PELLETCAL_SIMD bool Any(PackMask mask) {
  // Folded in registers (two lane swaps and ors); a lane-by-lane loop goes through memory.
  static_assert(kLanes == 4);
  mask |= __builtin_shufflevector(mask, mask, 2, 3, 0, 1);
  mask |= __builtin_shufflevector(mask, mask, 1, 0, 3, 2);
  return mask[0] != 0;
}
PELLETCAL_SIMD bool Any(WidePackMask mask) {
  return Any(__builtin_shufflevector(mask, mask, 0, 1, 2, 3) | __builtin_shufflevector(mask, mask, 4, 5, 6, 7));
}

// Per-lane choice: a where the mask is set, b elsewhere.
inline double Select(bool mask, double a, double b) { return mask ? a : b; }
PELLETCAL_SIMD Pack Select(PackMask mask, Pack a, Pack b) { return mask ? a : b; }
PELLETCAL_SIMD WidePack Select(WidePackMask mask, WidePack a, WidePack b) { return mask ? a : b; }

}  // namespace pelletcal::core::dem
