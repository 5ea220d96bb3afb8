// The kernels of projectors.cpp on a kLanes-lane float vector type V (with an index type I:
// projector_wide.inc): the projection templates of projectors.h (on core's optics) instantiated
// with V, and the voxel update. Compiled three times: for SSE2 (eight 4-lane registers), and in
// regions compiled for AVX2 (four 8-lane registers) and AVX-512 (two 16-lane registers). Every
// operation is an IEEE-754 basic operation in the same order in all three (no fused
// multiply-add: projectors.cpp is compiled with -ffp-contract=off, recon/CMakeLists.txt), so they
// give the same bits, and each lane the bits of the template's scalar float instantiation.
// Included by projectors.cpp only, inside a namespace that defines V; the vector-scalar operators
// (a scalar broadcast with Set) are defined here, once.

inline V operator+(V a, float s) {
  return a + Set(s);
}
inline V operator-(V a, float s) {
  return a - Set(s);
}
inline V operator*(V a, float s) {
  return a * Set(s);
}
inline V operator/(V a, float s) {
  return a / Set(s);
}
inline V operator+(float s, V a) {
  return Set(s) + a;
}
inline V operator-(float s, V a) {
  return Set(s) - a;
}
inline V operator*(float s, V a) {
  return Set(s) * a;
}
inline V operator/(float s, V a) {
  return Set(s) / a;
}

inline void StoreMask(V mask, bool* out) {
  float lanes[kLanes];
  Store(lanes, Select(mask, Set(1.0f), Set(0.0f)));
  for (int k = 0; k < kLanes; ++k) out[k] = lanes[k] != 0.0f;
}

// The templates are defined outside this ISA's target region, so they are compiled for the
// default target unless inlined into a kernel compiled for it: flatten inlines the whole call
// tree (and with it this ISA's operations) into each kernel.
[[gnu::flatten]] void Pinhole(const CameraOpticsT<float>& camera, const float* px, const float* py,
                              const float* pz, Projection* out) {
  V u, v, distance;
  const V ok = ProjectPinholeT(camera, Load(px), Load(py), Load(pz), &u, &v, &distance);
  Store(out->u, u);
  Store(out->v, v);
  Store(out->distance, distance);
  StoreMask(ok, out->ok);
}

[[gnu::flatten]] void Refractive(const RefractiveOpticsT<float>& optics,
                                 const AirSineTable<float>& table, const float* px, const float* py,
                                 const float* pz, Projection* out) {
  V u, v, distance;
  const V ok = ProjectRefractiveT(optics, table, Load(px), Load(py), Load(pz), &u, &v, &distance);
  Store(out->u, u);
  Store(out->v, v);
  Store(out->distance, distance);
  StoreMask(ok, out->ok);
}

// TsdfVolume::Integrate's update of kLanes voxels (tsdf.cpp) from their projection: the nearest
// pixel's measured ray distance, the truncated signed distance, the running mean and the capped
// weight, on the lanes where the voxel is in view, the pixel valid, and the voxel not more than
// the truncation distance behind the measurement. Returns those lanes, and the negative ones.
VoxelUpdateBits Update(const VoxelUpdateParams& p, const Projection& projection, float* tsdf,
                       float* weight) {
  float in_view[kLanes];
  for (int k = 0; k < kLanes; ++k) in_view[k] = projection.ok[k] ? 1.0f : 0.0f;
  const V ok = Gt(Load(in_view), Set(0.0f));
  // Nearest pixel: u + 0.5 >= 0 where in view, so truncation is floor; the row-major index is
  // exact in float (< 2^24). Lanes out of view read pixel 0 and are not updated.
  const V iu = Min(V(Truncate(Load(projection.u) + 0.5f)), Set(p.u_last));
  const V iv = Min(V(Truncate(Load(projection.v) + 0.5f)), Set(p.v_last));
  const V measured = Gather(p.ray_distance, Truncate(Select(ok, iv * p.width + iu, Set(0.0f))));
  const V sdf = measured - Load(projection.distance);
  const V valid =
      And(Gt(measured, Set(0.0f)), Lt(measured, Set(std::numeric_limits<float>::infinity())));
  const V update = And(And(ok, valid), Not(Lt(sdf, Set(-p.truncation))));
  const V t = Min(sdf * p.inv_truncation, Set(1.0f));
  const V mean = Load(tsdf), w = Load(weight);
  const V w1 = w + 1.0f;
  const V new_mean = Select(update, Select(Gt(w, Set(0.0f)), mean + (t - mean) / w1, t), mean);
  Store(tsdf, new_mean);
  Store(weight, Select(update, Min(w1, Set(p.max_weight)), w));
  float updated[kLanes], negative[kLanes];
  Store(updated, Select(update, Set(1.0f), Set(0.0f)));
  Store(negative, Select(Lt(new_mean, Set(0.0f)), Set(1.0f), Set(0.0f)));  // false for NaN
  VoxelUpdateBits bits;
  for (int k = 0; k < kLanes; ++k) {
    bits.updated |= static_cast<std::uint64_t>(updated[k] != 0.0f) << k;
    bits.negative |= static_cast<std::uint64_t>(negative[k] != 0.0f) << k;
  }
  return bits;
}
