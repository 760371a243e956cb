// The viewer's edits: overrides checked like the file, keyframes, and saved scenes that
// render reads back to the same scene.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_util.h"
#include "tof/core/error.h"
#include "tof/io/meta.h"
#include "tof/viewer/scene_edits.h"

using namespace tof;

namespace {

std::string write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

const char* kScene = R"(format = 1
# a comment that is not kept
[sensor]
resolution = [16, 12]
[[object]]
name = "wall"
shape = "plane"
size = [4.0, 4.0]
position = [0.0, 0.0, -2.0]
[[object]]
name = "stool"
file = "models/stool.wrl"
position = [0.2, -0.5, -1.5]
)";

}  // namespace

TEST(SceneEdits, SavedSceneReadsBackToTheEditedSceneFromAnotherFolder) {
  test::TempDir dir;
  std::filesystem::create_directories(dir.path() + "/scene/models");
  std::filesystem::copy_file(std::string(TOF_SOURCE_DIR) + "/examples/default/models/stool.wrl",
                             dir.path() + "/scene/models/stool.wrl");
  const std::string path = write(dir.path() + "/scene/scene.toml", kScene);
  SceneEdits edits(path);
  edits.set("object.wall.nir_reflectivity", toml_number(0.25));
  edits.set("sensor.modulation_frequency_hz", "30e6");
  edits.set("object.1.position", toml_vector({0.5, -0.5, -1.25}));
  edits.set("sensor.modulation_frequency_hz", "40e6");  // the latest value of a key wins
  ASSERT_EQ(edits.overrides().size(), 3u);
  std::filesystem::create_directories(dir.path() + "/elsewhere");
  const std::string saved = dir.path() + "/elsewhere/edited.toml";
  edits.save(saved);

  const SceneDesc expected = edits.scene(), got = parse_scene_file(saved);
  EXPECT_EQ(got.sensor.modulation_frequency_hz, 40e6);
  EXPECT_EQ(got.objects[0].nir_reflectivity, 0.25);
  EXPECT_EQ(got.objects[1].position, (Vec3d{0.5, -0.5, -1.25}));
  // The model is still found from the new folder, and everything else is the same scene.
  EXPECT_EQ(std::filesystem::weakly_canonical(got.objects[1].resolved_file),
            std::filesystem::weakly_canonical(dir.path() + "/scene/models/stool.wrl"));
  nlohmann::json a = scene_to_json(expected), b = scene_to_json(got);
  a["object"][1].erase("file"), b["object"][1].erase("file");
  EXPECT_EQ(a, b);
}

TEST(SceneEdits, KeyframesGoInTimeOrderAndReplaceOneAtTheSameTime) {
  std::vector<PoseKey> keys(2);
  keys[0].time_s = 0.0, keys[0].position = Vec3d{0, 0, 0};
  keys[1].time_s = 1.0, keys[1].position = Vec3d{1, 0, 0};
  PoseKey middle;
  middle.time_s = 0.5;
  middle.position = Vec3d{0.5, 2, 0};
  middle.orientation = AxisAngle{{0, 0, 1}, 90};
  test::TempDir dir;
  const std::string path = write(dir.path() + "/s.toml", kScene);
  SceneEdits edits(path);
  edits.set("object.wall.keys", toml_keys_with(keys, middle));
  SceneDesc scene = edits.scene();
  ASSERT_EQ(scene.objects[0].keys.size(), 3u);
  EXPECT_EQ(scene.objects[0].keys[1].time_s, 0.5);
  EXPECT_EQ(scene.objects[0].keys[1].position, (Vec3d{0.5, 2, 0}));
  EXPECT_EQ(scene.objects[0].keys[1].orientation->angle_deg, 90);
  middle.position = Vec3d{0.5, 3, 0};
  edits.set("object.wall.keys", toml_keys_with(scene.objects[0].keys, middle));
  scene = edits.scene();
  ASSERT_EQ(scene.objects[0].keys.size(), 3u);
  EXPECT_EQ(scene.objects[0].keys[1].position, (Vec3d{0.5, 3, 0}));
}

TEST(SceneEdits, ABadEditIsRefusedWithItsLocationAndCanBeUndone) {
  test::TempDir dir;
  const std::string path = write(dir.path() + "/s.toml", kScene);
  SceneEdits edits(path);
  edits.set("object.wall.nir_reflectivity", "0.5");
  const auto good = edits.overrides();
  edits.set("sensor.fill_factor", "3.0");
  try {
    edits.scene();
    FAIL() << "fill_factor 3 was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--set sensor.fill_factor=3.0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(edits.save(dir.path() + "/never.toml"), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir.path() + "/never.toml"));
  edits.restore(good);
  EXPECT_EQ(edits.scene().objects[0].nir_reflectivity, 0.5);
}

TEST(SceneEdits, NumbersReadBackExactly) {
  for (double v : {0.1, 1.0, -2.5e-7, 3e8, 1.0 / 3.0}) EXPECT_EQ(std::stod(toml_number(v)), v) << toml_number(v);
  EXPECT_EQ(toml_number(2.0), "2.0");  // a TOML float, not an integer
}
