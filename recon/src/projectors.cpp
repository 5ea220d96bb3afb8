// The projection kernels of projectors.h: projector_kernels.inc compiled for SSE2 and for AVX2,
// chosen once by what the CPU has. Both give the same bits (see the .inc).
#include "projectors.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace aquatof {
namespace fusion_detail {
namespace {

namespace sse2 {

// 8 lanes as two SSE registers.
struct V {
  __m128 lo, hi;
};
inline V Load(const float* p) {
  return {_mm_loadu_ps(p), _mm_loadu_ps(p + 4)};
}
inline void Store(float* p, V x) {
  _mm_storeu_ps(p, x.lo);
  _mm_storeu_ps(p + 4, x.hi);
}
inline V Set(float s) {
  return {_mm_set1_ps(s), _mm_set1_ps(s)};
}
inline V operator+(V a, V b) {
  return {_mm_add_ps(a.lo, b.lo), _mm_add_ps(a.hi, b.hi)};
}
inline V operator-(V a, V b) {
  return {_mm_sub_ps(a.lo, b.lo), _mm_sub_ps(a.hi, b.hi)};
}
inline V operator*(V a, V b) {
  return {_mm_mul_ps(a.lo, b.lo), _mm_mul_ps(a.hi, b.hi)};
}
inline V operator/(V a, V b) {
  return {_mm_div_ps(a.lo, b.lo), _mm_div_ps(a.hi, b.hi)};
}
inline V Sqrt(V a) {
  return {_mm_sqrt_ps(a.lo), _mm_sqrt_ps(a.hi)};
}
inline V Gt(V a, V b) {
  return {_mm_cmpgt_ps(a.lo, b.lo), _mm_cmpgt_ps(a.hi, b.hi)};
}
inline V Ge(V a, V b) {
  return {_mm_cmpge_ps(a.lo, b.lo), _mm_cmpge_ps(a.hi, b.hi)};
}
inline V Lt(V a, V b) {
  return {_mm_cmplt_ps(a.lo, b.lo), _mm_cmplt_ps(a.hi, b.hi)};
}
// mask ? a : b, mask lanes all ones or all zeros.
inline V Select(V mask, V a, V b) {
  return {_mm_or_ps(_mm_and_ps(mask.lo, a.lo), _mm_andnot_ps(mask.lo, b.lo)),
          _mm_or_ps(_mm_and_ps(mask.hi, a.hi), _mm_andnot_ps(mask.hi, b.hi))};
}

inline V Le(V a, V b) {
  return {_mm_cmple_ps(a.lo, b.lo), _mm_cmple_ps(a.hi, b.hi)};
}
inline V Min(V a, V b) {
  return {_mm_min_ps(a.lo, b.lo), _mm_min_ps(a.hi, b.hi)};
}
inline V And(V a, V b) {
  return {_mm_and_ps(a.lo, b.lo), _mm_and_ps(a.hi, b.hi)};
}
inline V Or(V a, V b) {
  return {_mm_or_ps(a.lo, b.lo), _mm_or_ps(a.hi, b.hi)};
}
inline V Not(V a) {
  const __m128 ones = _mm_castsi128_ps(_mm_set1_epi32(-1));
  return {_mm_xor_ps(a.lo, ones), _mm_xor_ps(a.hi, ones)};
}
// Table indices (int32 lanes).
struct I {
  __m128i lo, hi;
};
inline I Truncate(V a) {
  return {_mm_cvttps_epi32(a.lo), _mm_cvttps_epi32(a.hi)};
}
inline V ToFloat(I a) {
  return {_mm_cvtepi32_ps(a.lo), _mm_cvtepi32_ps(a.hi)};
}
inline V Gather(const float* table, I index) {
  alignas(16) int k[8];
  _mm_store_si128(reinterpret_cast<__m128i*>(k), index.lo);
  _mm_store_si128(reinterpret_cast<__m128i*>(k + 4), index.hi);
  return {_mm_setr_ps(table[k[0]], table[k[1]], table[k[2]], table[k[3]]),
          _mm_setr_ps(table[k[4]], table[k[5]], table[k[6]], table[k[7]])};
}

#include "projector_kernels.inc"

}  // namespace sse2

#if defined(__GNUC__) && defined(__x86_64__)
#define AQUATOF_PROJECTORS_AVX2 1
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {

// 8 lanes in one AVX register. AVX2 without FMA: no multiply-add is contracted.
struct V {
  __m256 v;
};
inline V Load(const float* p) {
  return {_mm256_loadu_ps(p)};
}
inline void Store(float* p, V x) {
  _mm256_storeu_ps(p, x.v);
}
inline V Set(float s) {
  return {_mm256_set1_ps(s)};
}
inline V operator+(V a, V b) {
  return {_mm256_add_ps(a.v, b.v)};
}
inline V operator-(V a, V b) {
  return {_mm256_sub_ps(a.v, b.v)};
}
inline V operator*(V a, V b) {
  return {_mm256_mul_ps(a.v, b.v)};
}
inline V operator/(V a, V b) {
  return {_mm256_div_ps(a.v, b.v)};
}
inline V Sqrt(V a) {
  return {_mm256_sqrt_ps(a.v)};
}
inline V Gt(V a, V b) {
  return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ)};
}
inline V Ge(V a, V b) {
  return {_mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ)};
}
inline V Lt(V a, V b) {
  return {_mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ)};
}
inline V Select(V mask, V a, V b) {
  return {_mm256_blendv_ps(b.v, a.v, mask.v)};
}

inline V Le(V a, V b) {
  return {_mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ)};
}
inline V Min(V a, V b) {
  return {_mm256_min_ps(a.v, b.v)};
}
inline V And(V a, V b) {
  return {_mm256_and_ps(a.v, b.v)};
}
inline V Or(V a, V b) {
  return {_mm256_or_ps(a.v, b.v)};
}
inline V Not(V a) {
  return {_mm256_xor_ps(a.v, _mm256_castsi256_ps(_mm256_set1_epi32(-1)))};
}
struct I {
  __m256i v;
};
inline I Truncate(V a) {
  return {_mm256_cvttps_epi32(a.v)};
}
inline V ToFloat(I a) {
  return {_mm256_cvtepi32_ps(a.v)};
}
inline V Gather(const float* table, I index) {
  return {_mm256_i32gather_ps(table, index.v, 4)};
}

#include "projector_kernels.inc"

}  // namespace avx2
#pragma GCC pop_options
#endif

bool UseAvx2() {
#ifdef AQUATOF_PROJECTORS_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2;
#else
  return false;
#endif
}

}  // namespace

void ProjectPinhole8(const PinholeParams& k, const float* px, const float* py, const float* pz,
                     Projection8* out) {
#ifdef AQUATOF_PROJECTORS_AVX2
  if (UseAvx2()) return avx2::Pinhole(k, px, py, pz, out);
#endif
  sse2::Pinhole(k, px, py, pz, out);
}

void ProjectRefractive8(const RefractiveParams& m, const float* px, const float* py,
                        const float* pz, Projection8* out) {
#ifdef AQUATOF_PROJECTORS_AVX2
  if (UseAvx2()) return avx2::Refractive(m, px, py, pz, out);
#endif
  sse2::Refractive(m, px, py, pz, out);
}

void ProjectPinhole8Sse2(const PinholeParams& k, const float* px, const float* py, const float* pz,
                         Projection8* out) {
  sse2::Pinhole(k, px, py, pz, out);
}

void ProjectRefractive8Sse2(const RefractiveParams& m, const float* px, const float* py,
                            const float* pz, Projection8* out) {
  sse2::Refractive(m, px, py, pz, out);
}

PinholeParams::PinholeParams(const Intrinsics& k)
    : fx(static_cast<float>(k.fx_px)),
      fy(static_cast<float>(k.fy_px)),
      cx(static_cast<float>(k.cx_px)),
      cy(static_cast<float>(k.cy_px)),
      u_end(static_cast<float>(k.width_px) - 0.5f),
      v_end(static_cast<float>(k.height_px) - 0.5f),
      k1(static_cast<float>(k.k1)),
      k2(static_cast<float>(k.k2)),
      k3(static_cast<float>(k.k3)),
      p1(static_cast<float>(k.p1)),
      p2(static_cast<float>(k.p2)) {}

}  // namespace fusion_detail
}  // namespace aquatof
