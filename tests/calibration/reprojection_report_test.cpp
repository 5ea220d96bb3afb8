// The reprojection report shared by the pinhole and the refractive calibration
// (reprojection_report.h). Oracle: closed-form RMS of residuals chosen as 3-4-5 and 6-8-10
// triangles; outliers and unprojected corners counted, never averaged in.
#include "aquatof/calibration/reprojection_report.h"

#include <gtest/gtest.h>

#include <cmath>

namespace aquatof {
namespace {

TEST(ReprojectionReport, RmsIsOverTheUsedCornersAndTheOthersAreCounted) {
  ReprojectionReport report;
  report.BeginImage("a", 4);
  report.AddResidual(3, 4);
  report.AddOutlier();
  report.AddResidual(0, 0);
  report.AddUnprojected();
  report.BeginImage("b", 1);
  report.AddResidual(-6, 8);
  report.BeginImage("c", 2);  // nothing used: RMS 0, not 0 / 0
  report.AddOutlier();
  report.AddUnprojected();
  Calibration c;
  c.images.push_back({"stale", 1, 1, 0, 0});
  report.WriteTo(&c);
  ASSERT_EQ(c.images.size(), 3u);
  EXPECT_EQ(c.images[0].name, "a");
  EXPECT_EQ(c.images[0].corners, 4);
  EXPECT_EQ(c.images[0].outliers, 1);
  EXPECT_EQ(c.images[0].unprojected, 1);
  EXPECT_DOUBLE_EQ(c.images[0].rms_px, std::sqrt(25.0 / 2.0));
  EXPECT_EQ(c.images[1].outliers + c.images[1].unprojected, 0);
  EXPECT_DOUBLE_EQ(c.images[1].rms_px, 10.0);
  EXPECT_EQ(c.images[2].outliers, 1);
  EXPECT_EQ(c.images[2].unprojected, 1);
  EXPECT_EQ(c.images[2].rms_px, 0.0);
  EXPECT_DOUBLE_EQ(c.rms_px, std::sqrt(125.0 / 3.0));
  EXPECT_EQ(report.used_corners(), 3u);
  EXPECT_DOUBLE_EQ(report.sum_squares_px2(), 125.0);
}

TEST(ReprojectionReport, NoUsedCornerGivesAZeroRms) {
  ReprojectionReport report;
  report.BeginImage("a", 1);
  report.AddUnprojected();
  Calibration c;
  report.WriteTo(&c);
  EXPECT_EQ(c.rms_px, 0.0);
  ASSERT_EQ(c.images.size(), 1u);
  EXPECT_EQ(c.images[0].unprojected, 1);
}

}  // namespace
}  // namespace aquatof
