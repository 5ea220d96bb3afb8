#pragma once
// Depth preprocessing for fusion (KinectFusion, Newcombe et al. 2011, section 3.2): a bilateral
// filter of the per-pixel ray distances, vertex and normal maps in the camera frame, and a
// pyramid of both. Everything goes through ProjectiveModel, so the same code serves the pinhole
// and the refractive camera (rays need not start at the camera origin).
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "aquatof/recon/projective_model.h"

namespace aquatof {

// A frame as fusion sees it: per pixel a metric distance along the model's measurement ray
// (metres from the ray's origin; 0 = invalid). Row-major, index v * width + u. Not Z-depth: a
// pinhole's distance is the range |p|.
struct RayDistanceImage {
  int width = 0;
  int height = 0;
  std::vector<float> distance;  // metres

  float at(int u, int v) const { return distance[static_cast<std::size_t>(v) * width + u]; }
};

// True for a usable distance (finite and > 0).
inline bool IsValidDistance(float d) {
  return d > 0.0f && d < 1e30f;
}

struct BilateralOptions {
  int radius_px = 2;            // half side of the square window, pixels; [1, 10]
  double sigma_space_px = 4.0;  // spatial Gaussian standard deviation, pixels; > 0
  double sigma_range_m = 0.03;  // range (distance) Gaussian standard deviation, metres; > 0
  // Throws InputError naming "bilateral.<field>" with its value and allowed range.
  void Check() const;
};

// Edge-preserving bilateral filter of the distances (KinectFusion step 1): the weighted mean of
// the valid distances in the window, weights exp(-r^2 / 2 sigma_space^2) exp(-dd^2 / 2
// sigma_range^2). Invalid pixels stay invalid and never contribute. At the image border the
// window shrinks symmetrically (radius = distance to the border), so a sloped surface is not
// shifted there; the border pixels themselves stay as they are. Runs on all TBB threads;
// the result does not depend on the thread count. Throws InputError on bad options or a
// distance vector that is not width * height.
RayDistanceImage BilateralFilter(const RayDistanceImage& image, const BilateralOptions& options);

// Vertex and normal maps in the camera frame (metres; unit normals), row-major like the image.
// A vertex map of a raycast may hold world-frame vectors instead: the consumer says which.
struct VertexNormalMap {
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector3f> vertices;  // NaN where there is no valid distance
  std::vector<Eigen::Vector3f> normals;   // NaN where undefined

  std::size_t index(int u, int v) const { return static_cast<std::size_t>(v) * width + u; }
};

// vertex = ray.origin + d * ray.direction; normal = normalised (V(u+1,v) - V(u,v)) x
// (V(u,v+1) - V(u,v)), oriented toward the camera (normal . ray.direction < 0); NaN where a
// vertex or one of the two neighbours is missing (the last column and row have no normal).
// Throws InputError unless the image has the model's size.
VertexNormalMap ComputeVertexNormals(const ProjectiveModel& model, const RayDistanceImage& image);

// The camera of pyramid level `level` (>= 1) of `base`: width >> level by height >> level
// pixels; level pixel (u, v) is centred on the continuous base pixel ((u + 0.5) 2^level - 0.5,
// (v + 0.5) 2^level - 0.5). Rays are the bilinear interpolation of the base rays around that
// position (origin and direction; the direction renormalised), then corrected so that the base
// model's Project() of the ray's point at 1 m lands on that position (invalid unless within
// 0.01 base pixels); Project() is the base model's, rescaled. Keeps a reference to `base`, which
// must outlive it.
class DownsampledModel final : public ProjectiveModel {
 public:
  DownsampledModel(const ProjectiveModel& base, int level);
  int width() const override { return width_; }
  int height() const override { return height_; }
  const MeasurementRay& Ray(int u, int v) const override {
    return rays_[static_cast<std::size_t>(v) * width_ + u];
  }
  bool Project(const Eigen::Vector3f& p, float* u, float* v, float* distance) const override;
  void ProjectBatch(const float* px, const float* py, const float* pz,
                    ProjectionBatch* out) const override;
  int level() const { return level_; }
  const ProjectiveModel& base() const { return base_; }

 private:
  const ProjectiveModel& base_;
  int level_;
  int width_;
  int height_;
  float scale_;  // 2^level
  std::vector<MeasurementRay> rays_;
};

struct PyramidOptions {
  int levels = 3;  // number of levels, the full-resolution one included; [1, 6]
  // A 2x2 block's distances take part in its average only if within this of the block's
  // reference pixel (metres; > 0). PCL KinFu's pyrDown uses 3 sigma_range of the bilateral
  // filter (3 x 0.03 m): enough to average noise, far below depth steps worth keeping.
  double block_range_m = 0.09;
  // Throws InputError naming "pyramid.<field>" with its value and allowed range.
  void Check() const;
};

// One level down (KinectFusion's pyrDown): pixel (u, v) of the result averages the valid
// distances of the block (2u..2u+1, 2v..2v+1) within block_range_m of the block's reference,
// its top-left pixel (2u, 2v), or, if that is invalid, the first valid one in row-major order.
// Invalid only if the whole block is. Size (width / 2, height / 2), rounded down.
RayDistanceImage DownsampleDistances(const RayDistanceImage& finer, const PyramidOptions& options);

// The cameras of all levels of a pyramid: level 0 is `base` itself, level l a DownsampledModel.
// Keeps a reference to `base`, which must outlive it. Build it once per camera, not per frame.
class ModelPyramid {
 public:
  ModelPyramid(const ProjectiveModel& base, int levels);
  int levels() const { return static_cast<int>(coarse_.size()) + 1; }
  const ProjectiveModel& level(int l) const;

  // Vertex and normal maps of every level, finest first, from the (filtered) distances of
  // level 0. options.levels must equal levels().
  std::vector<VertexNormalMap> ComputeVertexNormals(const RayDistanceImage& level0,
                                                    const PyramidOptions& options) const;

 private:
  const ProjectiveModel& base_;
  std::vector<std::unique_ptr<DownsampledModel>> coarse_;
};

}  // namespace aquatof
