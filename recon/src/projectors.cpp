// The projection kernels of projectors.h: projector_kernels.inc compiled for SSE2, AVX2 and
// AVX-512, the widest the CPU has chosen once. All give the same bits (see the .inc).
#include "projectors.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>

namespace aquatof {
namespace fusion_detail {
namespace {

// The templates' constants, rounded to float by the lanes' V(c), are the kernels' float constants.
static_assert(static_cast<float>(1e-6) == 1e-6f && static_cast<float>(1e-9) == 1e-9f);

namespace sse2 {

// 32 lanes as eight SSE registers: more live values than SSE's 16 registers hold, so this
// fallback (for CPUs without AVX2) spills; it is there to be correct everywhere.
using R = __m128;
using RI = __m128i;
constexpr int kRegisters = 8;
inline R NLoad(const float* p) {
  return _mm_loadu_ps(p);
}
inline void NStore(float* p, R x) {
  _mm_storeu_ps(p, x);
}
inline R NSet(float s) {
  return _mm_set1_ps(s);
}
inline R NAdd(R a, R b) {
  return _mm_add_ps(a, b);
}
inline R NSub(R a, R b) {
  return _mm_sub_ps(a, b);
}
inline R NMul(R a, R b) {
  return _mm_mul_ps(a, b);
}
inline R NDiv(R a, R b) {
  return _mm_div_ps(a, b);
}
inline R NSqrt(R a) {
  return _mm_sqrt_ps(a);
}
inline R NMin(R a, R b) {
  return _mm_min_ps(a, b);
}
inline R NGt(R a, R b) {
  return _mm_cmpgt_ps(a, b);
}
inline R NGe(R a, R b) {
  return _mm_cmpge_ps(a, b);
}
inline R NLt(R a, R b) {
  return _mm_cmplt_ps(a, b);
}
inline R NLe(R a, R b) {
  return _mm_cmple_ps(a, b);
}
inline R NAnd(R a, R b) {
  return _mm_and_ps(a, b);
}
inline R NOr(R a, R b) {
  return _mm_or_ps(a, b);
}
inline R NNot(R a) {
  return _mm_xor_ps(a, _mm_castsi128_ps(_mm_set1_epi32(-1)));
}
inline R NSelect(R mask, R a, R b) {
  return _mm_or_ps(_mm_and_ps(mask, a), _mm_andnot_ps(mask, b));
}
inline RI NTruncate(R a) {
  return _mm_cvttps_epi32(a);
}
inline R NToFloat(RI a) {
  return _mm_cvtepi32_ps(a);
}
inline R NGather(const float* table, RI index) {
  alignas(16) int k[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(k), index);
  return _mm_setr_ps(table[k[0]], table[k[1]], table[k[2]], table[k[3]]);
}

#include "projector_wide.inc"  // V and I, from the native operations above
// The kernels, on V and I.
#include "projector_kernels.inc"

}  // namespace sse2

#if defined(__GNUC__) && defined(__x86_64__)
#define AQUATOF_PROJECTORS_X86 1
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {

// 32 lanes as four AVX registers.
using R = __m256;
using RI = __m256i;
constexpr int kRegisters = 4;
inline R NLoad(const float* p) {
  return _mm256_loadu_ps(p);
}
inline void NStore(float* p, R x) {
  _mm256_storeu_ps(p, x);
}
inline R NSet(float s) {
  return _mm256_set1_ps(s);
}
inline R NAdd(R a, R b) {
  return _mm256_add_ps(a, b);
}
inline R NSub(R a, R b) {
  return _mm256_sub_ps(a, b);
}
inline R NMul(R a, R b) {
  return _mm256_mul_ps(a, b);
}
inline R NDiv(R a, R b) {
  return _mm256_div_ps(a, b);
}
inline R NSqrt(R a) {
  return _mm256_sqrt_ps(a);
}
inline R NMin(R a, R b) {
  return _mm256_min_ps(a, b);
}
inline R NGt(R a, R b) {
  return _mm256_cmp_ps(a, b, _CMP_GT_OQ);
}
inline R NGe(R a, R b) {
  return _mm256_cmp_ps(a, b, _CMP_GE_OQ);
}
inline R NLt(R a, R b) {
  return _mm256_cmp_ps(a, b, _CMP_LT_OQ);
}
inline R NLe(R a, R b) {
  return _mm256_cmp_ps(a, b, _CMP_LE_OQ);
}
inline R NAnd(R a, R b) {
  return _mm256_and_ps(a, b);
}
inline R NOr(R a, R b) {
  return _mm256_or_ps(a, b);
}
inline R NNot(R a) {
  return _mm256_xor_ps(a, _mm256_castsi256_ps(_mm256_set1_epi32(-1)));
}
inline R NSelect(R mask, R a, R b) {
  return _mm256_blendv_ps(b, a, mask);
}
inline RI NTruncate(R a) {
  return _mm256_cvttps_epi32(a);
}
inline R NToFloat(RI a) {
  return _mm256_cvtepi32_ps(a);
}
inline R NGather(const float* table, RI index) {
  return _mm256_i32gather_ps(table, index, 4);
}

#include "projector_wide.inc"  // V and I, from the native operations above
// The kernels, on V and I.
#include "projector_kernels.inc"

}  // namespace avx2
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f,avx512dq")
namespace avx512 {

// 32 lanes as two AVX-512 registers; masks are kept as vectors (all-ones lanes) so that the
// kernels read as for the other ISAs.
using R = __m512;
using RI = __m512i;
constexpr int kRegisters = 2;
// GCC 12's plain forms of sqrt, min, the conversions and the gather start from an undefined
// register and trip -Wuninitialized (GCC bug 105593); the zero-masked forms with every lane
// enabled compute the same and do not.
constexpr __mmask16 kAll = 0xffff;
inline R NLoad(const float* p) {
  return _mm512_loadu_ps(p);
}
inline void NStore(float* p, R x) {
  _mm512_storeu_ps(p, x);
}
inline R NSet(float s) {
  return _mm512_set1_ps(s);
}
inline R NAdd(R a, R b) {
  return _mm512_add_ps(a, b);
}
inline R NSub(R a, R b) {
  return _mm512_sub_ps(a, b);
}
inline R NMul(R a, R b) {
  return _mm512_mul_ps(a, b);
}
inline R NDiv(R a, R b) {
  return _mm512_div_ps(a, b);
}
inline R NSqrt(R a) {
  return _mm512_maskz_sqrt_ps(kAll, a);
}
inline R NMin(R a, R b) {
  return _mm512_maskz_min_ps(kAll, a, b);
}
inline R MaskToVector(__mmask16 m) {
  return _mm512_castsi512_ps(_mm512_movm_epi32(m));
}
inline R NGt(R a, R b) {
  return MaskToVector(_mm512_cmp_ps_mask(a, b, _CMP_GT_OQ));
}
inline R NGe(R a, R b) {
  return MaskToVector(_mm512_cmp_ps_mask(a, b, _CMP_GE_OQ));
}
inline R NLt(R a, R b) {
  return MaskToVector(_mm512_cmp_ps_mask(a, b, _CMP_LT_OQ));
}
inline R NLe(R a, R b) {
  return MaskToVector(_mm512_cmp_ps_mask(a, b, _CMP_LE_OQ));
}
inline R NAnd(R a, R b) {
  return _mm512_and_ps(a, b);
}
inline R NOr(R a, R b) {
  return _mm512_or_ps(a, b);
}
inline R NNot(R a) {
  return _mm512_xor_ps(a, _mm512_castsi512_ps(_mm512_set1_epi32(-1)));
}
inline R NSelect(R mask, R a, R b) {
  return _mm512_mask_blend_ps(_mm512_movepi32_mask(_mm512_castps_si512(mask)), b, a);
}
inline RI NTruncate(R a) {
  return _mm512_maskz_cvttps_epi32(kAll, a);
}
inline R NToFloat(RI a) {
  return _mm512_maskz_cvtepi32_ps(kAll, a);
}
inline R NGather(const float* table, RI index) {
  return _mm512_mask_i32gather_ps(_mm512_setzero_ps(), kAll, index, table, 4);
}

#include "projector_wide.inc"  // V and I, from the native operations above
// The kernels, on V and I.
#include "projector_kernels.inc"

}  // namespace avx512
#pragma GCC pop_options
#endif

}  // namespace

const char* IsaName(Isa isa) {
  switch (isa) {
    case Isa::kSse2:
      return "sse2";
    case Isa::kAvx2:
      return "avx2";
    case Isa::kAvx512:
      return "avx512";
  }
  return "?";
}

bool IsaSupported(Isa isa) {
  switch (isa) {
    case Isa::kSse2:
      return true;
#ifdef AQUATOF_PROJECTORS_X86
    case Isa::kAvx2:
      return __builtin_cpu_supports("avx2");
    case Isa::kAvx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
#endif
    default:
      return false;
  }
}

Isa BestIsa() {
  static const Isa best = IsaSupported(Isa::kAvx512) ? Isa::kAvx512
                          : IsaSupported(Isa::kAvx2) ? Isa::kAvx2
                                                     : Isa::kSse2;
  return best;
}

namespace {

// The kernels of one instruction set.
struct Kernels {
  void (*pinhole)(const CameraOpticsT<float>&, const float*, const float*, const float*,
                  Projection*);
  void (*refractive)(const RefractiveOpticsT<float>&, const AirSineTable<float>&, const float*,
                     const float*, const float*, Projection*);
  VoxelUpdateBits (*update)(const VoxelUpdateParams&, const Projection&, float*, float*);
};

const Kernels& KernelsFor(Isa isa) {
  static const Kernels sse2_kernels{&sse2::Pinhole, &sse2::Refractive, &sse2::Update};
#ifdef AQUATOF_PROJECTORS_X86
  static const Kernels avx2_kernels{&avx2::Pinhole, &avx2::Refractive, &avx2::Update};
  static const Kernels avx512_kernels{&avx512::Pinhole, &avx512::Refractive, &avx512::Update};
  if (isa == Isa::kAvx512) return avx512_kernels;
  if (isa == Isa::kAvx2) return avx2_kernels;
#endif
  return sse2_kernels;
}

}  // namespace

void ProjectPinhole(Isa isa, const CameraOpticsT<float>& camera, const float* px, const float* py,
                    const float* pz, Projection* out) {
  KernelsFor(isa).pinhole(camera, px, py, pz, out);
}

void ProjectRefractive(Isa isa, const RefractiveOpticsT<float>& optics,
                       const AirSineTable<float>& table, const float* px, const float* py,
                       const float* pz, Projection* out) {
  KernelsFor(isa).refractive(optics, table, px, py, pz, out);
}

VoxelUpdateBits UpdateVoxels(Isa isa, const VoxelUpdateParams& p, const Projection& projection,
                             float* tsdf, float* weight) {
  return KernelsFor(isa).update(p, projection, tsdf, weight);
}

VoxelUpdateBits UpdateVoxels(const VoxelUpdateParams& p, const Projection& projection, float* tsdf,
                             float* weight) {
  return UpdateVoxels(BestIsa(), p, projection, tsdf, weight);
}

void ProjectPinhole(const CameraOpticsT<float>& camera, const float* px, const float* py,
                    const float* pz, Projection* out) {
  ProjectPinhole(BestIsa(), camera, px, py, pz, out);
}

void ProjectRefractive(const RefractiveOpticsT<float>& optics, const AirSineTable<float>& table,
                       const float* px, const float* py, const float* pz, Projection* out) {
  ProjectRefractive(BestIsa(), optics, table, px, py, pz, out);
}

}  // namespace fusion_detail
}  // namespace aquatof
