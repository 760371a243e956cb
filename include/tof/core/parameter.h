#pragma once
// A declared numeric parameter, as stages (StageInfo::parameters) and materials
// (MaterialInfo::parameters) declare theirs: the docs, the checks and the defaults come from it.
#include <string>

namespace tof {

struct NumberParameter {
  std::string name;
  std::string unit;  // "" for dimensionless
  double default_value;
  double min, max;  // inclusive range
  std::string meaning;
};

}  // namespace tof
