#include "aquatof/core/media.h"

#include <algorithm>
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

namespace {
// Pope & Fry (1997), their table of a_w, 400-700 nm in 2.5 nm steps, m^-1.
constexpr double kPopeFryStart_nm = 400.0, kPopeFryStep_nm = 2.5;
constexpr double kPopeFry1997[] = {
    0.00663, 0.00579, 0.0053,  0.00503, 0.00473, 0.00452, 0.00444, 0.00442, 0.00454, 0.00474,
    0.00478, 0.00482, 0.00495, 0.00504, 0.0053,  0.0058,  0.00635, 0.00696, 0.00751, 0.0083,
    0.00922, 0.00969, 0.00962, 0.00957, 0.00979, 0.01005, 0.01011, 0.0102,  0.0106,  0.0109,
    0.0114,  0.0121,  0.0127,  0.0131,  0.0136,  0.0144,  0.015,   0.0162,  0.0173,  0.0191,
    0.0204,  0.0228,  0.0256,  0.028,   0.0325,  0.0372,  0.0396,  0.0399,  0.0409,  0.0416,
    0.0417,  0.0428,  0.0434,  0.0447,  0.0452,  0.0466,  0.0474,  0.0489,  0.0511,  0.0537,
    0.0565,  0.0593,  0.0596,  0.0606,  0.0619,  0.064,   0.0642,  0.0672,  0.0695,  0.0733,
    0.0772,  0.0836,  0.0896,  0.0989,  0.11,    0.122,   0.1351,  0.1516,  0.1672,  0.1925,
    0.2224,  0.247,   0.2577,  0.2629,  0.2644,  0.2665,  0.2678,  0.2707,  0.2755,  0.281,
    0.2834,  0.2904,  0.2916,  0.2995,  0.3012,  0.3077,  0.3108,  0.322,   0.325,   0.335,
    0.34,    0.358,   0.371,   0.393,   0.41,    0.424,   0.429,   0.436,   0.439,   0.448,
    0.448,   0.461,   0.465,   0.478,   0.486,   0.502,   0.516,   0.538,   0.559,   0.592,
    0.624};
constexpr std::size_t kPopeFryRows = sizeof(kPopeFry1997) / sizeof(kPopeFry1997[0]);
static_assert(kPopeFryRows == 121, "400-700 nm in 2.5 nm steps");

// Jerlov (1976) Table XXVII, K_d in m^-1 at 400, 425, ..., 700 nm.
constexpr int kJerlovColumns = 13;
constexpr double kJerlovStart_nm = 400.0, kJerlovStep_nm = 25.0;
constexpr double kJerlov1976[10][kJerlovColumns] = {
    {0.027, 0.022, 0.019, 0.018, 0.027, 0.043, 0.063, 0.089, 0.235, 0.305, 0.36, 0.42, 0.56},
    {0.038, 0.031, 0.026, 0.025, 0.032, 0.048, 0.067, 0.094, 0.24, 0.31, 0.37, 0.43, 0.57},
    {0.051, 0.042, 0.036, 0.033, 0.042, 0.054, 0.072, 0.099, 0.245, 0.315, 0.375, 0.435, 0.58},
    {0.096, 0.081, 0.068, 0.062, 0.07, 0.076, 0.089, 0.115, 0.26, 0.335, 0.4, 0.465, 0.61},
    {0.185, 0.16, 0.135, 0.116, 0.115, 0.116, 0.12, 0.148, 0.295, 0.375, 0.445, 0.52, 0.66},
    {0.51, 0.36, 0.25, 0.17, 0.14, 0.13, 0.12, 0.15, 0.3, 0.37, 0.45, 0.51, 0.65},
    {0.78, 0.54, 0.39, 0.29, 0.22, 0.2, 0.19, 0.21, 0.33, 0.4, 0.46, 0.56, 0.71},
    {1.1, 0.78, 0.56, 0.43, 0.36, 0.31, 0.3, 0.33, 0.4, 0.48, 0.54, 0.65, 0.8},
    {1.6, 1.2, 0.89, 0.71, 0.58, 0.49, 0.46, 0.46, 0.48, 0.54, 0.63, 0.78, 0.92},
    {2.4, 1.9, 1.6, 1.23, 0.99, 0.78, 0.63, 0.58, 0.6, 0.65, 0.76, 0.92, 1.1}};
constexpr const char* kJerlovNames[10] = {"I",  "IA", "IB", "II", "III",
                                          "1C", "3C", "5C", "7C", "9C"};

// Linear interpolation in a table of `rows` values starting at start_nm with step_nm.
double InterpolateUniform(const double* table, std::size_t rows, double start_nm, double step_nm,
                          double nm) {
  const double x = (nm - start_nm) / step_nm;
  std::size_t i = static_cast<std::size_t>(std::floor(x));
  if (i >= rows - 1) i = rows - 2;
  const double f = x - static_cast<double>(i);
  return table[i] + f * (table[i + 1] - table[i]);
}

void RequireVisible(double wavelength_m, const char* what) {
  const double nm = wavelength_m * 1e9;
  if (!(nm >= 400.0 - 1e-9 && nm <= 700.0 + 1e-9)) {
    std::ostringstream msg;
    msg << "wavelength " << nm << " nm is outside the tabulated " << what << " (400-700 nm)";
    throw InputError(msg.str());
  }
}
}  // namespace

double PopeFryWaterAbsorption_per_m(double wavelength_m) {
  RequireVisible(wavelength_m, "pure-water absorption");
  return InterpolateUniform(kPopeFry1997, kPopeFryRows, kPopeFryStart_nm, kPopeFryStep_nm,
                            std::clamp(wavelength_m * 1e9, 400.0, 700.0));
}

double MolecularScatteringSeawater_per_m(double wavelength_m) {
  return 0.0076 * std::pow(400e-9 / wavelength_m, 4.32);
}

const char* ToString(JerlovType type) {
  return kJerlovNames[static_cast<int>(type)];
}

bool JerlovTypeFromString(const std::string& name, JerlovType* type) {
  for (int i = 0; i < 10; ++i) {
    if (name == kJerlovNames[i]) {
      *type = static_cast<JerlovType>(i);
      return true;
    }
  }
  return false;
}

double JerlovDiffuseAttenuation_per_m(JerlovType type, double wavelength_m) {
  RequireVisible(wavelength_m, "Jerlov attenuation");
  return InterpolateUniform(kJerlov1976[static_cast<int>(type)], kJerlovColumns, kJerlovStart_nm,
                            kJerlovStep_nm, std::clamp(wavelength_m * 1e9, 400.0, 700.0));
}

const ThesisIndices kThesisIndices = {1.00, 1.49, 1.33};

}  // namespace aquatof
