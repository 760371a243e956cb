#pragma once
// An illuminator's radiant-intensity profile I(theta, phi) in its own frame (docs/physics.md,
// "Illuminators"): theta from its axis, phi about it from its `up` direction's perpendicular
// (the light frame's x), as VCSEL and diffuser data sheets give it. The profile is relative:
// the light's power fixes its scale, I = P p(theta, phi) / integral of p over the sphere.
#include <vector>

namespace tof {

class LightProfile {
 public:
  // `theta_deg` ascending from 0 (at least two), `phi_deg` ascending in [0, 360) (empty: the
  // same at every phi), `values` row-major [theta][phi] (one per theta when phi is empty), all
  // >= 0 and not all 0. Beyond the last theta the light emits nothing. Throws
  // std::invalid_argument saying what is wrong.
  LightProfile(std::vector<double> theta_deg, std::vector<double> phi_deg, std::vector<double> values);

  // The relative intensity towards a unit direction given in the light's frame (z along the
  // axis): bilinear in theta and (periodically) in phi.
  float operator()(float x, float y, float z) const;
  // The integral of p over all directions (sr): the light's intensity is P / this.
  double integral_sr() const { return integral_sr_; }
  double max_theta_rad() const { return theta_rad_.back(); }

 private:
  double at(double theta_rad, double phi_rad) const;
  std::vector<double> theta_rad_, phi_rad_, values_;
  double integral_sr_ = 0;
};

}  // namespace tof
