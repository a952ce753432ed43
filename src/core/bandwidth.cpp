// Memory bandwidth of this machine, the roofline a bandwidth-bound LBM sweep is measured
// against (STREAM-like copy and triad). Stores are non-temporal (streaming): they bypass the
// cache, so no write-allocate read is spent and the bytes moved are exactly the bytes counted:
// copy a = b: 8 B read + 8 B written per element; triad a = b + s*c: 16 B read + 8 B written.
//
// 256-bit (AVX) streaming stores; an AVX-512 variant measured the same on the 2-core AMD EPYC
// this was written on.
//
// Every thread owns one contiguous slab of each array, the same slab in the first touch
// (which places the pages) and in every kernel, so each thread streams its own memory.
#include "lbdem/core/bandwidth.hpp"

#include <immintrin.h>
#include <omp.h>
#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>

namespace lbdem {
namespace {

/// 2 MiB alignment (a multiple of the 64 B cache line) lets the kernel back the arrays with
/// transparent huge pages, which keeps TLB misses out of the measurement.
constexpr std::size_t kAlign = std::size_t(2) << 20;
/// Slabs are whole multiples of 8 doubles (one cache line), so vector stores stay aligned.
constexpr std::size_t kBlock = 8;

struct FreeDeleter {
  void operator()(double* p) const { std::free(p); }
};
using Buffer = std::unique_ptr<double, FreeDeleter>;

Buffer allocate(std::size_t n) {
  const std::size_t bytes = (n * sizeof(double) + kAlign - 1) / kAlign * kAlign;
  void* p = std::aligned_alloc(kAlign, bytes);
  if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  (void)::madvise(p, bytes, MADV_HUGEPAGE);  // a hint only; ignored where unsupported
#endif
  return Buffer(static_cast<double*>(p));
}

/// [begin, end) of thread t's slab of n elements (n a multiple of kBlock).
void slab(std::size_t n, int t, int threads, std::size_t& begin, std::size_t& end) {
  const std::size_t blocks = n / kBlock;
  begin = blocks * static_cast<std::size_t>(t) / static_cast<std::size_t>(threads) * kBlock;
  end = blocks * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(threads) * kBlock;
}

void copy_nt(double* __restrict a, const double* __restrict b, std::size_t i0, std::size_t i1) {
#if defined(__AVX__)
  for (std::size_t i = i0; i < i1; i += 4) _mm256_stream_pd(a + i, _mm256_load_pd(b + i));
#elif defined(__SSE2__)
  for (std::size_t i = i0; i < i1; i += 2) _mm_stream_pd(a + i, _mm_load_pd(b + i));
#else
  for (std::size_t i = i0; i < i1; ++i) a[i] = b[i];
#endif
}

void triad_nt(double* __restrict a, const double* __restrict b, const double* __restrict c,
              double s, std::size_t i0, std::size_t i1) {
  // Multiply then add, unfused (the build forbids contraction; the value is checked below).
#if defined(__AVX__)
  const __m256d vs = _mm256_set1_pd(s);
  for (std::size_t i = i0; i < i1; i += 4) {
    _mm256_stream_pd(
        a + i, _mm256_add_pd(_mm256_load_pd(b + i), _mm256_mul_pd(vs, _mm256_load_pd(c + i))));
  }
#elif defined(__SSE2__)
  const __m128d vs = _mm_set1_pd(s);
  for (std::size_t i = i0; i < i1; i += 2) {
    _mm_stream_pd(a + i, _mm_add_pd(_mm_load_pd(b + i), _mm_mul_pd(vs, _mm_load_pd(c + i))));
  }
#else
  for (std::size_t i = i0; i < i1; ++i) a[i] = b[i] + s * c[i];
#endif
}

void store_fence() {
#if defined(__SSE2__)
  _mm_sfence();  // streaming stores are weakly ordered: make them globally visible
#endif
}

/// Check a few elements of `a` (also keeps the compiler from discarding the kernels).
void verify(const double* a, std::size_t n, double expected, const char* kernel) {
  for (const std::size_t i : {std::size_t(0), n / 3, n / 2, n - 1}) {
    if (a[i] != expected) {
      throw std::runtime_error(std::string("measure_bandwidth: ") + kernel +
                               " kernel produced a wrong value at element " + std::to_string(i));
    }
  }
}

}  // namespace

BandwidthResult measure_bandwidth(int threads, std::size_t bytes_per_array, int repeats) {
  if (threads < 1) threads = omp_get_max_threads();
  if (repeats < 1) repeats = 1;
  std::size_t n = (bytes_per_array + sizeof(double) - 1) / sizeof(double);
  n = std::max<std::size_t>((n + kBlock - 1) / kBlock * kBlock,
                            kBlock * static_cast<std::size_t>(threads));
  Buffer a = allocate(n), b = allocate(n), c = allocate(n);
  double* pa = a.get();
  double* pb = b.get();
  double* pc = c.get();
  constexpr double kS = 3.0, kB = 1.0, kC = 2.0;

  // First touch with the kernels' slabs, so each page lives where its thread streams it.
#pragma omp parallel num_threads(threads)
  {
    std::size_t i0, i1;
    slab(n, omp_get_thread_num(), omp_get_num_threads(), i0, i1);
    for (std::size_t i = i0; i < i1; ++i) {
      pa[i] = 0.0;
      pb[i] = kB;
      pc[i] = kC;
    }
  }

  auto time_kernel = [&](auto&& kernel) {
    double best = std::numeric_limits<double>::infinity();
    for (int r = 0; r < repeats; ++r) {
      const double t0 = omp_get_wtime();
#pragma omp parallel num_threads(threads)
      {
        std::size_t i0, i1;
        slab(n, omp_get_thread_num(), omp_get_num_threads(), i0, i1);
        kernel(i0, i1);
        store_fence();
      }
      best = std::min(best, omp_get_wtime() - t0);
    }
    return best;
  };

  BandwidthResult res;
  const double elems = static_cast<double>(n);
  const double t_copy =
      time_kernel([&](std::size_t i0, std::size_t i1) { copy_nt(pa, pb, i0, i1); });
  verify(pa, n, kB, "copy");
  res.copy_gbs = 16.0 * elems / t_copy / 1e9;
  const double t_triad =
      time_kernel([&](std::size_t i0, std::size_t i1) { triad_nt(pa, pb, pc, kS, i0, i1); });
  verify(pa, n, kB + kS * kC, "triad");
  res.triad_gbs = 24.0 * elems / t_triad / 1e9;
  return res;
}

}  // namespace lbdem
