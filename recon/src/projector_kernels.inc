// The projection kernels of projectors.cpp, written once against a kLanes-lane float vector type
// V (Load, Store, Set, Sqrt, Min, comparisons, And, Or, Not, Select, the arithmetic operators,
// and for the table an index type I with Truncate, ToFloat and Gather: projector_wide.inc) and
// compiled three times: for SSE2 (eight 4-lane registers), and in regions compiled for AVX2 (four
// 8-lane registers) and AVX-512 (two 16-lane registers). Every operation is an IEEE-754 basic
// operation in the same order in all three (no fused multiply-add: projectors.cpp is compiled
// with -ffp-contract=off, recon/CMakeLists.txt), so they give the same bits. Included by
// projectors.cpp only, inside a namespace that defines V; the vector-scalar operators (a scalar
// broadcast with Set) are defined here, once.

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

// PinholeModel::Project: DistortNormalized term by term, the same image bounds.
struct Pixel {
  V u, v;
};
inline Pixel PixelOf(const PinholeParams& k, V x, V y) {
  const V r2 = x * x + y * y;
  const V radial = 1.0f + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  const V xd = x * radial + (2.0f * k.p1) * x * y + k.p2 * (r2 + 2.0f * x * x);
  const V yd = y * radial + k.p1 * (r2 + 2.0f * y * y) + (2.0f * k.p2) * x * y;
  return {k.fx * xd + k.cx, k.fy * yd + k.cy};
}

// -0.5 <= u < width - 0.5 and the same for v (false for NaN).
inline V InImage(const PinholeParams& k, const Pixel& p) {
  return And(And(Ge(p.u, Set(-0.5f)), Lt(p.u, Set(k.u_end))),
             And(Ge(p.v, Set(-0.5f)), Lt(p.v, Set(k.v_end))));
}

inline void StorePixel(const Pixel& p, Projection* out) {
  Store(out->u, p.u);
  Store(out->v, p.v);
}

inline void StoreMask(V mask, bool* out) {
  float lanes[kLanes];
  Store(lanes, Select(mask, Set(1.0f), Set(0.0f)));
  for (int k = 0; k < kLanes; ++k) out[k] = lanes[k] != 0.0f;
}

void Pinhole(const PinholeParams& k, const float* px, const float* py, const float* pz,
             Projection* out) {
  const V x = Load(px), y = Load(py), z = Load(pz);
  const V inv_z = 1.0f / z;
  const Pixel pixel = PixelOf(k, x * inv_z, y * inv_z);
  StorePixel(pixel, out);
  Store(out->distance, Sqrt(x * x + y * y + z * z));
  StoreMask(And(Gt(z, Set(1e-6f)), InImage(k, pixel)), out->ok);
}

// RefractiveModel::Project step by step (divisions shared where the double path divides twice by
// the same value).
void Refractive(const RefractiveParams& m, const float* px, const float* py, const float* pz,
                Projection* out) {
  // The port frame: q = camera_from_port^T p.
  V qx = Load(px), qy = Load(py), qz = Load(pz);
  if (m.tilted) {
    const V x = qx, y = qy, z = qz;
    qx = m.r[0][0] * x + m.r[1][0] * y + m.r[2][0] * z;
    qy = m.r[0][1] * x + m.r[1][1] * y + m.r[2][1] * z;
    qz = m.r[0][2] * x + m.r[1][2] * y + m.r[2][2] * z;
  }
  const V water = qz - m.gt;
  const V rho = Sqrt(qx * qx + qy * qy);
  // Table coordinates: x = gt / (w + gt) in (0, 1], q = rho / w (for w > 0); the first guess is
  // the bilinear interpolation of the table (gathers), 0 on the axis. Lanes that fail (behind
  // the port, beyond the field of view, NaN) take index 0 and stay invalid.
  const V in_water = Gt(water, Set(1e-6f));  // false for NaN
  const V off_axis = Gt(rho, Set(0.0f));
  const V fx = (m.gt / (water + m.gt)) * static_cast<float>(m.nx - 1);
  const V q = rho / water;
  const V fxc = Select(And(in_water, off_axis), fx, Set(0.0f));
  const V fi = ToFloat(Truncate(Min(fxc, Set(static_cast<float>(m.nx - 2)))));  // i = floor
  const V a = fxc - fi;
  const I i0 = Truncate(fi), i1 = Truncate(fi + 1.0f);
  const V q_max0 = Gather(m.q_max, i0);
  const V q_max = q_max0 + a * (Gather(m.q_max, i1) - q_max0);
  const V q_norm = q / q_max;
  const V in_view = Le(q_norm, Set(1.0f));  // false for NaN
  const V guess = And(And(in_water, off_axis), in_view);
  const V fq = Select(guess, q_norm, Set(0.0f)) * static_cast<float>(m.nq - 1);
  const V fj = ToFloat(Truncate(Min(fq, Set(static_cast<float>(m.nq - 2)))));
  const V b = fq - fj;
  // Row-major index i nq + j, exact in float (< 2^24).
  const V index = fi * static_cast<float>(m.nq) + fj;
  const V r00 = Gather(m.sine, Truncate(index)), r01 = Gather(m.sine, Truncate(index + 1.0f));
  const V r10 = Gather(m.sine, Truncate(index + static_cast<float>(m.nq)));
  const V r11 = Gather(m.sine, Truncate(index + static_cast<float>(m.nq + 1)));
  const V interpolated =
      (1.0f - a) * ((1.0f - b) * r00 + b * r01) + a * ((1.0f - b) * r10 + b * r11);
  const V valid = And(in_water, Or(in_view, Not(off_axis)));
  // One Newton step of F(s) = g tan(a) + t tan(p) + w tan(o) - rho (FlatPort::SolveAirSine):
  // tan = s / r and dtan/ds = n^2 / r^3 with r = sqrt(n^2 - s^2).
  V s = Select(guess, interpolated, Set(0.0f));
  {
    const V s2 = s * s;
    const V ia = 1.0f / Sqrt(1.0f - s2), ip = 1.0f / Sqrt(m.n_port2 - s2),
            io = 1.0f / Sqrt(m.n_out2 - s2);
    const V df = m.gap * ia * ia * ia + (m.thickness * m.n_port2) * ip * ip * ip +
                 water * m.n_out2 * io * io * io;
    const V f = s * (m.gap * ia + m.thickness * ip + water * io) - rho;
    V next = s - f / df;
    next = Select(Ge(next, Set(m.s_max)), 0.5f * (s + m.s_max), next);
    next = Select(Lt(next, Set(0.0f)), 0.5f * s, next);
    s = Select(Gt(rho, Set(0.0f)), next, Set(0.0f));
  }
  const V s2 = s * s;
  const V c = Sqrt(1.0f - s2);
  const V inv_c = 1.0f / c;
  const V inv_rho = Select(Gt(rho, Set(0.0f)), 1.0f / rho, Set(0.0f));
  // tan(air) / rho: the direction's lateral part per unit of q, and the window's scale.
  const V tan_per_rho = s * inv_c * inv_rho;
  V xn = tan_per_rho * qx, yn = tan_per_rho * qy, dz = c;
  if (m.tilted) {
    const V radial = s * inv_rho;
    const V cx = radial * qx, cy = radial * qy;
    const V dx = m.r[0][0] * cx + m.r[0][1] * cy + m.r[0][2] * c;
    const V dy = m.r[1][0] * cx + m.r[1][1] * cy + m.r[1][2] * c;
    dz = m.r[2][0] * cx + m.r[2][1] * cy + m.r[2][2] * c;
    const V inv_dz = 1.0f / dz;
    xn = dx * inv_dz;
    yn = dy * inv_dz;
  }
  const Pixel pixel = PixelOf(m.camera, xn, yn);
  StorePixel(pixel, out);
  // Distance along the water ray from its exit point.
  const V exit_rho = m.gap * s * inv_c + m.thickness * s / Sqrt(m.n_port2 - s2);
  const V along = rho - exit_rho;
  Store(out->distance, Sqrt(along * along + water * water));
  // The housing frame: the ray must cross the inner face inside the window.
  V good = And(And(valid, Gt(dz, Set(1e-9f))), InImage(m.camera, pixel));
  const V r_inner = m.gap * tan_per_rho;
  // |lateral| > half window (false for NaN, as std::abs(NaN) > h).
  const auto outside = [](V lateral, float half) {
    return Or(Gt(lateral, Set(half)), Lt(lateral, Set(-half)));
  };
  if (m.half_window_w > 0.0f) good = And(good, Not(outside(qx * r_inner, m.half_window_w)));
  if (m.half_window_h > 0.0f) good = And(good, Not(outside(qy * r_inner, m.half_window_h)));
  StoreMask(good, out->ok);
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
  const V iu = Min(ToFloat(Truncate(Load(projection.u) + 0.5f)), Set(p.u_last));
  const V iv = Min(ToFloat(Truncate(Load(projection.v) + 0.5f)), Set(p.v_last));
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
