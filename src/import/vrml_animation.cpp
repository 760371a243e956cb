#include "vrml_animation.h"

#include <Inventor/SbRotation.h>
#include <Inventor/VRMLnodes/SoVRMLOrientationInterpolator.h>
#include <Inventor/VRMLnodes/SoVRMLPositionInterpolator.h>
#include <Inventor/VRMLnodes/SoVRMLScalarInterpolator.h>
#include <Inventor/VRMLnodes/SoVRMLTimeSensor.h>
#include <Inventor/VRMLnodes/SoVRMLTransform.h>
#include <Inventor/actions/SoSearchAction.h>
#include <Inventor/engines/SoEngineOutput.h>
#include <Inventor/engines/SoNodeEngine.h>
#include <Inventor/lists/SoPathList.h>

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>

namespace tof {
namespace {

// The node whose output feeds `field` through a ROUTE, or null.
SoNode* source_of(const SoField& field) {
  SoEngineOutput* output = nullptr;
  if (field.getConnectedEngine(output) && output) return output->getNodeContainer();
  return nullptr;
}

// Where in `keys` the fraction falls, and how far into that interval (VRML97 4.6.8: before
// the first key the first value, after the last the last value).
void locate(const float* keys, int n, double f, int& i, double& s) {
  if (n <= 1 || f <= keys[0]) {
    i = 0;
    s = 0;
    return;
  }
  if (f >= keys[n - 1]) {
    i = n - 2;
    s = 1;
    return;
  }
  i = int(std::upper_bound(keys, keys + n, float(f)) - keys) - 1;
  i = std::clamp(i, 0, n - 2);
  const double span = keys[i + 1] - keys[i];
  s = span > 0 ? (f - keys[i]) / span : 0.0;
}

// The fraction arriving at an interpolator's set_fraction at `time_s`: from a TimeSensor,
// possibly through ScalarInterpolators. -1 when nothing has fired.
double fraction_into(SoNode* interpolator, double time_s, int depth = 0) {
  if (depth > 16) return -1;  // a ROUTE cycle
  auto* base = static_cast<SoVRMLInterpolator*>(interpolator);
  SoNode* source = source_of(base->set_fraction);
  if (!source) return -1;
  if (source->isOfType(SoVRMLTimeSensor::getClassTypeId())) {
    auto* t = static_cast<SoVRMLTimeSensor*>(source);
    return time_sensor_fraction(t->cycleInterval.getValue().getValue(), t->loop.getValue(),
                                t->startTime.getValue().getValue(), t->stopTime.getValue().getValue(),
                                t->enabled.getValue(), time_s);
  }
  if (source->isOfType(SoVRMLScalarInterpolator::getClassTypeId())) {
    auto* scalar = static_cast<SoVRMLScalarInterpolator*>(source);
    const double f = fraction_into(scalar, time_s, depth + 1);
    const int n = std::min(scalar->key.getNum(), scalar->keyValue.getNum());
    if (f < 0 || n == 0) return -1;
    int i;
    double s;
    locate(scalar->key.getValues(0), n, f, i, s);
    if (n == 1) return scalar->keyValue[0];
    return (1 - s) * scalar->keyValue[i] + s * scalar->keyValue[i + 1];
  }
  return -1;
}

bool evaluable(SoNode* interpolator, int depth = 0) {
  if (depth > 16) return false;
  SoNode* source = source_of(static_cast<SoVRMLInterpolator*>(interpolator)->set_fraction);
  if (!source) return false;
  if (source->isOfType(SoVRMLTimeSensor::getClassTypeId())) return true;
  if (source->isOfType(SoVRMLScalarInterpolator::getClassTypeId())) return evaluable(source, depth + 1);
  return false;
}

}  // namespace

double time_sensor_fraction(double cycle, bool loop, double start, double stop, bool enabled, double t) {
  if (!enabled || !(cycle > 0) || t < start) return -1;
  // A stopTime after the startTime ends the sensor; the last event is the one at stopTime.
  if (stop > start && t > stop) t = stop;
  const double elapsed = (t - start) / cycle;
  if (!loop && elapsed >= 1.0) return 1.0;  // one cycle, then the last event: fraction 1
  const double whole = std::floor(elapsed);
  const double f = elapsed - whole;
  // At an exact cycle boundary after the start, VRML97 sends 1, not 0.
  return (f == 0.0 && whole > 0) ? 1.0 : f;
}

std::vector<TransformDriver> take_over_transform_animation(SoNode* root, std::vector<std::string>& ignored) {
  SoSearchAction search;
  search.setType(SoVRMLTransform::getClassTypeId());
  search.setInterest(SoSearchAction::ALL);
  search.setSearchingAll(TRUE);
  search.apply(root);
  // In file order, each node once (DEF/USE gives several paths to one node).
  std::vector<SoVRMLTransform*> transforms;
  std::set<SoVRMLTransform*> seen;
  const SoPathList& paths = search.getPaths();
  for (int i = 0; i < paths.getLength(); ++i) {
    auto* t = static_cast<SoVRMLTransform*>(paths[i]->getTail());
    if (seen.insert(t).second) transforms.push_back(t);
  }

  std::vector<TransformDriver> drivers;
  for (SoVRMLTransform* t : transforms) {
    SoField* fields[] = {&t->translation, &t->rotation, &t->scale, &t->center, &t->scaleOrientation};
    for (SoField* field : fields) {
      if (!field->isConnected()) continue;
      SoNode* source = source_of(*field);
      const bool position = source && source->isOfType(SoVRMLPositionInterpolator::getClassTypeId());
      const bool orientation = source && source->isOfType(SoVRMLOrientationInterpolator::getClassTypeId());
      const bool matches = (position && field->isOfType(SoSFVec3f::getClassTypeId())) ||
                           (orientation && field->isOfType(SoSFRotation::getClassTypeId()));
      // Keep the file's value, not whatever Coin's engine last wrote.
      field->disconnect();
      if (matches && evaluable(source)) {
        TransformDriver d{t, field, source, {}, {}};
        if (position)
          d.file_vector = static_cast<SoSFVec3f*>(field)->getValue();
        else
          d.file_rotation = static_cast<SoSFRotation*>(field)->getValue();
        drivers.push_back(d);
      } else {
        SbName name;
        t->getFieldName(field, name);
        ignored.push_back(
            fmt::format("Transform {}.{} is driven by {}, which tofsim does not evaluate; it keeps its "
                        "file value",
                        t->getName().getLength() ? t->getName().getString() : "(unnamed)", name.getString(),
                        source ? source->getTypeId().getName().getString() : "a field"));
      }
    }
  }
  return drivers;
}

void apply_animation(const std::vector<TransformDriver>& drivers, double time_s) {
  for (const TransformDriver& d : drivers) {
    const double f = fraction_into(d.interpolator, time_s);
    const bool position = d.interpolator->isOfType(SoVRMLPositionInterpolator::getClassTypeId());
    if (f < 0) {
      // Nothing has fired by this time: the file value stands (whatever was evaluated before).
      if (position)
        static_cast<SoSFVec3f*>(d.field)->setValue(d.file_vector);
      else
        static_cast<SoSFRotation*>(d.field)->setValue(d.file_rotation);
      continue;
    }
    if (position) {
      auto* p = static_cast<SoVRMLPositionInterpolator*>(d.interpolator);
      const int n = std::min(p->key.getNum(), p->keyValue.getNum());
      if (n == 0) continue;
      int i;
      double s;
      locate(p->key.getValues(0), n, f, i, s);
      const SbVec3f a = p->keyValue[i], b = p->keyValue[std::min(i + 1, n - 1)];
      static_cast<SoSFVec3f*>(d.field)->setValue(a + float(s) * (b - a));
    } else {
      auto* o = static_cast<SoVRMLOrientationInterpolator*>(d.interpolator);
      const int n = std::min(o->key.getNum(), o->keyValue.getNum());
      if (n == 0) continue;
      int i;
      double s;
      locate(o->key.getValues(0), n, f, i, s);
      // Spherical linear interpolation along the shortest path (VRML97 6.32).
      const SbRotation value = SbRotation::slerp(o->keyValue[i], o->keyValue[std::min(i + 1, n - 1)], float(s));
      static_cast<SoSFRotation*>(d.field)->setValue(value);
    }
  }
}

}  // namespace tof
