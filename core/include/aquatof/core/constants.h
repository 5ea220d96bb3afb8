#pragma once
// Physical and mathematical constants. SI units throughout the code base.

namespace aquatof {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kSpeedOfLightVacuum_m_per_s = 299792458.0;  // exact, SI
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kZeroCelsius_K = 273.15;

}  // namespace aquatof
