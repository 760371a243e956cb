#pragma once
// The `filtered` multipath estimator's filter (docs/physics.md, "Multipath at dataset scale"):
// the part of a frame's taps that sampled light paths carry (sampled_tap_a_<i>, sampled_tap_b_<i>,
// gathered apart from the exact part in the same pass) smoothed over each surface by an
// edge-aware local quadratic regression guided by the ground truth (position, normal, object
// and part), divided by the surface's reflectivity first (so that the irradiance, not a
// texture, is smoothed) and multiplied by it after, then added to the exact part. The taps are
// linear in the light, so filtering every exposure's taps (and the transient's bins) with the
// same weights filters the indirect phasor: the distances stay right, the exposures keep their
// common light paths, and the transient still correlates to the taps.
#include <span>

#include "tof/core/frame.h"
#include "tof/render/lens.h"

namespace tof {

struct IndirectFilterSettings {
  // The spatial Gaussian's sigma in pixels: 0 adds the sampled light unfiltered.
  double sigma_px = 0;
  // The window's reach in sigmas, sampled every `stride` pixels (each sample first the mean of
  // its stride x stride neighbourhood on the same surface).
  double reach_sigmas = 2.0;
  int stride = 1;
  int grid_px = 1;  // the spacing of the pixels whose local models the others blend
  // Neighbours off the pixel's tangent plane by more than about this (m, plus this share of
  // the depth) count less; neighbours on another object, part or facing elsewhere not at all.
  double plane_tolerance_m = 0.002;
  double plane_tolerance_per_m = 0.004;
  double normal_power = 16;     // facing^power weighs a neighbour's normal; a power of two
  bool by_reflectivity = true;  // smooth sampled light / reflectivity (the irradiance)
};

// The window for `paths` light paths per camera sample: sigma = sigma_at_32_paths
// sqrt(32 / paths), at most max_sigma_px, shrinking as 1 / sqrt(paths) so that with more paths
// the estimator tends to the plain path tracer's answer (none below 0.35 px: with the defaults
// beyond about 29,000 paths).
IndirectFilterSettings indirect_filter_for(int paths, double sigma_at_32_paths = 10.5, double max_sigma_px = 16.0);
// `shape` with the window of a Gaussian of sigma_px (sigma, stride and grid; none below 0.35 px).
IndirectFilterSettings with_window(IndirectFilterSettings shape, double sigma_px);

// One channel of sampled light to filter and the channel it is added to, `components` floats
// per pixel (pixel-major, as a frame's channels).
struct SampledLight {
  const float* sampled = nullptr;
  float* into = nullptr;
  int components = 1;
};

// `guide` holds the ground truth (gt_distance, gt_normal, object_id, part_id, reflectivity).
// Adds each channel's filtered sampled light into its `into` (all with the same weights).
void add_filtered_sampled_light(const Frame& guide, const Lens& lens, const IndirectFilterSettings& settings,
                                std::span<const SampledLight> channels);

}  // namespace tof
