// Textures in the three model formats, part ids, and their errors: the reflectivity image of a
// textured quad against the texels decoded and filtered here (sRGB to linear, bilinear,
// repeat), the right way up.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>

#include "test_util.h"
#include "tof/io/png.h"
#include "tof/import/model_loader.h"
#include "tof/simulator.h"

namespace tof {
namespace {

using ::testing::HasSubstr;

// The texture: 4 x 4 grey sRGB codes, row 0 the image's top.
constexpr int kTexels = 4;
const uint8_t kCodes[kTexels][kTexels] = {
    {255, 200, 150, 100}, {90, 60, 30, 0}, {10, 40, 70, 110}, {130, 170, 210, 240}};

double linear(int code) {
  const double c = code / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

// Bilinear between texel centres, wrapping (repeat); t = 0 at the image's bottom.
double expected_texture(double s, double t, double factor = 1.0) {
  const double x = s * kTexels - 0.5, y = (1 - t) * kTexels - 0.5;
  const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
  const double wx = x - x0, wy = y - y0;
  auto texel = [&](int r, int c) { return linear(kCodes[((r % 4) + 4) % 4][((c % 4) + 4) % 4]) * factor; };
  return (texel(y0, x0) * (1 - wx) + texel(y0, x0 + 1) * wx) * (1 - wy) +
         (texel(y0 + 1, x0) * (1 - wx) + texel(y0 + 1, x0 + 1) * wx) * wy;
}

std::string texture_png() {
  std::vector<uint8_t> rgb;
  for (const auto& row : kCodes)
    for (uint8_t code : row) rgb.insert(rgb.end(), {code, code, code});
  return encode_png_rgb8(kTexels, kTexels, rgb);
}

// A camera at the origin looking down -z at a 2 m x 2 m quad at z = -2 (x, y in [-1, 1]) whose
// texture coordinates run (0, 0) at the bottom-left to (1, 1) at the top-right.
std::string scene_of(const std::string& model, const std::string& object_extra = "") {
  return fmt::format(R"(format = 1
[sensor]
resolution = [32, 32]
fx = 32.0
fy = 32.0
noise = false
[[object]]
name = "board"
file = "{}"
{}
)",
                     model, object_extra);
}

// Compares the ground-truth reflectivity with the texture at each pixel centre's hit point.
void expect_texture_image(const Frame& f, double factor = 1.0) {
  const Channel& refl = f.channels.at("reflectivity");
  int checked = 0;
  for (int v = 0; v < 32; ++v)
    for (int u = 0; u < 32; ++u) {
      const double x = (u - 15.5) / 32 * 2, y = -(v - 15.5) / 32 * 2;  // on the quad at z = -2
      const double s = (x + 1) / 2, t = (y + 1) / 2;
      ASSERT_NEAR(refl.data<float>()[v * 32 + u], expected_texture(s, t, factor), 2e-5) << u << "," << v;
      ++checked;
    }
  EXPECT_EQ(checked, 32 * 32);
  // The amplitude follows the reflectivity (the same light, the same geometry up to 1%).
  const Channel& amplitude = f.channels.at("amplitude");
  const float a0 = amplitude.data<float>()[16 * 32 + 16], r0 = refl.data<float>()[16 * 32 + 16];
  const float a1 = amplitude.data<float>()[16 * 32 + 17], r1 = refl.data<float>()[16 * 32 + 17];
  EXPECT_NEAR((a1 / r1) / (a0 / r0), 1.0, 1e-2);
}

Frame render_file(const std::string& scene_path) { return Simulator(parse_scene_file(scene_path), 0).render(0); }

const char* kQuadObj = R"(mtllib board.mtl
v -1 -1 -2
v 1 -1 -2
v 1 1 -2
v -1 1 -2
vt 0 0
vt 1 0
vt 1 1
vt 0 1
usemtl board
f 1/1 2/2 3/3
f 1/1 3/3 4/4
)";

TEST(Textures, AnImageIsDecodedOnceForEveryMaterialThatUsesIt) {
  // Three materials, one image, two colour factors: two texel buffers cross from the importer,
  // the materials with the same factor share one (a 261 KB PNG took 1 GB per material before).
  test::TempDir dir;
  dir.write("board.png", texture_png());
  dir.write("three.mtl",
            "newmtl a\nKd 1 1 1\nmap_Kd board.png\nnewmtl b\nKd 1 1 1\nmap_Kd ./board.png\n"
            "newmtl c\nKd 0.5 0.5 0.5\nmap_Kd board.png\n");
  dir.write("three.obj",
            "mtllib three.mtl\nv -1 -1 -2\nv 1 -1 -2\nv 1 1 -2\nv -1 1 -2\nvt 0 0\nvt 1 0\nvt 1 1\n"
            "usemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 1/1 3/3 4/2\nusemtl c\nf 2/1 3/2 4/3\n");
  const Model model = load_model(dir.path() + "/three.obj");
  const Mesh& m = model.static_mesh;
  std::map<std::string, const std::vector<float>*> buffer_of;
  for (const Material& material : m.materials)
    if (material.texture >= 0) buffer_of[material.name] = m.textures[size_t(material.texture)].reflectivity.get();
  ASSERT_EQ(buffer_of.size(), 3u);
  EXPECT_EQ(buffer_of["a"], buffer_of["b"]);
  EXPECT_NE(buffer_of["a"], buffer_of["c"]);
  EXPECT_NEAR((*buffer_of["c"])[5], 0.5 * (*buffer_of["a"])[5], 1e-6);
}

TEST(Textures, AnObjTextureWithoutKdIsTakenAsItIs) {
  // Blender's MTL has map_Kd and no Kd: Assimp's default Kd 0.6 must not multiply the texture;
  // an explicit Kd still does.
  test::TempDir dir;
  dir.write("board.png", texture_png());
  dir.write("board.mtl", "newmtl board\nmap_Kd board.png\n");
  dir.write("board.obj", kQuadObj);
  expect_texture_image(render_file(dir.write("scene.toml", scene_of("board.obj"))));
  dir.write("board.mtl", "newmtl board\nKd 0.5 0.5 0.5\nmap_Kd board.png\n");
  expect_texture_image(render_file(dir.write("half.toml", scene_of("board.obj"))), 0.5);
}

TEST(Textures, ObjMapKdGivesTheTexelsTheRightWayUp) {
  test::TempDir dir;
  dir.write("board.png", texture_png());
  dir.write("board.mtl", "newmtl board\nKd 1 1 1\nmap_Kd board.png\n");
  dir.write("board.obj", kQuadObj);
  expect_texture_image(render_file(dir.write("scene.toml", scene_of("board.obj"))));
}

// The quad as glTF 2.0: positions, texture coordinates in glTF's convention ((0, 0) at the
// image's top-left, so t_gltf = 1 - t) and indices in one buffer; the image external
// (`image_uri`) or, for GLB, in the binary chunk after the geometry.
struct Gltf {
  nlohmann::json json;
  std::string buffer;
};
Gltf quad_gltf(const std::string& image_uri, const std::string& embedded_png, std::array<double, 4> factor) {
  std::string buffer;
  auto put = [&](const auto& v) { buffer.append(reinterpret_cast<const char*>(&v), sizeof v); };
  const float positions[4][3] = {{-1, -1, -2}, {1, -1, -2}, {1, 1, -2}, {-1, 1, -2}};
  const float uvs[4][2] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  const uint16_t indices[6] = {0, 1, 2, 0, 2, 3};
  put(positions);
  put(uvs);
  put(indices);
  buffer.append(2, '\0');  // to a multiple of 4
  nlohmann::json j = nlohmann::json::parse(R"({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0, "name": "board"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
    "materials": [{"name": "board", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}}],
    "samplers": [{"wrapS": 10497, "wrapT": 10497}],
    "textures": [{"source": 0, "sampler": 0}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, -2], "max": [1, 1, -2]},
      {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
      {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
    "bufferViews": [
      {"buffer": 0, "byteOffset": 0, "byteLength": 48},
      {"buffer": 0, "byteOffset": 48, "byteLength": 32},
      {"buffer": 0, "byteOffset": 80, "byteLength": 12}]
  })");
  j["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = factor;
  if (!embedded_png.empty()) {
    nlohmann::json view;
    view["buffer"] = 0, view["byteOffset"] = buffer.size(), view["byteLength"] = embedded_png.size();
    j["bufferViews"].push_back(view);
    j["images"] = nlohmann::json::parse(R"([{"bufferView": 3, "mimeType": "image/png"}])");
    buffer += embedded_png;
    while (buffer.size() % 4) buffer.push_back('\0');
  } else {
    j["images"] = nlohmann::json::array();
    j["images"].push_back(nlohmann::json::object());
    j["images"][0]["uri"] = image_uri;
  }
  j["buffers"] = nlohmann::json::array();
  j["buffers"].push_back(nlohmann::json::object());
  j["buffers"][0]["byteLength"] = buffer.size();
  return {j, buffer};
}

std::string glb_of(const Gltf& g) {
  std::string json = g.json.dump();
  while (json.size() % 4) json.push_back(' ');
  std::string out;
  auto u32 = [&](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  out += "glTF";
  u32(2);
  u32(uint32_t(12 + 8 + json.size() + 8 + g.buffer.size()));
  u32(uint32_t(json.size()));
  out += "JSON";
  out += json;
  u32(uint32_t(g.buffer.size()));
  out.append("BIN\0", 4);
  out += g.buffer;
  return out;
}

TEST(Textures, GltfBaseColorTextureExternalAndEmbeddedTimesItsFactor) {
  test::TempDir dir;
  dir.write("board.png", texture_png());
  Gltf external = quad_gltf("board.png", "", {1, 1, 1, 1});
  external.json["buffers"][0]["uri"] = "data:application/octet-stream;base64," + test::base64(external.buffer);
  dir.write("board.gltf", external.json.dump());
  expect_texture_image(render_file(dir.write("scene.toml", scene_of("board.gltf"))));
  // GLB with the image in its binary chunk, and a colour factor: NIR = mean(0.5, 1, 1) x texel.
  dir.write("embedded.glb", glb_of(quad_gltf("", texture_png(), {0.5, 1, 1, 1})));
  expect_texture_image(render_file(dir.write("glb.toml", scene_of("embedded.glb"))), 2.5 / 3);
}

TEST(Textures, ATexturedMeshUnderAnAnimatedNodeKeepsItsTexture) {
  // Every textured mesh moves: the model's static part holds the materials and no geometry
  // (this failed as "a texture without texture coordinates"). Keys that hold the quad in place.
  test::TempDir dir;
  dir.write("board.png", texture_png());
  Gltf g = quad_gltf("board.png", "", {1, 1, 1, 1});
  const size_t at = g.buffer.size();
  const float times[2] = {0.0f, 1.0f};
  const float translations[2][3] = {{0, 0, 0}, {0, 0, 0}};
  g.buffer.append(reinterpret_cast<const char*>(times), sizeof times);
  g.buffer.append(reinterpret_cast<const char*>(translations), sizeof translations);
  g.json["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", at}, {"byteLength", 8}});
  g.json["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", at + 8}, {"byteLength", 24}});
  const size_t views = g.json["bufferViews"].size();
  g.json["accessors"].push_back({{"bufferView", views - 2},
                                 {"componentType", 5126},
                                 {"count", 2},
                                 {"type", "SCALAR"},
                                 {"min", {0}},
                                 {"max", {1}}});
  g.json["accessors"].push_back({{"bufferView", views - 1}, {"componentType", 5126}, {"count", 2}, {"type", "VEC3"}});
  const size_t accessors = g.json["accessors"].size();
  g.json["animations"] =
      nlohmann::json::parse(R"([{"channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}]}])");
  g.json["animations"][0]["samplers"] = {{{"input", accessors - 2}, {"output", accessors - 1}}};
  g.json["buffers"][0]["byteLength"] = g.buffer.size();
  g.json["buffers"][0]["uri"] = "data:application/octet-stream;base64," + test::base64(g.buffer);
  dir.write("board.gltf", g.json.dump());
  expect_texture_image(render_file(dir.write("scene.toml", scene_of("board.gltf"))));
}

// The quad as VRML97 with an IndexedFaceSet and explicit texture coordinates.
std::string vrml_quad(const std::string& texture_node) {
  return "#VRML V2.0 utf8\nShape {\n  appearance Appearance { texture " + texture_node +
         " }\n  geometry IndexedFaceSet {\n    coord Coordinate { point [ -1 -1 -2, 1 -1 -2, 1 1 -2, -1 1 -2 ] }\n"
         "    texCoord TextureCoordinate { point [ 0 0, 1 0, 1 1, 0 1 ] }\n    coordIndex [ 0 1 2 3 -1 ]\n  }\n}\n";
}

TEST(Textures, VrmlImageTextureAndPixelTexture) {
  test::TempDir dir;
  dir.write("board.png", texture_png());
  dir.write("image.wrl", vrml_quad("ImageTexture { url \"board.png\" }"));
  expect_texture_image(render_file(dir.write("image.toml", scene_of("image.wrl"))));
  // An Inline'd file's textures are relative to that file (here two folders down, through two Inlines).
  dir.write("parts/deeper/board.png", texture_png());
  dir.write("parts/deeper/quad.wrl", vrml_quad("ImageTexture { url \"board.png\" }"));
  dir.write("parts/middle.wrl", "#VRML V2.0 utf8\nInline { url \"deeper/quad.wrl\" }\n");
  dir.write("top.wrl", "#VRML V2.0 utf8\nInline { url \"parts/middle.wrl\" }\n");
  std::filesystem::remove(dir.path() + "/board.png");
  expect_texture_image(render_file(dir.write("inline.toml", scene_of("top.wrl"))));
  dir.write("board.png", texture_png());
  // PixelTexture: SFImage lists its rows from the bottom.
  std::string image = "PixelTexture { image 4 4 1";
  for (int r = kTexels - 1; r >= 0; --r)
    for (int c = 0; c < kTexels; ++c) image += fmt::format(" 0x{:02X}", kCodes[r][c]);
  dir.write("pixels.wrl", vrml_quad(image + " }"));
  expect_texture_image(render_file(dir.write("pixels.toml", scene_of("pixels.wrl"))));
}

TEST(Textures, AnObjectsReflectivityOverridesItsTexture) {
  test::TempDir dir;
  dir.write("board.png", texture_png());
  dir.write("board.mtl", "newmtl board\nKd 1 1 1\nmap_Kd board.png\n");
  dir.write("board.obj", kQuadObj);
  const Frame f = render_file(dir.write("scene.toml", scene_of("board.obj", "nir_reflectivity = 0.3")));
  const Channel& refl = f.channels.at("reflectivity");
  for (int p = 0; p < 32 * 32; ++p) ASSERT_EQ(refl.data<float>()[p], 0.3f);
}

TEST(Textures, MissingAndUndecodableImagesAreLocatedErrors) {
  test::TempDir dir;
  dir.write("board.mtl", "newmtl board\nKd 1 1 1\nmap_Kd missing.png\n");
  dir.write("board.obj", kQuadObj);
  const std::string missing = test::input_error_of([&] { render_file(dir.write("a.toml", scene_of("board.obj"))); });
  EXPECT_THAT(missing, AllOf(HasSubstr("board.obj"), HasSubstr("texture 'missing.png' of material 'board'"),
                             HasSubstr("cannot read")));
  dir.write("broken.png", "this is not a PNG");
  dir.write("image.wrl", vrml_quad("ImageTexture { url \"broken.png\" }"));
  const std::string broken = test::input_error_of([&] { render_file(dir.write("b.toml", scene_of("image.wrl"))); });
  EXPECT_THAT(broken, AllOf(HasSubstr("image.wrl"), HasSubstr("ImageTexture"), HasSubstr("not a decodable image")));
}

TEST(PartId, EachVrmlShapeAndAssimpMeshIsItsOwnPart) {
  test::TempDir dir;
  // Two Shapes side by side (x < 0 and x > 0) in a VRML file; the second one is used twice.
  dir.write("two.wrl", R"(#VRML V2.0 utf8
Shape { geometry IndexedFaceSet { coord Coordinate { point [ -0.5 -0.5 -2, 0 -0.5 -2, 0 0.5 -2, -0.5 0.5 -2 ] } coordIndex [ 0 1 2 3 -1 ] } }
DEF RIGHT Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 -0.5 -2, 0.5 -0.5 -2, 0.5 0 -2, 0 0 -2 ] } coordIndex [ 0 1 2 3 -1 ] } }
Transform { translation 0 0.5 0 children [ USE RIGHT ] }
)");
  const std::string scene = fmt::format(R"(format = 1
[sensor]
resolution = [32, 32]
fx = 32.0
fy = 32.0
noise = false
[[object]]
name = "backdrop"
shape = "plane"
size = [40.0, 40.0]
position = [0.0, 0.0, -5.0]
[[object]]
name = "two"
file = "two.wrl"
)");
  const Frame f = render_file(dir.write("scene.toml", scene));
  const Channel& part = f.channels.at("part_id");
  const Channel& object = f.channels.at("object_id");
  EXPECT_EQ(part.dtype, DType::i32);
  auto at = [&](const Channel& c, int u, int v) { return c.data<int32_t>()[v * 32 + u]; };
  EXPECT_EQ(at(object, 8, 16), 1);
  EXPECT_EQ(at(part, 8, 16), 0);   // left (x = -0.47 m): the first Shape
  EXPECT_EQ(at(part, 20, 20), 1);  // bottom right: the second
  EXPECT_EQ(at(part, 20, 12), 1);  // top right: the second one again, USEd
  EXPECT_EQ(at(object, 0, 0), 0);  // the backdrop: a built-in shape
  EXPECT_EQ(at(part, 0, 0), 0);
  // An Assimp file's meshes: two OBJ objects (groups) are two meshes.
  dir.write(
      "two.obj",
      "v -0.5 -0.5 -2\nv 0 -0.5 -2\nv 0 0.5 -2\nv -0.5 0.5 -2\nv 0 -0.5 -2\nv 0.5 -0.5 -2\nv 0.5 0.5 -2\nv 0 0.5 -2\n"
      "o left\nf 1 2 3 4\no right\nf 5 6 7 8\n");
  std::string obj_scene = scene;
  obj_scene.replace(obj_scene.find("two.wrl"), 7, "two.obj");
  const Frame g = render_file(dir.write("obj.toml", obj_scene));
  EXPECT_EQ(at(g.channels.at("part_id"), 8, 16), 0);
  EXPECT_EQ(at(g.channels.at("part_id"), 20, 16), 1);
}

}  // namespace
}  // namespace tof

namespace tof {
namespace {

// A glTF file: a 4 m x 4 m quad (in its node's z = 0 plane) on node "board", translated by a
// sampler over keys (0 s: z = -2) and (1 s: z = -4) with the given interpolation.
std::string animated_gltf(const std::string& interpolation) {
  std::string buffer;
  auto put = [&](const auto& v) { buffer.append(reinterpret_cast<const char*>(&v), sizeof v); };
  const float positions[4][3] = {{-2, -2, 0}, {2, -2, 0}, {2, 2, 0}, {-2, 2, 0}};
  const uint16_t indices[6] = {0, 1, 2, 0, 2, 3};
  const float times[2] = {0.0f, 1.0f};
  const float translations[2][3] = {{0, 0, -2}, {0, 0, -4}};
  put(positions);     // 0 .. 48
  put(indices);       // 48 .. 60
  put(times);         // 60 .. 68
  put(translations);  // 68 .. 92
  nlohmann::json j = nlohmann::json::parse(R"({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0, "name": "board", "translation": [0, 0, -2]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-2, -2, 0], "max": [2, 2, 0]},
      {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"},
      {"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]},
      {"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"}],
    "bufferViews": [
      {"buffer": 0, "byteOffset": 0, "byteLength": 48},
      {"buffer": 0, "byteOffset": 48, "byteLength": 12},
      {"buffer": 0, "byteOffset": 60, "byteLength": 8},
      {"buffer": 0, "byteOffset": 68, "byteLength": 24}],
    "animations": [{"channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
                    "samplers": [{"input": 2, "output": 3}]}]
  })");
  j["animations"][0]["samplers"][0]["interpolation"] = interpolation;
  j["buffers"] = nlohmann::json::array();
  j["buffers"].push_back(nlohmann::json::object());
  j["buffers"][0]["byteLength"] = buffer.size();
  j["buffers"][0]["uri"] = "data:application/octet-stream;base64," + test::base64(buffer);
  return j.dump();
}

TEST(GltfAnimation, TheNodeIsWhereItsKeysSayAtEachFramesTime) {
  test::TempDir dir;
  for (const std::string interpolation : {"LINEAR", "STEP"}) {
    dir.write("board.gltf", animated_gltf(interpolation));
    const std::string scene = R"(format = 1
[sensor]
resolution = [8, 8]
fx = 8.0
fy = 8.0
noise = false
frame_rate_hz = 4.0
[sequence]
frames = 6
[[object]]
name = "board"
file = "board.gltf"
)";
    Simulator sim(parse_scene_file(dir.write("scene.toml", scene)), 0);
    for (int k = 0; k < 6; ++k) {
      const Frame f = sim.render(k);
      const double t = sim.timing(k).gt_time_s;  // k / 4 s + 2 ms
      const double z = interpolation == "STEP" ? (t < 1.0 ? 2.0 : 4.0) : 2.0 + 2.0 * std::clamp(t, 0.0, 1.0);
      EXPECT_NEAR(f.channels.at("gt_depth").data<float>()[4 * 8 + 4], z, 1e-5) << interpolation << " frame " << k;
    }
  }
}

}  // namespace
}  // namespace tof

namespace tof {
namespace {

TEST(ModelNotes, WhatAFileHoldsAndTofsimDoesNotUseIsReportedOncePerKind) {
  test::TempDir dir;
  dir.write("room.wrl", R"(#VRML V2.0 utf8
Viewpoint { position 0 0 5 }
PointLight { location 0 2 0 }
PointLight { location 1 2 0 }
Fog { }
Shape { geometry Box { } }
)");
  // Viewpoints and lights are read (the scene notes those no from_model takes, see cli_test).
  const Model vrml = load_model(dir.path() + "/room.wrl");
  ASSERT_EQ(vrml.notes.size(), 1u);
  EXPECT_THAT(vrml.notes[0], HasSubstr("1 Fog node not used"));
  EXPECT_EQ(vrml.cameras.size(), 1u);
  EXPECT_EQ(vrml.lights.size(), 2u);
  // A glTF camera and light (KHR_lights_punctual).
  Gltf g = quad_gltf("board.png", "", {1, 1, 1, 1});
  dir.write("board.png", texture_png());
  g.json["buffers"][0]["uri"] = "data:application/octet-stream;base64," + test::base64(g.buffer);
  g.json["cameras"] = nlohmann::json::parse(R"([{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}])");
  g.json["extensionsUsed"] = {"KHR_lights_punctual"};
  g.json["extensions"] = nlohmann::json::parse(R"({"KHR_lights_punctual": {"lights": [{"type": "point"}]}})");
  g.json["nodes"].push_back(nlohmann::json::parse(R"({"camera": 0, "name": "cam"})"));
  g.json["nodes"].push_back(
      nlohmann::json::parse(R"({"extensions": {"KHR_lights_punctual": {"light": 0}}, "name": "lamp"})"));
  g.json["scenes"][0]["nodes"] = {0, 1, 2};
  dir.write("lit.gltf", g.json.dump());
  const Model gltf = load_model(dir.path() + "/lit.gltf");
  EXPECT_TRUE(gltf.notes.empty()) << fmt::format("{}", fmt::join(gltf.notes, " | "));
  ASSERT_EQ(gltf.cameras.size(), 1u);
  ASSERT_EQ(gltf.lights.size(), 1u);
  EXPECT_EQ(gltf.lights[0].name, "lamp");
}

}  // namespace
}  // namespace tof

#include "tof/io/meta.h"

namespace tof {
namespace {

TEST(FromModel, AGltfCameraGivesThePoseAndFieldOfViewInMetaJson) {
  test::TempDir dir;
  dir.write("board.png", texture_png());
  Gltf g = quad_gltf("board.png", "", {1, 1, 1, 1});
  g.json["buffers"][0]["uri"] = "data:application/octet-stream;base64," + test::base64(g.buffer);
  g.json["cameras"] = nlohmann::json::parse(R"([{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}])");
  // 20 degrees about y, 3 m back and a little up; under a rig node 1 m to the right.
  const double half = 10.0 * M_PI / 180;
  nlohmann::json cam = nlohmann::json::parse(R"({"camera": 0, "name": "tripod_cam", "translation": [0.0, 0.2, 3.0]})");
  cam["rotation"] = {0.0, std::sin(half), 0.0, std::cos(half)};
  g.json["nodes"].push_back(cam);
  g.json["nodes"].push_back(
      nlohmann::json::parse(R"({"name": "rig", "translation": [1.0, 0.0, 0.0], "children": [1]})"));
  g.json["scenes"][0]["nodes"] = {0, 2};
  dir.write("shot.gltf", g.json.dump());
  const std::string scene = R"(format = 1
[sensor]
resolution = [64, 48]
[camera]
from_model = { object = "set", name = "tripod_cam" }
[[object]]
name = "set"
file = "shot.gltf"
position = [0.0, 0.0, -1.0]
)";
  const Simulator sim(parse_scene_file(dir.write("scene.toml", scene)), 0);
  RunInfo run;
  run.channels = {"distance"};
  run.formats = {"npy"};
  const nlohmann::json meta = make_meta(sim.desc(), sim.intrinsics(), run, false);
  const auto& camera = meta["scene"]["camera"];
  EXPECT_NEAR(camera["position"][0].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(camera["position"][1].get<double>(), 0.2, 1e-9);
  EXPECT_NEAR(camera["position"][2].get<double>(), 2.0, 1e-9);  // 3 m in the file, the object at z = -1
  EXPECT_NEAR(camera["orientation"]["angle_deg"].get<double>(), 20.0, 1e-9);
  EXPECT_NEAR(std::abs(camera["orientation"]["axis"][1].get<double>()), 1.0, 1e-9);
  EXPECT_EQ(camera["from_model"]["name"], "tripod_cam");
  // yfov 0.8 rad over 48 rows: fy = 24 / tan(0.4).
  EXPECT_NEAR(meta["fy"].get<double>(), 24 / std::tan(0.4), 1e-9);
  EXPECT_NEAR(meta["fx"].get<double>(), 24 / std::tan(0.4), 1e-9);

  // The camera's aspectRatio: without a resolution in the scene the width follows it (the
  // default height, 144): Blender's 54.4 degrees at 512x424, not 50.5 at 176x144. With one,
  // the scene's resolution stands and yfov spans its rows.
  g.json["cameras"][0]["perspective"]["aspectRatio"] = 512.0 / 424.0;
  dir.write("shot.gltf", g.json.dump());
  std::string no_resolution = scene;
  no_resolution.erase(no_resolution.find("resolution = [64, 48]\n"), 22);
  const Simulator shaped(parse_scene_file(dir.write("shaped.toml", no_resolution)), 0);
  EXPECT_EQ(shaped.intrinsics().width, 174);  // round(144 x 1.2075)
  EXPECT_EQ(shaped.intrinsics().height, 144);
  const double f = 72 / std::tan(0.4);
  EXPECT_NEAR(shaped.intrinsics().fy, f, 1e-9);
  const double horizontal_deg = 2 * std::atan(87 / f) * 180 / M_PI;
  const double blender_deg = 2 * std::atan(std::tan(0.4) * 512.0 / 424.0) * 180 / M_PI;
  EXPECT_NEAR(horizontal_deg, blender_deg, 0.3);  // within a pixel's rounding of the width
  const Simulator given(parse_scene_file(dir.write("given.toml", scene)), 0);
  EXPECT_EQ(given.intrinsics().width, 64);
  EXPECT_NEAR(given.intrinsics().fy, 24 / std::tan(0.4), 1e-9);

  // A name the file does not have, and an object that is not there, are located errors.
  std::string wrong = scene;
  wrong.replace(wrong.find("tripod_cam"), 10, "tripod");
  EXPECT_THAT(test::input_error_of([&] { Simulator(parse_scene_file(dir.write("wrong.toml", wrong)), 0); }),
              AllOf(HasSubstr("wrong.toml:5:"), HasSubstr("no camera 'tripod' in shot.gltf (it has: tripod_cam)")));
  std::string missing = scene;
  missing.replace(missing.find("object = \"set\""), 14, "object = \"sett\"");
  EXPECT_THAT(test::input_error_of([&] { parse_scene_file(dir.write("missing.toml", missing)); }),
              AllOf(HasSubstr("missing.toml:5:"), HasSubstr("no object named 'sett'")));
}

TEST(FromModel, AVrmlViewpointPlacesTheCamera) {
  test::TempDir dir;
  dir.write("room.wrl", R"(#VRML V2.0 utf8
Viewpoint { position 0 1.5 4 orientation 1 0 0 -0.3 fieldOfView 0.9 description "door" }
Shape { geometry Box { size 2 2 2 } }
)");
  const std::string scene = R"(format = 1
[sensor]
resolution = [64, 48]
[camera]
from_model = { object = "room" }
[[object]]
name = "room"
file = "room.wrl"
)";
  const Simulator sim(parse_scene_file(dir.write("scene.toml", scene)), 0);
  const CameraDesc& c = sim.desc().camera;
  EXPECT_NEAR(c.position[1], 1.5, 1e-9);
  EXPECT_NEAR(c.position[2], 4.0, 1e-9);
  ASSERT_TRUE(c.orientation);
  EXPECT_NEAR(c.orientation->angle_deg, 0.3 * 180 / M_PI, 1e-4);  // Coin keeps floats
  // fieldOfView is the smaller angle: the 48 rows.
  EXPECT_NEAR(sim.intrinsics().fy, 24 / std::tan(0.45), 1e-5);
}

}  // namespace
}  // namespace tof
