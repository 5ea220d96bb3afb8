// Fusion's projection kernels (recon/src/projectors.h, internal to recon/): the dispatching
// kernels (AVX2 where the CPU has it) against the SSE2 ones, bit for bit.
#include <gtest/gtest.h>

#include <cstring>

#include "../../recon/src/projectors.h"
#include "aquatof/core/rng.h"

namespace aquatof {
namespace {

using fusion_detail::Projection8;

bool SameBits(const Projection8& a, const Projection8& b) {
  for (int k = 0; k < fusion_detail::kLanes; ++k)
    if (a.ok[k] != b.ok[k] || std::memcmp(&a.u[k], &b.u[k], sizeof(float)) != 0 ||
        std::memcmp(&a.v[k], &b.v[k], sizeof(float)) != 0 ||
        std::memcmp(&a.distance[k], &b.distance[k], sizeof(float)) != 0)
      return false;
  return true;
}

// Oracle: the kernels' construction (projector_kernels.inc): the same IEEE-754 operations in the
// same order for both instruction sets, no contraction, so the same bits for every point:
// random points in front of the camera and around it (behind, inside the housing, out of view,
// on the axis). On a CPU without AVX2 both sides are the SSE2 kernel and this holds trivially.
TEST(ProjectorKernels, Avx2AndSse2GiveTheSameBits) {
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
  const fusion_detail::PinholeParams pinhole(k);
  long ok = 0, lanes = 0;
  for (const RefractiveCamera* camera : {&tilted, &straight}) {
    const RefractiveModel model(*camera);
    const fusion_detail::RefractiveParams refractive(model);
    for (int batch = 0; batch < 20000; ++batch) {
      float px[8], py[8], pz[8];
      for (int i = 0; i < 8; ++i) {
        const std::uint64_t n = static_cast<std::uint64_t>(batch) * 24 + 3 * i;
        px[i] = static_cast<float>(1.6 * rng.Uniform(n) - 0.8);
        py[i] = static_cast<float>(1.4 * rng.Uniform(n + 1) - 0.7);
        pz[i] = static_cast<float>(2.2 * rng.Uniform(n + 2) - 0.2);
      }
      if (batch % 100 == 0) px[0] = py[0] = 0.0f;  // on the axis
      Projection8 a, b;
      fusion_detail::ProjectRefractive8(refractive, px, py, pz, &a);
      fusion_detail::ProjectRefractive8Sse2(refractive, px, py, pz, &b);
      ASSERT_TRUE(SameBits(a, b)) << "refractive, batch " << batch;
      fusion_detail::ProjectPinhole8(pinhole, px, py, pz, &a);
      fusion_detail::ProjectPinhole8Sse2(pinhole, px, py, pz, &b);
      ASSERT_TRUE(SameBits(a, b)) << "pinhole, batch " << batch;
      for (int i = 0; i < 8; ++i) ok += a.ok[i];
      lanes += 8;
    }
  }
  EXPECT_GT(ok, lanes / 10);  // a good share of the points is in view
  EXPECT_LT(ok, lanes);       // and some are not
}

}  // namespace
}  // namespace aquatof
