// The paper's test SSU (Keller et al. 2007, Fig. 4): the average of the sub-frames' distance
// images, i.e. of the ideal distance at each phase image's time.
#include "stages.h"

namespace tof {
namespace {

class SubframeSum final : public SampleStage {
 public:
  void run(const StageContext& ctx, int exposure, const SampleBuffer& b, SampleValues&, TapSums& taps,
           float time_weight) const override {
    // Uses the first tap array as the accumulator of distance x weight; the matching pixel
    // stage below divides.
    (void)ctx;
    (void)exposure;
    float* sum = taps.a[0].data();
    float* weight = taps.b[0].data();
    for (int i = 0; i < b.count; ++i) {
      if (!b.hit[i]) continue;
      sum[b.pixel[i]] += b.weight[i] * time_weight * b.distance_m[i];
      weight[b.pixel[i]] += b.weight[i] * time_weight;
    }
  }
};

class SubframeAverage final : public PixelStage {
 public:
  void run(const StageContext& ctx, Frame& frame) const override {
    const int w = ctx.width, h = ctx.height;
    const float* sum = frame.at(channel::tap_a, 0);
    const float* weight = frame.at(channel::tap_b, 0);
    float* out = frame.add("subframe_distance", DType::f32, w, h).data<float>();
    for (size_t p = 0; p < size_t(w) * h; ++p) out[p] = weight[p] > 0 ? sum[p] / weight[p] : 0.0f;
  }
};

}  // namespace

void register_subframe_average(StageRegistry& r) {
  r.add(StageInfo{.name = "subframe_sum",
                  .kind = StageKind::sample,
                  .summary =
                      "The paper's test SSU, first half: sums each pixel's hit distances over all samples of all phase "
                      "images (into the tap arrays, which it therefore replaces: use with default_pipeline = false).",
                  .parameters = {},
                  .reads = {"distance_m", "weight"},
                  .writes = {channel::tap_a.pattern, channel::tap_b.pattern},
                  .example = "default_pipeline = false\n[[pipeline]]\nstage = \"subframe_sum\"\n[[pipeline]]\nstage = "
                             "\"subframe_average\""},
        StageRegistry::SampleFactory([](const StageParams&) { return std::make_unique<SubframeSum>(); }));
  r.add(StageInfo{.name = "subframe_average",
                  .kind = StageKind::pixel,
                  .summary =
                      "The paper's test SSU (Fig. 4), second half: subframe_distance = the mean of the sub-frames' "
                      "distance images, where each phase image sees the scene at its own time.",
                  .parameters = {},
                  .reads = {channel::tap_a.pattern, channel::tap_b.pattern},
                  .writes = {"subframe_distance"},
                  .example = ""},
        StageRegistry::PixelFactory([](const StageParams&) { return std::make_unique<SubframeAverage>(); }));
}

}  // namespace tof
