// The visible-light tables (media.h) and the colour camera behind the port (colour_camera.h).
#include <gtest/gtest.h>

#include <cmath>

#include "aquatof/core/colour_camera.h"
#include "aquatof/core/error.h"
#include "aquatof/core/media.h"

namespace aquatof {
namespace {

// Oracle: the printed table of Pope & Fry (1997) at its own nodes, and linear interpolation
// between two of them.
TEST(ColourOptics, PopeFryTableAtItsNodesAndBetween) {
  EXPECT_DOUBLE_EQ(PopeFryWaterAbsorption_per_m(400e-9), 0.00663);
  EXPECT_DOUBLE_EQ(PopeFryWaterAbsorption_per_m(550e-9), 0.0565);
  EXPECT_DOUBLE_EQ(PopeFryWaterAbsorption_per_m(600e-9), 0.2224);
  EXPECT_DOUBLE_EQ(PopeFryWaterAbsorption_per_m(700e-9), 0.624);
  EXPECT_NEAR(PopeFryWaterAbsorption_per_m(551.25e-9), 0.5 * (0.0565 + 0.0593), 1e-12);
  EXPECT_THROW(PopeFryWaterAbsorption_per_m(399e-9), InputError);
  EXPECT_THROW(PopeFryWaterAbsorption_per_m(701e-9), InputError);
}

// Oracle: the band mean of a linear function is its value at the band centre (the trapezoid rule
// is exact for it); water's band means are ordered red >> green >> blue, each inside the
// table's range over its band.
TEST(ColourOptics, BandAveragesOfPureWater) {
  const ColourBand red = kColourBands[0], green = kColourBands[1], blue = kColourBands[2];
  EXPECT_NEAR(BandAverage([](double l) { return 3.0 + 1e9 * l; }, red), 3.0 + 650.0, 1e-9);
  const auto a = [](double l) { return PopeFryWaterAbsorption_per_m(l); };
  const double ar = BandAverage(a, red), ag = BandAverage(a, green), ab = BandAverage(a, blue);
  EXPECT_GT(ar, 0.2224);
  EXPECT_LT(ar, 0.624);
  EXPECT_GT(ag, 0.0204);
  EXPECT_LT(ag, 0.2224);
  EXPECT_GT(ab, 0.00442);
  EXPECT_LT(ab, 0.0204);
  EXPECT_GT(ar, 4 * ag);
  EXPECT_GT(ag, 3 * ab);
}

// Oracle: Jerlov's Table XXVII at its nodes; murkier types attenuate blue more.
TEST(ColourOptics, JerlovTypes) {
  EXPECT_DOUBLE_EQ(JerlovDiffuseAttenuation_per_m(JerlovType::kI, 475e-9), 0.018);
  EXPECT_DOUBLE_EQ(JerlovDiffuseAttenuation_per_m(JerlovType::kCoastal9, 400e-9), 2.4);
  EXPECT_DOUBLE_EQ(JerlovDiffuseAttenuation_per_m(JerlovType::kIII, 700e-9), 0.66);
  JerlovType t;
  ASSERT_TRUE(JerlovTypeFromString("5C", &t));
  EXPECT_EQ(t, JerlovType::kCoastal5);
  EXPECT_FALSE(JerlovTypeFromString("IV", &t));
  EXPECT_GT(JerlovDiffuseAttenuation_per_m(JerlovType::kCoastal1, 450e-9),
            JerlovDiffuseAttenuation_per_m(JerlovType::kIB, 450e-9));
}

Housing TiltedWaterHousing() {
  OpticalConditions c;
  c.wavelength_m = 550e-9;
  Housing h = NominalHousingAt(c, "water", "pmma");
  h.air_gap_m = 0.002;
  h.thickness_m = 0.003;
  h.tilt_rad = Eigen::Vector2d(0.02, -0.03);
  return h;
}

// Oracle: the port is one plate. A colour camera 52 mm to the side (and slightly turned) sees
// the plate where the IR camera does: each of its rays leaves the port on the IR housing's outer
// face (n_ir . p = gap + thickness in the IR frame), and its ray refracts by Snell's law at that
// face (the tangential component times n_water equals the air ray's, sine invariant).
TEST(ColourCamera, OffsetCameraLooksThroughTheSamePlate) {
  const Housing ir = TiltedWaterHousing();
  Rigid3 ir_from_colour = KinectV2IrFromColour();
  ir_from_colour.rotation = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitY());
  const Housing h = HousingSeenFrom(ir, ir_from_colour);
  const PortCamera cam(KinectV2ColourIntrinsics(), FlatPort(h));
  const Eigen::Vector3d n_ir = PortNormal(ir.tilt_rad);
  for (const Eigen::Vector2d& px :
       {Eigen::Vector2d(959.5, 539.5), Eigen::Vector2d(10, 20), Eigen::Vector2d(1900, 1070)}) {
    const FlatPort::Trace tr = cam.Ray(px.x(), px.y());
    ASSERT_EQ(tr.status, RayStatus::kOk);
    const Eigen::Vector3d exit_ir = ir_from_colour * tr.exit_point;
    EXPECT_NEAR(n_ir.dot(exit_ir), ir.air_gap_m + ir.thickness_m, 1e-12);
    const Eigen::Vector3d d_ir = ir_from_colour.rotation * tr.direction_out;
    const double sin_out = (d_ir - d_ir.dot(n_ir) * n_ir).norm();
    const Eigen::Vector3d xu((px.x() - 959.5) / 1081.372, (px.y() - 539.5) / 1081.372,
                             1.0);  // no distortion
    const Eigen::Vector3d a_ir = ir_from_colour.rotation * xu.normalized();
    const double sin_air = (a_ir - a_ir.dot(n_ir) * n_ir).norm();
    EXPECT_NEAR(h.outside.n_phase * sin_out, sin_air, 1e-12);
    // And back: the point 0.7 m along the ray projects to the same pixel.
    const PortCamera::Projection p = cam.Project(tr.exit_point + 0.7 * tr.direction_out);
    ASSERT_EQ(p.status, RayStatus::kOk);
    EXPECT_NEAR((p.pixel - px).norm(), 0.0, 1e-6);
    EXPECT_NEAR(p.outside_length_m, 0.7, 1e-9);
  }
}

// Oracle: a camera centre beyond the inner face is not behind the port.
TEST(ColourCamera, CentreBeyondThePortIsRejected) {
  Rigid3 p;
  p.translation = Eigen::Vector3d(0, 0, 0.0025);
  EXPECT_THROW(HousingSeenFrom(TiltedWaterHousing(), p), InputError);
}

}  // namespace
}  // namespace aquatof
