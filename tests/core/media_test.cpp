// Optical constants against the check values of their sources (physics.md sections 4 and 7).
#include "aquatof/core/media.h"

#include <gtest/gtest.h>

#include <cmath>

#include "aquatof/core/error.h"

namespace aquatof {
namespace {

TEST(Media, KellDensityOfWater) {
  // Oracle: tabulated density of air-free water, 998.21 kg/m^3 at 20 C, maximum 999.97 at ~4 C.
  EXPECT_NEAR(WaterDensityKell_kg_per_m3(20.0), 998.21, 0.02);
  EXPECT_NEAR(WaterDensityKell_kg_per_m3(4.0), 999.97, 0.02);
  EXPECT_GT(WaterDensityKell_kg_per_m3(4.0), WaterDensityKell_kg_per_m3(0.0));
}

TEST(Media, IapwsWaterIndexCheckValues) {
  // Oracle: physics.md's check values, relative to vacuum: n = 1.32777 at 850 nm, 20 C and
  // 1.33286 at 589.3 nm, 25 C (IAPWS R9-97; refractometer tables quote 1.3325 relative to air).
  EXPECT_NEAR(WaterPhaseIndex(850e-9, 20.0, 0.0), 1.32777, 2e-5);
  EXPECT_NEAR(WaterPhaseIndex(589.3e-9, 25.0, 0.0), 1.33286, 2e-5);
}

TEST(Media, WaterGroupIndexFromDispersion) {
  // Oracle: physics.md, n_g = 1.3416 at 850 nm, 20 C.
  EXPECT_NEAR(WaterGroupIndex(850e-9, 20.0, 0.0), 1.3416, 2e-4);
  EXPECT_GT(WaterGroupIndex(850e-9, 20.0, 0.0), WaterPhaseIndex(850e-9, 20.0, 0.0));
}

TEST(Media, TemperatureAndSalinityCoefficients) {
  // Oracle: physics.md, dn/dT about -8e-5 per K near 20 C; about +0.006 at 35 PSU.
  const double dndt = (WaterPhaseIndex(850e-9, 21.0, 0.0) - WaterPhaseIndex(850e-9, 19.0, 0.0)) / 2;
  EXPECT_NEAR(dndt, -8e-5, 3e-5);
  EXPECT_NEAR(SeawaterIndexIncrement(850e-9, 20.0, 35.0), 0.006, 0.0006);
  EXPECT_DOUBLE_EQ(SeawaterIndexIncrement(850e-9, 20.0, 0.0), 0.0);
}

TEST(Media, PmmaIndices) {
  // Oracle: physics.md (Sultanova 2009): 1.4835 phase, 1.496 group at 850 nm.
  EXPECT_NEAR(PmmaPhaseIndex(850e-9), 1.4835, 2e-4);
  EXPECT_NEAR(PmmaGroupIndex(850e-9), 1.496, 1e-3);
}

TEST(Media, AirIndex) {
  // Oracle: physics.md, about 1.00027 (phase) and 1.00028 (group) at 850 nm.
  EXPECT_NEAR(AirPhaseIndex(850e-9, 20.0), 1.00027, 1e-5);
  EXPECT_NEAR(AirGroupIndex(850e-9, 20.0), 1.00028, 1e-5);
}

TEST(Media, GroupIndexOfCauchyFormIsExact) {
  // Oracle: n = A + B / lambda^2 gives n_g = A + 3 B / lambda^2 in closed form.
  const double a = 1.4, b = 3e-15;
  const double l = 850e-9;
  EXPECT_NEAR(GroupIndexOf([&](double x) { return a + b / (x * x); }, l), a + 3 * b / (l * l),
              1e-9);
}

TEST(Media, KouAbsorptionTable) {
  // Oracle: the Kou, Labrie & Chylek (1993) values physics.md quotes (22 C), m^-1.
  const double k = kKouReferenceTemperature_c;
  EXPECT_NEAR(PureWaterAbsorption_per_m(800e-9, k), 2.246, 1e-3);
  EXPECT_NEAR(PureWaterAbsorption_per_m(810e-9, k), 2.188, 1e-3);
  EXPECT_NEAR(PureWaterAbsorption_per_m(850e-9, k), 4.199, 1e-3);
  EXPECT_NEAR(PureWaterAbsorption_per_m(870e-9, k), 4.752, 1e-3);
  EXPECT_NEAR(PureWaterAbsorption_per_m(880e-9, k), 5.298, 1e-3);
  EXPECT_NEAR(PureWaterAbsorption_per_m(827e-9, k), 2.84, 0.02);
  EXPECT_NEAR(PureWaterAbsorption_per_m(830e-9, k), 3.20, 0.02);
  EXPECT_NEAR(PureWaterAbsorption_per_m(860e-9, k), 4.45, 0.02);
  // The temperature term: +0.015 m^-1 per K by default.
  EXPECT_NEAR(PureWaterAbsorption_per_m(850e-9, k + 10) - PureWaterAbsorption_per_m(850e-9, k),
              0.15, 1e-9);
  // Two-way attenuation: physics.md quotes 0.013 at 0.5 m (with Hale & Querry's 4.33 m^-1;
  // Kou's 4.2 gives 0.015) and 0.0043 at 0.65 m.
  const double a = PureWaterAbsorption_per_m(850e-9, 22.0);
  EXPECT_NEAR(std::exp(-2 * a * 0.5), 0.015, 0.002);
  EXPECT_NEAR(std::exp(-2 * a * 0.65), 0.0043, 0.0005);
}

TEST(Media, AbsorptionOutsideTheTableIsAnInputError) {
  EXPECT_THROW(PureWaterAbsorption_per_m(650e-9, 20.0), InputError);
  EXPECT_THROW(PureWaterAbsorption_per_m(1050e-9, 20.0), InputError);
  EXPECT_NO_THROW(PureWaterAbsorption_per_m(700e-9, 20.0));
  EXPECT_NO_THROW(PureWaterAbsorption_per_m(1000e-9, 20.0));
}

}  // namespace
}  // namespace aquatof
