#pragma once
// VRML97 animation, evaluated from the scene time: TimeSensor (cycleInterval, loop,
// startTime, stopTime, enabled), PositionInterpolator, OrientationInterpolator and
// ScalarInterpolator (feeding another interpolator's set_fraction), wired by ROUTEs into
// Transform fields. tofsim follows the ROUTEs that Coin turned into field connections,
// disconnects the Transform fields from Coin's real-time engines, and sets them itself from
// the VRML97 formulas, so that any time can be evaluated in any order with the same result.
#include <Inventor/SbRotation.h>
#include <Inventor/SbVec3f.h>

#include <string>
#include <vector>

class SoNode;
class SoField;
class SoVRMLTransform;

namespace tof {

// One Transform field driven by an interpolator chain.
struct TransformDriver {
  SoVRMLTransform* transform = nullptr;
  SoField* field = nullptr;        // translation, rotation, scale, center or scaleOrientation
  SoNode* interpolator = nullptr;  // Position- or OrientationInterpolator
  SbVec3f file_vector;             // the field's value in the file, restored while nothing fires
  SbRotation file_rotation;
};

// Finds every animated Transform field under `root`, disconnects it from Coin's engines and
// returns the drivers. Chains tofsim cannot evaluate (Scripts, other sources) leave the field
// at its file value and are reported in `ignored`.
std::vector<TransformDriver> take_over_transform_animation(SoNode* root, std::vector<std::string>& ignored);

// Sets every driven field to its value at `time_s` (VRML97 section 4.11 and the TimeSensor,
// interpolator node descriptions). The caller holds the Coin lock.
void apply_animation(const std::vector<TransformDriver>& drivers, double time_s);

// VRML97 TimeSensor fraction_changed at `time_s`, or -1 when the sensor has never fired by
// then (not enabled, or before its startTime): the driven fields then keep their file values.
double time_sensor_fraction(double cycle_interval_s, bool loop, double start_time_s, double stop_time_s, bool enabled,
                            double time_s);

}  // namespace tof
