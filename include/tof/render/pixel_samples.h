#pragma once
// Where a pixel's samples land: stratified positions over the pixel's sensitive area, their
// weights, and (for depth of field) stratified positions on the lens aperture.
#include <vector>

#include <Eigen/Core>

#include "tof/scene/scene_desc.h"

namespace tof {

struct PixelSample {
  double du = 0, dv = 0;                           // offset from the pixel centre, pixels
  double weight = 1;                               // sums to 1 over the pattern
  Eigen::Vector2d lens = Eigen::Vector2d::Zero();  // point on the unit disc (0 = lens centre)
};

class SamplePattern {
 public:
  // spatial x spatial strata over the central sqrt(fill_factor) x sqrt(fill_factor) of the
  // pixel, each with lens x lens aperture samples; spatial = lens = 1 is exactly the pixel
  // centre through the lens centre.
  static SamplePattern from_scene(const SamplingDesc& sampling, const SensorDesc& sensor);
  // One sample at the pixel centre, through the lens centre: the ground-truth ray.
  static SamplePattern centre();

  int count() const { return int(samples_.size()); }
  const PixelSample& operator[](int i) const { return samples_[size_t(i)]; }
  const std::vector<PixelSample>& samples() const { return samples_; }

 private:
  std::vector<PixelSample> samples_;
};

// Shirley and Chiu's concentric map from the unit square to the unit disc: it keeps strata
// compact, so stratified square samples stay stratified on the aperture.
Eigen::Vector2d concentric_disc(double a, double b);

}  // namespace tof
