#pragma once
// The `filtered` multipath estimator (sampling.indirect_estimator, docs/physics.md): the
// sampled part of a frame's taps (path traced minus what comes without sampled paths: the
// direct light and mirror image sources) smoothed over each surface by an
// edge-aware local quadratic regression guided by the ground truth (position, normal, object and
// part), then added back to the exact part. The taps are linear in the light,
// so filtering every exposure's taps with the same weights filters the indirect phasor: the
// distances stay right, and the exposures keep their common light paths.
#include "tof/core/frame.h"
#include "tof/render/lens.h"

namespace tof {

struct IndirectFilterSettings {
  // The spatial Gaussian's sigma in pixels: 0 leaves the taps as traced.
  double sigma_px = 0;
  // The window's reach in sigmas, sampled every `stride` pixels (each sample first the mean of
  // its stride x stride neighbourhood on the same surface).
  double reach_sigmas = 2.0;
  int stride = 1;
  // Neighbours off the pixel's tangent plane by more than about this (m, plus this share of
  // the depth) count less; neighbours on another object, part or facing elsewhere not at all.
  double plane_tolerance_m = 0.002;
  double plane_tolerance_per_m = 0.004;
  double normal_power = 16;  // facing^power weighs a neighbour's normal; a power of two
};

// The filter's windows for `paths` light paths per camera sample, shrinking as 1 / sqrt(paths),
// so that with more paths the estimator tends to the plain path tracer's answer (no filtering
// beyond about 21,000 paths).
IndirectFilterSettings indirect_filter_for(int paths);

// `traced` holds the full taps (tap_a_<i>, tap_b_<i>) and the ground truth (gt_distance,
// gt_normal, object_id, part_id); `exact` the same exposures' taps without sampled paths.
// Replaces traced's taps by exact + filtered (traced - exact).
void filter_indirect_taps(Frame& traced, const Frame& exact, const Lens& lens, const IndirectFilterSettings& settings);

}  // namespace tof
