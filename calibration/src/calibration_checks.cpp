#include "aquatof/calibration/calibration_checks.h"

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "aquatof/core/lens_check.h"

namespace aquatof {
namespace {

// A coefficient moving an image corner by less than this (px) does not matter.
constexpr double kNegligibleCornerShiftPx = 1.0;
// A standard deviation above this fraction of the value: the value is not determined.
constexpr double kUndeterminedRelativeStd = 0.5;

double& Coefficient(Intrinsics& k, const std::string& key) {
  if (key == "k1") return k.k1;
  if (key == "k2") return k.k2;
  if (key == "p1") return k.p1;
  if (key == "p2") return k.p2;
  return k.k3;
}

// The largest move (px) of the four image corners' pixels when the lens changes from k to
// other, for the scene directions k maps to them (a corner that does not undistort under k, or
// only to a direction beyond a fold of the lens, is left out: LensFoldWarning reports that).
double CornerShiftPx(const Intrinsics& k, const Intrinsics& other) {
  double shift = 0;
  const double u1 = k.width_px - 1, v1 = k.height_px - 1;
  for (const Eigen::Vector2d& corner : {Eigen::Vector2d(0, 0), Eigen::Vector2d(u1, 0),
                                        Eigen::Vector2d(0, v1), Eigen::Vector2d(u1, v1)}) {
    const UndistortResult xu = Undistort(LensOf(k), DistortedFromPixel(k, corner.x(), corner.y()));
    if (!xu.converged || !(DistortionJacobianT(LensOf(k), xu.xu.x(), xu.xu.y()).determinant() > 0))
      continue;
    const Eigen::Vector2d moved = PixelFromDistorted(other, Distort(other, xu.xu));
    shift = std::max(shift, (moved - corner).norm());
  }
  return shift;
}

}  // namespace

std::optional<std::string> LensFoldWarning(const Intrinsics& k) {
  const std::optional<Eigen::Vector2d> fold = LensFoldInImage(k);
  if (!fold) return std::nullopt;
  std::ostringstream msg;
  msg.precision(4);
  msg << "the lens model (k1 " << k.k1 << ", k2 " << k.k2 << ", k3 " << k.k3
      << ") folds back inside the image, at pixel (" << std::lround(fold->x()) << ", "
      << std::lround(fold->y())
      << "): pixels beyond the fold cannot be undistorted (reconstruct fails there); the boards "
         "did not reach that part of the image: add views with the board near the image corners";
  return msg.str();
}

std::vector<std::string> DistortionConditionWarnings(const Intrinsics& k,
                                                     const std::map<std::string, double>& std) {
  std::vector<std::string> out;
  for (const char* key : {"k1", "k2", "p1", "p2", "k3"}) {
    const auto it = std.find(key);
    if (it == std.end()) continue;
    Intrinsics without = k;
    const double value = Coefficient(without, key);
    Coefficient(without, key) = 0;
    const double shift = CornerShiftPx(k, without);
    if (!(it->second > kUndeterminedRelativeStd * std::abs(value)) ||
        !(shift > kNegligibleCornerShiftPx))
      continue;
    std::ostringstream msg;
    msg.precision(3);
    msg << "the distortion is ill-conditioned: " << key << " = " << value << " with a std of "
        << it->second << " moves the image corners by " << shift
        << " px; the views do not determine it: add views with the board near the image corners, "
           "tilted, at more than one distance";
    out.push_back(msg.str());
  }
  return out;
}

std::vector<std::string> EmptyImageCells(const std::vector<BoardView>& views, int width,
                                         int height) {
  std::array<bool, 9> covered{};
  for (const BoardView& v : views)
    for (const Eigen::Vector2d& p : v.image_points) {
      const int i = std::clamp(static_cast<int>(std::floor(3.0 * (p.x() + 0.5) / width)), 0, 2);
      const int j = std::clamp(static_cast<int>(std::floor(3.0 * (p.y() + 0.5) / height)), 0, 2);
      covered[static_cast<std::size_t>(3 * j + i)] = true;
    }
  static const char* const kNames[9] = {"top-left",    "top",    "top-right",
                                        "left",        "centre", "right",
                                        "bottom-left", "bottom", "bottom-right"};
  std::vector<std::string> empty;
  for (std::size_t c = 0; c < covered.size(); ++c)
    if (!covered[c]) empty.push_back(kNames[c]);
  return empty;
}

std::optional<std::string> CoverageWarning(const std::vector<BoardView>& views, int width,
                                           int height) {
  const std::vector<std::string> empty = EmptyImageCells(views, width, height);
  if (empty.empty()) return std::nullopt;
  std::ostringstream msg;
  msg << "the boards do not cover the image: no corner in " << empty.size()
      << " of the 9 cells of a 3 x 3 grid over it (";
  for (std::size_t i = 0; i < empty.size(); ++i) msg << (i ? ", " : "") << empty[i];
  msg << "); the distortion there is extrapolated: add views with the board in those parts of "
         "the image";
  return msg.str();
}

std::vector<std::string> CalibrationWarnings(const Calibration& c,
                                             const std::vector<BoardView>& views) {
  std::vector<std::string> out;
  if (std::optional<std::string> w = LensFoldWarning(c.intrinsics)) out.push_back(*w);
  for (std::string& w : DistortionConditionWarnings(c.intrinsics, c.std))
    out.push_back(std::move(w));
  if (std::optional<std::string> w =
          CoverageWarning(views, c.intrinsics.width_px, c.intrinsics.height_px))
    out.push_back(*w);
  return out;
}

}  // namespace aquatof
