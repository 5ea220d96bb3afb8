#include "aquatof/core/media.h"

#include <cmath>
#include <iterator>
#include <sstream>

#include "aquatof/core/constants.h"
#include "aquatof/core/error.h"

namespace aquatof {
namespace {

double Micrometres(double wavelength_m) {
  return wavelength_m * 1e6;
}

// Kou, Labrie & Chylek (1993), Appl. Opt. 32:3531, pure water at 22 C: absorption coefficient
// in cm^-1 at the tabulated wavelengths (nm). Rows taken from the published data set (OMLC's
// transcription "kou93b"): about every 5 nm from 700 to 1000 nm and every tabulated row in the
// steep 800-870 nm edge where the Kinect's 827-860 nm emitter sits.
struct AbsorptionRow {
  double wavelength_nm;
  double absorption_per_cm;
};
constexpr AbsorptionRow kKou1993[] = {
    {700, 0.006678}, {705, 0.007522},  {710, 0.008655}, {715, 0.010492}, {719, 0.012427},
    {725, 0.015253}, {730, 0.019624},  {735, 0.025304}, {740, 0.027680}, {745, 0.028338},
    {750, 0.028484}, {755, 0.028794},  {760, 0.028605}, {765, 0.028582}, {770, 0.028234},
    {775, 0.027565}, {780, 0.026905},  {785, 0.025933}, {790, 0.024656}, {795, 0.023552},
    {800, 0.022462}, {803, 0.022222},  {805, 0.022011}, {808, 0.021773}, {810, 0.021875},
    {813, 0.022103}, {816, 0.022484},  {818, 0.023043}, {820, 0.023294}, {822, 0.024460},
    {824, 0.025163}, {825, 0.026199},  {826, 0.027689}, {828, 0.029139}, {829, 0.031075},
    {831, 0.032966}, {832, 0.034588},  {833, 0.036055}, {835, 0.037022}, {836, 0.037879},
    {838, 0.038539}, {840, 0.039494},  {842, 0.039997}, {843, 0.040397}, {845, 0.040748},
    {846, 0.041145}, {848, 0.041493},  {849, 0.042036}, {850, 0.041986}, {851, 0.042232},
    {853, 0.042723}, {855, 0.043064},  {856, 0.043601}, {858, 0.043792}, {859, 0.044326},
    {861, 0.044661}, {862, 0.045047},  {864, 0.045524}, {865, 0.046052}, {866, 0.046580},
    {868, 0.047052}, {870, 0.047521},  {873, 0.048941}, {876, 0.050495}, {880, 0.052979},
    {885, 0.055661}, {890, 0.058314},  {895, 0.060936}, {899, 0.063601}, {904, 0.066724},
    {909, 0.070366}, {914, 0.075618},  {919, 0.084095}, {924, 0.098192}, {929, 0.119441},
    {935, 0.146496}, {940, 0.181811},  {945, 0.228721}, {950, 0.297625}, {954, 0.362238},
    {958, 0.418442}, {961, 0.453749},  {965, 0.470099}, {969, 0.478534}, {974, 0.486399},
    {978, 0.485694}, {982, 0.478597},  {986, 0.467734}, {990, 0.453151}, {994, 0.436157},
    {998, 0.416780}, {1000, 0.407150},
};
constexpr std::size_t kKouRows = std::size(kKou1993);

}  // namespace

double WaterDensityKell_kg_per_m3(double t) {
  // Kell (1975), eq. for air-free water at 1 atm; t in C (ITS-68, the difference to ITS-90 is
  // far below what matters here).
  const double num = 999.83952 + 16.945176 * t - 7.9870401e-3 * t * t - 46.170461e-6 * t * t * t +
                     105.56302e-9 * t * t * t * t - 280.54253e-12 * t * t * t * t * t;
  return num / (1.0 + 16.879850e-3 * t);
}

double WaterPhaseIndexIapws(double wavelength_m, double temperature_c, double density) {
  constexpr double a0 = 0.244257733, a1 = 9.74634476e-3, a2 = -3.73234996e-3, a3 = 2.68678472e-4,
                   a4 = 1.58920570e-3, a5 = 2.45934259e-3, a6 = 0.900704920, a7 = -1.66626219e-2;
  constexpr double lambda_uv = 0.2292020, lambda_ir = 5.432937;
  const double t_r = (temperature_c + kZeroCelsius_K) / kZeroCelsius_K;
  const double rho_r = density / 1000.0;
  const double l_r = Micrometres(wavelength_m) / 0.589;
  const double l2 = l_r * l_r;
  const double rhs = a0 + a1 * rho_r + a2 * t_r + a3 * l2 * t_r + a4 / l2 +
                     a5 / (l2 - lambda_uv * lambda_uv) + a6 / (l2 - lambda_ir * lambda_ir) +
                     a7 * rho_r * rho_r;
  const double lorentz_lorenz = rhs * rho_r;  // (n^2 - 1)/(n^2 + 2)
  return std::sqrt((1.0 + 2.0 * lorentz_lorenz) / (1.0 - lorentz_lorenz));
}

double SeawaterIndexIncrement(double wavelength_m, double temperature_c, double salinity_psu) {
  // Quan & Fry (1995): the terms of their fit that carry S.
  constexpr double n1 = 1.779e-4, n2 = -1.05e-6, n3 = 1.6e-8, n6 = 0.01155;
  const double t = temperature_c;
  const double lambda_nm = wavelength_m * 1e9;
  return (n1 + n2 * t + n3 * t * t) * salinity_psu + n6 * salinity_psu / lambda_nm;
}

double WaterPhaseIndex(double wavelength_m, double temperature_c, double salinity_psu) {
  return WaterPhaseIndexIapws(wavelength_m, temperature_c,
                              WaterDensityKell_kg_per_m3(temperature_c)) +
         SeawaterIndexIncrement(wavelength_m, temperature_c, salinity_psu);
}

double WaterGroupIndex(double wavelength_m, double temperature_c, double salinity_psu) {
  return GroupIndexOf([&](double l) { return WaterPhaseIndex(l, temperature_c, salinity_psu); },
                      wavelength_m);
}

double PmmaPhaseIndex(double wavelength_m) {
  const double l2 = Micrometres(wavelength_m) * Micrometres(wavelength_m);
  return std::sqrt(1.0 + 1.1819 * l2 / (l2 - 0.011313));
}

double PmmaGroupIndex(double wavelength_m) {
  return GroupIndexOf(PmmaPhaseIndex, wavelength_m);
}

double AirPhaseIndex(double wavelength_m, double temperature_c) {
  const double sigma2 = 1.0 / (Micrometres(wavelength_m) * Micrometres(wavelength_m));
  const double n_minus_1_15c =
      (5792105.0 / (238.0185 - sigma2) + 167917.0 / (57.362 - sigma2)) * 1e-8;
  const double density_ratio = (15.0 + kZeroCelsius_K) / (temperature_c + kZeroCelsius_K);
  return 1.0 + n_minus_1_15c * density_ratio;
}

double AirGroupIndex(double wavelength_m, double temperature_c) {
  return GroupIndexOf([&](double l) { return AirPhaseIndex(l, temperature_c); }, wavelength_m);
}

double PureWaterAbsorption_per_m(double wavelength_m, double temperature_c,
                                 double temperature_coeff_per_m_per_k) {
  const double nm = wavelength_m * 1e9;
  if (!(nm >= kKou1993[0].wavelength_nm && nm <= kKou1993[kKouRows - 1].wavelength_nm)) {
    std::ostringstream msg;
    msg << "wavelength " << nm << " nm is outside the tabulated water absorption (700-1000 nm)";
    throw InputError(msg.str());
  }
  std::size_t i = 1;
  while (i < kKouRows - 1 && kKou1993[i].wavelength_nm < nm) ++i;
  const AbsorptionRow& lo = kKou1993[i - 1];
  const AbsorptionRow& hi = kKou1993[i];
  const double f = (nm - lo.wavelength_nm) / (hi.wavelength_nm - lo.wavelength_nm);
  const double a_per_cm = lo.absorption_per_cm + f * (hi.absorption_per_cm - lo.absorption_per_cm);
  const double a = 100.0 * a_per_cm +
                   temperature_coeff_per_m_per_k * (temperature_c - kKouReferenceTemperature_c);
  return a > 0.0 ? a : 0.0;
}

MediumOptics WaterOpticsRelativeToAir(double wavelength_m, double temperature_c,
                                      double salinity_psu) {
  MediumOptics m;
  m.n_phase = WaterPhaseIndex(wavelength_m, temperature_c, salinity_psu) /
              AirPhaseIndex(wavelength_m, temperature_c);
  m.n_group = WaterGroupIndex(wavelength_m, temperature_c, salinity_psu) /
              AirGroupIndex(wavelength_m, temperature_c);
  return m;
}

MediumOptics PmmaOpticsRelativeToAir(double wavelength_m, double temperature_c) {
  MediumOptics m;
  m.n_phase = PmmaPhaseIndex(wavelength_m) / AirPhaseIndex(wavelength_m, temperature_c);
  m.n_group = PmmaGroupIndex(wavelength_m) / AirGroupIndex(wavelength_m, temperature_c);
  return m;
}

const ThesisIndices kThesisIndices = {1.00, 1.49, 1.33};

}  // namespace aquatof
