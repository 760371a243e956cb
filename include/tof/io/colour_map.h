#pragma once
// Colour maps: x in [0, 1] (clamped) -> RGB in [0, 1].
// Turbo (Mikhailov 2019, Google) is a perceptual rainbow, here the polynomial approximation
// published with it.
#include <array>

namespace tof {

std::array<float, 3> turbo(float x);
// Black to white.
std::array<float, 3> grey(float x);
// Blue through white to red, for signed values (errors, phase images) centred on 0.5.
std::array<float, 3> diverging(float x);

}  // namespace tof
