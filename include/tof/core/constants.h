#pragma once
// Physical constants (CODATA, exact by the SI definitions).

namespace tof {

inline constexpr double kSpeedOfLight_m_s = 299792458.0;
inline constexpr double kPlanck_J_s = 6.62607015e-34;

}  // namespace tof
