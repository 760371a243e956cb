// The default multipath estimator's filter as a stage (indirect_filter), its one gathering pass
// that keeps the sampled light apart, and the pooled light of still sequences: against the
// path tracer's own taps (linearity), the stage lists, and the sensor noise model.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "tof/core/error.h"
#include "tof/render/indirect_filter.h"
#include "tof/scene/scene_desc.h"
#include "tof/sensor/pipeline.h"
#include "tof/sensor/registry.h"
#include "tof/simulator.h"

namespace tof {
namespace {

// A 32 x 24 camera 2 m before the inside corner of a back wall and a side wall, one light at
// the lens; `sampling` and `extra` (more tables) as given.
std::string corner_scene(const std::string& sampling, const std::string& extra = "", const std::string& sensor = "") {
  return "format = 1\n" + extra + "[sensor]\nresolution = [32, 24]\nfov_deg = 60.0\n" +
         (sensor.empty() ? "noise = false\n" : sensor) + "[sampling]\n" + sampling +
         "\n[camera]\nposition = [-0.6, 0.0, 2.0]\nlook_at = [-0.6, 0.0, 1.0]\n"
         "[[object]]\nname = \"back\"\nshape = \"plane\"\nsize = [4.0, 4.0]\nposition = [-2.0, 0.0, 0.0]\n"
         "nir_reflectivity = 0.8\n"
         "[[object]]\nname = \"side\"\nshape = \"plane\"\nsize = [4.0, 4.0]\nposition = [0.0, 0.0, 2.0]\n"
         "orientation = { axis = [0.0, 1.0, 0.0], angle_deg = 90.0 }\nnir_reflectivity = 0.8\n";
}

bool same_bytes(const Channel& a, const Channel& b) {
  return a.bytes.size() == b.bytes.size() && std::memcmp(a.bytes.data(), b.bytes.data(), a.bytes.size()) == 0;
}

std::vector<std::string> stage_names(const std::string& toml) {
  return Simulator(parse_scene_text(toml, "filter.toml")).pipeline().names();
}

TEST(IndirectFilter, IsADefaultStageOfTheFilteredEstimatorOnly) {
  ASSERT_NE(StageRegistry::global().find("indirect_filter"), nullptr) << "tofsim stages lists it";
  const std::vector<std::string> filtered = stage_names(corner_scene("bounces = 1"));
  const std::vector<std::string> expected = {"radiometry", "correlation", "indirect_filter", "shot_noise",
                                             "read_noise", "saturation",  "demodulation"};
  EXPECT_EQ(filtered, expected);
  const std::vector<std::string> plain = default_stage_names();
  EXPECT_EQ(stage_names(corner_scene("bounces = 1\nindirect_estimator = \"path_traced\"")), plain);
  EXPECT_EQ(stage_names(corner_scene("bounces = 0")), plain) << "no sampled light, no filter";
  // Configured in place by a table, like any default stage.
  const std::string table = "[[pipeline]]\nstage = \"indirect_filter\"\nsigma_px_at_32_paths = 5.0\n";
  EXPECT_EQ(stage_names(corner_scene("bounces = 1") + table), expected);
  // An unknown parameter is a located error at the table.
  EXPECT_THROW(stage_names(corner_scene("bounces = 1") + "[[pipeline]]\nstage = \"indirect_filter\"\nsigma = 2.0\n"),
               InputError);
}

// One gathering pass: the taps hold the exact light and sampled_tap_* the sampled paths'
// (the taps are linear in the light), so that their sum is the path tracer's taps of the same
// paths. Leaving the stage out (default_pipeline = false) is the path tracer's estimate.
TEST(IndirectFilter, TheExactAndSampledPartsSumToThePathTracersTaps) {
  const std::string sampling = "bounces = 1\nindirect_samples = 16\nindirect_estimator = \"{}\"";
  const Simulator filtered(parse_scene_text(corner_scene(fmt::format(fmt::runtime(sampling), "filtered")), "f.toml"),
                           3);
  const Simulator traced(parse_scene_text(corner_scene(fmt::format(fmt::runtime(sampling), "path_traced")), "t.toml"),
                         3);
  const Frame parts = filtered.gather_taps(0), whole = traced.gather_taps(0);
  double largest = 0, sampled_sum = 0;
  for (const char* tap : {"tap_a_", "tap_b_"})
    for (int i = 0; i < 4; ++i) {
      const float* exact = parts.channels.at(tap + std::to_string(i)).data<float>();
      const float* sampled = parts.channels.at("sampled_" + std::string(tap) + std::to_string(i)).data<float>();
      const float* all = whole.channels.at(tap + std::to_string(i)).data<float>();
      for (size_t p = 0; p < 32 * 24; ++p) {
        largest = std::max(largest, std::abs(double(exact[p]) + sampled[p] - all[p]) / std::max(1e-30f, all[p]));
        sampled_sum += sampled[p];
      }
    }
  EXPECT_LT(largest, 1e-5);
  EXPECT_GT(sampled_sum, 0.0) << "the corner's walls light each other";
  EXPECT_FALSE(traced.gather_taps(0).has("sampled_tap_a_0")) << "the path tracer keeps nothing apart";

  // Without the stage: the path tracer's bytes.
  std::string stages;
  for (const std::string& name : default_stage_names()) stages += "[[pipeline]]\nstage = \"" + name + "\"\n";
  const Frame unfiltered =
      Simulator(
          parse_scene_text(
              corner_scene(fmt::format(fmt::runtime(sampling), "filtered"), "default_pipeline = false\n") + stages,
              "u.toml"),
          3)
          .render(0);
  EXPECT_TRUE(same_bytes(unfiltered.channels.at("distance"), traced.render(0).channels.at("distance")));
  // A window too small to filter (sigma below 0.35 px) adds the sampled light as traced.
  const std::string tiny = "[[pipeline]]\nstage = \"indirect_filter\"\nsigma_px = 0.2\n";
  const Frame narrow =
      Simulator(parse_scene_text(corner_scene(fmt::format(fmt::runtime(sampling), "filtered")) + tiny, "n.toml"), 3)
          .render(0);
  const float* d_narrow = narrow.channels.at("distance").data<float>();
  const Frame traced_frame = traced.render(0);
  const float* d_traced = traced_frame.channels.at("distance").data<float>();
  for (size_t p = 0; p < 32 * 24; ++p) EXPECT_NEAR(d_narrow[p], d_traced[p], 2e-6) << p;
}

// The filter's smoothing changes the light, not where it is: the mean tap over the back wall
// stays the path tracer's (within its Monte Carlo error), and its noise falls.
TEST(IndirectFilter, SmoothsTheSampledLightWithoutMovingItsMean) {
  const std::string sampling = "bounces = 1\nindirect_samples = 16\nindirect_estimator = \"{}\"";
  auto sampled_mean_and_noise = [&](const char* estimator) {
    double mean = 0, noise = 0;
    const Frame a =
        Simulator(parse_scene_text(corner_scene(fmt::format(fmt::runtime(sampling), estimator)), "s.toml"), 1)
            .render(0);
    const Frame b =
        Simulator(parse_scene_text(corner_scene(fmt::format(fmt::runtime(sampling), estimator)), "s.toml"), 2)
            .render(0);
    const float *ta = a.channels.at("tap_a_0").data<float>(), *tb = b.channels.at("tap_a_0").data<float>();
    const int32_t* object = a.channels.at("object_id").data<int32_t>();
    int n = 0;
    for (size_t p = 0; p < 32 * 24; ++p)
      if (object[p] == 0) mean += ta[p], noise += std::abs(ta[p] - tb[p]), ++n;
    return std::pair{mean / n, noise / n};
  };
  const auto [traced_mean, traced_noise] = sampled_mean_and_noise("path_traced");
  const auto [filtered_mean, filtered_noise] = sampled_mean_and_noise("filtered");
  EXPECT_NEAR(filtered_mean, traced_mean, 0.005 * traced_mean);
  EXPECT_LT(filtered_noise, traced_noise / 3);
}

// A still sequence: every frame takes the same sampled light, the mean of the paths of its
// frames, so frames differ by sensor noise alone; each frame's own paths differ.
TEST(IndirectFilter, AStillSequencesFramesShareTheLightOfAllTheirPaths) {
  const std::string sequence = "[sequence]\nframes = 6\n";
  const Simulator pooled(parse_scene_text(corner_scene("bounces = 1", sequence), "p.toml"), 4);
  EXPECT_EQ(pooled.pooled_frames(), 6);
  const Frame f0 = pooled.render(0), f5 = pooled.render(5);
  EXPECT_TRUE(same_bytes(f0.channels.at("distance"), f5.channels.at("distance")));
  const Simulator own(parse_scene_text(corner_scene("bounces = 1\npool_still_paths = false", sequence), "o.toml"), 4);
  EXPECT_EQ(own.pooled_frames(), 0);
  EXPECT_FALSE(same_bytes(own.render(0).channels.at("distance"), own.render(5).channels.at("distance")));
  // A moving camera sees other light in every frame: nothing is pooled.
  const std::string moving =
      "[camera]\nposition = [-0.6, 0.0, 2.0]\nlook_at = [-0.6, 0.0, 1.0]\n"
      "keys = [{ time_s = 0.0, position = [-0.6, 0.0, 2.0] }, { time_s = 1.0, position = [-0.5, 0.0, 2.0] }]\n";
  std::string moving_scene = corner_scene("bounces = 1", sequence);
  moving_scene.replace(moving_scene.find("[camera]"), moving_scene.find("[[object]]") - moving_scene.find("[camera]"),
                       moving);
  EXPECT_EQ(Simulator(parse_scene_text(moving_scene, "m.toml"), 4).pooled_frames(), 0);
  // More frames, more paths: the pooled light of 6 frames is closer to a reference of many
  // paths than one frame's.
  const Frame reference =
      Simulator(parse_scene_text(corner_scene("bounces = 1\nindirect_samples = 2048\nindirect_estimator = "
                                              "\"path_traced\""),
                                 "r.toml"),
                9)
          .render(0);
  const Frame single = Simulator(parse_scene_text(corner_scene("bounces = 1"), "s.toml"), 4).render(0);
  auto error = [&](const Frame& f) {
    const float *d = f.channels.at("distance").data<float>(), *r = reference.channels.at("distance").data<float>();
    double sum = 0;
    for (size_t p = 0; p < 32 * 24; ++p) sum += std::abs(d[p] - r[p]);
    return sum / (32 * 24);
  };
  EXPECT_LT(error(f0), 0.8 * error(single)) << error(f0) << " " << error(single);
}

// With sensor noise, a pooled still sequence's temporal noise is the sensor's alone: the
// measured standard deviation over frames matches what the noise model predicts for each pixel
// (distance_sigma), with bounces and without. Each frame's own paths would add their Monte
// Carlo noise on top.
TEST(IndirectFilter, TemporalNoiseOfAStillMultipathSceneIsTheSensorsAlone) {
  constexpr int kFrames = 40;
  const std::string sequence = fmt::format("[sequence]\nframes = {}\n", kFrames);
  const std::string sensor = "noise = true\n";
  auto measured_over_predicted = [&](const std::string& sampling) {
    const Simulator sim(parse_scene_text(corner_scene(sampling, sequence, sensor), "n.toml"), 11);
    std::vector<double> sum(32 * 24), sum2(32 * 24), predicted(32 * 24);
    for (int f = 0; f < kFrames; ++f) {
      const Frame frame = sim.render(f);
      const float* d = frame.channels.at("distance").data<float>();
      const float* sigma = frame.channels.at("distance_sigma").data<float>();
      for (size_t p = 0; p < sum.size(); ++p) sum[p] += d[p], sum2[p] += double(d[p]) * d[p], predicted[p] = sigma[p];
    }
    double ratio = 0;
    for (size_t p = 0; p < sum.size(); ++p) {
      const double mean = sum[p] / kFrames;
      ratio += std::sqrt((sum2[p] - kFrames * mean * mean) / (kFrames - 1)) / predicted[p];
    }
    return ratio / double(sum.size());
  };
  const double direct = measured_over_predicted("bounces = 0");
  const double pooled = measured_over_predicted("bounces = 1");
  const double own_paths = measured_over_predicted("bounces = 1\npool_still_paths = false");
  std::printf("temporal std / predicted: direct %.3f, 1 bounce pooled %.3f, each frame's own paths %.3f\n", direct,
              pooled, own_paths);
  // 40 frames: a pixel's standard deviation is known to about 11 %, the mean of 768 pixels
  // to well under 2 % (c4's bias of 0.6 % included).
  EXPECT_NEAR(direct, 1.0, 0.03);
  EXPECT_NEAR(pooled, 1.0, 0.03);
  // (The filter leaves little of it: 3-4 % over the sensor's here.)
  EXPECT_GT(own_paths, pooled + 0.02) << "a frame's own paths add Monte Carlo noise";
}

}  // namespace
}  // namespace tof
