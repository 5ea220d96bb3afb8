#pragma once
// Optical constants of the media a Kinect in a flat-port housing looks through (physics.md
// sections 4 and 7). Every function here returns a value RELATIVE TO VACUUM unless its name says
// otherwise; the optics model itself works with indices relative to air (the device is calibrated
// in air), see OpticalConstants below. Wavelengths are in metres, temperatures in degrees Celsius.

#include <string>

namespace aquatof {

// Density of air-free fresh water at 1 atm, Kell (1975), J. Chem. Eng. Data 20:97, valid 0-150 C.
double WaterDensityKell_kg_per_m3(double temperature_c);

// Phase index of fresh water relative to vacuum, IAPWS R9-97 (valid 0.2-1.1 um, 261-773 K),
// at the given density (pass WaterDensityKell_kg_per_m3(T) for liquid water at 1 atm).
double WaterPhaseIndexIapws(double wavelength_m, double temperature_c, double density_kg_per_m3);

// Increment of the phase index due to dissolved salts: the salinity terms of Quan & Fry (1995),
// Appl. Opt. 34:3477 (only the increment is used; their NIR dispersion is poor). About +0.006 at
// 35 PSU.
double SeawaterIndexIncrement(double wavelength_m, double temperature_c, double salinity_psu);

// Phase index of (sea) water relative to vacuum: IAPWS plus the salinity increment.
double WaterPhaseIndex(double wavelength_m, double temperature_c, double salinity_psu);
// Group index n_g = n - lambda dn/dlambda of the same formula (central difference).
double WaterGroupIndex(double wavelength_m, double temperature_c, double salinity_psu);

// PMMA (Perspex), Sellmeier fit of Sultanova, Kasarova & Nikolov (2009), Acta Phys. Pol. A
// 116:585: n^2 - 1 = 1.1819 lambda^2 / (lambda^2 - 0.011313 um^2). 1.4835 at 850 nm.
double PmmaPhaseIndex(double wavelength_m);
double PmmaGroupIndex(double wavelength_m);

// Standard air (Ciddor 1996, Appl. Opt. 35:1566, dry air, 450 ppm CO2, 101325 Pa) with (n - 1)
// scaled to the given temperature by the ideal-gas density ratio. About 1.000271 at 850 nm, 20 C.
double AirPhaseIndex(double wavelength_m, double temperature_c);
double AirGroupIndex(double wavelength_m, double temperature_c);

// Absorption coefficient of pure water, m^-1, linearly interpolated in the tabulated data of
// Kou, Labrie & Chylek (1993), Appl. Opt. 32:3531 (measured at 22 C), 700-1000 nm, then shifted
// by temperature_coeff_per_m_per_k * (T - 22 C). Throws InputError outside 700-1000 nm.
// physics.md gives about +0.015 m^-1 per K near 835 nm (the Kinect band) as the default.
inline constexpr double kKouReferenceTemperature_c = 22.0;
inline constexpr double kWaterAbsorptionTemperatureCoeffDefault_per_m_per_k = 0.015;
double PureWaterAbsorption_per_m(
    double wavelength_m, double temperature_c,
    double temperature_coeff_per_m_per_k = kWaterAbsorptionTemperatureCoeffDefault_per_m_per_k);
inline constexpr double kKouTableMinWavelength_m = 700e-9;
inline constexpr double kKouTableMaxWavelength_m = 1000e-9;

// ---- Visible light (the colour camera) ----
// Absorption coefficient of pure water, m^-1, 400-700 nm, linearly interpolated in the table of
// Pope & Fry (1997), "Absorption spectrum (380-700 nm) of pure water. II. Integrating cavity
// measurements", Appl. Opt. 36:8710 (2.5 nm steps, measured at 22 C). Throws InputError outside
// 400-700 nm.
double PopeFryWaterAbsorption_per_m(double wavelength_m);
inline constexpr double kPopeFryMinWavelength_m = 400e-9;
inline constexpr double kPopeFryMaxWavelength_m = 700e-9;
// Molecular scattering coefficient of pure sea water, m^-1: Morel (1974) as tabulated by Smith &
// Baker (1981), 0.0076 (400 nm / lambda)^4.32 (fresh water scatters about 30 % less; both are
// below 0.01 m^-1 in the visible, negligible beside absorption at the ranges of a Kinect).
double MolecularScatteringSeawater_per_m(double wavelength_m);

// Jerlov's optical water types: the diffuse attenuation coefficient K_d of downwelling irradiance,
// m^-1, tabulated at 400, 425, ..., 700 nm (Jerlov 1976, Marine Optics, 2nd ed., Table XXVII),
// linearly interpolated. Ocean types I, IA, IB, II, III and coastal types 1, 3, 5, 7, 9.
enum class JerlovType {
  kI,
  kIA,
  kIB,
  kII,
  kIII,
  kCoastal1,
  kCoastal3,
  kCoastal5,
  kCoastal7,
  kCoastal9
};
// The names accepted in a scene file: "I", "IA", "IB", "II", "III", "1C", "3C", "5C", "7C", "9C".
const char* ToString(JerlovType type);
bool JerlovTypeFromString(const std::string& name, JerlovType* type);
double JerlovDiffuseAttenuation_per_m(JerlovType type, double wavelength_m);

// The colour camera's three bands as rectangles, [lo, hi) in metres: blue 400-500 nm, green
// 500-600 nm, red 600-700 nm (a documented simplification of the Bayer filters' curves), and the
// mean of a spectral function over one (trapezoidal, 1 nm steps). Channel order R, G, B.
struct ColourBand {
  double lo_m, hi_m;
};
inline constexpr ColourBand kColourBands[3] = {
    {600e-9, 700e-9}, {500e-9, 600e-9}, {400e-9, 500e-9}};
template <typename SpectralFn>
double BandAverage(SpectralFn&& f, const ColourBand& band) {
  const int steps = static_cast<int>((band.hi_m - band.lo_m) / 1e-9 + 0.5);
  double sum = 0.5 * (f(band.lo_m) + f(band.hi_m));
  for (int i = 1; i < steps; ++i) sum += f(band.lo_m + (band.hi_m - band.lo_m) * i / steps);
  return sum / steps;
}

// Group index of any phase-index function n(lambda): n - lambda dn/dlambda by a central
// difference with a 0.1 nm step (truncation error ~1e-11 for the smooth fits used here).
template <typename PhaseIndexFn>
double GroupIndexOf(PhaseIndexFn&& n_of_lambda, double wavelength_m) {
  const double h = 1e-10;
  const double dn = (n_of_lambda(wavelength_m + h) - n_of_lambda(wavelength_m - h)) / (2 * h);
  return n_of_lambda(wavelength_m) - wavelength_m * dn;
}

// A homogeneous medium as the optics model sees it. Indices are RELATIVE TO AIR.
struct MediumOptics {
  double n_phase = 1.0;           // governs refraction (Snell)
  double n_group = 1.0;           // governs the ToF delay
  double absorption_per_m = 0.0;  // a
  double scattering_per_m = 0.0;  // b (particles); beam attenuation c = a + b
  double attenuation_per_m() const { return absorption_per_m + scattering_per_m; }
};

// The nominal optics of the materials, RELATIVE TO AIR at the same wavelength and temperature
// (n / n_air of the functions above, phase by phase and group by group); absorption and
// scattering are left 0. Air relative to itself is exactly 1.
MediumOptics WaterOpticsRelativeToAir(double wavelength_m, double temperature_c,
                                      double salinity_psu);
MediumOptics PmmaOpticsRelativeToAir(double wavelength_m, double temperature_c);

// The indices the thesis states and its corrections use (Anwer 2017): air 1.00 and water 1.33
// (its Fig. 3.12, phase indices), Perspex 1.49 (its section 3.2.1, a visible-light value).
// Constants of the thesis's pipeline that we reproduce, not physics: the model's own indices are
// the functions above.
struct ThesisIndices {
  double air;
  double perspex;
  double water;
};
extern const ThesisIndices kThesisIndices;

}  // namespace aquatof
