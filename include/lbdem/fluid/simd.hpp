// Explicit SIMD through GCC vector extensions: the cell kernels are templates on the value
// type V (double, or a vector of W doubles) so the same code runs one cell or W cells.
#pragma once
#include <cmath>
#include <cstring>
#ifdef __AVX__
#include <immintrin.h>
#endif

namespace lbdem::fluid::simd {

#if defined(__AVX512F__)
inline constexpr int kWidth = 8;
#elif defined(__AVX__)
inline constexpr int kWidth = 4;
#else
inline constexpr int kWidth = 2;
#endif

typedef double VecD __attribute__((vector_size(kWidth * 8)));
typedef float VecF __attribute__((vector_size(kWidth * 4)));

template <class V>
inline __attribute__((always_inline)) V splat(double s) {
  if constexpr (std::is_same_v<V, double>)
    return s;
  else
    return V{} + s;
}

inline __attribute__((always_inline)) double vsqrt(double v) {
  return std::sqrt(v);
}
inline __attribute__((always_inline)) VecD vsqrt(VecD v) {
#if defined(__AVX512F__)
  const __m512d m = reinterpret_cast<__m512d>(v);  // masked form: no undefined source
  return reinterpret_cast<VecD>(_mm512_mask_sqrt_pd(m, __mmask8(0xFF), m));
#elif defined(__AVX__)
  return reinterpret_cast<VecD>(_mm256_sqrt_pd(reinterpret_cast<__m256d>(v)));
#else
  VecD r;
  for (int l = 0; l < kWidth; ++l) r[l] = std::sqrt(v[l]);
  return r;
#endif
}

/// Unaligned load of W values of T (double or float), widened to doubles.
template <class V, class T>
inline __attribute__((always_inline)) V load(const T* p) {
  if constexpr (std::is_same_v<V, double>)
    return double(*p);
  else if constexpr (std::is_same_v<T, double>) {
    V v;
    std::memcpy(&v, p, sizeof(V));
    return v;
  } else {
    VecF f;
    std::memcpy(&f, p, sizeof(VecF));
    return __builtin_convertvector(f, VecD);
  }
}

/// Unaligned store of W values, narrowed to T.
template <class V, class T>
inline __attribute__((always_inline)) void store(T* p, V v) {
  if constexpr (std::is_same_v<V, double>)
    *p = T(v);
  else if constexpr (std::is_same_v<T, double>)
    std::memcpy(p, &v, sizeof(V));
  else {
    const VecF f = __builtin_convertvector(v, VecF);
    std::memcpy(p, &f, sizeof(VecF));
  }
}

/// Streaming (non-temporal) store of W values to an address aligned to the vector size:
/// bypasses the cache, so the line is not read first (no write-allocate traffic).
template <class T>
inline __attribute__((always_inline)) void stream(T* p, VecD v) {
#if defined(__AVX512F__)
  if constexpr (std::is_same_v<T, double>)
    _mm512_stream_pd(reinterpret_cast<double*>(p), reinterpret_cast<__m512d>(v));
  else
    _mm256_stream_ps(reinterpret_cast<float*>(p),
                     reinterpret_cast<__m256>(__builtin_convertvector(v, VecF)));
#elif defined(__AVX__)
  if constexpr (std::is_same_v<T, double>)
    _mm256_stream_pd(reinterpret_cast<double*>(p), reinterpret_cast<__m256d>(v));
  else
    _mm_stream_ps(reinterpret_cast<float*>(p),
                  reinterpret_cast<__m128>(__builtin_convertvector(v, VecF)));
#else
  store(p, v);
#endif
}

#if defined(__AVX512F__)
inline constexpr bool kLaneShift = true;

/// W doubles at p = a + Off (a 64-byte aligned, Off = ±1) from the two aligned vectors that
/// hold them and one lane shift (valignq), instead of a load split across two cache lines.
/// (The zero-masked forms with a full mask: the unmasked ones take an undefined source.)
template <int Off>
inline __attribute__((always_inline)) VecD load_off(const double* p) {
  static_assert(Off == 1 || Off == -1);
  const double* a = p - Off;
  const __m512i lo = _mm512_castpd_si512(_mm512_load_pd(Off < 0 ? a - kWidth : a));
  const __m512i hi = _mm512_castpd_si512(_mm512_load_pd(Off < 0 ? a : a + kWidth));
  return reinterpret_cast<VecD>(
      _mm512_castsi512_pd(_mm512_maskz_alignr_epi64(__mmask8(0xFF), hi, lo, Off < 0 ? 7 : 1)));
}

/// W doubles to p = a + Off (a aligned, Off = ±1): the vector rotated by one lane and written
/// with two masked aligned stores (only the W target slots are written).
template <int Off>
inline __attribute__((always_inline)) void store_off(double* p, VecD v) {
  static_assert(Off == 1 || Off == -1);
  double* a = p - Off;
  const __m512i vi = _mm512_castpd_si512(reinterpret_cast<__m512d>(v));
  if constexpr (Off > 0) {  // a+1 … a+8 ← v0 … v7
    const __m512d r = _mm512_castsi512_pd(_mm512_maskz_alignr_epi64(__mmask8(0xFF), vi, vi, 7));
    _mm512_mask_store_pd(a, __mmask8(0xFE), r);
    _mm512_mask_store_pd(a + kWidth, __mmask8(0x01), r);
  } else {  // a−1 … a+6 ← v0 … v7
    const __m512d r = _mm512_castsi512_pd(_mm512_maskz_alignr_epi64(__mmask8(0xFF), vi, vi, 1));
    _mm512_mask_store_pd(a - kWidth, __mmask8(0x80), r);
    _mm512_mask_store_pd(a, __mmask8(0x7F), r);
  }
}
#else
inline constexpr bool kLaneShift = false;
#endif

}  // namespace lbdem::fluid::simd
