// Fusion's projection kernels (recon/src/projectors.h, internal to recon/): every instruction set
// this CPU supports (AVX2, AVX-512) against SSE2, bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <vector>

#include "../../recon/src/projectors.h"
#include "aquatof/core/rng.h"

namespace aquatof {
namespace {

using fusion_detail::Isa;
using fusion_detail::kLanes;
using fusion_detail::Projection;

bool SameBits(const Projection& a, const Projection& b) {
  for (int k = 0; k < kLanes; ++k)
    if (a.ok[k] != b.ok[k] || std::memcmp(&a.u[k], &b.u[k], sizeof(float)) != 0 ||
        std::memcmp(&a.v[k], &b.v[k], sizeof(float)) != 0 ||
        std::memcmp(&a.distance[k], &b.distance[k], sizeof(float)) != 0)
      return false;
  return true;
}

// Oracle: the kernels' construction (projector_kernels.inc): the same IEEE-754 operations in the
// same order for all instruction sets, no contraction, so the same bits for every point: random
// points in front of the camera and around it (behind, inside the housing, out of view, on the
// axis). An ISA the CPU lacks is skipped (and said so); the dispatching kernel (the widest ISA)
// is compared too.
TEST(ProjectorKernels, EveryInstructionSetGivesTheSameBitsAsSse2) {
  std::vector<Isa> isas;
  for (Isa isa : {Isa::kAvx2, Isa::kAvx512}) {
    if (fusion_detail::IsaSupported(isa))
      isas.push_back(isa);
    else
      std::cout << fusion_detail::IsaName(isa) << " is not supported here: not compared\n";
  }
  EXPECT_TRUE(fusion_detail::IsaSupported(fusion_detail::BestIsa()));
  FlatPort::Options o;
  o.tilt_rad = Eigen::Vector2d(0.04, -0.03);
  o.port.n_phase = 1.4831;
  o.outside.n_phase = 1.3274;
  o.window_width_m = 0.0062;
  o.window_height_m = 0.0062;
  o.air_gap_m = 0.006;
  Intrinsics k = Intrinsics::KinectV2();
  k.p1 = 0.001;
  const RefractiveCamera tilted(k, FlatPort(o));
  o.tilt_rad.setZero();
  const RefractiveCamera straight(k, FlatPort(o));
  const RandomStream rng(42, 0x9e0, 0);
  const PinholeModel pinhole_model(k);
  const CameraOpticsT<float>& pinhole = pinhole_model.float_optics();
  long ok = 0, lanes = 0;
  for (const RefractiveCamera* camera : {&tilted, &straight}) {
    const RefractiveModel model(*camera);
    const RefractiveOpticsT<float>& optics = model.float_optics();
    const AirSineTable<float> table = model.float_table();
    for (int batch = 0; batch < 10000; ++batch) {
      float px[kLanes], py[kLanes], pz[kLanes];
      for (int i = 0; i < kLanes; ++i) {
        const std::uint64_t n = static_cast<std::uint64_t>(batch) * 3 * kLanes + 3 * i;
        px[i] = static_cast<float>(1.6 * rng.Uniform(n) - 0.8);
        py[i] = static_cast<float>(1.4 * rng.Uniform(n + 1) - 0.7);
        pz[i] = static_cast<float>(2.2 * rng.Uniform(n + 2) - 0.2);
      }
      if (batch % 100 == 0) px[0] = py[0] = 0.0f;  // on the axis
      Projection sse2_refractive, sse2_pinhole, a;
      fusion_detail::ProjectRefractive(Isa::kSse2, optics, table, px, py, pz, &sse2_refractive);
      fusion_detail::ProjectPinhole(Isa::kSse2, pinhole, px, py, pz, &sse2_pinhole);
      for (Isa isa : isas) {
        fusion_detail::ProjectRefractive(isa, optics, table, px, py, pz, &a);
        ASSERT_TRUE(SameBits(a, sse2_refractive))
            << fusion_detail::IsaName(isa) << " refractive, batch " << batch;
        fusion_detail::ProjectPinhole(isa, pinhole, px, py, pz, &a);
        ASSERT_TRUE(SameBits(a, sse2_pinhole))
            << fusion_detail::IsaName(isa) << " pinhole, batch " << batch;
      }
      fusion_detail::ProjectRefractive(optics, table, px, py, pz, &a);
      ASSERT_TRUE(SameBits(a, sse2_refractive)) << "dispatching refractive, batch " << batch;
      for (int i = 0; i < kLanes; ++i) ok += sse2_refractive.ok[i];
      lanes += kLanes;
    }
  }
  EXPECT_GT(ok, lanes / 10);  // a good share of the points is in view
  EXPECT_LT(ok, lanes);       // and some are not
}

// Oracle: the update's rule (projectors.h, as TsdfVolume::Integrate applied it voxel by voxel
// before it was vectorised), written out per voxel in scalar float: random projections in and out
// of view, onto pixels with valid, zero and infinite distances, voxels in front of, within and
// behind the truncation band, first observations (weight 0, NaN mean) and capped weights. Every
// instruction set must give these bits and lanes.
TEST(ProjectorKernels, VoxelUpdateFollowsItsRuleOnEveryInstructionSet) {
  constexpr int kWidth = 64, kHeight = 48;
  const RandomStream rng(7, 0x0dd, 0);
  std::vector<float> distance(kWidth * kHeight);
  for (std::size_t i = 0; i < distance.size(); ++i) {
    const double r = rng.Uniform(i);
    distance[i] = r < 0.1   ? 0.0f
                  : r < 0.2 ? std::numeric_limits<float>::infinity()
                            : static_cast<float>(0.4 + 0.3 * rng.Uniform(i + 100000));
  }
  const fusion_detail::VoxelUpdateParams p(distance.data(), kWidth, kHeight, 0.0104f, 8.0f);
  long updated = 0, negatives = 0, lanes = 0;
  for (int batch = 0; batch < 2000; ++batch) {
    Projection projection;
    float tsdf[kLanes], weight[kLanes];
    for (int k = 0; k < kLanes; ++k) {
      const std::uint64_t n = (static_cast<std::uint64_t>(batch) * kLanes + k) * 8 + 200000;
      projection.ok[k] = rng.Uniform(n) < 0.8;
      // In view: within [-0.5, size - 0.5) as the projectors give; out of view: anything.
      projection.u[k] = projection.ok[k] ? static_cast<float>(-0.5 + kWidth * rng.Uniform(n + 1))
                                         : static_cast<float>(1e6 * (rng.Uniform(n + 1) - 0.5));
      projection.v[k] = projection.ok[k] ? static_cast<float>(-0.5 + kHeight * rng.Uniform(n + 2))
                                         : std::numeric_limits<float>::quiet_NaN();
      projection.distance[k] = static_cast<float>(0.38 + 0.34 * rng.Uniform(n + 3));
      const double w = rng.Uniform(n + 4);
      weight[k] = w < 0.3 ? 0.0f : w < 0.5 ? p.max_weight : static_cast<float>(std::floor(8 * w));
      tsdf[k] = weight[k] > 0.0f ? static_cast<float>(2 * rng.Uniform(n + 5) - 1)
                                 : std::numeric_limits<float>::quiet_NaN();
    }
    float want_tsdf[kLanes], want_weight[kLanes];
    std::uint64_t want_bits = 0, want_negative = 0;
    for (int k = 0; k < kLanes; ++k) {
      want_tsdf[k] = tsdf[k];
      want_weight[k] = weight[k];
      if (!projection.ok[k]) continue;
      const int iu = std::min(static_cast<int>(projection.u[k] + 0.5f), kWidth - 1);
      const int iv = std::min(static_cast<int>(projection.v[k] + 0.5f), kHeight - 1);
      const float measured = distance[static_cast<std::size_t>(iv) * kWidth + iu];
      if (!(measured > 0.0f && measured < std::numeric_limits<float>::infinity())) continue;
      const float sdf = measured - projection.distance[k];
      if (sdf < -p.truncation) continue;
      const float t = std::min(1.0f, sdf * p.inv_truncation);
      want_tsdf[k] = weight[k] > 0.0f ? tsdf[k] + (t - tsdf[k]) / (weight[k] + 1.0f) : t;
      want_weight[k] = std::min(weight[k] + 1.0f, p.max_weight);
      want_bits |= std::uint64_t{1} << k;
    }
    for (int k = 0; k < kLanes; ++k)
      if (want_tsdf[k] < 0.0f) want_negative |= std::uint64_t{1} << k;
    updated += std::popcount(want_bits);
    negatives += std::popcount(want_negative);
    lanes += kLanes;
    for (Isa isa : {Isa::kSse2, Isa::kAvx2, Isa::kAvx512}) {
      if (!fusion_detail::IsaSupported(isa)) continue;
      float got_tsdf[kLanes], got_weight[kLanes];
      std::copy(tsdf, tsdf + kLanes, got_tsdf);
      std::copy(weight, weight + kLanes, got_weight);
      const fusion_detail::VoxelUpdateBits bits =
          fusion_detail::UpdateVoxels(isa, p, projection, got_tsdf, got_weight);
      ASSERT_EQ(bits.updated, want_bits) << fusion_detail::IsaName(isa) << ", batch " << batch;
      ASSERT_EQ(bits.negative, want_negative) << fusion_detail::IsaName(isa) << ", batch " << batch;
      ASSERT_EQ(std::memcmp(got_tsdf, want_tsdf, sizeof got_tsdf), 0)
          << fusion_detail::IsaName(isa) << ", batch " << batch;
      ASSERT_EQ(std::memcmp(got_weight, want_weight, sizeof got_weight), 0)
          << fusion_detail::IsaName(isa) << ", batch " << batch;
    }
  }
  // Every case occurs: some lanes are updated, most are not (out of view, invalid pixel, behind).
  EXPECT_GT(updated, lanes / 20);
  EXPECT_LT(updated, lanes / 2);
  EXPECT_GT(negatives, lanes / 20);  // and some are negative afterwards
}

}  // namespace
}  // namespace aquatof
