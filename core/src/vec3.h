// A 3-vector value type for use inside kernels only. State is stored as separate flat
// arrays (ParticleArrays, ContactList, BondArrays); kernels load into Vec3 locals, compute
// and scatter back, so the compiler keeps everything in registers.
//
// The component type T is double (one contact) or Pack (several contacts side by side,
// see simd.h); kernels written once against Vec3T<T> serve both, and since each lane
// performs the same IEEE operations in the same order the results are bit-identical.
#pragma once

#include <cmath>

namespace pelletcal::core::dem {

template <class T>
struct Vec3T {
  T x{}, y{}, z{};
};
using Vec3 = Vec3T<double>;

template <class T>
inline __attribute__((always_inline)) Vec3T<T> operator+(Vec3T<T> a, Vec3T<T> b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
inline __attribute__((always_inline)) Vec3T<T> operator-(Vec3T<T> a, Vec3T<T> b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class T>
inline __attribute__((always_inline)) Vec3T<T> operator-(Vec3T<T> a) {
  return {-a.x, -a.y, -a.z};
}
// Scalar factor: S is T itself or double (broadcast to every lane).
template <class S, class T>
inline __attribute__((always_inline)) Vec3T<T> operator*(S s, Vec3T<T> a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <class S, class T>
inline __attribute__((always_inline)) Vec3T<T> operator*(Vec3T<T> a, S s) {
  return {s * a.x, s * a.y, s * a.z};
}
template <class T>
inline __attribute__((always_inline)) Vec3T<T>& operator+=(Vec3T<T>& a, Vec3T<T> b) {
  a.x += b.x;
  a.y += b.y;
  a.z += b.z;
  return a;
}
template <class T>
inline __attribute__((always_inline)) Vec3T<T>& operator-=(Vec3T<T>& a, Vec3T<T> b) {
  a.x -= b.x;
  a.y -= b.y;
  a.z -= b.z;
  return a;
}
template <class T>
inline __attribute__((always_inline)) T Dot(Vec3T<T> a, Vec3T<T> b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
inline __attribute__((always_inline)) Vec3T<T> Cross(Vec3T<T> a, Vec3T<T> b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T>
inline __attribute__((always_inline)) T Norm2(Vec3T<T> a) {
  return Dot(a, a);
}
inline double Norm(Vec3 a) { return std::sqrt(Dot(a, a)); }

}  // namespace pelletcal::core::dem
