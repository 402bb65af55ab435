#pragma once
// What the contact law needs of its value type, for T = double (one contact) and
// T = xsimd::batch<double, Arch> (one contact per lane). Branches are selects on masks.
#include <immintrin.h>

#include <cmath>
#include <cstddef>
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

// The fused multiply-adds of the law: a b + c, a b - c, c - a b and -(a b + c), with one
// rounding where the machine has FMA (the same instruction for one contact and for a batch, so
// that a pair gives the same bits in either) and with two everywhere else. The build keeps the
// compiler from contracting anything itself (-ffp-contract=off): which products are fused is
// written here, not left to the optimizer.
enum class Fused { Add, Sub, NegatedAdd, NegatedSub };

template <Fused F>
double fused(double a, double b, double c) {
#if defined(__FMA__)
  if constexpr (F == Fused::Add) return std::fma(a, b, c);
  if constexpr (F == Fused::Sub) return std::fma(a, b, -c);  // negation is exact
  if constexpr (F == Fused::NegatedAdd) return std::fma(-a, b, c);
  if constexpr (F == Fused::NegatedSub) return -std::fma(a, b, c);
#else
  if constexpr (F == Fused::Add) return a * b + c;
  if constexpr (F == Fused::Sub) return a * b - c;
  if constexpr (F == Fused::NegatedAdd) return c - a * b;
  if constexpr (F == Fused::NegatedSub) return -(a * b + c);
#endif
}
template <Fused F, class A>
xsimd::batch<double, A> fused(const xsimd::batch<double, A>& a, const xsimd::batch<double, A>& b,
                              const xsimd::batch<double, A>& c) {
  [[maybe_unused]] constexpr std::size_t W = xsimd::batch<double, A>::size;
#if defined(__AVX512F__)
  if constexpr (W == 8) {
    if constexpr (F == Fused::Add) return _mm512_fmadd_pd(a, b, c);
    if constexpr (F == Fused::Sub) return _mm512_fmsub_pd(a, b, c);
    if constexpr (F == Fused::NegatedAdd) return _mm512_fnmadd_pd(a, b, c);
    if constexpr (F == Fused::NegatedSub) return _mm512_fnmsub_pd(a, b, c);
  }
#endif
#if defined(__FMA__)
  if constexpr (W == 4) {
    if constexpr (F == Fused::Add) return _mm256_fmadd_pd(a, b, c);
    if constexpr (F == Fused::Sub) return _mm256_fmsub_pd(a, b, c);
    if constexpr (F == Fused::NegatedAdd) return _mm256_fnmadd_pd(a, b, c);
    if constexpr (F == Fused::NegatedSub) return _mm256_fnmsub_pd(a, b, c);
  }
#endif
  if constexpr (F == Fused::Add) return a * b + c;
  if constexpr (F == Fused::Sub) return a * b - c;
  if constexpr (F == Fused::NegatedAdd) return c - a * b;
  if constexpr (F == Fused::NegatedSub) return -(a * b + c);
}
template <class T> T fma(const T& a, const T& b, const T& c) { return fused<Fused::Add>(a, b, c); }
template <class T> T fms(const T& a, const T& b, const T& c) { return fused<Fused::Sub>(a, b, c); }
template <class T> T fnma(const T& a, const T& b, const T& c) { return fused<Fused::NegatedAdd>(a, b, c); }
template <class T> T fnms(const T& a, const T& b, const T& c) { return fused<Fused::NegatedSub>(a, b, c); }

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
template <class T> Vec3<T> fma(const T& s, const Vec3<T>& a, const Vec3<T>& b) {  // s a + b
  return {lanes::fma(s, a.x, b.x), lanes::fma(s, a.y, b.y), lanes::fma(s, a.z, b.z)};
}
template <class T> Vec3<T> fnma(const T& s, const Vec3<T>& a, const Vec3<T>& b) {  // b - s a
  return {lanes::fnma(s, a.x, b.x), lanes::fnma(s, a.y, b.y), lanes::fnma(s, a.z, b.z)};
}
template <class T> Vec3<T> fnms(const T& s, const Vec3<T>& a, const Vec3<T>& b) {  // -(s a + b)
  return {lanes::fnms(s, a.x, b.x), lanes::fnms(s, a.y, b.y), lanes::fnms(s, a.z, b.z)};
}
template <class T> T dot(const Vec3<T>& a, const Vec3<T>& b) {
  return lanes::fma(a.z, b.z, lanes::fma(a.y, b.y, a.x * b.x));
}
// The distance's norm unfused, as the reference computes it: the overlap a_i + a_j - |r| cancels,
// and a fused square would move it by a rounding of |r|, far more than one of delta.
template <class T> T squared_norm(const Vec3<T>& a) { return a.x * a.x + a.y * a.y + a.z * a.z; }
template <class T> T norm(const Vec3<T>& a) { return lanes::sqrt(squared_norm(a)); }
template <class T> Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {lanes::fms(a.y, b.z, a.z * b.y), lanes::fms(a.z, b.x, a.x * b.z), lanes::fms(a.x, b.y, a.y * b.x)};
}
template <class T, class M> Vec3<T> select(const M& m, const Vec3<T>& a, const Vec3<T>& b) {
  return {lanes::select(m, a.x, b.x), lanes::select(m, a.y, b.y), lanes::select(m, a.z, b.z)};
}

}  // namespace swell::kernels::lanes
