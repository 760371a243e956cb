#pragma once
// Turbo (Mikhailov 2019, Google): a perceptual rainbow colour map, as the polynomial
// approximation published with it. x in [0, 1] (clamped) -> RGB in [0, 1].
#include <array>

namespace tof {

std::array<float, 3> turbo(float x);

}  // namespace tof
