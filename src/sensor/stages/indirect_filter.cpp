// The default multipath estimator's filter as a stage (docs/physics.md, "Multipath at dataset
// scale"): the light of the sampled paths, which the gathering keeps apart from the exact light
// (sampled_tap_a_<i>, sampled_tap_b_<i>, sampled_transient) while this stage is in the pipeline,
// smoothed over each surface and added to the taps (and the transient), which hold the exact
// part until then. Without it the sampled light is the plain path tracer's.
#include <algorithm>
#include <vector>

#include "tof/render/indirect_filter.h"
#include "stages.h"

namespace tof {
namespace {

class IndirectFilter final : public PixelStage {
 public:
  explicit IndirectFilter(const StageParams& p)
      : sigma_px_(p.number("sigma_px")),
        sigma_at_32_paths_(p.number("sigma_px_at_32_paths")),
        max_sigma_px_(p.number("max_sigma_px")) {
    shape_.reach_sigmas = p.number("reach_sigmas");
    shape_.plane_tolerance_m = p.number("plane_tolerance_m");
    shape_.plane_tolerance_per_m = p.number("plane_tolerance_per_m");
    shape_.normal_power = p.number("normal_power");
    shape_.by_reflectivity = p.number("by_reflectivity") != 0;
  }

  void run(const StageContext& ctx, Frame& frame) const override {
    if (!frame.has(channel::sampled_tap_a.name(0))) return;  // no sampled light apart (no bounces)
    std::vector<SampledLight> light;
    for (size_t i = 0; i < ctx.timing->exposures.size(); ++i) {
      light.push_back({frame.at(channel::sampled_tap_a, i), frame.at(channel::tap_a, i), 1});
      light.push_back({frame.at(channel::sampled_tap_b, i), frame.at(channel::tap_b, i), 1});
    }
    if (ctx.transient && frame.has(channel::sampled_transient) && frame.has(channel::transient))
      light.push_back({frame.at(channel::sampled_transient), frame.at(channel::transient), ctx.transient->bins});
    add_filtered_sampled_light(frame, *ctx.lens, settings(ctx.sampled_paths), light);
  }

  // The window for the paths behind the frame's sampled light, or the one the table gives.
  IndirectFilterSettings settings(int paths) const {
    if (sigma_px_ > 0) return with_window(shape_, sigma_px_);
    return with_window(shape_, indirect_filter_for(paths, sigma_at_32_paths_, max_sigma_px_).sigma_px);
  }

 private:
  double sigma_px_, sigma_at_32_paths_, max_sigma_px_;
  IndirectFilterSettings shape_;
};

}  // namespace

void register_indirect_filter(StageRegistry& r) {
  StageInfo info{
      .name = "indirect_filter",
      .kind = StageKind::pixel,
      .summary =
          "The default multipath estimator's filter (sampling.indirect_estimator = \"filtered\" puts it after the "
          "sample stages): while it is in the pipeline the gathering keeps the light of the sampled paths apart "
          "(sampled_tap_a_<i>, sampled_tap_b_<i>, and sampled_transient with [transient]) and the taps hold the "
          "exact light (direct, mirror images); this stage smooths the sampled light over each surface "
          "(an edge-aware local quadratic fit guided by the ground truth, of the light divided by the "
          "reflectivity) and adds it to the taps and the transient, all with the same weights. The window's "
          "sigma shrinks as 1/sqrt(paths), so more paths mean less filtering. Leave the stage out "
          "(default_pipeline = false) for the unfiltered estimate.",
      .parameters = {{"sigma_px", "px", 0.0, 0.0, 1000.0,
                      "the window's Gaussian sigma; 0: sigma_px_at_32_paths sqrt(32 / paths), at most max_sigma_px"},
                     {"sigma_px_at_32_paths", "px", 10.5, 0.1, 1000.0, "the sigma at 32 paths per camera sample"},
                     {"max_sigma_px", "px", 16.0, 0.35, 1000.0, "the largest sigma it takes for few paths"},
                     {"reach_sigmas", "", 2.0, 0.5, 10.0, "the window's half width in sigmas"},
                     {"plane_tolerance_m", "m", 0.002, 1e-6, 10.0,
                      "a neighbour this far off the pixel's tangent plane weighs about 1/e as much"},
                     {"plane_tolerance_per_m", "1/m", 0.004, 0.0, 1.0, "the tolerance's growth with the distance"},
                     {"normal_power", "", 16.0, 1.0, 1024.0, "a neighbour's weight falls as (n_p . n_q)^power"},
                     {"by_reflectivity", "", 1.0, 0.0, 1.0,
                      "1: smooth the light per unit reflectivity (textures stay sharp), 0: the light itself"}},
      .reads = {channel::gt_distance.name, channel::gt_normal.name, channel::object_id.name, channel::part_id.name,
                channel::reflectivity.name, channel::sampled_tap_a.pattern, channel::sampled_tap_b.pattern,
                channel::tap_a.pattern, channel::tap_b.pattern},
      .writes = {channel::tap_a.pattern, channel::tap_b.pattern},
      .example = "[[pipeline]]\nstage = \"indirect_filter\"\nsigma_px_at_32_paths = 6.0"};
  info.runs_before = "shot_noise";
  r.add(std::move(info),
        StageRegistry::PixelFactory([](const StageParams& p) { return std::make_unique<IndirectFilter>(p); }));
}

}  // namespace tof
