#pragma once
// The reprojection report of a calibration (calib.json's rms_px and images[]), one definition for
// the pinhole and the refractive fit: per image, the RMS of the corner residuals (projected -
// detected, px) at the estimate over the corners the fit used, and how many it did not use. A
// corner is used, or an outlier (rejected as a misdetection and left out of the fit), or
// unprojected (its point at the estimate does not project: not beyond the port, or behind the
// camera). Outliers and unprojected corners are counted, never averaged in.
#include <cstddef>
#include <string>
#include <vector>

#include "aquatof/core/calibration_file.h"

namespace aquatof {

class ReprojectionReport {
 public:
  // Starts the next image: its name and its number of detected corners.
  void BeginImage(const std::string& name, int corners);
  // A corner of the current image, by its fate.
  void AddResidual(double du_px, double dv_px);
  void AddOutlier();
  void AddUnprojected();

  // c's rms_px (over every used corner; 0 when there is none) and images (one per image, in
  // order; an image's RMS is 0 when it has no used corner).
  void WriteTo(Calibration* c) const;
  double sum_squares_px2() const;  // of du^2 + dv^2 over the used corners
  std::size_t used_corners() const;

 private:
  struct Image {
    CalibrationImageReport report;
    double sum_squares_px2 = 0;
    std::size_t used = 0;
  };
  std::vector<Image> images_;
};

}  // namespace aquatof
