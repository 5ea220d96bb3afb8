#include "aquatof/calibration/pinhole.h"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "aquatof/core/constants.h"
#include "aquatof/core/error.h"

namespace aquatof {

Calibration CalibratePinhole(const std::vector<BoardView>& views, int width, int height,
                             const PinholeCalibrationOptions& options) {
  options.Check();
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  std::vector<std::string> names;
  for (const BoardView& v : views) {
    if (v.image_points.size() < 6 || v.image_points.size() != v.object_points.size()) continue;
    object.emplace_back();
    image.emplace_back();
    for (std::size_t i = 0; i < v.image_points.size(); ++i) {
      object.back().emplace_back(static_cast<float>(v.object_points[i].x()),
                                 static_cast<float>(v.object_points[i].y()),
                                 static_cast<float>(v.object_points[i].z()));
      image.back().emplace_back(static_cast<float>(v.image_points[i].x()),
                                static_cast<float>(v.image_points[i].y()));
    }
    names.push_back(v.name);
  }
  if (object.size() < 3)
    throw InputError("", 0, "",
                     "too few usable board views for a calibration (need >= 3, have " +
                         std::to_string(object.size()) + ")");
  cv::Mat camera_matrix, dist, std_intrinsics, std_extrinsics, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  int flags = 0;
  if (options.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (options.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  // calibrateCamera's last digits are not reproducible: the same views gave fx =
  // 485.09962265594487 on a process's first call and ...593953 on later ones, or either under
  // load, and the thesis pipeline's tracking turns that into another mesh (EndToEnd's thesis
  // flatness 2.32 or 2.26 mm). Part of it is OpenCV's thread-local random generator
  // (cv::theRNG()), which calibrateCamera draws from, and its threads: it runs here on one OpenCV
  // thread from OpenCV's default seed, and the caller's generator and thread count are restored
  // afterwards. That made EndToEnd's result the same in 10 runs under load (7 of 14 differed
  // before); some dependence remains (two calls in one test process can still differ in the
  // 14th digit), so this is a mitigation, not a guarantee.
  struct Deterministic {
    cv::RNG saved = cv::theRNG();
    int threads = cv::getNumThreads();
    Deterministic() {
      cv::setNumThreads(1);
      cv::theRNG() = cv::RNG();
    }
    ~Deterministic() {
      cv::theRNG() = saved;
      cv::setNumThreads(threads);
    }
  } deterministic;
  const double rms = cv::calibrateCamera(
      object, image, cv::Size(width, height), camera_matrix, dist, rvecs, tvecs, std_intrinsics,
      std_extrinsics, per_view, flags,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12));
  Calibration c;
  c.model = "pinhole";
  c.intrinsics.width_px = width;
  c.intrinsics.height_px = height;
  c.intrinsics.fx_px = camera_matrix.at<double>(0, 0);
  c.intrinsics.fy_px = camera_matrix.at<double>(1, 1);
  c.intrinsics.cx_px = camera_matrix.at<double>(0, 2);
  c.intrinsics.cy_px = camera_matrix.at<double>(1, 2);
  c.intrinsics.k1 = dist.at<double>(0);
  c.intrinsics.k2 = dist.at<double>(1);
  c.intrinsics.p1 = dist.at<double>(2);
  c.intrinsics.p2 = dist.at<double>(3);
  c.intrinsics.k3 = dist.at<double>(4);
  const char* keys[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  for (int i = 0; i < 9; ++i) c.std[keys[i]] = std_intrinsics.at<double>(i);
  c.rms_px = rms;
  for (std::size_t i = 0; i < names.size(); ++i)
    c.images.push_back(
        {names[i], per_view.at<double>(static_cast<int>(i)), static_cast<int>(image[i].size())});
  return c;
}

std::vector<BoardView> SyntheticBoardViews(const RefractiveCamera& camera,
                                           const std::vector<Eigen::Vector3d>& corners,
                                           const std::vector<Rigid3>& camera_from_board) {
  std::vector<BoardView> views;
  for (std::size_t v = 0; v < camera_from_board.size(); ++v) {
    BoardView view;
    view.name = "synthetic_" + std::to_string(v);
    for (const Eigen::Vector3d& c : corners) {
      const RefractiveCamera::Projection p = camera.Project(camera_from_board[v] * c);
      if (p.status != RayStatus::kOk) continue;
      if (p.pixel.x() < 0 || p.pixel.y() < 0 || p.pixel.x() > camera.width() - 1 ||
          p.pixel.y() > camera.height() - 1)
        continue;
      view.object_points.push_back(c);
      view.image_points.push_back(p.pixel);
    }
    views.push_back(view);
  }
  return views;
}

std::vector<Rigid3> CalibrationBoardPoses(double distance_m, double max_tilt_deg, int count) {
  std::vector<Rigid3> poses;
  for (int i = 0; i < count; ++i) {
    // Golden-angle spiral over the field of view, tilts alternating in sign.
    const double r = std::sqrt((i + 0.5) / count);
    const double a = i * 2.399963229728653;
    const double tx = max_tilt_deg * std::sin(2.0 * a) * kDegToRad;
    const double ty = max_tilt_deg * std::cos(3.0 * a) * kDegToRad;
    Rigid3 p;
    p.rotation =
        Eigen::Quaterniond(RotationFromXyzFixed(Eigen::Vector3d(tx, ty, 0.1 * std::sin(a))));
    p.translation =
        Eigen::Vector3d(0.35 * distance_m * r * std::cos(a), 0.28 * distance_m * r * std::sin(a),
                        distance_m * (0.9 + 0.2 * ((i % 3) / 2.0)));
    poses.push_back(p);
  }
  return poses;
}

}  // namespace aquatof
