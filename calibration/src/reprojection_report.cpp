#include "aquatof/calibration/reprojection_report.h"

#include <cassert>
#include <cmath>

namespace aquatof {

void ReprojectionReport::BeginImage(const std::string& name, int corners) {
  Image image;
  image.report.name = name;
  image.report.corners = corners;
  images_.push_back(image);
}

void ReprojectionReport::AddResidual(double du_px, double dv_px) {
  assert(!images_.empty());
  images_.back().sum_squares_px2 += du_px * du_px + dv_px * dv_px;
  ++images_.back().used;
}

void ReprojectionReport::AddOutlier() {
  assert(!images_.empty());
  ++images_.back().report.outliers;
}

void ReprojectionReport::AddUnprojected() {
  assert(!images_.empty());
  ++images_.back().report.unprojected;
}

double ReprojectionReport::sum_squares_px2() const {
  double total = 0;
  for (const Image& image : images_) total += image.sum_squares_px2;
  return total;
}

std::size_t ReprojectionReport::used_corners() const {
  std::size_t used = 0;
  for (const Image& image : images_) used += image.used;
  return used;
}

void ReprojectionReport::WriteTo(Calibration* c) const {
  c->images.clear();
  for (const Image& image : images_) {
    CalibrationImageReport report = image.report;
    report.rms_px =
        image.used > 0 ? std::sqrt(image.sum_squares_px2 / static_cast<double>(image.used)) : 0.0;
    c->images.push_back(report);
  }
  const std::size_t used = used_corners();
  c->rms_px = used > 0 ? std::sqrt(sum_squares_px2() / static_cast<double>(used)) : 0.0;
}

}  // namespace aquatof
