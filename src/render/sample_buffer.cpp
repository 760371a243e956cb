#include "tof/render/sample_buffer.h"

namespace tof {

const std::vector<SampleValueInfo>& gathered_sample_values() {
  static const std::vector<SampleValueInfo> values = {
      {"hit", std::nullopt, "", "1 when the sample's ray hit a surface; the values below are then valid"},
      {"weight", std::nullopt, "", "the sample pattern's weight of the sample (they sum to 1 per pixel)"},
      {"cos_axis", std::nullopt, "", "cosine between the pixel's chief ray and the optical axis"},
      {"distance_m", SampleField::distance_m, "m", "radial distance of the hit from the optical centre"},
      {"depth_m", SampleField::depth_m, "m", "z of the hit in the OpenCV camera frame"},
      {"position", SampleField::position, "m", "the hit point, world frame"},
      {"normal", SampleField::normal, "", "shading normal at the hit, world frame, facing the camera"},
      {"geometric_normal", SampleField::geometric_normal, "",
       "the hit triangle's normal, world frame, facing the camera"},
      {"object_id", SampleField::object_id, "", "index of the [[object]] hit, -1 for none"},
      {"part_id", SampleField::part_id, "", "the model file's shape hit, -1 for none"},
      {"material_id", SampleField::material_id, "", "index into the hit object's mesh materials"},
      {"reflectivity", SampleField::reflectivity, "", "NIR reflectivity at the hit"},
      {"light_distance_m", SampleField::lights, "m", "per illuminator: distance from the hit to it"},
      {"light_cos", SampleField::lights, "", "per illuminator: cosine between the normal and the direction to it"},
      {"light_visible", SampleField::lights, "",
       "per illuminator: 1 when nothing blocks it and the surface reflects it by Lambert's law"},
      {"returns", SampleField::returns, "",
       "further light paths to the hit (multipath, non-Lambertian materials): length and gain each"},
  };
  return values;
}

std::optional<SampleField> SampleFields::named(const std::string& name) {
  for (const SampleValueInfo& v : gathered_sample_values())
    if (v.name == name) return v.field;
  return std::nullopt;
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
  size_if(instance, wanted.has(SampleField::instance), n);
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
