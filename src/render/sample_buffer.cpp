#include "tof/render/sample_buffer.h"

#include <map>

namespace tof {

std::optional<SampleField> SampleFields::named(const std::string& name) {
  static const std::map<std::string, SampleField> fields = {
      {"distance_m", SampleField::distance_m},
      {"depth_m", SampleField::depth_m},
      {"position", SampleField::position},
      {"normal", SampleField::normal},
      {"geometric_normal", SampleField::geometric_normal},
      {"object_id", SampleField::object_id},
      {"part_id", SampleField::part_id},
      {"material_id", SampleField::material_id},
      {"reflectivity", SampleField::reflectivity},
      {"light_distance_m", SampleField::lights},
      {"light_cos", SampleField::lights},
      {"light_visible", SampleField::lights},
      {"returns", SampleField::returns},
  };
  auto it = fields.find(name);
  if (it == fields.end()) return std::nullopt;
  return it->second;
}

namespace {

template <class T>
void size_if(std::vector<T>& v, bool wanted, size_t n) {
  if (wanted)
    v.resize(n);
  else
    v.clear();  // keeps the capacity for the next tile that wants it
}

}  // namespace

void SampleBuffer::resize(int samples, int light_count, SampleFields wanted) {
  count = samples;
  lights = light_count;
  fields = wanted;
  const size_t n = (size_t(samples) + kPadding - 1) / kPadding * kPadding, nl = n * size_t(light_count);
  pixel.resize(n), sample.resize(n), weight.resize(n), hit.resize(n), cos_axis.resize(n);
  size_if(distance_m, wanted.has(SampleField::distance_m), n);
  size_if(depth_m, wanted.has(SampleField::depth_m), n);
  size_if(position, wanted.has(SampleField::position), n);
  size_if(normal, wanted.has(SampleField::normal), n);
  size_if(geometric_normal, wanted.has(SampleField::geometric_normal), n);
  size_if(object_id, wanted.has(SampleField::object_id), n);
  size_if(part_id, wanted.has(SampleField::part_id), n);
  size_if(material_id, wanted.has(SampleField::material_id), n);
  size_if(reflectivity, wanted.has(SampleField::reflectivity), n);
  const bool with_lights = wanted.has(SampleField::lights);
  size_if(light_distance_m, with_lights, nl);
  size_if(light_cos, with_lights, nl);
  size_if(light_visible, with_lights, nl);
  pixel_area_scale.clear();  // the renderer fills it when the lens distorts
  return_begin.clear();      // the renderer fills them when the scene has returns
  returns.clear();
}

}  // namespace tof
