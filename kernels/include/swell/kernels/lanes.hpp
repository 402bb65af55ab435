#pragma once
// What the contact law needs of its value type, for T = double (one contact) and
// T = xsimd::batch<double, Arch> (one contact per lane). Branches are selects on masks.
#include <cmath>
#include <xsimd/xsimd.hpp>

// The law is a chain of small functions on structs of batches; inlined, the batches stay in
// registers instead of being passed through the stack.
#define SWELL_INLINE [[gnu::always_inline]] inline

namespace swell::kernels::lanes {

inline double select(bool m, double a, double b) { return m ? a : b; }
template <class A>
xsimd::batch<double, A> select(const xsimd::batch_bool<double, A>& m, const xsimd::batch<double, A>& a,
                               const xsimd::batch<double, A>& b) {
  return xsimd::select(m, a, b);
}

inline bool both(bool a, bool b) { return a && b; }
template <class A>
xsimd::batch_bool<double, A> both(const xsimd::batch_bool<double, A>& a, const xsimd::batch_bool<double, A>& b) {
  return a & b;
}

inline bool either(bool a, bool b) { return a || b; }
template <class A>
xsimd::batch_bool<double, A> either(const xsimd::batch_bool<double, A>& a, const xsimd::batch_bool<double, A>& b) {
  return a | b;
}

inline bool none(bool m) { return !m; }
template <class A>
bool none(const xsimd::batch_bool<double, A>& m) { return xsimd::none(m); }

inline double sqrt(double x) { return std::sqrt(x); }
template <class A>
xsimd::batch<double, A> sqrt(const xsimd::batch<double, A>& x) { return xsimd::sqrt(x); }

inline double min(double a, double b) { return std::min(a, b); }
template <class A>
xsimd::batch<double, A> min(const xsimd::batch<double, A>& a, const xsimd::batch<double, A>& b) {
  return xsimd::min(a, b);
}
inline double max(double a, double b) { return std::max(a, b); }
template <class A>
xsimd::batch<double, A> max(const xsimd::batch<double, A>& a, const xsimd::batch<double, A>& b) {
  return xsimd::max(a, b);
}
inline double abs(double a) { return std::abs(a); }
template <class A>
xsimd::batch<double, A> abs(const xsimd::batch<double, A>& a) { return xsimd::abs(a); }
inline double round(double a) { return std::nearbyint(a); }
template <class A>
xsimd::batch<double, A> round(const xsimd::batch<double, A>& a) { return xsimd::nearbyint(a); }

// 3-vectors of lanes.
template <class T>
struct Vec3 {
  T x, y, z;
};
template <class T> Vec3<T> operator+(const Vec3<T>& a, const Vec3<T>& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class T> Vec3<T> operator-(const Vec3<T>& a, const Vec3<T>& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class T> Vec3<T> operator-(const Vec3<T>& a) { return {-a.x, -a.y, -a.z}; }
template <class T> Vec3<T> operator*(const T& s, const Vec3<T>& a) { return {s * a.x, s * a.y, s * a.z}; }
template <class T> Vec3<T> operator*(const Vec3<T>& a, const T& s) { return {a.x * s, a.y * s, a.z * s}; }
template <class T> Vec3<T> operator/(const Vec3<T>& a, const T& s) { return {a.x / s, a.y / s, a.z / s}; }
template <class T> T dot(const Vec3<T>& a, const Vec3<T>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class T> T norm(const Vec3<T>& a) { return lanes::sqrt(dot(a, a)); }
template <class T> Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T, class M> Vec3<T> select(const M& m, const Vec3<T>& a, const Vec3<T>& b) {
  return {lanes::select(m, a.x, b.x), lanes::select(m, a.y, b.y), lanes::select(m, a.z, b.z)};
}

}  // namespace swell::kernels::lanes
